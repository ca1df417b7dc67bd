"""``hapdata.manifest``: every output folder declares its kind, and commands keep to theirs."""

from __future__ import annotations

import json
import threading
from pathlib import Path

import pytest

from hapdata.errors import FileError
from hapdata.manifest import (
    MANIFEST_FILE,
    Manifest,
    check_replaceable,
    claim_folder,
    read_manifest,
    require_manifest,
    write_manifest,
)


def test_claim_makes_the_folder_and_declares_it_first(tmp_path: Path) -> None:
    run = tmp_path / "a" / "run"
    manifest = claim_folder(run, "fcn-run", fields={"model_kind": "path-prediction"})
    assert manifest.kind == "fcn-run"
    data = json.loads((run / MANIFEST_FILE).read_text(encoding="utf-8"))
    assert data["format"] == "hapdata.folder"
    assert data["kind"] == "fcn-run"
    assert data["model_kind"] == "path-prediction"
    assert [p.name for p in run.iterdir()] == [MANIFEST_FILE]  # no temporary left
    back = read_manifest(run)
    assert back is not None
    assert back.kind == "fcn-run"
    assert back.fields == {"model_kind": "path-prediction"}


def test_claiming_a_folder_of_the_same_kind_again_keeps_it(tmp_path: Path) -> None:
    claim_folder(tmp_path / "r", "irl-run")
    (tmp_path / "r" / "history.csv").write_text("x\n")
    assert claim_folder(tmp_path / "r", "irl-run").kind == "irl-run"
    assert (tmp_path / "r" / "history.csv").exists()


def test_a_folder_of_another_kind_is_refused_naming_both(tmp_path: Path) -> None:
    claim_folder(tmp_path / "r", "fcn-run")
    with pytest.raises(FileError) as info:
        claim_folder(tmp_path / "r", "irl-run", command="hapdata irl fit")
    message = str(info.value)
    assert "\n" not in message
    assert "an FCN training run (hapdata train)" in message
    assert "an IRL run (hapdata irl fit)" in message
    assert read_manifest(tmp_path / "r") == Manifest("fcn-run", {})


def test_a_folder_of_user_files_is_refused_and_left_alone(tmp_path: Path) -> None:
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "notes.txt").write_text("mine\n")
    with pytest.raises(FileError, match="not a folder hapdata wrote"):
        claim_folder(tmp_path / "d", "plan")
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == ["notes.txt"]


def test_hidden_files_do_not_make_a_folder_non_empty(tmp_path: Path) -> None:
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / ".hapdata.lock").write_text("1\n")
    assert claim_folder(tmp_path / "d", "plan").kind == "plan"


def test_damaged_and_foreign_manifests_name_the_file(tmp_path: Path) -> None:
    (tmp_path / "d").mkdir()
    path = tmp_path / "d" / MANIFEST_FILE
    for text, reason in (("{", "corrupt or truncated"), ('{"format": "x"}', "no \"format\""),
                         ('{"format": "hapdata.folder", "version": 9, "kind": "plan"}',
                          "version 9"),
                         ('{"format": "hapdata.folder", "version": 1, "kind": "boat"}',
                          "unknown folder kind")):
        path.write_text(text)
        with pytest.raises(FileError) as info:
            read_manifest(tmp_path / "d")
        assert str(info.value).startswith(f"{path}: ")
        assert reason in str(info.value)


def test_require_manifest_says_what_was_expected(tmp_path: Path) -> None:
    with pytest.raises(FileError, match="no such folder"):
        require_manifest(tmp_path / "nope", wanted="a model")
    (tmp_path / "old").mkdir()
    with pytest.raises(FileError, match=r"not a model: it has no hapdata\.json"):
        require_manifest(tmp_path / "old", wanted="a model")


def test_only_one_of_two_racing_claims_of_different_kinds_wins(tmp_path: Path) -> None:
    target = tmp_path / "race"
    outcomes: list[str] = []

    def claim(kind: str) -> None:
        try:
            claim_folder(target, kind)  # type: ignore[arg-type]
            outcomes.append("ok")
        except FileError:
            outcomes.append("refused")

    threads = [threading.Thread(target=claim, args=(k,)) for k in ("export-hf",
                                                                   "export-lerobot")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(outcomes) == ["ok", "refused"]


def test_overwrite_replaces_only_its_own_kind(tmp_path: Path) -> None:
    assert check_replaceable(tmp_path / "absent", "export-hf") is None
    claim_folder(tmp_path / "hf", "export-hf")
    assert check_replaceable(tmp_path / "hf", "export-hf") is not None
    with pytest.raises(FileError,
                       match=r"is a Hugging Face export.*replaces only a LeRobot export"):
        check_replaceable(tmp_path / "hf", "export-lerobot")
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "notes.txt").write_text("x")
    with pytest.raises(FileError, match="never other files"):
        check_replaceable(tmp_path / "notes", "export-hf")
    (tmp_path / "empty").mkdir()
    assert check_replaceable(tmp_path / "empty", "export-hf") is None


def test_write_manifest_refuses_a_second_one(tmp_path: Path) -> None:
    write_manifest(tmp_path, Manifest("eval"))
    with pytest.raises(FileError, match="already exists"):
        write_manifest(tmp_path, Manifest("eval"))
