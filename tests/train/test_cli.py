"""``hapdata train`` and the ``export onnx`` handler, through the real parser."""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.cli.main import main


def test_train_resume_and_evaluate(tiny_dataset: Path, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    args = ["train", str(tiny_dataset), "--split", "tiny", "-o", str(run), "--epochs", "1",
            "--batch-size", "4", "--no-progress"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "epoch 1/1" in out
    assert "test MSE" in out
    assert main(["train", str(tiny_dataset), "-o", str(run), "--resume", "--epochs", "2",
                 "--no-progress"]) == 0
    assert "epoch 2/2" in capsys.readouterr().out
    assert main(args) == 1  # the run exists and --resume is not given
    assert "already holds a run" in capsys.readouterr().err
    assert main(["train", str(tiny_dataset), "-o", str(run), "--evaluate-only",
                 "--test-split-part", "val", "--no-progress"]) == 0
    assert "tiny/val (2 episodes" in capsys.readouterr().out


def test_init_from_takes_the_network_of_that_run(trained_run: Path, tiny_dataset: Path,
                                                 tmp_path: Path) -> None:
    import json

    saved = json.loads((trained_run / "config.json").read_text())["config"]
    assert main(["train", str(tiny_dataset), "--split", "tiny", "-o", str(tmp_path / "ft"),
                 "--init-from", str(trained_run), "--epochs", "1", "--batch-size", "4",
                 "--test-split-part", "-", "--no-progress"]) == 0
    run = json.loads((tmp_path / "ft" / "config.json").read_text())["config"]
    # (recorded relative to the run folder: hapdata.references)
    assert (tmp_path / "ft" / run["init_from"]).resolve() == trained_run.resolve()
    assert run["model"] == saved["model"]
    assert run["encoding"] == saved["encoding"]


def test_train_usage_errors(tiny_dataset: Path, tmp_path: Path,
                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", str(tiny_dataset), "-o", str(tmp_path / "r")]) == 2  # a usage error
    assert "--split NAME is required" in capsys.readouterr().err
    assert main(["train", str(tiny_dataset), "--split", "nope", "-o", str(tmp_path / "r")]) == 1
    assert "no split 'nope'" in capsys.readouterr().err


def test_export_onnx_command(trained_run: Path, tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("onnx")
    assert main(["export", "onnx", str(trained_run), "-o", str(tmp_path / "m.onnx")]) == 0
    assert capsys.readouterr().out == f"wrote {tmp_path / 'm.onnx'}\n"
    assert (tmp_path / "m.onnx").stat().st_size > 100_000
