"""The exact visitation estimator in the medirl loop (hapdata.irl.medirl.ExactVisitations):
its visitations on the episodes' own planning problems, the demonstrations' visitations,
the gradient it gives a free cost map, and a whole run with it."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
import torch

from hapdata.eval.demonstrations import load_problem
from hapdata.executor import WorkerPool
from hapdata.irl.medirl import (
    ExactTask,
    ExactVisitations,
    RRTStarVisitations,
    demonstration_visitation,
    exact_visits,
)
from hapdata.irl.planned_training import fit_medirl
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.config import ModelConfig
from hapdata.plan import blocked_cells, path_cost
from hapdata.train import MedirlConfig, load_config
from hapdata.train.history import HISTORY_FILE, MEDIRL_TABLE
from hapdata.train.medirl.trainer import surrogate_loss
from tests.irl.test_medirl import medirl_config


def _files(dataset: Path) -> list[Path]:
    return sorted(dataset.glob("*.mcap"))


def test_exact_visits_on_an_episode(dataset: Path) -> None:
    f = str(_files(dataset)[0])
    sample = load_problem(f)
    blocked = blocked_cells(sample.problem, 0.2, True)
    cost = np.full(sample.grid.shape, 6.0, np.float32)
    v = exact_visits(ExactTask(f, cost, 80.0, 0.2, 2))
    assert v.solved == 2  # counts as the plans it stands for
    assert not v.visitation[blocked].any()
    # metres: at least the straight line from the robot to the goal region's edge
    assert sample.demo_xy_m is not None
    straight = float(np.linalg.norm(sample.problem.goal_xy_m)) - 0.2
    assert v.visitation.sum() > straight
    # the demonstration measured the same way: its length up to the goal region
    demo = demonstration_visitation(f, 0.2)
    assert not demo[blocked].any()
    length = float(np.linalg.norm(np.diff(sample.demo_xy_m, axis=0), axis=1).sum())
    assert straight < demo.sum() <= length + 1e-6
    # its ∫ c ds is the planner's cost of the same polyline (up to the goal region)
    c = 1.0 + np.random.default_rng(0).random(sample.grid.shape)
    assert float((demo * c).sum()) <= path_cost(sample.demo_xy_m, c, sample.grid) + 1e-9


def test_validation_plans_are_rrtstar(dataset: Path) -> None:
    files = [str(f) for f in _files(dataset)[:2]]
    costs = np.full((2, 200, 200), 6.0, np.float32)
    with WorkerPool(1) as pool:
        sampled = RRTStarVisitations(pool, 0.2)
        exact = ExactVisitations(pool, 0.2, 80.0, sampled)
        a = exact.visitations(files, costs, [[7], [8]], 2000, measure=True)
        b = sampled.visitations(files, costs, [[7], [8]], 2000, measure=True)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        assert np.isfinite(a[2]).all()
        visits, solved, mus = exact.visitations(files, costs, [[7, 9], [8, 10]], 2000,
                                                measure=False)
        assert solved.tolist() == [2, 2]
        assert np.isnan(mus).all()
        assert set(np.unique(visits.round(6))) - {0.0, 1.0}  # metres, not a 0/1 raster
        demos = exact.demonstrations(files)
        assert demos.shape == (2, 200, 200)
        assert sampled.demonstrations(files) is None  # type: ignore[func-returns-value]


def test_the_exact_gradient_brings_the_expectation_onto_the_demonstration(
        dataset: Path) -> None:
    """The loop without the network: descending the surrogate with the exact visitations on a
    free cost map moves the expected path onto the demonstration; ascending moves it away."""
    f = str(_files(dataset)[1])
    demo = demonstration_visitation(f, 0.2)

    def overlap(cost: np.ndarray) -> float:
        v = exact_visits(ExactTask(f, cost.astype(np.float32), 80.0, 0.2, 1)).visitation
        return float(np.minimum(v, demo).sum() / demo.sum())

    for sign in (1.0, -1.0):
        cost = np.full(demo.shape, 6.0)
        start = overlap(cost)
        for _ in range(10):
            v = exact_visits(ExactTask(f, cost.astype(np.float32), 80.0, 0.2, 1)).visitation
            c = torch.from_numpy(cost)[None].requires_grad_()
            surrogate_loss(c, torch.from_numpy(demo)[None].double(),
                           torch.from_numpy(v)[None].double(), torch.tensor([1]),
                           "raw").backward()  # type: ignore[no-untyped-call]
            assert c.grad is not None
            cost = np.clip(cost - sign * 40.0 * c.grad[0].numpy(), 1.0, 11.0)
        end = overlap(cost)
        if sign > 0:
            assert end > 0.8 > start, (start, end)
        else:
            assert end < start, (start, end)


class _OwnDemonstrations:
    """A planner whose learning visitations are its own demonstrations' (the length per cell,
    not the label): the gradient vanishes only if the loop takes its demonstrations from
    the planner, in whatever frame the network saw the scene."""

    def __init__(self, pool: WorkerPool) -> None:
        self.sampled = RRTStarVisitations(pool, 0.2)

    def visitations(self, files: Sequence[str], costs: npt.NDArray[np.float32],
                    seeds: Sequence[Sequence[int]], iterations: int, *, measure: bool,
                    bias: float = 0.0) -> tuple[npt.NDArray[np.float32],
                                                npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        if measure:
            return self.sampled.visitations(files, costs, seeds, iterations, measure=True,
                                            bias=bias)
        return self.demonstrations(files), np.ones(len(files), np.int64), np.zeros(len(files))

    def demonstrations(self, files: Sequence[str]) -> npt.NDArray[np.float32]:
        return np.stack([demonstration_visitation(f, 0.2) for f in files])


def test_the_loop_takes_the_demonstrations_from_the_planner(dataset: Path,
                                                            tmp_path: Path) -> None:
    from hapdata.model.network import build_model
    from hapdata.train.medirl.trainer import train_medirl

    config = dataclasses.replace(
        medirl_config(dataset, tmp_path / "own", epochs=1, augment="dihedral",
                      model=ModelConfig(head="cost", dropout=0.0)),
        medirl=MedirlConfig(visitations="exact", mass="raw", val_iterations=500))
    with WorkerPool(1) as pool:
        train_medirl(config, _OwnDemonstrations(pool), progress="never")
    torch.manual_seed(config.optim.seed)
    start = build_model(config.model).state_dict()
    end = load_checkpoint(tmp_path / "own", "last").model_state
    assert all(torch.equal(v, end[k]) for k, v in start.items())


def test_a_run_with_exact_visitations(dataset: Path, tmp_path: Path) -> None:
    config = dataclasses.replace(
        medirl_config(dataset, tmp_path / "exact", epochs=2),
        medirl=MedirlConfig(visitations="exact", beta=80.0, mass="raw", val_iterations=1000))
    run = fit_medirl(config, workers=1, progress="never")
    assert run.epochs_done == 2
    saved = load_config(tmp_path / "exact")
    assert (saved.medirl.visitations, saved.medirl.beta) == ("exact", 80.0)
    rows = MEDIRL_TABLE.read(tmp_path / "exact" / HISTORY_FILE)
    assert all(r["train_solved"] == 1.0 and np.isfinite(r["val_loss"]) for r in rows)
    # the estimate has no randomness of its own, and the tasks' order none: two workers
    # learn the weights one does
    two = config.with_fields(run_dir=str(tmp_path / "two"), epochs=1)
    one = config.with_fields(run_dir=str(tmp_path / "one"), epochs=1)
    fit_medirl(one, workers=1, progress="never")
    fit_medirl(two, workers=2, progress="never")
    a = load_checkpoint(tmp_path / "one", "last").model_state
    b = load_checkpoint(tmp_path / "two", "last").model_state
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_exact_visitations_from_the_command_line(dataset: Path, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    from hapdata.cli.main import main
    from tests.irl.conftest import SPLIT

    base = ["train", str(dataset), "--split", SPLIT, "--objective", "medirl", "--epochs", "1",
            "--batch-size", "4", "--val-iterations", "500", "--no-progress"]
    assert main([*base, "-o", str(tmp_path / "r"), "--visitations", "exact", "--beta",
                 "60"]) == 0
    medirl = load_config(tmp_path / "r").medirl
    assert (medirl.visitations, medirl.beta) == ("exact", 60.0)
    capsys.readouterr()
    assert main([*base, "-o", str(tmp_path / "bad"), "--visitations", "exact", "--beta",
                 "0"]) == 2
    assert capsys.readouterr().err.strip().startswith("hapdata train: error: --beta:")
