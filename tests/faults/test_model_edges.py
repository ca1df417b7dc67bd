"""Model and checkpoint edges of the hostile pass (issue 29, point 6): each a one-line
refusal before anything is written, or a re-run that repairs what was lost."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from hapdata.cli.main import main
from hapdata.mcapio import write_episode
from tests.episodes import make_episode


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    assert "SystemExit" not in err
    assert len(err.splitlines()) == 1, err
    return err


def test_a_garbage_model_leaves_no_output_folder(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """``plan --model garbage.h5`` used to fail but leave ``OUT/plan.json`` behind."""
    episode = write_episode(make_episode(), tmp_path / "ep.mcap")
    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(b"not an hdf5 file at all\n")
    out = tmp_path / "out"
    assert main(["plan", str(episode), "-o", str(out), "--model", str(garbage),
                 "--iterations", "100", "--no-progress"]) != 0
    assert "garbage.h5: not an HDF5 file" in _one_line(capsys)
    assert not out.exists()


def test_a_run_whose_best_checkpoint_was_lost_is_trained_again(
        trained_run_copy: Path, tiny_dataset: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A finished run without its best checkpoint used to fail on every re-run (``reproduce``
    expects ``best.json``) and never repair it: resuming it trains it again, to the same
    weights."""
    from hapdata.model.checkpoint import load_checkpoint

    before = load_checkpoint(trained_run_copy, "best")
    for name in ("best.json", "best.safetensors"):
        (trained_run_copy / name).unlink()
    assert main(["train", str(tiny_dataset), "--split", "tiny", "-o", str(trained_run_copy),
                 "--resume", "--no-progress"]) == 0
    assert "the run starts again from its first epoch" in capsys.readouterr().err
    after = load_checkpoint(trained_run_copy, "best")
    assert after.epoch == before.epoch
    for name, tensor in before.model_state.items():  # the same weights, bit for bit
        assert after.model_state[name].equal(tensor), name


def test_reproduce_checks_its_models_before_the_first_step(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``reproduce --init-from pretrained:nosuch`` used to fail only after ingest, index and
    split."""
    out = tmp_path / "repro"
    assert main(["reproduce", "synthetic-paper", "-o", str(out), "--n", "30",
                 "--init-from", "pretrained:nosuch", "--no-progress"]) != 0
    assert "pretrained:nosuch: no such pretrained model" in _one_line(capsys)
    assert not out.exists()
    assert main(["reproduce", "synthetic-paper", "-o", str(out), "--n", "30",
                 "--medirl-init-from", str(tmp_path / "nowhere"), "--no-progress"]) != 0
    assert "nowhere: no such file or folder (--medirl-init-from" in _one_line(capsys)
    assert not out.exists()


def test_an_ensemble_where_one_network_is_expected_says_so(
        trained_run: Path, tiny_dataset: Path, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    """An ensemble given as ``--init-from`` used to say "best.json: no such checkpoint
    file"."""
    assert main(["ensemble", str(trained_run), "pretrained:synthetic-paper", "-o",
                 str(tmp_path / "ens")]) == 0
    capsys.readouterr()
    assert main(["train", str(tiny_dataset), "--split", "tiny", "-o", str(tmp_path / "ft"),
                 "--init-from", str(tmp_path / "ens"), "--no-progress"]) != 0
    assert "is several networks, not one (use one of its members)" in _one_line(capsys)
    assert not (tmp_path / "ft").exists()
    assert main(["export", "onnx", str(tmp_path / "ens"), "-o", str(tmp_path / "m.onnx")]) != 0
    assert "is several networks" in _one_line(capsys)


@pytest.mark.slow
def test_a_distributed_resume_of_a_run_whose_checkpoints_are_both_broken_is_one_line(
        tiny_dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``train --resume --nproc 2`` with both checkpoints truncated used to print
    "SystemExit: 143" and torch tracebacks from the ranks (2 runs in 5)."""
    run = tmp_path / "run"
    argv = ["train", str(tiny_dataset), "--split", "tiny", "-o", str(run), "--epochs", "1",
            "--batch-size", "4", "--nproc", "2", "--device", "cpu", "--precision", "fp32",
            "--test-split-part", "-", "--no-progress"]
    assert main(argv) == 0
    capsys.readouterr()
    for name in ("best.safetensors", "last.safetensors"):
        data = (run / name).read_bytes()
        (run / name).write_bytes(data[: len(data) // 2])
    kept = sorted(p.name for p in run.iterdir())
    assert main([*argv, "--resume"]) != 0
    assert "last.safetensors: " in _one_line(capsys)
    assert sorted(p.name for p in run.iterdir()) == kept
    shutil.rmtree(run)
