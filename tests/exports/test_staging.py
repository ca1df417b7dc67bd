"""hapdata.exports.staging: an export folder appears whole or not at all."""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.errors import ConfigError, FileError
from hapdata.exports.staging import staged_folder
from hapdata.manifest import MANIFEST_FILE, read_manifest


def _export(out: Path, source: Path, name: str, *, overwrite: bool = False) -> None:
    """A tiny "export" of one file ``name``."""
    with staged_folder(out, source=source, kind="export-hf", overwrite=overwrite) as tmp:
        (tmp / name).write_text(name)


def test_the_folder_appears_only_when_the_block_ends(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with staged_folder(out, source=tmp_path / "ds", kind="export-hf") as tmp:
        (tmp / "a.txt").write_text("a")
        assert not out.exists()
        assert tmp.parent == tmp_path
        assert tmp.name.startswith(".out.tmp-")
    assert (out / "a.txt").read_text() == "a"
    manifest = read_manifest(out)  # the export says what it is
    assert manifest is not None
    assert manifest.kind == "export-hf"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_failure_leaves_the_previous_export_and_no_temporary_folder(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _export(out, tmp_path / "ds", "old.txt")

    def fail() -> None:
        with staged_folder(out, source=tmp_path / "ds", kind="export-hf",
                           overwrite=True) as tmp:
            (tmp / "new.txt").write_text("new")
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        fail()
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST_FILE, "old.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_overwrite_replaces_and_otherwise_a_non_empty_folder_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _export(out, tmp_path / "ds", "old.txt")
    with pytest.raises(FileError, match="not empty"), \
            staged_folder(out, source=tmp_path, kind="export-hf"):
        pass
    _export(out, tmp_path / "ds", "new.txt", overwrite=True)
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST_FILE, "new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_an_empty_folder_is_used(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    _export(out, tmp_path / "ds", "a")
    assert (out / "a").exists()


@pytest.mark.parametrize("out", [".", ".."])
def test_the_source_folder_and_its_parents_are_never_the_target(tmp_path: Path,
                                                                out: str) -> None:
    source = tmp_path / "ds"
    source.mkdir()
    with pytest.raises(ConfigError, match="dataset folder"), \
            staged_folder(source / out, source=source, kind="export-hf", overwrite=True):
        pass
    assert source.is_dir()


def test_a_file_is_not_a_target(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("")
    with pytest.raises(FileError, match="not a folder"), \
            staged_folder(tmp_path / "f", source=tmp_path / "ds", kind="export-hf",
                          overwrite=True):
        pass
