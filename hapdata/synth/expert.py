"""The expert: a path from the robot to the goal on the social cost, feasible in the world.

Both experts plan on the same :class:`~hapdata.plan.PlanningProblem`: the obstacles are the
true map's window (not only what the laser saw, so that a label is feasible in the world),
the people are discs of ``person_radius_m``, both inflated by ``robot_radius_m``; the cost is
the social cost grid of the scene (:func:`hapdata.social.social_cost_grid`).

- ``rrtstar``: the plan stage's RRT* (:func:`hapdata.plan.plan`, ``cost="social"``), run for
  ``rrt_iterations`` iterations (deterministic for its seed); its path ends inside the 0.2 m
  goal region and is extended to the goal point itself.
- ``grid``: the optimal 8-connected grid planner (:class:`hapdata.plan.GridPlannerConfig`).

With ``smooth`` both paths are shortcut (:func:`hapdata.plan.shortcut`), never at a higher
cost; with ``round_corners_m`` their corners are then rounded where that is free and costs
at most 2 % more (and never more than a free straight line). A path is accepted only if it
starts at the robot, ends at the goal and every segment is free of the inflated obstacles
(the planners' exact cell walk, :func:`hapdata.plan.segment_costs`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hapdata.grid import PAPER_GRID, GridSpec
from hapdata.plan import (
    GridPlannerConfig,
    PlanningProblem,
    RRTStarConfig,
    blocked_cells,
    path_cost,
    plan,
    round_corners,
    segment_costs,
    shortcut,
)
from hapdata.synth.config import SynthConfig
from hapdata.synth.sampler import Scenario

FloatArray = npt.NDArray[np.float64]

ROUNDING_COST_TOLERANCE = 0.02
"""Rounded corners may raise the path's cost by this fraction (2 %), no more."""


def _rounding_budget(xy: FloatArray, blocked: npt.NDArray[np.uint8], cost: FloatArray,
                     grid: GridSpec) -> float:
    """The most a rounded path may cost: 2 % over the path, and below the straight line
    from start to goal when that line is free (the expert stays cheaper than it)."""
    budget = path_cost(xy, cost, grid, blocked=blocked) * (1.0 + ROUNDING_COST_TOLERANCE)
    straight = path_cost(np.stack([xy[0], xy[-1]]), cost, grid, blocked=blocked)
    return min(budget, straight)


@dataclass(frozen=True)
class ExpertPath:
    """The expert's path and what it cost."""

    xy_m: FloatArray
    """The path ``(K, 2)``, scene frame: the robot (0, 0) first, the goal last."""
    cost: float
    """Line integral of the social cost along the path."""
    planner: str
    """``rrtstar`` or ``grid``."""
    iterations: int
    """Iterations (RRT*) or cells expanded (grid)."""


def planning_problem(scenario: Scenario, cost_grid: npt.ArrayLike,
                     grid: GridSpec = PAPER_GRID) -> PlanningProblem:
    """The expert's planning problem for a scenario and its social cost grid."""
    goal = scenario.scene.goal
    return PlanningProblem(obstacles=scenario.blocked, people=scenario.people_mask,
                           start_xy_m=np.zeros(2), goal_xy_m=np.array([goal.x_m, goal.y_m]),
                           social_cost=np.asarray(cost_grid), grid=grid)


def expert_path(scenario: Scenario, cost_grid: npt.ArrayLike, config: SynthConfig, seed: int,
                grid: GridSpec = PAPER_GRID) -> ExpertPath | None:
    """The expert's path (module docstring), or None when the planner found none."""
    problem = planning_problem(scenario, cost_grid, grid)
    blocked = np.ascontiguousarray(
        blocked_cells(problem, config.robot_radius_m, True), dtype=np.uint8)
    cost = np.ascontiguousarray(problem.social_cost, dtype=np.float64)
    goal = problem.goal_xy_m
    if config.expert == "grid":
        outcome = plan(problem, GridPlannerConfig(cost="social",
                                                  robot_radius_m=config.robot_radius_m,
                                                  people_as_obstacles=True,
                                                  smooth=config.smooth), seed=seed)
        if outcome.path is None:
            return None
        xy = outcome.path.xy_m
    else:
        outcome = plan(problem, RRTStarConfig(max_iterations=config.rrt_iterations,
                                              max_time_s=0.0, cost="social",
                                              robot_radius_m=config.robot_radius_m,
                                              people_as_obstacles=True), seed=seed)
        if outcome.path is None:
            return None
        xy = np.asarray(outcome.path.xy_m)
        if np.any(xy[-1] != goal):
            xy = np.vstack([xy, goal])
        if config.smooth:
            xy = shortcut(xy, cost, grid, blocked=blocked)
    if config.round_corners_m > 0 and len(xy) > 2:
        xy = round_corners(xy, cost, grid, radius_m=config.round_corners_m, blocked=blocked,
                           max_cost=_rounding_budget(xy, blocked, cost, grid))
    seg = segment_costs(xy, cost, grid, blocked=blocked)
    if len(xy) < 2 or not np.isfinite(seg).all() or np.any(xy[0] != 0.0) \
            or np.any(xy[-1] != goal):
        return None
    return ExpertPath(xy_m=np.array(xy), cost=float(seg.sum()), planner=config.expert,
                      iterations=outcome.stats.iterations)
