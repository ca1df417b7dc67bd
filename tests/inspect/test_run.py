"""``log_run``: a training run directory's curves and sample predictions."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from hapdata.grid import GridSpec
from hapdata.inspect import Logged, is_run_dir, log_run
from hapdata.inspect import entities as ent
from hapdata.inspect.run import curve_entity
from hapdata.mcapio import write_episode
from tests.episodes import make_episode
from tests.inspect.factories import write_run_dir
from tests.inspect.recording import Recording, verify


def _log(tmp_path: Path, run_dir: Path, *, samples: int = 3) -> tuple[Recording, Logged]:
    path = tmp_path / "run.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(path)
    logged = log_run(run_dir, stream, samples=samples)
    stream.flush()
    stream.disconnect()
    verify(path)
    return Recording(path), logged


def test_curve_entities() -> None:
    assert curve_entity("train_loss") == "loss/train"
    assert curve_entity("val_precision") == "precision/val"
    assert curve_entity("lr") == "lr"


def test_curves_without_samples(tmp_path: Path) -> None:
    run = write_run_dir(tmp_path / "my run", epochs=4)
    assert is_run_dir(run)
    rec, logged = _log(tmp_path, run)
    rows = rec.rows("/runs/my_run/loss/train", "Scalars:scalars")
    assert [r["epoch"] for r in rows] == [1, 2, 3, 4]
    np.testing.assert_allclose([r["Scalars:scalars"][0] for r in rows], [1, 1 / 2, 1 / 3, 1 / 4])
    val = [r["Scalars:scalars"][0] for r in rec.rows("/runs/my_run/mse/val", "Scalars:scalars")]
    assert math.isnan(val[0])
    assert val[1] == pytest.approx(0.3)
    assert {"/runs/my_run/lr", "/runs/my_run/seconds", "/runs/my_run/loss/val"} <= rec.entities
    # The loss and MSE charts: PNG pictures, static (shown whatever the timeline).
    for metric in ("loss", "mse"):
        png = bytes(rec.one(f"/runs/my_run/charts/{metric}", "EncodedImage:blob")[0])
        assert png.startswith(b"\x89PNG")
        assert "EncodedImage:blob" in rec.static[f"/runs/my_run/charts/{metric}"]
    summary = rec.one("/runs/my_run/summary", "TextDocument:text")[0]
    assert "no sample predictions" in summary
    assert "tiny" in summary
    assert logged.counts == {"epochs": 4, "samples": 0, "curves": 6, "sample_errors": 1}


def test_not_a_run(tmp_path: Path) -> None:
    from hapdata.errors import FileError

    (tmp_path / "metrics.csv").write_text("a,b\n1,2\n")
    stream = rr.RecordingStream(ent.APPLICATION_ID)
    with pytest.raises(FileError, match=r"metrics\.csv: not a hapdata metrics table"):
        log_run(tmp_path, stream)


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run trained for one epoch on 8 episodes of 48 x 48 (2 val, 2 test)."""
    from hapdata.dataset import index_dataset, write_split
    from hapdata.dataset.split import Split
    from hapdata.train import TrainConfig, train

    data = tmp_path_factory.mktemp("data")
    ids = [f"ep{i}" for i in range(8)]
    for i, eid in enumerate(ids):
        write_episode(make_episode(eid, people=1 + i % 3, grid=GridSpec(48, 48, 0.05)),
                      data / f"{eid}.mcap")
    index_dataset(data, progress="never")
    write_split(data, Split("tiny", {"train": tuple(ids[:4]), "val": tuple(ids[4:6]),
                                     "test": tuple(ids[6:])}))
    run = tmp_path_factory.mktemp("runs") / "run"
    train(TrainConfig.build(dataset_dir=str(data), split="tiny", run_dir=str(run), epochs=1,
                      batch_size=4, threads=1), progress="never")
    return run


def test_sample_predictions(tmp_path: Path, trained_run: Path) -> None:
    rec, logged = _log(tmp_path, trained_run, samples=5)
    assert logged.counts["samples"] == 2  # the test part has two
    for k in range(2):
        base = f"/runs/run/samples/{k}"
        [fmt] = rec.one(f"{base}/prediction", "GridMap:format")
        assert (fmt["width"], fmt["height"]) == (48, 48)
        np.testing.assert_allclose(rec.one(f"{base}/prediction", "GridMap:translation"),
                                   [[-1.2, -1.2, 0.02]], atol=1e-6)
        assert rec.has(f"{base}/input", "GridMap:data")
        assert rec.has(f"{base}/path", "LineStrips3D:strips")
        assert "MSE" in rec.one(f"{base}/info", "TextDocument:text")[0]
        assert rec.has(f"{base}/prediction/legend", "GridMap:data")
    assert [r["epoch"] for r in rec.rows("/runs/run/loss/val", "Scalars:scalars")] == [1]
    assert [t.split(" (MSE ")[0] for t in logged.titles] == ["ep6", "ep7"]


@pytest.fixture(scope="module")
def medirl_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A medirl run (``hapdata train --objective medirl``) trained for two epochs on six
    synthetic episodes (4 learning, 1 validation, 1 test)."""
    from hapdata.dataset import index_dataset, write_split
    from hapdata.dataset.split import Split
    from hapdata.irl.planned_training import fit_medirl
    from hapdata.model.config import ModelConfig
    from hapdata.synth import SynthConfig, generate_dataset
    from hapdata.train import MedirlConfig, TrainConfig

    data = tmp_path_factory.mktemp("medirl-data")
    assert generate_dataset(data, 6, seed=5, config=SynthConfig(
        expert="rrtstar", rrt_iterations=2000, smooth=False, round_corners_m=0.0),
        workers=1, progress="never").ok
    ids = sorted(index_dataset(data, progress="never").table["episode_id"].astype(str))
    write_split(data, Split("tiny", {"train": tuple(ids[:4]), "val": (ids[4],),
                                     "test": (ids[5],)}))
    run = tmp_path_factory.mktemp("medirl-runs") / "costs"
    fit_medirl(TrainConfig.build(dataset_dir=str(data), split="tiny", run_dir=str(run), epochs=2,
                           batch_size=4, objective="medirl", model=ModelConfig(head="cost"),
                           device="cpu", precision="fp32", threads=1,
                           medirl=MedirlConfig(iterations=1000, val_iterations=1000)),
               workers=1, progress="never")
    return run


def test_a_medirl_run_shows_its_mu_and_its_cost_maps(tmp_path: Path, medirl_run: Path) -> None:
    from hapdata.train.history import MEDIRL_TABLE

    assert is_run_dir(medirl_run)
    assert not (medirl_run / "metrics.csv").exists()
    rec, logged = _log(tmp_path, medirl_run, samples=2)
    # its validation loss is μ to the demonstration, charted as such; no "loss" chart
    history = MEDIRL_TABLE.read(medirl_run / "history.csv")
    mu = [r["Scalars:scalars"][0] for r in rec.rows("/runs/costs/mu_m/val", "Scalars:scalars")]
    np.testing.assert_allclose(mu, [r["val_loss"] for r in history])
    assert rec.has("/runs/costs/surrogate/train", "Scalars:scalars")
    assert logged.charts == (("mu_m", "validation μ to the demonstration (m)"),
                             ("mse", "visitation MSE"))
    for metric in ("mu_m", "mse"):
        png = bytes(rec.one(f"/runs/costs/charts/{metric}", "EncodedImage:blob")[0])
        assert png.startswith(b"\x89PNG")
    assert "/runs/costs/charts/loss" not in rec.entities
    # the sample is the learned cost map (per metre, within the head's bounds)
    assert logged.counts["samples"] == 1
    info = rec.one("/runs/costs/samples/0/info", "TextDocument:text")[0]
    assert "cost map" in info
    assert "MSE" not in info
    low, high = (float(v) for v in info.split("cost map ")[1].split(" per metre")[0].split("-"))
    assert 1.0 <= low < high <= 11.0
    summary = rec.one("/runs/costs/summary", "TextDocument:text")[0]
    assert "best val μ" in summary
    assert "medirl" in summary


def test_a_run_selected_by_mu_charts_its_validation_mu(tmp_path: Path) -> None:
    from hapdata.train.history import FCN_TABLE

    run = write_run_dir(tmp_path / "by mu", epochs=3)
    mus = [0.5, 0.3, 0.4]
    FCN_TABLE.write(run / "metrics.csv", [
        {"epoch": e, "train_loss": 1 / e, "val_loss": 0.5 / e, "train_mse": 1 / e,
         "val_mse": 0.5 / e, "val_mu_m": m, "val_mu_median_m": m / 2, "val_solved": 1.0,
         "lr": 1e-3, "seconds": 2.0} for e, m in zip((1, 2, 3), mus, strict=True)])
    rec, logged = _log(tmp_path, run)
    # Its loss is the MSE (the same columns): one chart says both.
    assert logged.charts == (("loss", "loss (MSE)"),
                             ("mu_m", "validation μ to the demonstration (m)"))
    got = [r["Scalars:scalars"][0] for r in rec.rows("/runs/by_mu/mu_m/val", "Scalars:scalars")]
    np.testing.assert_allclose(got, mus)
    for metric in ("loss", "mu_m"):
        png = bytes(rec.one(f"/runs/by_mu/charts/{metric}", "EncodedImage:blob")[0])
        assert png.startswith(b"\x89PNG")
    assert "/runs/by_mu/charts/mse" not in rec.entities
    summary = rec.one("/runs/by_mu/summary", "TextDocument:text")[0]
    assert "best val μ | 0.300 m" in summary
    assert "validation μ of plans" in summary


def test_a_run_selected_by_a_smoothed_mu_says_so(tmp_path: Path) -> None:
    from hapdata.train.history import FCN_TABLE

    run = write_run_dir(tmp_path / "smooth", epochs=3)
    mus, smoothed = [0.5, 0.3, 0.4], [0.5, 0.4, 0.35]
    FCN_TABLE.write(run / "metrics.csv", [
        {"epoch": e, "train_loss": 1 / e, "val_loss": 0.5 / e, "train_mse": 1 / e,
         "val_mse": 0.5 / e, "val_mu_m": m, "val_mu_median_m": m / 2, "val_solved": 1.0,
         "lr": 1e-3, "seconds": 2.0, "val_mu_smooth_m": s}
        for e, m, s in zip((1, 2, 3), mus, smoothed, strict=True)])
    rec, _ = _log(tmp_path, run)
    summary = rec.one("/runs/smooth/summary", "TextDocument:text")[0]
    assert "the mean of the last epochs" in summary
    assert "best val μ | 0.300 m" in summary
    assert "best smoothed val μ | 0.350 m" in summary
