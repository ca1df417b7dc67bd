"""Validation through the planner: plan validation episodes on a network's output, measure μ.

Two learners plan in their loop: ``hapdata train --select-by mu`` picks the FCN's best epoch by
the μ of RRT* plans on its predictions (:class:`PredictionPlanner`, a
:class:`hapdata.train.selection.PathPlanner`; :func:`fit` wires it in), and the medirl
objective plans on its cost maps (``hapdata.irl.medirl``, which reads its episodes through
:func:`load_sample` too).

The planning problem is ``hapdata plan``'s (:func:`hapdata.plan.problem_from_episode`), with
the prediction in it, planned as ``hapdata plan --model RUN`` plans on a path prediction
(``cost='prediction'``, the run's bias, prediction scale and α, an iteration budget and a
seed per episode: reproducible). Episodes are read once per worker process (keyed by path,
size and modification time: the workers plan on the same episodes every epoch). This module
sits above plan and train in the layers; the workers import only it and plan (never torch).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError, HapdataError, PlanError
from hapdata.eval.measure import demonstration_path
from hapdata.executor import ExecutorKind, WorkerPool, run_batch
from hapdata.grid import GridSpec, RasterStyle
from hapdata.mcapio import read_episode
from hapdata.metrics import mu
from hapdata.plan import PlanningProblem, RRTStarConfig, plan, problem_from_episode
from hapdata.progress import ProgressMode
from hapdata.results import PredictionGrid

if TYPE_CHECKING:
    from hapdata.train import EpochRecord, SelectionConfig, TrainConfig, TrainResult

@dataclass(frozen=True)
class Sample:
    """One demonstration as a learner plans on it: its planning problem, its path (None if
    it has none) and its grid."""

    problem: PlanningProblem
    demo_xy_m: npt.NDArray[np.float64] | None
    grid: GridSpec
    style: RasterStyle


@functools.lru_cache(maxsize=1024)
def _read(file: str, size: int, mtime_ns: int) -> Sample:  # noqa: ARG001 (the cache's key)
    path = Path(file)
    episode = read_episode(path, frames=False)
    try:
        problem = problem_from_episode(episode)
    except (ConfigError, ValueError) as exc:
        raise PlanError(path, f"cannot build the planning problem: {exc}") from exc
    return Sample(problem, demonstration_path(episode), episode.grid, episode.style)


def load_sample(episode_file: str) -> Sample:
    """The planning problem, demonstration and raster geometry of an episode file, kept per
    process (see the module docstring)."""
    try:
        st = Path(episode_file).stat()
    except OSError:
        return _read(episode_file, -1, -1)  # reading it says what is wrong, on one line
    return _read(episode_file, st.st_size, st.st_mtime_ns)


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
    sample = load_sample(task.episode_file)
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
    """:class:`hapdata.train.selection.PathPlanner` on a :class:`WorkerPool`."""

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


def fit(config: TrainConfig, *, resume: bool = False, workers: int | None = None,
        executor: ExecutorKind = "local", address: str | None = None,
        progress: ProgressMode = "auto",
        on_epoch: Callable[[EpochRecord], None] | None = None) -> TrainResult:
    """Train the FCN run ``config`` describes (:func:`hapdata.train.train`), its validation
    plans on ``workers`` local processes (default: every CPU) or Ray when it selects by μ."""
    from hapdata.train import train  # torch: only when a run is trained

    if config.selection.by != "mu":
        return train(config, resume=resume, progress=progress, on_epoch=on_epoch)
    with WorkerPool(workers, executor=executor, address=address) as pool:
        return train(config, resume=resume, progress=progress, on_epoch=on_epoch,
                     planner=PredictionPlanner(pool))
