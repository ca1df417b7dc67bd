"""Real training on tiny data: loss goes down, artefacts, determinism, exact resume."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import safetensors.torch
import torch

from hapdata.errors import ConfigError, HapdataError
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.config import ModelConfig
from hapdata.train import TrainConfig, train
from hapdata.train.config import Loss
from hapdata.train.results import EpochRecord


def config(dataset: Path, run: Path, **kw: object) -> TrainConfig:
    base: dict[str, object] = {"epochs": 2, "batch_size": 4, "seed": 7}
    base.update(kw)
    return TrainConfig.build(dataset_dir=str(dataset), split="tiny", run_dir=str(run),
                       **base)  # type: ignore[arg-type]


def weights(run: Path, name: str = "last") -> dict[str, torch.Tensor]:
    return safetensors.torch.load_file(run / f"{name}.safetensors")


def test_tiny_run_learns_and_writes_everything(tiny_dataset: Path, tmp_path: Path) -> None:
    seen: list[EpochRecord] = []
    out = train(config(tiny_dataset, tmp_path / "run", epochs=3), progress="never",
                on_epoch=seen.append)
    run = out.run_dir
    assert [int(r.row["epoch"]) for r in seen] == [1, 2, 3]
    losses = [r["train_loss"] for r in out.history]
    assert losses[-1] < losses[0]
    assert out.history[-1]["val_loss"] < out.history[0]["val_loss"]
    for name in ("config.json", "metrics.csv", "loss.png", "best.json", "best.safetensors",
                 "last.json", "last.safetensors", "eval-tiny-test.json"):
        assert (run / name).stat().st_size > 0, name
    assert (run / "loss.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.DictReader((run / "metrics.csv").open()))
    assert len(rows) == 3
    assert {"train_mse", "val_precision", "val_recall"} <= set(rows[0])
    assert out.test is not None
    assert out.test.part == "test"
    assert out.test.episodes == 2
    assert 0 < out.test.scores["mse"] < 0.1
    best = load_checkpoint(run, "best")
    assert best.epoch == out.best_epoch
    assert load_checkpoint(run, "last").epoch == 3


def test_same_seed_same_weights(tiny_dataset: Path, tmp_path: Path) -> None:
    a = train(config(tiny_dataset, tmp_path / "a", test_part="-"), progress="never")
    b = train(config(tiny_dataset, tmp_path / "b", test_part="-"), progress="never")
    wa, wb = weights(a.run_dir), weights(b.run_dir)
    assert wa.keys() == wb.keys()
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    c = train(config(tiny_dataset, tmp_path / "c", test_part="-", seed=8), progress="never")
    assert not torch.equal(wa["model.out.weight"], weights(c.run_dir)["model.out.weight"])


def test_resume_is_exact(tiny_dataset: Path, tmp_path: Path) -> None:
    whole = train(config(tiny_dataset, tmp_path / "whole", epochs=3, test_part="-"),
                  progress="never")
    part = config(tiny_dataset, tmp_path / "part", epochs=1, test_part="-")
    first = train(part, progress="never")
    assert first.epochs_done == 1
    rest = train(part.with_fields(epochs=3), resume=True, progress="never")
    assert rest.epochs_done == 3
    assert len(rest.history) == 3
    ww, wr = weights(whole.run_dir), weights(rest.run_dir)
    assert all(torch.equal(ww[k], wr[k]) for k in ww)  # model and Adam state
    assert [r["val_loss"] for r in rest.history] == [r["val_loss"] for r in whole.history]


def test_existing_run_and_resume_mismatch_refused(tiny_dataset: Path, tmp_path: Path) -> None:
    cfg = config(tiny_dataset, tmp_path / "run", epochs=1, test_part="-")
    train(cfg, progress="never")
    with pytest.raises(ConfigError, match="already holds a run"):
        train(cfg, progress="never")
    with pytest.raises(ConfigError,
                       match=r"--resume: optim\.lr was 0\.001 in the saved run, now 0\.1"):
        train(cfg.with_fields(lr=0.1), resume=True, progress="never")


def test_patience_stops_early(tiny_dataset: Path, tmp_path: Path) -> None:
    # a learning rate of 0 never improves after the first epoch
    out = train(config(tiny_dataset, tmp_path / "run", epochs=5, lr=1e-12, patience=1,
                       test_part="-"), progress="never")
    assert out.stopped_early
    assert out.epochs_done < 5


@pytest.mark.parametrize(("loss", "encoding"), [("bce", "six"), ("dice", "multi")])
def test_variants_train(tiny_dataset: Path, tmp_path: Path, loss: Loss, encoding: str) -> None:
    channels = 4 if encoding == "multi" else 1
    cfg = config(tiny_dataset, tmp_path / "run", epochs=1, loss="mse", test_part="-"
                 ).with_fields(loss=loss, encoding=encoding,
                               model=ModelConfig(in_channels=channels, head="sigmoid"))
    out = train(cfg, progress="never")
    assert out.history[0]["val_loss"] > 0


def test_carved_validation_and_channel_check(tiny_dataset: Path, tmp_path: Path) -> None:
    out = train(config(tiny_dataset, tmp_path / "run", epochs=1).with_fields(split="novalid"),
                progress="never")
    assert out.parts.val_part == "train[carved]"
    assert len(out.parts.val) == 2
    assert len(out.parts.train) == 16
    with pytest.raises(ConfigError, match="4 channel"):
        train(config(tiny_dataset, tmp_path / "bad", encoding="multi"), progress="never")


def test_bf16_autocast_on_cpu(tiny_dataset: Path, tmp_path: Path) -> None:
    out = train(config(tiny_dataset, tmp_path / "run", epochs=2, precision="bf16",
                       test_part="-"), progress="never")
    assert out.runtime.startswith("cpu, bf16")
    assert out.history[-1]["train_loss"] < out.history[0]["train_loss"]


def test_rerun_recording(tiny_dataset: Path, tmp_path: Path) -> None:
    pytest.importorskip("rerun")
    rrd = tmp_path / "run.rrd"
    cfg = config(tiny_dataset, tmp_path / "run", epochs=1, test_part="-", rerun=str(rrd))
    with pytest.raises(ConfigError, match="pass the epoch log that writes it"):
        train(cfg, progress="never")  # (train does not import the viewer's layer)
    assert not rrd.exists()

    from hapdata.inspect.training_log import RerunLog

    train(cfg, progress="never", epoch_log=lambda: RerunLog(rrd, "run"))
    assert rrd.stat().st_size > 1000
    assert rrd.read_bytes()[:3] == b"RRF"


def test_init_from_starts_at_another_runs_best_weights(trained_run: Path, tiny_dataset: Path,
                                                       tmp_path: Path) -> None:
    # lr so small that one epoch leaves the weights where they started
    out = train(config(tiny_dataset, tmp_path / "ft", epochs=1, lr=1e-12, test_part="-",
                       init_from=str(trained_run)), progress="never")
    start = {k: v for k, v in weights(trained_run, "best").items() if k.startswith("model.")}
    after = weights(out.run_dir)
    assert start
    assert all(torch.allclose(start[k], after[k], rtol=0, atol=1e-9) for k in start)
    fresh = weights(train(config(tiny_dataset, tmp_path / "fresh", epochs=1, lr=1e-12,
                                 test_part="-"), progress="never").run_dir)
    assert not all(torch.allclose(start[k], fresh[k]) for k in start)


def test_init_from_another_network_is_refused(trained_run: Path, tiny_dataset: Path,
                                              tmp_path: Path) -> None:
    wide = ModelConfig(coarse_width=8)
    with pytest.raises(ConfigError, match=r"--init-from .* network"):
        train(config(tiny_dataset, tmp_path / "x", model=wide, init_from=str(trained_run)),
              progress="never")


def test_a_bad_init_from_leaves_no_run_folder(tiny_dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(HapdataError, match=r"none: no such file or folder \(--init-from: "):
        train(config(tiny_dataset, tmp_path / "r", init_from=str(tmp_path / "none")),
              progress="never")
    assert not (tmp_path / "r").exists()
