"""The exact expected visitations (hapdata.irl.visitations) against a dense forward-backward
reference and a brute-force enumeration of paths (tests/irl/visitations_reference.py), and
the identities the module docstring states: the visitation sums to the expected length and
is −(1/β) ∂ log Z / ∂ c; only β c matters; a potential (constant on the goal) moves log Z
only; a constant added to every cell's cost is no invariance (it prefers shorter paths)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest

from hapdata.errors import ConfigError
from hapdata.grid import GridSpec
from hapdata.irl.visitations import (
    MOVE_COLS,
    MOVE_ROWS,
    goal_region,
    move_costs,
    path_visitation,
    problem_visitations,
    soft_visitations,
)
from hapdata.plan import PlanningProblem, blocked_cells, path_cost
from tests.irl.visitations_reference import brute_force_visitations, reference_visitations

RES = 0.05
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def small_world(seed: int = 0, shape: tuple[int, int] = (9, 11),
                ) -> tuple[FloatArray, BoolArray, BoolArray, tuple[int, int]]:
    """Random costs in (1, 3) per metre, a wall with a gap, a goal region of several cells."""
    rng = np.random.default_rng(seed)
    rows, cols = shape
    cost = 1.0 + 2.0 * rng.random(shape)
    blocked = np.zeros(shape, bool)
    blocked[1:rows - 2, cols // 2] = True
    blocked[rows // 2, 2] = True
    goal = np.zeros(shape, bool)
    goal[rows // 2 - 1:rows // 2 + 1, cols - 2:] = True
    return cost, blocked, goal, (rows // 2, 0)


def test_matches_the_dense_reference() -> None:
    for seed, beta in ((0, 40.0), (1, 60.0), (2, 150.0)):
        cost, blocked, goal, start = small_world(seed)
        mc = move_costs(cost, blocked, goal, RES)
        got = soft_visitations(mc, goal, start, beta, RES, tol=1e-13)
        want = reference_visitations(mc, goal, start, beta, RES)
        assert got.solved
        assert got.log_partition == pytest.approx(want.log_partition, rel=1e-10)
        assert got.expected_length_m == pytest.approx(want.expected_length_m, rel=1e-8)
        np.testing.assert_allclose(got.visitation_m, want.visitation_m, rtol=1e-7, atol=1e-12)
        assert got.absorbed == pytest.approx(1.0, abs=1e-9)


def test_matches_a_brute_force_enumeration_of_every_path() -> None:
    # 3 x 3 cells, one blocked (so some diagonals are corner cuts), random costs: every path
    # of at most 8 moves enumerated; the paths beyond carry ~1e-11 of the weight (measured:
    # the enumeration at 6, 8 and 10 moves converges to the kernel's number)
    rng = np.random.default_rng(1)
    cost = 1.0 + rng.random((3, 3))
    blocked = np.zeros((3, 3), bool)
    blocked[1, 2] = True
    goal = np.zeros((3, 3), bool)
    goal[2, 2] = True
    mc = move_costs(cost, blocked, goal, RES)
    beta = 60.0
    brute = brute_force_visitations(mc, goal, (0, 0), beta, RES, horizon=8)
    # the enumeration and the series truncated at the same horizon are the same sum
    truncated = reference_visitations(mc, goal, (0, 0), beta, RES, horizon=8)
    assert brute.log_partition == pytest.approx(truncated.log_partition, rel=1e-12)
    np.testing.assert_allclose(brute.visitation_m, truncated.visitation_m, atol=1e-15)
    got = soft_visitations(mc, goal, (0, 0), beta, RES, tol=1e-14)
    assert got.log_partition == pytest.approx(brute.log_partition, rel=1e-9)
    assert got.expected_length_m == pytest.approx(brute.expected_length_m, rel=1e-8)
    np.testing.assert_allclose(got.visitation_m, brute.visitation_m, atol=1e-9)
    # nothing enters a blocked cell, and the visitation is not just the cheapest path's
    assert got.visitation_m[1, 2] == 0.0
    assert np.count_nonzero(got.visitation_m > 1e-4) > 4


def test_a_finite_horizon_converges_to_the_unbounded_one() -> None:
    cost, blocked, goal, start = small_world(3, (6, 7))
    mc = move_costs(cost, blocked, goal, RES)
    got = soft_visitations(mc, goal, start, 40.0, RES, tol=1e-14)
    # (the shortest way round the wall takes 5 moves; measured: 3e-2 at 5, 1e-9 at 13)
    gaps = [np.abs(reference_visitations(mc, goal, start, 40.0, RES, horizon=h).visitation_m
                   - got.visitation_m).max() for h in (5, 9, 13, 19)]
    assert gaps[0] > 1e-2
    assert gaps[0] > gaps[1] > gaps[2] > gaps[3]
    assert gaps[3] < 1e-12


def test_visitation_sums_to_the_expected_length_and_is_the_log_partitions_gradient() -> None:
    cost, blocked, goal, start = small_world(4)
    beta = 50.0

    def run(c: FloatArray) -> tuple[float, FloatArray, float]:
        v = soft_visitations(move_costs(c, blocked, goal, RES), goal, start, beta, RES,
                             tol=1e-14)
        return v.log_partition, v.visitation_m, v.expected_length_m

    _, visits, length = run(cost)
    # metres: the visitation sums to the expected length of a path
    assert visits.sum() == pytest.approx(length, rel=1e-12)
    # d log Z / dκ of a constant κ per metre added to every cell = −β E[L]
    h = 1e-5
    slope = (run(cost + h)[0] - run(cost - h)[0]) / (2 * h)
    assert -slope / beta == pytest.approx(length, rel=1e-6)
    # and cell by cell: D(x) = −(1/β) ∂ log Z / ∂ c(x)
    for r, c in [(start[0], 1), (2, 3), (7, 9), (4, 8)]:
        bump = np.zeros_like(cost)
        bump[r, c] = h
        grad = (run(cost + bump)[0] - run(cost - bump)[0]) / (2 * h)
        assert -grad / beta == pytest.approx(visits[r, c], rel=1e-5, abs=1e-12)


def test_only_beta_times_cost_matters() -> None:
    cost, blocked, goal, start = small_world(5)
    a = soft_visitations(move_costs(3.0 * cost, blocked, goal, RES), goal, start, 20.0, RES)
    b = soft_visitations(move_costs(cost, blocked, goal, RES), goal, start, 60.0, RES)
    np.testing.assert_allclose(a.visitation_m, b.visitation_m, rtol=1e-7, atol=1e-12)
    assert a.log_partition == pytest.approx(b.log_partition, rel=1e-9)


def test_a_potential_constant_on_the_goal_moves_log_z_only() -> None:
    """Adding φ(b) − φ(a) to every move a → b changes every path's cost by φ(goal) − φ(start)
    (0 − φ(start) here): the distribution, hence the visitation, is unchanged and log Z moves
    by β φ(start)."""
    cost, blocked, goal, start = small_world(6)
    beta = 50.0
    mc = move_costs(cost, blocked, goal, RES)
    rng = np.random.default_rng(6)
    # small enough that every move stays positive (Dijkstra's order needs it)
    phi = 0.02 * rng.random(cost.shape)
    phi[goal] = 0.0
    rows, cols = cost.shape
    pad = np.pad(phi, 1)
    shaped = mc.copy()
    for k in range(8):
        to = pad[1 + MOVE_ROWS[k]:1 + MOVE_ROWS[k] + rows, 1 + MOVE_COLS[k]:1 + MOVE_COLS[k] + cols]
        shaped[k] += to - phi
    assert np.isfinite(shaped).sum() == np.isfinite(mc).sum()
    assert shaped[np.isfinite(shaped)].min() > 0
    a = soft_visitations(mc, goal, start, beta, RES, tol=1e-13)
    b = soft_visitations(shaped, goal, start, beta, RES, tol=1e-13)
    np.testing.assert_allclose(b.visitation_m, a.visitation_m, rtol=1e-7, atol=1e-12)
    assert b.log_partition == pytest.approx(a.log_partition + beta * phi[start], rel=1e-10)


def test_a_constant_added_to_every_cell_prefers_shorter_paths() -> None:
    """Not an invariance: κ per metre adds κ L(ζ) to each path, so the expected length falls
    as κ grows (and the visitation moves), towards the shortest paths."""
    cost, blocked, goal, start = small_world(7)
    lengths = []
    maps = []
    for kappa in (0.0, 1.0, 4.0):
        v = soft_visitations(move_costs(cost + kappa, blocked, goal, RES), goal, start, 40.0,
                             RES)
        lengths.append(v.expected_length_m)
        maps.append(v.visitation_m)
    assert lengths[0] > lengths[1] > lengths[2]
    assert np.abs(maps[0] - maps[1]).max() > 1e-3


def test_no_path_and_start_in_the_goal() -> None:
    cost, blocked, goal, start = small_world(8)
    walled = blocked.copy()
    walled[:, cost.shape[1] // 2] = True  # the gap closed
    v = soft_visitations(move_costs(cost, walled, goal, RES), goal, start, 40.0, RES)
    assert not v.solved
    assert v.log_partition == -math.inf
    assert not v.visitation_m.any()
    r, c = (int(i) for i in np.argwhere(goal)[0])
    inside = (r, c)
    v = soft_visitations(move_costs(cost, blocked, goal, RES), goal, inside, 40.0, RES)
    assert v.solved
    assert v.expected_length_m == 0.0


def test_beta_too_small_for_the_costs_is_a_clear_error() -> None:
    # cost 1 per metre at 0.05 m: a straight move weighs e^-1 at beta 20; 8 of them sum
    # above 1, and on 30 x 30 open cells the sums over paths diverge
    cost = np.ones((30, 30))
    goal = np.zeros((30, 30), bool)
    goal[15, 28] = True
    mc = move_costs(cost, np.zeros((30, 30), bool), goal, RES)
    with pytest.raises(ConfigError, match="beta 20"):
        soft_visitations(mc, goal, (15, 1), 20.0, RES, max_sweeps=300)
    with pytest.raises(ConfigError, match="> 0"):
        soft_visitations(np.where(np.isfinite(mc), 0.0, np.inf), goal, (15, 1), 40.0, RES)


def test_moves_are_the_grid_planners() -> None:
    """Moves only between free cells, none out of the goal, no corner cutting, each costing
    step · (c_a + c_b) / 2."""
    cost = np.arange(1.0, 10.0).reshape(3, 3)
    blocked = np.zeros((3, 3), bool)
    blocked[0, 1] = True
    goal = np.zeros((3, 3), bool)
    goal[2, 2] = True
    mc = move_costs(cost, blocked, goal, RES)
    k_right, k_down_right, k_up_right = 4, 7, 2
    assert mc[k_right, 1, 0] == pytest.approx(RES * (4 + 5) / 2)
    assert mc[k_down_right, 1, 1] == pytest.approx(RES * math.sqrt(2) * (5 + 9) / 2)
    assert math.isinf(mc[k_up_right, 1, 0])  # into the blocked cell
    assert math.isinf(mc[k_right, 0, 0])  # into the blocked cell
    assert math.isinf(mc[k_up_right, 1, 1])  # into free (0, 2), but a corner cut past (0, 1)
    assert np.isinf(mc[:, 2, 2]).all()  # the goal absorbs
    assert np.isinf(mc[:, 0, 1]).all()  # nothing leaves a blocked cell
    assert math.isinf(mc[0, 0, 0])  # out of the grid
    assert math.isinf(mc[1, 0, 0])


def test_path_visitation_is_the_length_in_each_cell() -> None:
    grid = GridSpec(rows=40, cols=50, resolution_m=0.05)
    rng = np.random.default_rng(9)
    cost = 0.5 + rng.random(grid.shape)
    xy = np.column_stack([np.linspace(-1.1, 1.2, 9), 0.6 * np.sin(np.linspace(0, 3, 9))])
    xy[3] = xy[2]  # a repeated point
    xy[5] = [0.0, 0.0]  # a grid vertex
    v = path_visitation(xy, grid)
    length = float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())
    assert v.sum() == pytest.approx(length, rel=1e-12)
    # against the planner's own cell walk: Σ D c = ∫ c ds
    assert float((v * cost).sum()) == pytest.approx(path_cost(xy, cost, grid), rel=1e-12)
    # what lies outside the window is left out
    out = path_visitation([[0.0, 0.0], [2.0, 0.0]], grid)
    assert out.sum() == pytest.approx(grid.half_width_m, rel=1e-12)
    # `until`: the path stops once through its first cell of the region (x from 0.5 m)
    region = np.zeros(grid.shape, bool)
    region[:, 35:] = True
    cut = path_visitation([[-1.0, 0.01], [0.2, 0.01], [1.0, 0.01], [1.0, 0.5]], grid,
                          until=region)
    assert cut.sum() == pytest.approx(1.5 + 0.05, rel=1e-12)
    assert cut[:, 36:].sum() == 0.0


def test_problem_visitations_use_the_planners_blocked_cells_and_goal_region() -> None:
    grid = GridSpec(rows=40, cols=40, resolution_m=0.05)
    obstacles = np.zeros(grid.shape, bool)
    obstacles[5:30, 24] = True
    problem = PlanningProblem(obstacles=obstacles, start_xy_m=np.zeros(2),
                              goal_xy_m=np.array([0.75, 0.1]), grid=grid)
    cost = np.full(grid.shape, 2.0)
    v = problem_visitations(problem, cost, 60.0, robot_radius_m=0.1, goal_radius_m=0.15)
    blocked = blocked_cells(problem, 0.1, True)
    assert v.solved
    assert v.absorbed == pytest.approx(1.0, abs=1e-8)
    assert not v.visitation_m[blocked].any()
    goal = goal_region(problem, 0.15, blocked)
    assert goal.sum() > 1
    assert not (goal & blocked).any()
    # around the inflated wall: longer than the straight line to the goal region's edge
    assert v.expected_length_m > 0.75
    # a start in an obstacle plans nothing
    inside = PlanningProblem(obstacles=obstacles, start_xy_m=np.array([0.2, 0.3]),
                             goal_xy_m=np.array([0.75, 0.1]), grid=grid)
    assert not problem_visitations(inside, cost, 60.0, robot_radius_m=0.1,
                                   goal_radius_m=0.15).solved
