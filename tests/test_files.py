"""``hapdata.files``: atomic writes, the JSON writer, the rule for finding episode files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hapdata.errors import CheckpointError, ConfigError, FileError
from hapdata.files import (
    atomic_output,
    find_mcap_files,
    json_text,
    walk_mcap,
    write_atomic,
    write_json,
)

# --- atomic writes ---------------------------------------------------------------------------


def test_write_atomic_writes_whole_files_and_names_the_target(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    assert write_atomic(target, b"{}\n") == target
    assert target.read_bytes() == b"{}\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary left
    missing = tmp_path / "no-such-folder" / "m.csv"
    with pytest.raises(CheckpointError) as info:
        write_atomic(missing, b"x", what="the metrics", error=CheckpointError)
    message = str(info.value)
    assert message.startswith(f"{missing}: cannot write the metrics: ")
    assert "\n" not in message


def test_atomic_replace_of_an_existing_file(tmp_path: Path) -> None:
    target = tmp_path / "t.bin"
    target.write_bytes(b"old")
    write_atomic(target, b"new content")
    assert target.read_bytes() == b"new content"
    assert [p.name for p in tmp_path.iterdir()] == ["t.bin"]


def _fail_half_way(target: Path, exc: Exception, what: str | None = None) -> None:
    with atomic_output(target, what=what) as out:
        out.write(b"half of it")
        raise exc


def test_an_exception_leaves_no_partial_file(tmp_path: Path) -> None:
    target = tmp_path / "t.bin"
    target.write_bytes(b"previous")
    with pytest.raises(RuntimeError, match="boom"):  # not a write error: propagates as is
        _fail_half_way(target, RuntimeError("boom"))
    assert target.read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["t.bin"]
    fresh = tmp_path / "fresh.bin"
    with pytest.raises(RuntimeError):
        _fail_half_way(fresh, RuntimeError("boom"))
    assert not fresh.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["t.bin"]


def test_write_errors_name_the_target_and_hapdata_errors_pass_through(tmp_path: Path) -> None:
    target = tmp_path / "t.bin"
    with pytest.raises(FileError) as info:
        _fail_half_way(target, ValueError("a value the format cannot hold"), "the table")
    assert str(info.value) == (f"{target}: cannot write the table: a value the format "
                               f"cannot hold (ValueError)")
    with pytest.raises(FileError) as info:
        _fail_half_way(target, ValueError("bad"))
    assert info.value.reason == "bad (ValueError)"  # what=None: the bare reason
    # An error about another file (an input read inside the block) keeps its own message.
    with pytest.raises(ConfigError) as config_info:
        _fail_half_way(target, ConfigError("input.mcap: wrong"), "the table")
    assert str(config_info.value) == "input.mcap: wrong"
    assert list(tmp_path.iterdir()) == []


# --- JSON ------------------------------------------------------------------------------------


def _strict(text: str) -> object:
    """Parse as a strict JSON parser would: no NaN, Infinity or -Infinity tokens."""
    def refuse(token: str) -> object:
        raise ValueError(f"not JSON: {token}")
    return json.loads(text, parse_constant=refuse)


def test_json_nan_and_infinities_become_null(tmp_path: Path) -> None:
    path = write_json(tmp_path / "a.json", {"nan": math.nan, "inf": math.inf,
                                            "list": [1.5, -math.inf], "ok": 0.25})
    text = path.read_text(encoding="utf-8")
    assert _strict(text) == {"nan": None, "inf": None, "list": [1.5, None], "ok": 0.25}
    assert _strict(json_text({"x": np.float32("nan")})) == {"x": None}


def test_json_one_indent_utf8_newline_and_plain_values(tmp_path: Path) -> None:
    value = {"b": (1, 2), "a": Path("x") / "y.mcap", "μ": np.float64(0.5),
             "n": np.int64(3), "grid": np.arange(3, dtype=np.uint8), "flag": np.bool_(True),
             7: None}
    text = write_json(tmp_path / "b.json", value).read_text(encoding="utf-8")
    assert text == ('{\n "b": [\n  1,\n  2\n ],\n "a": "x/y.mcap",\n "μ": 0.5,\n "n": 3,\n'
                    ' "grid": [\n  0,\n  1,\n  2\n ],\n "flag": true,\n "7": null\n}\n')
    assert list(json.loads(json_text({"b": 1, "a": 2}, sort_keys=True))) == ["a", "b"]


def test_json_of_an_object_it_cannot_hold_is_a_bug_and_writes_nothing(tmp_path: Path) -> None:
    with pytest.raises(TypeError):
        write_json(tmp_path / "c.json", {"x": object()})
    assert list(tmp_path.iterdir()) == []


# --- finding episode files -------------------------------------------------------------------


def _touch(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"")
    return path


def test_a_folder_is_searched_recursively_skipping_hidden_names(tmp_path: Path) -> None:
    root = tmp_path / "data"
    for rel in ("b.mcap", "a.mcap", "sub/c.mcap", "sub/deeper/d.mcap", "notes.txt",
                "e.MCAP", ".hidden.mcap", ".ep.mcap.tmp-0123abcd", ".cache/x.mcap",
                "sub/.git/y.mcap", "sub/z.mcap.bak"):
        _touch(root / rel)
    found = find_mcap_files([root])
    assert [p.relative_to(root).as_posix() for p in found] == [
        "a.mcap", "b.mcap", "sub/c.mcap", "sub/deeper/d.mcap"]
    assert walk_mcap(root) == found


def test_files_given_are_taken_as_they_are(tmp_path: Path) -> None:
    hidden = _touch(tmp_path / ".odd.mcap")
    other = _touch(tmp_path / "episode.bin")
    folder = tmp_path / "f"
    inside = _touch(folder / "a.mcap")
    # Order of the arguments; a file reached twice is kept once, where it came first.
    assert find_mcap_files([other, folder, hidden, inside, folder]) == [other, inside, hidden]
    assert find_mcap_files([]) == []
    (tmp_path / "empty").mkdir()
    assert find_mcap_files([tmp_path / "empty"]) == []


def test_a_missing_path_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(FileError, match="no such file or folder") as info:
        find_mcap_files([tmp_path / "nope.mcap"])
    assert info.value.path == tmp_path / "nope.mcap"


def test_the_given_folder_may_be_hidden(tmp_path: Path) -> None:
    root = tmp_path / ".datasets" / "one"
    ep = _touch(root / "a.mcap")
    assert find_mcap_files([root]) == [ep]
    assert find_mcap_files([tmp_path / ".datasets"]) == [ep]


def test_symlinks(tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"
    far = _touch(elsewhere / "far.mcap")
    root = tmp_path / "data"
    near = _touch(root / "near.mcap")
    (root / "link.mcap").symlink_to(far)
    (root / "linked-folder").symlink_to(elsewhere, target_is_directory=True)
    (root / "loop").symlink_to(root, target_is_directory=True)
    # Links to files are taken; links to folders below the given one are not followed.
    assert find_mcap_files([root]) == [root / "link.mcap", near]
    # A folder given as a link is searched; the file it shares with "link.mcap" counts once.
    assert find_mcap_files([root / "linked-folder", root]) == [
        root / "linked-folder" / "far.mcap", near]


def test_walk_claims_folders_instead_of_searching_them(tmp_path: Path) -> None:
    _touch(tmp_path / "run" / "inside.mcap")
    a = _touch(tmp_path / "a.mcap")
    z = _touch(tmp_path / "z" / "z.mcap")
    assert walk_mcap(tmp_path, claim=lambda p: p.name == "run") == [a, tmp_path / "run", z]
    assert walk_mcap(tmp_path / "absent") == []
