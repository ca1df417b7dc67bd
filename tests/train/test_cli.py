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


def test_a_ladder_grown_from_a_run_starts_as_that_network(
        trained_run: Path, tiny_dataset: Path, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    import json

    import numpy as np

    from hapdata.model.loading import load_model

    ladder = tmp_path / "ladder"
    # lr so small that one epoch leaves the weights where they started
    assert main(["train", str(tiny_dataset), "--split", "tiny", "-o", str(ladder),
                 "--init-from", str(trained_run), "--architecture", "ladder", "--lr", "1e-12",
                 "--epochs", "1", "--batch-size", "4", "--test-split-part", "-",
                 "--no-progress"]) == 0
    saved = json.loads((trained_run / "config.json").read_text())["config"]["model"]
    model = json.loads((ladder / "config.json").read_text())["config"]["model"]
    assert model == {**saved, "architecture": "ladder"}
    grids = np.random.default_rng(0).integers(0, 5, (2, 64, 64), dtype=np.uint8)
    theirs = load_model(trained_run).predict_batch(grids)
    assert theirs.max() > 0
    np.testing.assert_allclose(load_model(ladder).predict_batch(grids), theirs, atol=1e-5)
    capsys.readouterr()
    assert main(["info", str(ladder)]) == 0
    assert "MSFCN8 ladder (117,409 parameters)" in capsys.readouterr().out
    try:
        import onnxruntime as ort
    except ImportError:
        pass
    else:  # its skips export too, and the graph computes what torch does
        from hapdata.raster import encode

        onnx_file = tmp_path / "l.onnx"
        assert main(["export", "onnx", str(ladder), "-o", str(onnx_file)]) == 0
        big = np.random.default_rng(1).integers(0, 5, (2, 200, 200), dtype=np.uint8)
        session = ort.InferenceSession(str(onnx_file), providers=["CPUExecutionProvider"])
        got = session.run(["prediction"], {"input": encode(big, "five")})[0]
        np.testing.assert_allclose(got[:, 0], load_model(ladder).predict_batch(big),
                                   rtol=0, atol=1e-4)
    # and not the other way: a ladder's weights are not an MSFCN8's
    assert main(["train", str(tiny_dataset), "--split", "tiny", "-o", str(tmp_path / "back"),
                 "--init-from", str(ladder), "--architecture", "msfcn8", "--epochs", "1",
                 "--no-progress"]) == 1
    assert "is not this run's" in capsys.readouterr().err
    assert not (tmp_path / "back").exists()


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
