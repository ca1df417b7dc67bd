"""The optimal grid planner: 8-connected Dijkstra over a cost grid (numba), as a planner.

One of the planners behind :func:`hapdata.plan.plan` (``grid``), so
``plan(problem, GridPlannerConfig())`` runs it like RRT*. It finds the cheapest path between
the centres of the start's and the goal's cells over the cells the robot may enter (the
problem's obstacles, and people if asked, inflated by the robot radius, exactly as RRT*
blocks them), moving to the 8 neighbours; a diagonal move needs both cells beside it free
(no corner cutting). A move's cost is the line integral of the cost grid along the segment
between the two centres, which for neighbours is exactly ``length · (c_a + c_b) / 2``, the
value :func:`hapdata.plan.path_cost` gives it. The path is the robot's position, the cell
centres, and the goal point; with ``smooth`` it is then shortcut
(:func:`hapdata.plan.shortcut`), never at a higher cost.

Deterministic (no random numbers; ties broken by cell index). ``iterations`` in the stats is
the number of cells expanded.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

import numba
import numpy as np
import numpy.typing as npt

from hapdata import spatial
from hapdata.config import NonNegative, check_fields, from_mapping, one_of
from hapdata.errors import ConfigError
from hapdata.grid import GridSpec
from hapdata.plan.config import DEFAULT_PREDICTION_ALPHA, planner_fields, planner_record
from hapdata.plan.cost import path_cost
from hapdata.plan.outcome import PlanOutcome
from hapdata.plan.problem import PlanningProblem, blocked_cells, objective_grid
from hapdata.plan.smooth import shortcut
from hapdata.results import COST_KINDS, PlanStats, Tree
from hapdata.scene import Path2D

FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]

_SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class GridPlannerConfig:
    """Settings of the grid planner (:func:`plan_grid`)."""

    planner: ClassVar[str] = "grid"

    cost: Annotated[str, one_of(COST_KINDS)] = "social"
    """Objective: ``length``, ``prediction`` (``1 + α (1 − p)``) or ``social`` (the
    problem's social cost grid); one of :data:`hapdata.results.COST_KINDS`."""
    robot_radius_m: NonNegative = 0.20
    """Robot radius, metres: obstacle (and people) cells are inflated by it."""
    people_as_obstacles: bool = True
    """Treat the problem's people cells as obstacles."""
    prediction_alpha: NonNegative = DEFAULT_PREDICTION_ALPHA
    """α of the prediction cost."""
    smooth: bool = True
    """Shortcut the cell path where a straight segment is free and no costlier."""

    def __post_init__(self) -> None:
        check_fields(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able record of every field, plus the planner's name."""
        return planner_record(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GridPlannerConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        return from_mapping(cls, planner_fields(cls, data))


# --- the kernel --------------------------------------------------------------------------------


@numba.njit(cache=True)
def dijkstra(blocked: npt.NDArray[np.uint8], cost: FloatArray, use_cost: bool,  # noqa: PLR0917
             res: float, start: int, goal: int, dist: FloatArray,
             parent: IntArray) -> int:
    """Cheapest costs from ``start`` (a row-major cell index) into ``dist`` and the tree into
    ``parent``; stops once ``goal`` is settled (``goal < 0``: settle everything reachable).
    Returns the number of cells expanded. ``dist`` must come filled with inf."""
    rows, cols = blocked.shape
    n = rows * cols
    cap = 8 * n + 1
    keys = np.empty(cap)
    vals = np.empty(cap, np.int64)
    done = np.zeros(n, np.uint8)
    dist[start] = 0.0
    parent[start] = -1
    size = spatial.heap_push(keys, vals, 0, 0.0, start)
    expanded = 0
    drs = (-1, -1, -1, 0, 0, 1, 1, 1)
    dcs = (-1, 0, 1, -1, 1, -1, 0, 1)
    while size > 0:
        d, u, size = spatial.heap_pop(keys, vals, size)
        if done[u] or d > dist[u]:
            continue
        done[u] = 1
        expanded += 1
        if u == goal:
            break
        r = u // cols
        c = u - r * cols
        cu = cost[r, c] if use_cost else 1.0
        for k in range(8):
            rr = r + drs[k]
            cc = c + dcs[k]
            if rr < 0 or rr >= rows or cc < 0 or cc >= cols or blocked[rr, cc]:
                continue
            diagonal = drs[k] != 0 and dcs[k] != 0
            if diagonal and (blocked[r, cc] or blocked[rr, c]):
                continue
            v = rr * cols + cc
            if done[v]:
                continue
            cv = cost[rr, cc] if use_cost else 1.0
            step = res * (_SQRT2 if diagonal else 1.0)
            nd = d + step * 0.5 * (cu + cv)
            if nd < dist[v]:
                dist[v] = nd
                parent[v] = u
                size = spatial.heap_push(keys, vals, size, nd, v)
    return expanded


@numba.njit(cache=True)
def _flood(blocked: npt.NDArray[np.uint8], start: int, out: npt.NDArray[np.uint8]) -> None:
    """Mark the cells reachable from ``start`` by the planner's moves (breadth first)."""
    rows, cols = blocked.shape
    queue = np.empty(rows * cols, np.int64)
    head = 0
    tail = 0
    queue[tail] = start
    tail += 1
    out[start // cols, start % cols] = 1
    while head < tail:
        u = queue[head]
        head += 1
        r = u // cols
        c = u - r * cols
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr = r + dr
                cc = c + dc
                if (dr == 0 and dc == 0) or rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                    continue
                if blocked[rr, cc] or out[rr, cc]:
                    continue
                if dr != 0 and dc != 0 and (blocked[r, cc] or blocked[rr, c]):
                    continue
                out[rr, cc] = 1
                queue[tail] = rr * cols + cc
                tail += 1


def reachable(blocked: npt.ArrayLike, start_rc: tuple[int, int]) -> BoolGrid:
    """Cells reachable from ``start_rc`` by the planner's moves (the start itself included
    when it is free; nothing when it is blocked)."""
    b = np.ascontiguousarray(np.asarray(blocked, dtype=np.uint8))
    rows, cols = b.shape
    r, c = start_rc
    out = np.zeros(b.shape, np.uint8)
    if 0 <= r < rows and 0 <= c < cols and not b[r, c]:
        _flood(b, r * cols + c, out)
    return out.astype(np.bool_)


def _cell_path(parent: IntArray, goal: int, cols: int, grid: GridSpec) -> FloatArray:
    chain = [goal]
    while parent[chain[-1]] >= 0:
        chain.append(int(parent[chain[-1]]))
    idx = np.array(chain[::-1], np.int64)
    return grid.cell_centers(idx // cols, idx % cols)


def plan_grid(problem: PlanningProblem, config: GridPlannerConfig,
              seed: int = 0) -> PlanOutcome:
    """Plan from ``problem.start_xy_m`` to ``problem.goal_xy_m`` on the grid (module doc)."""
    if not isinstance(config, GridPlannerConfig):
        raise ConfigError(f"plan_grid needs a GridPlannerConfig, got {type(config).__name__}")
    t0 = time.perf_counter()
    grid = problem.grid
    blocked = blocked_cells(problem, config.robot_radius_m, config.people_as_obstacles)
    cost = objective_grid(problem, config.cost, config.prediction_alpha)
    common: dict[str, Any] = {
        "planner": config.planner, "cost": config.cost, "bias": 0.0, "seed": seed,
        "params": config.to_dict(), "episode_id": problem.episode_id,
    }
    (sr,), (sc,) = grid.cells(problem.start_xy_m)
    (gr,), (gc,) = grid.cells(problem.goal_xy_m)
    if blocked[sr, sc]:
        stats = PlanStats(success=False, iterations=0, planning_time_s=time.perf_counter() - t0)
        return PlanOutcome(stats=stats, path=None, tree=Tree(), status="start_in_collision",
                           **common)
    rows, cols = grid.shape
    b8 = np.ascontiguousarray(blocked, dtype=np.uint8)
    cost_arr = np.ones((1, 1)) if cost is None else np.ascontiguousarray(cost, np.float64)
    dist = np.full(rows * cols, np.inf)
    parent = np.full(rows * cols, -1, np.int64)
    goal = int(gr * cols + gc)
    expanded = 0
    if not blocked[gr, gc]:
        expanded = dijkstra(b8, cost_arr, cost is not None, grid.resolution_m,
                            int(sr * cols + sc), goal, dist, parent)
    if not math.isfinite(dist[goal]):
        stats = PlanStats(success=False, iterations=expanded,
                          planning_time_s=time.perf_counter() - t0)
        return PlanOutcome(stats=stats, path=None, tree=Tree(), status="no_path", **common)
    centres = _cell_path(parent, goal, cols, grid)
    xy = np.vstack([problem.start_xy_m, centres, problem.goal_xy_m])
    keep = np.ones(len(xy), np.bool_)
    keep[1:] = np.any(np.diff(xy, axis=0) != 0, axis=1)
    xy = xy[keep]
    if config.smooth:
        xy = shortcut(xy, cost, grid, blocked=b8)
    total = path_cost(xy, cost, grid, blocked=b8)
    elapsed = time.perf_counter() - t0
    path = Path2D(xy)
    stats = PlanStats(success=True, iterations=expanded, planning_time_s=elapsed,
                      time_to_first_solution_s=elapsed, final_cost=total,
                      path_length_m=path.length_m, cost_curve_time_s=np.array([elapsed]),
                      cost_curve_cost=np.array([total]))
    return PlanOutcome(stats=stats, path=path, tree=Tree(), status="solved", **common)
