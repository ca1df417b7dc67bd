"""Validation through the planner (hapdata.eval.validation) and a run that selects its best
epoch by μ: what the plans measure, which epoch is kept, exact resume, and the CLI."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from hapdata.errors import ConfigError, HapdataError
from hapdata.eval.validation import PredictionPlanner, PredictionTask, plan_on_prediction
from hapdata.executor import WorkerPool
from hapdata.irl.planned_training import fit
from hapdata.mcapio import read_episode
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.config import ModelConfig
from hapdata.train import SelectionConfig, TrainConfig, train
from hapdata.train.history import FCN_TABLE, METRICS_FILE
from hapdata.train.loop import index_files
from hapdata.train.planners import selection_seed
from tests.irl.conftest import SPLIT

SETTINGS = SelectionConfig(by="mu", iterations=3000)


def select_config(data: Path, run_dir: Path, **fields: object) -> TrainConfig:
    base: dict[str, object] = {"epochs": 3, "batch_size": 4, "seed": 5, "device": "cpu",
                               "precision": "fp32", "selection": SETTINGS}
    return TrainConfig.build(dataset_dir=str(data), split=SPLIT, run_dir=str(run_dir),
                       **{**base, **fields})  # type: ignore[arg-type]


def _task(f: Path, prediction: np.ndarray, seed: int = 4) -> PredictionTask:
    return PredictionTask(str(f), prediction.astype(np.float32), seed, 4000, 0.7, "max", 30.0,
                          0.2)


def test_a_prediction_on_the_demonstration_plans_close_to_it(dataset: Path) -> None:
    # the label itself as the prediction draws the plan onto the demonstration; its mirror
    # image (a path on the other side of the robot) does not (measured on these scenes: μ
    # 0.06-0.08 m on the label, 0.11-0.88 m on its mirror image)
    on, off = [], []
    for f in sorted(dataset.glob("*.mcap"))[:6]:
        label = read_episode(f, frames=False).label_grid.astype(np.float32) / 255
        right = plan_on_prediction(_task(f, label))
        wrong = plan_on_prediction(_task(f, label[::-1, ::-1].copy()))
        assert right.solved
        assert wrong.solved
        assert right.mu_m < min(0.1, wrong.mu_m), (f.name, right.mu_m, wrong.mu_m)
        assert plan_on_prediction(_task(f, label)) == right  # seeded: the same plan again
        on.append(right.mu_m)
        off.append(wrong.mu_m)
    assert np.mean(off) > 3 * np.mean(on)


def test_the_planner_keeps_the_order_and_names_a_bad_file(dataset: Path,
                                                          tmp_path: Path) -> None:
    files = sorted(dataset.glob("*.mcap"))[:3]
    labels = np.stack([read_episode(f, frames=False).label_grid for f in files]) / 255
    with WorkerPool(2) as pool:
        planner = PredictionPlanner(pool)
        mu, ok = planner.plan_mu([str(f) for f in files], labels.astype(np.float32),
                                 [1, 2, 3], dataclasses.replace(SETTINGS, bias=0.7))
        assert ok.all()
        for i, f in enumerate(files):
            one = plan_on_prediction(PredictionTask(str(f), labels[i].astype(np.float32),
                                                    i + 1, 3000, 0.7, "raw", 3.0, 0.2))
            assert mu[i] == one.mu_m
        with pytest.raises(HapdataError, match=r"nope\.mcap"):
            planner.plan_mu([str(tmp_path / "nope.mcap")], labels[:1].astype(np.float32),
                            [1], SETTINGS)


def test_a_run_keeps_the_epoch_of_the_lowest_validation_mu(dataset: Path,
                                                           tmp_path: Path) -> None:
    run = tmp_path / "mu"
    result = fit(select_config(dataset, run), workers=1, progress="never")
    rows = FCN_TABLE.read(run / METRICS_FILE)
    assert [r["epoch"] for r in rows] == [1, 2, 3]
    assert all(np.isfinite(r["val_mu_m"]) and r["val_solved"] == 1 for r in rows)
    mus = [r["val_mu_m"] for r in rows]
    assert result.best_epoch == 1 + int(np.argmin(mus))  # ties: the earlier epoch
    assert result.best_val_loss == min(mus)
    assert load_checkpoint(run, "best").epoch == result.best_epoch
    assert (run / "loss.png").stat().st_size > 0

    # stopped after one epoch and resumed: the weights and the μ of the uninterrupted run
    part = tmp_path / "part"
    fit(select_config(dataset, part, epochs=1), workers=1, progress="never")
    resumed = fit(select_config(dataset, part), resume=True, workers=2, progress="never")
    assert [r["val_mu_m"] for r in FCN_TABLE.read(part / METRICS_FILE)] == mus
    assert resumed.best_epoch == result.best_epoch
    a = load_checkpoint(run, "last").model_state
    b = load_checkpoint(part, "last").model_state
    assert all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)

    # the same run selected by loss trains the same weights and keeps the lowest loss
    by_loss = fit(select_config(dataset, tmp_path / "loss", selection=SelectionConfig()),
                  workers=1, progress="never")
    losses = [r["val_loss"] for r in FCN_TABLE.read(tmp_path / "loss" / METRICS_FILE)]
    assert losses == [r["val_loss"] for r in rows]
    assert by_loss.best_epoch == 1 + int(np.argmin(losses))
    c = load_checkpoint(tmp_path / "loss", "last").model_state
    assert all(np.array_equal(a[k].numpy(), c[k].numpy()) for k in a)


def test_selection_by_mu_needs_a_planner_and_one_process(dataset: Path,
                                                         tmp_path: Path) -> None:
    config = select_config(dataset, tmp_path / "r", epochs=1)
    with pytest.raises(ConfigError, match="pass a planner"):
        train(config, progress="never")
    with pytest.raises(ConfigError, match="one process"):
        fit(config.with_fields(nproc=2), workers=1, progress="never")
    assert not (tmp_path / "r").exists()
    with pytest.raises(ConfigError, match="selection"):
        TrainConfig.build(dataset_dir="d", split="s", run_dir="r", objective="medirl",
                    model=ModelConfig(head="cost"), selection=SelectionConfig(by="mu"))


def test_the_cli_selects_by_mu(dataset: Path, tmp_path: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    from hapdata.cli.main import main
    from hapdata.train import load_config

    run = tmp_path / "cli"
    assert main(["train", str(dataset), "--split", SPLIT, "-o", str(run), "--epochs", "2",
                 "--batch-size", "4", "--device", "cpu", "--select-by", "mu",
                 "--select-iterations", "2000", "--select-scale", "max", "--select-alpha",
                 "30", "--workers", "1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "mu " in out.splitlines()[0]
    assert "best epoch" in out
    assert ": val mu " in out
    saved = load_config(run).selection
    assert (saved.by, saved.iterations, saved.prediction_scale, saved.alpha) == (
        "mu", 2000, "max", 30.0)
    assert main(["train", str(dataset), "--split", SPLIT, "-o", str(tmp_path / "bad"),
                 "--select-by", "mu", "--select-bias", "2", "--no-progress"]) == 2
    assert capsys.readouterr().err.strip().startswith("hapdata train: error: --select-bias")


def test_a_smoothed_score_keeps_the_epoch_of_the_lowest_mean_of_the_last_epochs(
        dataset: Path, tmp_path: Path) -> None:
    smooth = dataclasses.replace(SETTINGS, smooth=2)
    run = tmp_path / "smooth"
    result = fit(select_config(dataset, run, epochs=4, selection=smooth), workers=1,
                 progress="never")
    rows = FCN_TABLE.read(run / METRICS_FILE)
    mus = [r["val_mu_m"] for r in rows]
    scores = [float(np.mean(mus[max(0, i - 1):i + 1])) for i in range(len(mus))]
    assert [r["val_mu_smooth_m"] for r in rows] == pytest.approx(scores, abs=1e-12)
    assert result.best_epoch == 1 + int(np.argmin(scores))  # ties: the earlier epoch
    assert result.best_val_loss == pytest.approx(min(scores), abs=1e-12)
    assert load_checkpoint(run, "best").epoch == result.best_epoch
    assert (run / "loss.png").stat().st_size > 0

    # the smoothing changes the choice, not the training: the raw μ of an unsmoothed run
    plain = FCN_TABLE.read(fit(select_config(dataset, tmp_path / "plain", epochs=4),
                               workers=1, progress="never").run_dir / METRICS_FILE)
    assert [r["val_mu_m"] for r in plain] == mus

    # resumed after two epochs, the window reaches back into the saved table
    part = tmp_path / "part"
    fit(select_config(dataset, part, epochs=2, selection=smooth), workers=1, progress="never")
    fit(select_config(dataset, part, epochs=4, selection=smooth), resume=True, workers=1,
        progress="never")
    assert [r["val_mu_smooth_m"] for r in FCN_TABLE.read(part / METRICS_FILE)] == \
        pytest.approx(scores, abs=1e-12)

    # patience counts the smoothed score
    patient = tmp_path / "patient"
    fit(select_config(dataset, patient, epochs=4, patience=1, selection=smooth), workers=1,
        progress="never")
    stop = next((i + 1 for i in range(1, 4) if scores[i] >= min(scores[:i])), 4)
    assert len(FCN_TABLE.read(patient / METRICS_FILE)) == stop


class _Recording:
    """The real planner, with what it was asked and what it measured kept."""

    def __init__(self, planner: PredictionPlanner) -> None:
        self.planner = planner
        self.calls: list[tuple[list[str], list[int], np.ndarray]] = []

    def plan_mu(self, files: Sequence[str], predictions: np.ndarray, seeds: Sequence[int],
                settings: SelectionConfig) -> tuple[np.ndarray, np.ndarray]:
        mu, ok = self.planner.plan_mu(files, predictions, seeds, settings)
        self.calls.append((list(files), list(seeds), mu))
        return mu, ok


def test_several_plans_per_bag_are_seeded_apart_and_averaged_per_episode(
        dataset: Path, tmp_path: Path) -> None:
    def planned(seeds: int) -> tuple[_Recording, dict[str, float]]:
        config = select_config(dataset, tmp_path / f"s{seeds}", epochs=1,
                               selection=dataclasses.replace(SETTINGS, seeds=seeds))
        with WorkerPool(2) as pool:
            recording = _Recording(PredictionPlanner(pool))
            result = train(config, progress="never", planner=recording)
        return recording, result.history[-1]

    one, row1 = planned(1)
    three, row3 = planned(3)
    files = [f for call in one.calls for f in call[0]]
    episode_of = {str(dataset / f): e for e, f in index_files(dataset).items()}
    ids = [episode_of[f] for f in files]
    assert [s for call in one.calls for s in call[1]] == [selection_seed(5, e) for e in ids]
    assert [f for call in three.calls for f in call[0]] == [f for f in files for _ in range(3)]
    seeds = [s for call in three.calls for s in call[1]]
    assert seeds == [selection_seed(5, e, j) for e in ids for j in range(3)]
    assert seeds[::3] == [s for call in one.calls for s in call[1]]  # plan 0: one plan's seed
    assert len(set(seeds)) == len(seeds)
    mu = np.concatenate([call[2] for call in three.calls]).reshape(len(ids), 3)
    assert np.isfinite(mu).all()
    assert row3["val_mu_m"] == pytest.approx(float(mu.mean(axis=1).mean()), abs=1e-12)
    assert row3["val_solved"] == 1
    assert row1["val_mu_m"] == pytest.approx(float(one.calls[0][2][0]), abs=1e-12)


def test_seeds_and_smooth_need_selection_by_mu(dataset: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    from hapdata.cli.main import main

    for field in ("seeds", "smooth"):
        with pytest.raises(ConfigError, match="need by = 'mu'"):
            TrainConfig.build(dataset_dir="d", split="s", run_dir="r",
                              selection=SelectionConfig(**{field: 2}))  # type: ignore[arg-type]
        option = f"--select-{field}"
        assert main(["train", str(dataset), "--split", SPLIT, "-o", str(tmp_path / "r"),
                     option, "2", "--no-progress"]) == 2
        assert capsys.readouterr().err.strip() == (
            f"hapdata train: error: {option}: an option of --select-by mu; this run selects "
            f"its best epoch by loss")
    assert main(["train", str(dataset), "--split", SPLIT, "-o", str(tmp_path / "r"),
                 "--select-by", "mu", "--select-seeds", "0", "--no-progress"]) == 2
    assert capsys.readouterr().err.strip().startswith("hapdata train: error: --select-seeds")
    assert not (tmp_path / "r").exists()

    from hapdata.train import load_config

    run = tmp_path / "cli"
    assert main(["train", str(dataset), "--split", SPLIT, "-o", str(run), "--epochs", "2",
                 "--batch-size", "4", "--device", "cpu", "--select-by", "mu",
                 "--select-iterations", "2000", "--select-seeds", "2", "--select-smooth", "2",
                 "--workers", "1", "--no-progress"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert ", smoothed " in lines[1]
    assert any(": val mu (mean of the last 2 epochs) " in line for line in lines)
    saved = load_config(run).selection
    assert (saved.seeds, saved.smooth) == (2, 2)
