"""Training runs: where a resumed run writes, two writers of one folder, a checkpoint pair
cut in two by a kill, a damaged grid cache."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import safetensors.torch
import torch

from hapdata.errors import HapdataError
from hapdata.train.data.store import CACHE_SUBDIR, GridStore
from tests.faults import corpus
from tests.faults.corpus import hapdata, snapshot

TRAIN = ("--split", "tiny", "--batch-size", "4", "--seed", "3", "--test-split-part", "-",
         "--no-progress")


def train(capsys: pytest.CaptureFixture[str], dataset: Path, run: Path, epochs: int,
          *extra: str) -> corpus.Ran:
    return hapdata(capsys, "train", dataset, "-o", run, "--epochs", str(epochs), *TRAIN,
                   *extra)


def weights(run: Path, name: str = "last") -> dict[str, torch.Tensor]:
    return safetensors.torch.load_file(run / f"{name}.safetensors")


def same(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def _trained(dataset: Path, folder: Path, epochs: int) -> Path:
    from hapdata.train import TrainConfig
    from hapdata.train import train as train_run

    run = folder / "run"
    train_run(TrainConfig.build(dataset_dir=str(dataset), split="tiny", run_dir=str(run),
                          epochs=epochs, batch_size=4, seed=3, test_part="-"),
              progress="never")
    return run


@pytest.fixture(scope="module")
def one_epoch(tiny_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run of one epoch (its last and best checkpoints are epoch 1's)."""
    return _trained(tiny_dataset, tmp_path_factory.mktemp("one"), 1)


@pytest.fixture(scope="module")
def two_epochs(tiny_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same run, uninterrupted, for two epochs."""
    return _trained(tiny_dataset, tmp_path_factory.mktemp("two"), 2)


def test_a_resumed_copy_writes_into_the_copy(one_epoch: Path, two_epochs: Path,
                                             tiny_dataset: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    original = snapshot(one_epoch)
    copy = Path(shutil.copytree(one_epoch, tmp_path / "copy"))
    ran = train(capsys, tiny_dataset, copy, 2, "--resume").ok()
    assert f"run in {copy}" in ran.out
    assert snapshot(one_epoch) == original  # the original is untouched
    assert same(weights(copy), weights(two_epochs))  # and the copy resumed exactly


def test_a_moved_run_or_an_edited_run_dir_resumes_where_it_is(one_epoch: Path,
                                                               tiny_dataset: Path,
                                                               tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[
                                                                   str]) -> None:
    moved = Path(shutil.copytree(one_epoch, tmp_path / "B"))
    config = moved / "config.json"
    data = json.loads(config.read_text())
    elsewhere = tmp_path / "elsewhere"
    data["config"]["run_dir"] = str(elsewhere)  # as if moved from there, or edited
    config.write_text(json.dumps(data))
    train(capsys, tiny_dataset, moved, 2, "--resume").ok()
    assert not elsewhere.exists()
    assert json.loads(config.read_text())["config"]["run_dir"] == "."  # where it is
    assert json.loads((moved / "last.json").read_text())["epoch"] == 2


def test_a_second_writer_of_a_run_folder_is_refused(tiny_dataset: Path, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    from hapdata.files import folder_lock

    run = tmp_path / "run"
    run.mkdir()
    with folder_lock(run):  # another process training into it (a lock is per open file)
        ran = train(capsys, tiny_dataset, run, 1)
    line = ran.refused(run, f"is in use: another hapdata process (pid {os.getpid()}) is "
                            f"training into it")
    assert "choose another folder" in line
    assert sorted(p.name for p in run.iterdir()) == [".hapdata.lock"]


def test_a_killed_writer_does_not_leave_its_run_folder_locked(tmp_path: Path) -> None:
    from hapdata.files import folder_lock

    run = tmp_path / "run"
    run.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from hapdata.files import folder_lock\n"
                               "with folder_lock(sys.argv[1]):\n"
                               "    print('locked', flush=True); time.sleep(600)", str(run)],
        stdout=subprocess.PIPE, text=True)
    assert holder.stdout is not None
    assert holder.stdout.readline() == "locked\n"
    from hapdata.errors import FileError

    with pytest.raises(FileError, match=rf"pid {holder.pid}\) is writing into it"), \
            folder_lock(run):
        pass
    holder.kill()
    holder.wait(30)
    with folder_lock(run):  # the operating system released it with the process
        pass


def test_a_checkpoint_pair_cut_by_a_kill_resumes_from_best(one_epoch: Path, two_epochs: Path,
                                                           tiny_dataset: Path, tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]
                                                           ) -> None:
    # Epoch 2 wrote its last.safetensors, then the process died before last.json: the JSON
    # is epoch 1's and does not match the tensors.
    run = Path(shutil.copytree(one_epoch, tmp_path / "run"))
    shutil.copy(two_epochs / "last.safetensors", run / "last.safetensors")
    hapdata(capsys, "plan", corpus.episode(tmp_path / "e.mcap"), "-o", tmp_path / "p",
            "--model", run, "--iterations", "5", "--no-progress").ok()  # best is whole
    ran = train(capsys, tiny_dataset, run, 2, "--resume").ok()
    assert "resuming from the best checkpoint instead (epoch 1)" in ran.err
    assert "last.safetensors: corrupt" in ran.err
    assert same(weights(run), weights(two_epochs))  # exact, as if never killed


def _cache_files(dataset: Path) -> list[Path]:
    return sorted((dataset / CACHE_SUBDIR).glob("*.grids"))


@pytest.mark.parametrize("damage", ["flip", "truncate"])
def test_a_damaged_grid_cache_is_rebuilt_not_trained_on(tmp_path: Path, damage: str,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    from tests.train.episodes import make_dataset

    ds = make_dataset(tmp_path / "ds", 6, parts={"train": 4, "val": 2})
    train(capsys, ds, tmp_path / "r1", 1).ok()
    (grids,) = _cache_files(ds)
    good = grids.read_bytes()
    stat = grids.stat()
    if damage == "flip":
        corpus.flipped(grids, grids, at=0.4)
    else:
        grids.write_bytes(good[: len(good) // 2])
    os.utime(grids, ns=(stat.st_atime_ns, stat.st_mtime_ns))  # the mtime kept
    with pytest.raises(HapdataError, match=r"delete .*\.\* and it is built again"):
        GridStore(grids.with_suffix(".json"))
    ran = train(capsys, ds, tmp_path / "r2", 1).ok()
    assert f"hapdata: note: {grids}: " in ran.err
    assert "building the training cache again" in ran.err
    assert grids.read_bytes() == good
    assert same(weights(tmp_path / "r1"), weights(tmp_path / "r2"))
