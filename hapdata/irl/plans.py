"""The worker's job: plan on one demonstration under given weights and count features.

:func:`plan_demonstration` reads the demonstration (:mod:`hapdata.irl.demos`), combines its
feature grid with the weights into the social cost (the one ``hapdata plan --model`` plans
on), plans ``len(seeds)`` times with uniform RRT* under an iteration limit, and returns the
mean feature count ``F`` of the plans that reached the goal, next to the demonstration's;
with ``measure`` also their mean μ to the demonstration. A plan that finds no path in its
budget is left out of the mean (``solved`` says how many counted); the learner leaves out a
demonstration none of whose plans did.

RLT plans on the loss-augmented cost ``max(c(x) - λ l(x), floor)`` with ``l(x) = 1 -
exp(-d(x)² / 2σ²)``, ``d`` the distance from the cell centre to the demonstrated path:
maximum-margin planning's "most violating" path, cheap and far from the demonstration
(Ratliff et al. 2006; Shiarlis et al. 2017). The authors' implementation of this term
(``navigation_features``' ``calculate_loss_function``) is not public in the code the
project could read, only its interface (``set_use_loss_func``, ``set_demo_path``); the sign
follows their gradient (``w + F_demo - F_plan``, a subgradient of the max-margin objective
with the loss subtracted from the cost), the shape and scale are hapdata's (docs/irl.md).

Everything a task holds is plain data (file name, weights, seeds, settings), so tasks run
alike in this process, a local pool or on Ray, and a plan depends only on its seed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hapdata import spatial
from hapdata.eval.measure import MeasureOptions, path_feature_count
from hapdata.grid import GridSpec
from hapdata.irl.demos import Demonstration, load_demonstration
from hapdata.metrics import mu, resample_polyline
from hapdata.plan import RRTStarConfig, plan
from hapdata.social import (
    DEFAULT_SHAPE,
    N_FEATURES,
    SocialShape,
    SocialWeights,
    combine_grid,
    float32_floor,
)

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class PlanSettings:
    """How the learner plans (from :class:`~hapdata.irl.config.IRLConfig`)."""

    iterations: int
    """RRT* iterations per plan."""
    robot_radius_m: float
    """Robot radius of the collision check, metres."""
    loss_weight: float = 0.0
    """λ of RLT's loss term (0: none, RTIRL and validation plans)."""
    loss_sigma_m: float = 0.5
    """σ of RLT's loss term, metres."""
    shape: SocialShape = DEFAULT_SHAPE
    """Shapes of the five features."""

    def rrtstar(self) -> RRTStarConfig:
        """Uniform RRT* on the social cost under an iteration limit (reproducible)."""
        return RRTStarConfig(max_iterations=self.iterations, max_time_s=0.0, cost="social",
                             bias=0.0, robot_radius_m=self.robot_radius_m)


@dataclass(frozen=True)
class PlanTask:
    """Plan on one demonstration (one item of a batch)."""

    episode_file: str
    weights: tuple[float, ...]
    """The five weights, feature order (:data:`hapdata.social.FEATURE_NAMES`)."""
    seeds: tuple[int, ...]
    """One plan per seed."""
    settings: PlanSettings
    measure: bool = False
    """Also measure μ of the plans to the demonstration (validation)."""


@dataclass(frozen=True)
class PlanCounts:
    """What the plans of one task gave."""

    episode_id: str
    demo_count: tuple[float, ...]
    """``F`` of the demonstration."""
    plan_count: tuple[float, ...]
    """Mean ``F`` of the solved plans (NaN when none was)."""
    solved: int
    """Plans that reached the goal (of ``len(seeds)``)."""
    mu_m: float = math.nan
    """Mean μ of the solved plans to the demonstration (``measure``; else NaN)."""
    cpu_s: float = 0.0
    """CPU time the task took in its worker, seconds (reading, features, plans, counts)."""

    @property
    def difference(self) -> FloatArray:
        """``F_demo - F_plan`` (NaN when no plan was solved)."""
        out: FloatArray = np.asarray(self.demo_count) - np.asarray(self.plan_count)
        return out


def cost_grid(demo: Demonstration, weights: SocialWeights, settings: PlanSettings) -> FloatArray:
    """The per-metre cost the learner plans on: the social cost of ``weights``, minus RLT's
    loss term when ``settings`` has one, floored (float32 floor, as the social cost)."""
    cost = combine_grid(demo.features, weights, settings.shape).astype(np.float64)
    if settings.loss_weight > 0:
        d = demonstration_distance(demo.path_xy_m, demo.grid)
        loss = 1.0 - np.exp(-(d * d) / (2.0 * settings.loss_sigma_m ** 2))
        cost = np.maximum(cost - settings.loss_weight * loss,
                          float(float32_floor(settings.shape.min_cost)))
    return cost


def demonstration_distance(path_xy_m: npt.ArrayLike, grid: GridSpec) -> FloatArray:
    """Distance from every cell centre to the path ``(K, 2)``, metres, ``grid.shape``
    (to the path resampled every half cell: within a quarter cell of the exact distance)."""
    pts = resample_polyline(path_xy_m, 0.5 * grid.resolution_m)
    order = np.argsort(pts[:, 0], kind="stable")
    col_x = grid.cell_centers(np.zeros(grid.cols), np.arange(grid.cols))[:, 0]
    row_y = grid.cell_centers(np.arange(grid.rows), np.zeros(grid.rows))[:, 1]
    out = np.empty(grid.shape)
    spatial.lattice_nearest(np.ascontiguousarray(pts[order, 0]),
                            np.ascontiguousarray(pts[order, 1]),
                            np.ascontiguousarray(col_x), np.ascontiguousarray(row_y), out)
    return out


def plan_demonstration(task: PlanTask) -> PlanCounts:
    """Plan on the task's demonstration (module docstring)."""
    cpu0 = time.process_time()
    settings = task.settings
    demo = load_demonstration(task.episode_file, settings.shape)
    weights = SocialWeights(*task.weights)
    problem = dataclasses.replace(demo.problem, social_cost=cost_grid(demo, weights, settings))
    config = settings.rrtstar()
    measure = MeasureOptions(shape=settings.shape)
    counts: list[FloatArray] = []
    mus: list[float] = []
    for seed in task.seeds:
        outcome = plan(problem, config, seed=seed)
        if not outcome.stats.success or outcome.path is None:
            continue
        xy = outcome.path.xy_m
        counts.append(path_feature_count(xy, demo.scene, measure))
        if task.measure:
            mus.append(mu(xy, demo.path_xy_m))
    mean = np.mean(counts, axis=0) if counts else np.full(N_FEATURES, math.nan)
    return PlanCounts(
        episode_id=demo.episode_id, demo_count=tuple(map(float, demo.feature_count)),
        plan_count=tuple(map(float, mean)), solved=len(counts),
        mu_m=float(np.mean(mus)) if mus else math.nan, cpu_s=time.process_time() - cpu0,
    )
