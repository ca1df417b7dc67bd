"""The planner in the loop of deep maximum-entropy IRL (``hapdata train --objective medirl``).

:class:`RRTStarVisitations` plans for a cost-map network in training
(:func:`hapdata.train.medirl.trainer.train_medirl`, the torch side;
:func:`hapdata.irl.planned_training.fit_medirl` wires it in): each call plans, for every
sample, RRT* paths on the sample's cost map through the executor (one task per sample, on a
:class:`~hapdata.executor.WorkerPool` that lives as long as the run) and rasterises each path
as the labels are drawn (:func:`hapdata.raster.rasterize_path`: the authors' thickness-3
line), so the planned visitation and the demonstration's label are the same kind of grid.

The planning problem is ``hapdata plan``'s (:func:`hapdata.plan.problem_from_episode`: the
input raster's obstacles and people, robot radius 0.2 m, the goal moved onto the window's
edge when beyond it), with the cost map as its cost grid (``cost='social'``, the plan stage's
slot for an externally computed cost) and a share ``bias`` of the samples drawn from its
cheap cells, as ``hapdata plan --model RUN`` plans on it; so the cost is learned on the
problems ``hapdata plan --model RUN`` plans on. This module sits above plan and train in the
layers; the workers import only it and plan (never torch).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError, HapdataError
from hapdata.eval.demonstrations import load_problem
from hapdata.executor import WorkerPool, run_batch
from hapdata.grid import GridSpec, RasterStyle
from hapdata.irl.visitations import goal_region, path_visitation, problem_visitations
from hapdata.metrics import mu
from hapdata.plan import RRTStarConfig, blocked_cells, plan
from hapdata.plan.batch import cost_map_problem_inputs
from hapdata.progress import ProgressMode
from hapdata.raster import rasterize_path
from hapdata.results import PredictionGrid

Float32Array = npt.NDArray[np.float32]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class VisitTask:
    """Plan on one sample's cost map (one item of a batch; plain data, picklable)."""

    episode_file: str
    cost: Float32Array
    """Cost per metre of every cell, ``(H, W)``."""
    seeds: tuple[int, ...]
    """One plan per seed."""
    iterations: int
    robot_radius_m: float
    measure: bool = False
    """Also measure μ of the plans to the demonstration."""
    bias: float = 0.0
    """Share of samples drawn from the cost map's cheap cells
    (:func:`hapdata.plan.batch.cost_map_problem_inputs`)."""


@dataclass(frozen=True)
class Visits:
    """What the plans of one task gave."""

    visitation: Float32Array
    """Mean rasterised visitation of the solved plans (0/1 per plan), ``(H, W)``; all 0 when
    none was solved."""
    solved: int
    mu_m: float = math.nan
    """Mean μ of the solved plans to the demonstration (``measure``; else NaN)."""
    cpu_s: float = 0.0


def visitation_grid(xy_m: npt.ArrayLike, grid: GridSpec, style: RasterStyle) -> Float32Array:
    """A path's visitation: 1 where the label raster would draw it, 0 elsewhere."""
    out: Float32Array = (rasterize_path(xy_m, grid, style) > 127).astype(np.float32)
    return out


def plan_visits(task: VisitTask) -> Visits:
    """Plan the task's RRT* paths and rasterise them (the module docstring)."""
    cpu0 = time.process_time()
    sample = load_problem(task.episode_file)
    density, cost = cost_map_problem_inputs(PredictionGrid(task.cost, sample.grid), task.bias)
    problem = dataclasses.replace(sample.problem, social_cost=cost, prediction=density)
    config = RRTStarConfig(max_iterations=task.iterations, max_time_s=0.0, cost="social",
                           bias=task.bias, robot_radius_m=task.robot_radius_m)
    total = np.zeros(sample.grid.shape, np.float32)
    solved = 0
    mus: list[float] = []
    for seed in task.seeds:
        outcome = plan(problem, config, seed=seed)
        if not outcome.stats.success or outcome.path is None:
            continue
        xy = outcome.path.xy_m
        total += visitation_grid(xy, sample.grid, sample.style)
        solved += 1
        if task.measure and sample.demo_xy_m is not None and len(sample.demo_xy_m) > 1:
            mus.append(mu(xy, sample.demo_xy_m))
    if solved:
        total /= solved
    return Visits(total, solved, float(np.mean(mus)) if mus else math.nan,
                  time.process_time() - cpu0)


def run_visits(fn: Callable[[Any], Visits], tasks: Sequence[Any], pool: WorkerPool,
               failed: str) -> list[Visits]:
    """Every task's :class:`Visits` in order (one task per sample on ``pool``), or one
    :class:`HapdataError` naming how many samples ``failed`` and the first reason."""
    report = run_batch(fn, list(tasks), pool=pool, desc="visitations", progress="never")
    if not report.ok:
        first = report.failed[0]
        raise HapdataError(f"medirl: {report.n_failed} of {len(report)} samples {failed}; "
                           f"first: {first.describe()}")
    return list(report.done)


class RRTStarVisitations:
    """:class:`hapdata.train.planners.VisitationPlanner` on a :class:`WorkerPool`."""

    def __init__(self, pool: WorkerPool, robot_radius_m: float,
                 progress: ProgressMode = "never") -> None:
        self.pool = pool
        self.robot_radius_m = robot_radius_m
        self.progress = progress
        self.cpu_s = 0.0
        """CPU time of every plan so far, in the workers, seconds."""

    def visitations(self, files: Sequence[str], costs: Float32Array,
                    seeds: Sequence[Sequence[int]], iterations: int, *, measure: bool,
                    bias: float = 0.0,
                    ) -> tuple[Float32Array, npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        tasks = [VisitTask(f, np.ascontiguousarray(c, np.float32), tuple(s), iterations,
                           self.robot_radius_m, measure, bias)
                 for f, c, s in zip(files, costs, seeds, strict=True)]
        done = run_visits(plan_visits, tasks, self.pool, "could not be planned on")
        self.cpu_s += sum(v.cpu_s for v in done)
        return (np.stack([v.visitation for v in done]),
                np.array([v.solved for v in done], np.int64),
                np.array([v.mu_m for v in done], np.float64))

    def demonstrations(self, files: Sequence[str]) -> None:
        """None: the labels are the demonstrations' visitations (the plans are rasterised
        as they are drawn)."""


@dataclass(frozen=True)
class ExactTask:
    """The exact expected visitation of one sample's cost map (plain data, picklable)."""

    episode_file: str
    cost: Float32Array
    """Cost per metre of every cell, ``(H, W)``."""
    beta: float
    robot_radius_m: float
    solved_as: int
    """What a solved sample counts as in :attr:`Visits.solved` (the plans it stands for)."""


def goal_radius_m() -> float:
    """The goal region's radius: RRT*'s (the region its plans, and so its demonstrations,
    stop in)."""
    return float(RRTStarConfig().goal_radius_m)


def exact_visits(task: ExactTask) -> Visits:
    """The task's exact expected visitation, metres per cell (:mod:`hapdata.irl.visitations`
    on ``hapdata plan``'s problem of the episode)."""
    cpu0 = time.process_time()
    sample = load_problem(task.episode_file)
    try:
        v = problem_visitations(sample.problem, task.cost.astype(np.float64), task.beta,
                                robot_radius_m=task.robot_radius_m,
                                goal_radius_m=goal_radius_m())
    except ConfigError as exc:
        raise HapdataError(f"{task.episode_file}: {exc}") from exc
    return Visits(v.visitation_m.astype(np.float32), task.solved_as if v.solved else 0,
                  math.nan, time.process_time() - cpu0)


def demonstration_visitation(episode_file: str, robot_radius_m: float) -> Float32Array:
    """The demonstration's length in each cell, metres ``(H, W)``, as the exact estimator's
    paths are measured: up to (and through) the first cell of the goal region it enters, 0
    in the cells the robot may not enter (no path of the model reaches them, so their cost
    has no gradient); all 0 without a demonstration."""
    sample = load_problem(episode_file)
    out = np.zeros(sample.grid.shape, np.float32)
    if sample.demo_xy_m is None or len(sample.demo_xy_m) < 2:
        return out
    blocked = blocked_cells(sample.problem, robot_radius_m, True)
    goal = goal_region(sample.problem, goal_radius_m(), blocked)
    visits = path_visitation(sample.demo_xy_m, sample.grid, until=goal)
    visits[blocked] = 0.0
    out[:] = visits
    return out


class ExactVisitations:
    """:class:`hapdata.train.planners.VisitationPlanner` with the exact expected
    visitations (one task per sample on a :class:`WorkerPool`); the validation plans
    (``measure``) are ``sampled``'s RRT* plans, so validation μ is measured as with the RRT*
    estimator. The demonstrations' visitations are their lengths per cell
    (:func:`demonstration_visitation`), kept per episode file."""

    def __init__(self, pool: WorkerPool, robot_radius_m: float, beta: float,
                 sampled: RRTStarVisitations) -> None:
        self.pool = pool
        self.robot_radius_m = robot_radius_m
        self.beta = beta
        self.sampled = sampled
        self.cpu_s = 0.0
        """CPU time of every exact visitation so far, in the workers, seconds."""
        self._demos: dict[str, Float32Array] = {}

    def visitations(self, files: Sequence[str], costs: Float32Array,
                    seeds: Sequence[Sequence[int]], iterations: int, *, measure: bool,
                    bias: float = 0.0,
                    ) -> tuple[Float32Array, npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        if measure:  # (μ needs a path: RRT* plans, as `hapdata plan --model` makes them)
            return self.sampled.visitations(files, costs, seeds, iterations, measure=True,
                                            bias=bias)
        tasks = [ExactTask(f, np.ascontiguousarray(c, np.float32), self.beta,
                           self.robot_radius_m, len(s))
                 for f, c, s in zip(files, costs, seeds, strict=True)]
        done = run_visits(exact_visits, tasks, self.pool, "had no visitations")
        self.cpu_s += sum(v.cpu_s for v in done)
        return (np.stack([v.visitation for v in done]),
                np.array([v.solved for v in done], np.int64),
                np.full(len(done), math.nan))

    def demonstrations(self, files: Sequence[str]) -> Float32Array:
        for f in files:
            if f not in self._demos:
                self._demos[f] = demonstration_visitation(f, self.robot_radius_m)
        return np.stack([self._demos[f] for f in files])
