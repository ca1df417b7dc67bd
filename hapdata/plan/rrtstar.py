"""Prediction-biased RRT*: the driver around its compiled kernel (:mod:`~.rrtstar_kernel`).

The driver prepares the arrays (inflated obstacles, cost grid, sampling CDF, bucket index),
draws the random stream chunk by chunk, lets the kernel grow the tree, grows the arrays
between chunks, and turns the final arrays into a :class:`PlanOutcome`.

Random stream (the contract the slow reference in ``tests/plan`` shares): iteration ``i``
uses row ``i`` of ``numpy.random.Generator(PCG64(seed)).random((N, 4))``, drawn in chunks
(PCG64 yields the same doubles however the draws are split).

Rewiring radius (Karaman & Frazzoli 2011, as OMPL's RRTstar computes it in radius mode):
``r(n) = min(cap, γ (log n / n)^(1/d))`` with ``d = 2``, ``n`` = nodes + 1 and
``γ = rewire_factor · (2 (1 + 1/d) · μ(X) / ζ_d)^(1/d)``, where ``μ(X)`` is the window's
area (an upper bound of the free area K&F ask for, so γ stays above their lower bound) and
``ζ_2 = π``; the cap defaults to the steering step.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError
from hapdata.grid import GridSpec
from hapdata.plan import rrtstar_kernel as kernel
from hapdata.plan.config import RRTStarConfig
from hapdata.plan.cost import scaled_prediction
from hapdata.plan.outcome import PlanOutcome
from hapdata.plan.problem import PlanningProblem, blocked_cells, objective_grid
from hapdata.results import PlanStats, Tree
from hapdata.scene import Path2D
from hapdata.spatial import COARSE

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

CHUNK_ITERATIONS = 4096
"""Iterations per kernel call: large enough that the call overhead vanishes (10-60 ms of
work at typical rates), small enough that the arrays grow in modest steps."""

_INITIAL_CAPACITY = 8192

_BUCKET_HALVINGS = 6
"""How often the bucket edge may halve: from 1 m (4x the default cap) to 1.6 cm, half the
radius at about 1.6 M nodes (beyond a few seconds of search)."""


def random_stream(seed: int) -> np.random.Generator:
    """The generator whose ``random((K, 4))`` rows drive the iterations (see module doc)."""
    return np.random.Generator(np.random.PCG64(seed))


def rewire_gamma(config: RRTStarConfig, grid: GridSpec) -> float:
    """γ of the rewiring radius for a 2-D window (module doc), metres."""
    d = 2.0
    area = (2.0 * grid.half_width_m) * (2.0 * grid.half_height_m)
    return float(config.rewire_factor * (2.0 * (1.0 + 1.0 / d) * area / math.pi) ** (1.0 / d))


def blocked_grid(problem: PlanningProblem, config: RRTStarConfig) -> npt.NDArray[np.bool_]:
    """:func:`blocked_cells` with the RRT* config's robot radius and people setting."""
    return blocked_cells(problem, config.robot_radius_m, config.people_as_obstacles)


def cost_grid(problem: PlanningProblem, config: RRTStarConfig) -> FloatArray | None:
    """:func:`objective_grid` of the RRT* config's objective."""
    return objective_grid(problem, config.cost, config.prediction_alpha,
                          config.prediction_scale)


def sampling_cdf(problem: PlanningProblem, config: RRTStarConfig) -> FloatArray:
    """Cumulative sampling weights of the cells (row-major), normalised to end at 1.

    Weight = predicted value under ``prediction_scale`` (clipped to [0, 1], or divided by its
    maximum), zeroed below ``bias_min_value``. Empty
    (all samples uniform) when ``bias`` is 0 or the prediction has no weight at all.
    """
    if config.bias == 0.0:
        return np.zeros(0)
    if problem.prediction is None:
        raise ConfigError(f"bias {config.bias} needs a prediction in the planning problem")
    w = scaled_prediction(problem.prediction, config.prediction_scale).reshape(-1)
    w[w < config.bias_min_value] = 0.0
    total = float(w.sum())
    if total == 0.0:
        return np.zeros(0)
    cdf: FloatArray = np.cumsum(w) / total
    cdf[-1] = 1.0
    return cdf


@dataclass
class _Tree:
    """The kernel's mutable arrays, reallocated (doubled) when a chunk might not fit."""

    nx: FloatArray
    ny: FloatArray
    parent: IntArray
    cc: FloatArray
    inc: FloatArray
    first_child: IntArray
    next_sib: IntArray
    prev_sib: IntArray
    bnext: IntArray
    is_goal: npt.NDArray[np.int8]
    near_idx: IntArray
    near_state: npt.NDArray[np.int8]
    near_c: FloatArray
    near_lb: FloatArray
    cand: IntArray
    stack: IntArray
    imp_iter: IntArray
    imp_time: FloatArray
    imp_cost: FloatArray

    @classmethod
    def empty(cls, capacity: int) -> _Tree:
        def f() -> FloatArray:
            return np.zeros(capacity)

        def i() -> IntArray:
            return np.full(capacity, -1, np.int64)

        def b() -> npt.NDArray[np.int8]:
            return np.zeros(capacity, np.int8)

        return cls(f(), f(), i(), f(), f(), i(), i(), i(), i(), b(), i(), b(), f(), f(), i(),
                   i(), i(), f(), f())

    @property
    def capacity(self) -> int:
        return len(self.nx)

    def reserve(self, capacity: int) -> None:
        if capacity <= self.capacity:
            return
        new = max(capacity, 2 * self.capacity)
        for name, arr in vars(self).items():
            grown = np.full(new, -1, arr.dtype) if arr.dtype == np.int64 else \
                np.zeros(new, arr.dtype)
            grown[:len(arr)] = arr
            setattr(self, name, grown)


def plan_rrtstar(problem: PlanningProblem, config: RRTStarConfig, seed: int = 0) -> PlanOutcome:
    """Plan from ``problem.start_xy_m`` to the goal region with RRT* (see the module doc)."""
    if not isinstance(config, RRTStarConfig):
        raise ConfigError(f"plan_rrtstar needs an RRTStarConfig, got {type(config).__name__}")
    grid = problem.grid
    blocked = blocked_grid(problem, config)
    cost = cost_grid(problem, config)
    cdf = sampling_cdf(problem, config)
    rng = random_stream(seed)
    common: dict[str, Any] = {
        "planner": config.planner, "cost": config.cost, "bias": config.bias, "seed": seed,
        "params": config.to_dict(), "episode_id": problem.episode_id,
    }
    start = problem.start_xy_m
    srow, scol = grid.cells(start)
    if blocked[srow[0], scol[0]]:
        stats = PlanStats(success=False, iterations=0, planning_time_s=0.0)
        return PlanOutcome(stats=stats, path=None, tree=Tree(), status="start_in_collision",
                           **common)

    cap = config.rewire_cap
    bsize = min(4.0 * cap, 2.0 * max(grid.half_width_m, grid.half_height_m))
    nbx = max(1, math.ceil(2.0 * grid.half_width_m / bsize))
    nby = max(1, math.ceil(2.0 * grid.half_height_m / bsize))
    # Room for the bucket grid to halve _BUCKET_HALVINGS times as the radius shrinks.
    bhead = np.full((nbx << _BUCKET_HALVINGS) * (nby << _BUCKET_HALVINGS) + 4, -1, np.int64)
    # Coarse cells: a 64th of the buckets, plus a partial row and column at the borders.
    ccount = np.zeros(len(bhead) // COARSE ** 2 + ((nbx + nby) << _BUCKET_HALVINGS) + 4, np.int64)
    first = config.max_iterations + 1 if config.max_iterations else _INITIAL_CAPACITY
    tree = _Tree.empty(min(first, _INITIAL_CAPACITY))
    ist = np.zeros(kernel.N_ISTATE, np.int64)
    ist[kernel.I_BEST] = -1
    ist[kernel.I_NBX], ist[kernel.I_NBY] = nbx, nby
    fst = np.array([-1.0, math.inf, math.inf, bsize])
    # Writable C-contiguous copies and Python floats throughout: numba specialises on
    # read-only flags and int-vs-float, and one compiled signature is all we want cached.
    blocked_u8 = blocked.astype(np.uint8)
    cost_arr = np.ones((1, 1)) if cost is None else np.array(cost, np.float64, order="C")
    # Length is computed by the same expression as the bound: exact. A grid cost sums
    # cells, so its bound gives up a relative 1e-9 against rounding.
    lb_per_m = 1.0 if cost is None else float(cost_arr.min()) * (1.0 - 1e-9)
    search = kernel.Search(
        blocked=blocked_u8, cost=cost_arr, use_cost=cost is not None, lb_per_m=lb_per_m,
        cdf=cdf, half_w=float(grid.half_width_m), half_h=float(grid.half_height_m),
        res=float(grid.resolution_m), start_x=float(start[0]), start_y=float(start[1]),
        goal_x=float(problem.goal_xy_m[0]), goal_y=float(problem.goal_xy_m[1]),
        goal_r=float(config.goal_radius_m), goal_bias=float(config.goal_bias),
        bias=float(config.bias), step=float(config.steer_step_m),
        r_rrt=rewire_gamma(config, grid), r_cap=float(cap), max_time_s=float(config.max_time_s),
        conv_iters=int(config.convergence_iterations),
        conv_tol=float(config.convergence_rel_tol))

    reason = kernel.CHUNK_DONE
    while True:
        k = CHUNK_ITERATIONS
        if config.max_iterations:
            k = min(k, config.max_iterations - int(ist[kernel.I_ITER]))
            if k <= 0:
                break
        u = rng.random((k, 4))
        need = int(ist[kernel.I_NODES]) + k + 1
        tree.reserve(max(need, int(ist[kernel.I_IMPROVED]) + k + 1))
        reason = kernel.grow(
            u, search,
            kernel.TreeArrays(tree.nx, tree.ny, tree.parent, tree.cc, tree.inc,
                              tree.first_child, tree.next_sib, tree.prev_sib, tree.is_goal),
            kernel.Buckets(bhead, tree.bnext, ccount),
            kernel.Record(tree.imp_iter, tree.imp_time, tree.imp_cost),
            kernel.Scratch(tree.near_idx, tree.near_state, tree.near_c, tree.near_lb,
                           tree.cand, tree.stack),
            ist, fst,
        )
        if reason != kernel.CHUNK_DONE:
            break
    elapsed = time.perf_counter() - fst[kernel.F_T0]
    return _outcome(tree, ist, fst, elapsed, common)


def _outcome(tree: _Tree, ist: IntArray, fst: FloatArray, elapsed_s: float,
             common: dict[str, Any]) -> PlanOutcome:
    n = int(ist[kernel.I_NODES])
    best = int(ist[kernel.I_BEST])
    xy = np.stack([tree.nx[:n], tree.ny[:n]], axis=1)
    par = tree.parent[1:n]
    segments = np.stack([xy[par], xy[1:n]], axis=1) if n > 1 else np.zeros((0, 2, 2))
    m = int(ist[kernel.I_IMPROVED])
    curve_t = tree.imp_time[:m].copy()
    curve_c = tree.imp_cost[:m].copy()
    path = None
    if best >= 0:
        chain = [best]
        while tree.parent[chain[-1]] >= 0:
            chain.append(int(tree.parent[chain[-1]]))
        path = Path2D(xy[chain[::-1]])
        if m == 0:  # the start lies in the goal region: solved before any iteration
            curve_t, curve_c = np.zeros(1), np.array([float(fst[kernel.F_BEST])])
    stats = PlanStats(
        success=best >= 0,
        iterations=int(ist[kernel.I_ITER]),
        planning_time_s=float(elapsed_s),
        time_to_first_solution_s=float(curve_t[0]) if len(curve_t) else math.nan,
        final_cost=float(fst[kernel.F_BEST]),
        path_length_m=path.length_m if path is not None else math.nan,
        cost_curve_time_s=curve_t,
        cost_curve_cost=curve_c,
    )
    return PlanOutcome(stats=stats, path=path, tree=Tree(segments),
                       status="solved" if best >= 0 else "no_path", **common)


def compile_kernels() -> float:
    """Compile (or load from numba's cache) the kernels on a tiny problem; seconds taken."""
    t0 = time.perf_counter()
    grid = GridSpec(rows=20, cols=20, resolution_m=0.05)
    problem = PlanningProblem(obstacles=np.zeros(grid.shape, np.bool_),
                              start_xy_m=np.zeros(2), goal_xy_m=np.array([0.3, 0.2]),
                              grid=grid)
    plan_rrtstar(problem, RRTStarConfig(max_iterations=50, max_time_s=0.0), seed=0)
    return time.perf_counter() - t0
