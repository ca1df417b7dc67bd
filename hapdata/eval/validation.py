"""Validation through the planner: plan validation episodes on a network's output, measure μ.

``hapdata train --select-by mu`` picks the FCN's best epoch by the μ of RRT* plans on its
predictions (:class:`PredictionPlanner`, a :class:`hapdata.train.planners.PathPlanner`;
:func:`hapdata.irl.planned_training.fit` wires it in; the medirl objective's planner is
:mod:`hapdata.irl.medirl`'s).

The planning problem is ``hapdata plan``'s, read once per worker process
(:func:`hapdata.eval.demonstrations.load_problem`), with the prediction in it, planned as
``hapdata plan --model RUN`` plans on a path prediction (``cost='prediction'``, the run's
bias, prediction scale and α, an iteration budget and a seed per episode: reproducible).
This module sits above plan and train in the layers; the workers import only it and plan
(never torch).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from hapdata.errors import HapdataError
from hapdata.eval.demonstrations import load_problem
from hapdata.executor import WorkerPool, run_batch
from hapdata.metrics import mu
from hapdata.plan import RRTStarConfig, plan
from hapdata.results import PredictionGrid

if TYPE_CHECKING:
    from hapdata.train import SelectionConfig


@dataclass(frozen=True)
class PredictionTask:
    """Plan once on one episode's prediction (plain data, picklable)."""

    episode_file: str
    prediction: npt.NDArray[np.float32]
    """The network's prediction on the episode's grid, ``(H, W)``."""
    seed: int
    iterations: int
    bias: float
    prediction_scale: str
    alpha: float
    robot_radius_m: float


@dataclass(frozen=True)
class PlannedMu:
    """What the plan of one task gave."""

    solved: bool
    mu_m: float
    """μ of the plan to the demonstration (NaN: unsolved, or no demonstration)."""


def plan_on_prediction(task: PredictionTask) -> PlannedMu:
    """Plan the task's RRT* path on its prediction and measure it (the module docstring)."""
    sample = load_problem(task.episode_file)
    problem = dataclasses.replace(sample.problem,
                                  prediction=PredictionGrid(task.prediction, sample.grid))
    config = RRTStarConfig(max_iterations=task.iterations, max_time_s=0.0, cost="prediction",
                           bias=task.bias, prediction_scale=task.prediction_scale,
                           prediction_alpha=task.alpha, robot_radius_m=task.robot_radius_m)
    outcome = plan(problem, config, seed=task.seed)
    if not outcome.stats.success or outcome.path is None:
        return PlannedMu(False, math.nan)
    demo = sample.demo_xy_m
    if demo is None or len(demo) < 2:
        return PlannedMu(True, math.nan)
    return PlannedMu(True, mu(outcome.path.xy_m, demo))


class PredictionPlanner:
    """:class:`hapdata.train.planners.PathPlanner` on a :class:`WorkerPool`."""

    def __init__(self, pool: WorkerPool) -> None:
        self.pool = pool

    def plan_mu(self, files: Sequence[str], predictions: npt.NDArray[np.float32],
                seeds: Sequence[int], settings: SelectionConfig
                ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        tasks = [PredictionTask(f, np.ascontiguousarray(p, np.float32), int(s),
                                settings.iterations, settings.bias, settings.prediction_scale,
                                settings.alpha, settings.robot_radius_m)
                 for f, p, s in zip(files, predictions, seeds, strict=True)]
        report = run_batch(plan_on_prediction, tasks, pool=self.pool, desc="validate",
                           progress="never")
        if not report.ok:
            first = report.failed[0]
            raise HapdataError(f"validation plans: {report.n_failed} of {len(report)} "
                               f"episodes could not be planned on; first: {first.describe()}")
        done = report.done
        return (np.array([d.mu_m for d in done], np.float64),
                np.array([d.solved for d in done], np.bool_))
