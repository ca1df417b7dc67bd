"""Exports never delete what they did not write (hapdata.exports.staging, hapdata.manifest):

- OUT that appears or changes while an export runs (another export, a user's file) is never
  replaced: the export that finds it so at its end fails with one line and is not kept.
- ``--overwrite`` replaces only an earlier export of the same kind, never a folder of user
  files or another kind of export.
- What a killed export leaves (its hidden staging folder, an earlier export moved aside) is
  swept by the next export into the same folder.
- A dataset folder whose path has a colon (``ds:1``) is a local path like any other.
"""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from hapdata.manifest import read_manifest
from tests.exports.datasets import write_dataset
from tests.faults.corpus import ENTRYPOINT, hapdata, hapdata_process, snapshot


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Five episodes with frames (both exports take them), indexed, split ``halves``."""
    return write_dataset(tmp_path_factory.mktemp("exports") / "ds")


def _kind(folder: Path) -> str | None:
    manifest = read_manifest(folder)
    return None if manifest is None else manifest.kind


def _hidden(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


# --- OUT appears or changes while the export runs ----------------------------------------

def test_two_exports_into_one_folder_at_once_keep_one_whole(dataset: Path,
                                                            tmp_path: Path) -> None:
    """The issue's case: ``export lerobot DS -o O & export hf DS -o O``. Both printed
    "wrote O" and the first export was gone; now the one that ends second fails."""
    out = tmp_path / "O"
    procs = {kind: subprocess.Popen([sys.executable, "-c", ENTRYPOINT, "export", kind,
                                     str(dataset), "-o", str(out), "--no-progress"],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for kind in ("lerobot", "hf")}
    ended = {kind: (proc.wait(timeout=240), proc.communicate()[1])
             for kind, proc in procs.items()}
    winners = [kind for kind, (code, _) in ended.items() if code == 0]
    assert len(winners) == 1, ended
    loser = "hf" if winners == ["lerobot"] else "lerobot"
    code, err = ended[loser]
    assert code == 1
    assert "Traceback" not in err
    assert err.startswith(f"hapdata export {loser}: error: {out}: "), err
    assert len(err.strip().splitlines()) == 1, err
    assert ("appeared while this export ran" in err or "filled while this export ran" in err
            or "exists and is not empty" in err), err
    assert _kind(out) == f"export-{winners[0]}"  # the winner's export, whole
    assert _hidden(tmp_path) == []  # the loser's staging folder is gone


def test_a_file_put_in_out_while_exporting_is_never_deleted(
        dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    import hapdata.exports.huggingface as hf

    out = tmp_path / "O"
    read = hf.episode_images

    def read_then_a_user_writes(path: str) -> tuple[str, bytes, bytes]:
        out.mkdir(exist_ok=True)
        (out / "notes.txt").write_text("mine")  # (a user, while the export runs)
        return read(path)

    monkeypatch.setattr(hf, "episode_images", read_then_a_user_writes)
    ran = hapdata(capsys, "export", "hf", dataset, "-o", out, "--no-progress")
    ran.refused(out, "appeared while this export ran")
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    assert _hidden(tmp_path) == []


def test_overwrite_keeps_an_earlier_export_that_changed_meanwhile(
        dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    import hapdata.exports.huggingface as hf

    out = tmp_path / "O"
    hapdata(capsys, "export", "hf", dataset, "-o", out, "--no-progress").ok()
    read = hf.episode_images

    def read_then_a_user_writes(path: str) -> tuple[str, bytes, bytes]:
        (out / "data" / "notes.txt").write_text("mine")
        return read(path)

    monkeypatch.setattr(hf, "episode_images", read_then_a_user_writes)
    ran = hapdata(capsys, "export", "hf", dataset, "-o", out, "--overwrite", "--no-progress")
    ran.refused(out, "data/notes.txt appeared in it while this export ran")
    assert (out / "data" / "notes.txt").read_text() == "mine"
    assert _kind(out) == "export-hf"
    assert _hidden(tmp_path) == []


# --- --overwrite replaces only the command's own kind of folder --------------------------

def test_overwrite_never_deletes_a_folder_of_user_files(dataset: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    """The issue's case: ``mkdir -p D/sub; echo x > D/notes.txt; export hf DS -o D
    --overwrite`` exited 0 and the notes were gone."""
    d = tmp_path / "D"
    (d / "sub").mkdir(parents=True)
    (d / "notes.txt").write_text("x\n")
    before = snapshot(d)
    for kind in ("hf", "lerobot"):
        ran = hapdata(capsys, "export", kind, dataset, "-o", d, "--overwrite", "--no-progress")
        ran.refused(d, "is not a folder hapdata wrote (no hapdata.json; it holds notes.txt")
    hidden_only = tmp_path / "H"
    hidden_only.mkdir()
    (hidden_only / ".config").write_text("mine")
    hapdata(capsys, "export", "hf", dataset, "-o", hidden_only, "--overwrite",
            "--no-progress").refused(hidden_only, "holds hidden files and no hapdata.json")
    assert snapshot(d) == before
    assert (hidden_only / ".config").read_text() == "mine"


def test_overwrite_replaces_its_own_kind_only(dataset: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "O"
    hapdata(capsys, "export", "hf", dataset, "-o", out, "--no-progress").ok()
    before = snapshot(out)
    ran = hapdata(capsys, "export", "lerobot", dataset, "-o", out, "--overwrite",
                  "--no-progress")
    ran.refused(out, "is a Hugging Face export (hapdata export hf); --overwrite replaces "
                     "only a LeRobot export")
    assert snapshot(out) == before
    hapdata(capsys, "export", "hf", dataset, "-o", out, "--split", "halves", "--overwrite",
            "--no-progress").ok()
    assert sorted(p.name for p in (out / "data").iterdir()) == [
        "test-00000-of-00001.parquet", "train-00000-of-00001.parquet"]
    assert _hidden(tmp_path) == []


# --- what a killed export leaves is swept --------------------------------------------------

KILLED_WHILE_WRITING = """
import os, signal, sys
from pathlib import Path
from hapdata.exports.staging import staged_folder
with staged_folder(Path(sys.argv[1]), source=Path(sys.argv[2]), kind="export-hf") as tmp:
    (tmp / "data").mkdir()
    (tmp / "data" / "part.parquet").write_bytes(b"half of a shard")
    os.kill(os.getpid(), signal.SIGKILL)
"""

# Killed between its two moves: the earlier export aside, the new one not yet in place.
KILLED_BETWEEN_THE_MOVES = """
import os, signal, sys
from pathlib import Path
import hapdata.exports.staging as staging
state = staging.folder_state
def kill_once_aside(folder):
    if ".old-" in folder.name:
        os.kill(os.getpid(), signal.SIGKILL)
    return state(folder)
staging.folder_state = kill_once_aside
with staging.staged_folder(Path(sys.argv[1]), source=Path(sys.argv[2]), kind="export-hf",
                           overwrite=True) as tmp:
    (tmp / "new.txt").write_text("new")
"""


def _killed(code: str, out: Path, dataset: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", code, str(out), str(dataset)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == -signal.SIGKILL, proc.stderr


def test_the_staging_folder_of_a_killed_export_is_swept(dataset: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    out = tmp_path / "O"
    _killed(KILLED_WHILE_WRITING, out, dataset)
    left = _hidden(tmp_path)
    assert len(left) == 1
    assert left[0].startswith(".O.tmp-")
    assert not out.exists()
    mine = tmp_path / ".O.tmp-notmine"  # a hidden folder of the user's, not a staging one
    mine.mkdir()
    # (a new process, as a user runs it: what is stale is older than the command's start)
    hapdata_process("export", "hf", dataset, "-o", out, "--no-progress").ok()
    assert _hidden(tmp_path) == [".O.tmp-notmine"]
    assert _kind(out) == "export-hf"


def test_an_earlier_export_moved_aside_by_a_killed_export_comes_back(
        dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "O"
    hapdata(capsys, "export", "hf", dataset, "-o", out, "--no-progress").ok()
    before = snapshot(out)
    _killed(KILLED_BETWEEN_THE_MOVES, out, dataset)
    assert not out.exists()  # killed between the moves: neither export has the name
    assert len(_hidden(tmp_path)) == 2  # the earlier export aside, the new one staged
    ran = hapdata_process("export", "hf", dataset, "-o", out, "--no-progress")
    ran.refused(out, "exists and is not empty")  # the earlier export is back first
    assert snapshot(out) == before
    assert _hidden(tmp_path) == []


# --- a colon in a dataset folder's path ---------------------------------------------------

def test_a_dataset_folder_with_a_colon_in_its_name(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """The issue's case: ``hapdata index ds:1`` worked, then split, export and train failed
    with pyarrow's "Unrecognized filesystem type in URI" (a relative path with a colon)."""
    from tests.train.episodes import make_dataset

    monkeypatch.chdir(tmp_path)
    write_dataset(tmp_path / "ds:1")
    hapdata(capsys, "index", "ds:1").ok()
    hapdata(capsys, "split", "ds:1", "--ratios", "0.6,0.4", "--parts", "train,test").ok()
    hapdata(capsys, "export", "hf", "ds:1", "-o", "hf:1", "--no-progress").ok()
    hapdata(capsys, "export", "lerobot", "ds:1", "-o", "lr:1", "--no-progress").ok()
    assert (_kind(tmp_path / "hf:1"), _kind(tmp_path / "lr:1")) == ("export-hf",
                                                                    "export-lerobot")
    make_dataset(tmp_path / "grids:1", 6, parts={"train": 4, "val": 2})  # (48 x 48: fast)
    hapdata(capsys, "train", "grids:1", "--split", "tiny", "-o", "run:1", "--epochs", "1",
            "--batch-size", "2", "--precision", "fp32", "--no-progress").ok()
    assert (tmp_path / "run:1" / "best.json").is_file()
