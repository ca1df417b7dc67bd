"""Exact expected visitations of the maximum-entropy path distribution on the planning grid.

The estimator of deep maximum-entropy IRL without sampling (Ziebart et al. 2008; Wulfmeier,
Ondrúška and Posner 2015/2016 on grid cost maps; ``hapdata train --objective medirl
--visitations exact``, docs/medirl.md).

**The model.** Paths are sequences of 8-connected moves between the centres of the cells
the robot may enter (``hapdata plan``'s problem: obstacles and people inflated by the robot
radius, :func:`hapdata.plan.blocked_cells`), a diagonal move only where both cells beside it
are free (no corner cutting), as the grid planner moves (:mod:`hapdata.plan`'s ``grid``
planner). A path starts in the robot's cell and ends at its first entry into the goal region
(the free cells whose centres lie within the goal radius of the goal point, the region
RRT* stops in), which absorbs it; it may have any number of moves. A move from cell ``a`` to
its neighbour ``b`` costs ``step · (c_a + c_b) / 2`` (``step``: the resolution, times √2 for
a diagonal), the line integral of the cell costs ``c`` (per metre) along the segment between
the centres, so a path's cost is ``C(ζ) = ∫ c ds``, the cost RRT* and ``hapdata.plan``
give a path on the same map. The distribution is

    P(ζ) = exp(−β C(ζ)) / Z,    Z = Σ_ζ exp(−β C(ζ)),

``β`` in nats per unit of path cost (cost per metre x metres).

**Visitation, in metres.** ``D(x)`` is the expected length of the path inside cell ``x``:
each move gives half its length to each of its two cells (the segment between two centres
lies half in each), so ``Σ_x D(x)`` is the expected path length in metres, and ``D(x) = −(1/β)
∂ log Z / ∂ c(x)``: the gradient of the demonstration's negative log-likelihood with respect
to the cost map is ``β (D_demo − D)``, where ``D_demo`` is the demonstration's length inside
each cell (:func:`path_visitation`, the same measure of a polyline).

**What is invariant.** Only ``β c`` matters: ``D`` under ``(β, λ c)`` is ``D`` under ``(λ β,
c)``. Adding a constant ``κ`` to every cell's cost per metre is *not* invariant: every path
pays ``κ L(ζ)`` more, so shorter paths gain (``d log Z / dκ = −β E[L]``). What leaves ``D``
unchanged is a change of every path's cost by the same constant, which only moves ``log
Z``: adding ``φ(b) − φ(a)`` to every move ``a → b`` for any potential ``φ`` that is constant on
the goal region changes every path's cost by ``φ(goal) − φ(start)`` and ``log Z`` by ``β
(φ(start) − φ(goal))``. (``tests/irl/test_visitations.py`` tests each of these statements.)

**The computation** (numba, one sample at a time; :func:`soft_visitations`). ``Z`` is finite
only when the weights ``exp(−β · move cost)`` fall fast enough along a path; on an open grid
of cost ``c`` that holds when ``β c · resolution > 1.78`` (``4 e^−u + 4 e^−√2u < 1``), e.g. β ≥
36 for the ``cost`` head's floor of 1 per metre at 0.05 m cells (:data:`CRITICAL_STEP_NATS`).
Then:

1. the cheapest cost ``V*(s)`` from every cell to the goal region (Dijkstra, backwards);
2. the soft value ``log Z(s) = log Σ_{ζ: s → goal} exp(−β C(ζ))``, the fixed point of
   ``log Z(s) = logsumexp_a (−β cost(s, a) + log Z(s'))`` with ``log Z = 0`` on the goal
   region, by Gauss-Seidel sweeps in the order of ``V*`` from ``−β V*`` (a lower bound, from
   which the sweeps rise monotonically; one sweep is exact where the cheapest ways are the
   only ones that matter), until no cell moves by more than ``tol`` nats;
3. the maximum-entropy policy ``π(s → s') = exp(−β cost(s, s') + log Z(s') − log Z(s))``
   and the forward pass of the visit counts ``N = e_start + πᵀ N`` (Gauss-Seidel sweeps in
   the reverse order), until no count moves by more than ``tol`` of the largest.

The fixed points are those of an unbounded horizon (paths of any number of moves), which
is what a finite horizon converges to once it is longer than the paths that carry weight:
no horizon needs choosing for the window. A ``β`` too small for the map (the sums diverge)
shows as sweeps that do not converge: :class:`~hapdata.errors.ConfigError`.

Memory per sample: the move costs and the policy, ``8 x H x W`` float64 each (2.6 MB each
at 200 x 200), and a few ``H x W`` arrays; about 7 MB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import numpy.typing as npt

from hapdata import spatial
from hapdata.errors import ConfigError
from hapdata.grid import GridSpec
from hapdata.plan import PlanningProblem, blocked_cells

FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]

MOVE_ROWS = np.array([-1, -1, -1, 0, 0, 1, 1, 1], np.int64)
"""Row offset of each of the 8 moves (move ``k`` and move ``7 − k`` are opposite)."""
MOVE_COLS = np.array([-1, 0, 1, -1, 1, -1, 0, 1], np.int64)
"""Column offset of each of the 8 moves."""
MOVE_STEPS = np.sqrt(np.abs(MOVE_ROWS) + np.abs(MOVE_COLS)).astype(np.float64)
"""Length of each move in cells (1 or √2)."""

CRITICAL_STEP_NATS = 1.7775816146633565
"""``u`` with ``4 e^−u + 4 e^−√2 u = 1``: on an open grid where a straight move weighs
``e^−u`` (a diagonal ``e^−√2 u``) the sums over paths converge only for ``u`` above it."""

DEFAULT_TOL = 1e-9
"""Convergence tolerance of both passes (nats for ``log Z``, a share of the largest count for
the forward pass)."""
DEFAULT_MAX_SWEEPS = 20000


@dataclass(frozen=True)
class SoftVisitation:
    """The expected visitation of one start, goal region and cost."""

    visitation_m: FloatArray
    """Expected length of the path inside each cell, metres, ``(H, W)``; sums to
    :attr:`expected_length_m`. All 0 when unsolved."""
    log_partition: float
    """``log Z`` of the paths from the start, nats (``−inf`` when unsolved)."""
    expected_length_m: float
    """Expected path length, metres (Σ over the moves of the expected times each is taken x
    its length)."""
    absorbed: float
    """Probability mass that reaches the goal region (1 up to the tolerance; 0 unsolved)."""
    backward_sweeps: int
    forward_sweeps: int
    solved: bool
    """The goal region is reachable from the start."""


def move_costs(cell_cost: npt.ArrayLike, blocked: npt.ArrayLike, goal: npt.ArrayLike,
               resolution_m: float) -> FloatArray:
    """The cost of every move ``(8, H, W)``: ``[k, r, c]`` is the move from cell ``(r, c)``
    by ``(MOVE_ROWS[k], MOVE_COLS[k])``, ``step · (c_a + c_b) / 2`` (module docstring), or
    ``inf`` where there is no such move: from a blocked or a goal cell (the goal absorbs),
    into a blocked cell or out of the grid, or a diagonal past a blocked cell."""
    c = np.asarray(cell_cost, dtype=np.float64)
    b = np.asarray(blocked, dtype=np.bool_)
    g = np.asarray(goal, dtype=np.bool_)
    if c.ndim != 2 or b.shape != c.shape or g.shape != c.shape:
        raise ConfigError(f"move costs: cost {c.shape}, blocked {b.shape} and goal "
                          f"{g.shape} must be the same 2-D shape")
    rows, cols = c.shape
    pad_b = np.pad(b, 1, constant_values=True)
    pad_c = np.pad(c, 1, constant_values=np.inf)
    out = np.full((8, rows, cols), np.inf)
    source_ok = ~b & ~g
    for k in range(8):
        dr, dc = int(MOVE_ROWS[k]), int(MOVE_COLS[k])
        to_b = pad_b[1 + dr:1 + dr + rows, 1 + dc:1 + dc + cols]
        to_c = pad_c[1 + dr:1 + dr + rows, 1 + dc:1 + dc + cols]
        ok = source_ok & ~to_b
        if dr and dc:  # no corner cutting: both cells beside the diagonal free
            ok &= ~pad_b[1 + dr:1 + dr + rows, 1:1 + cols]
            ok &= ~pad_b[1:1 + rows, 1 + dc:1 + dc + cols]
        cost = resolution_m * MOVE_STEPS[k] * 0.5 * (c + to_c)
        out[k][ok] = cost[ok]
    return out


@numba.njit(cache=True)
def _to_goal(move_cost: FloatArray, goal: npt.NDArray[np.uint8], dist: FloatArray,
             order: npt.NDArray[np.int64]) -> int:
    """Cheapest cost from every cell to the goal region into ``dist`` (inf: none), by
    Dijkstra backwards along the moves; the cells in the order they were settled into
    ``order``; returns how many."""
    _, rows, cols = move_cost.shape
    n = rows * cols
    keys = np.empty(8 * n + n + 1)
    vals = np.empty(8 * n + n + 1, np.int64)
    done = np.zeros(n, np.uint8)
    size = 0
    for v in range(n):
        if goal[v // cols, v % cols]:
            dist[v] = 0.0
            size = spatial.heap_push(keys, vals, size, 0.0, v)
    settled = 0
    while size > 0:
        d, v, size = spatial.heap_pop(keys, vals, size)
        if done[v] or d > dist[v]:
            continue
        done[v] = 1
        order[settled] = v
        settled += 1
        r = v // cols
        c = v - r * cols
        for k in range(8):
            # the predecessor u moves into v by move k
            ur = r - MOVE_ROWS[k]
            uc = c - MOVE_COLS[k]
            if ur < 0 or ur >= rows or uc < 0 or uc >= cols:
                continue
            w = move_cost[k, ur, uc]
            if not w < math.inf:
                continue
            u = ur * cols + uc
            nd = d + w
            if not done[u] and nd < dist[u]:
                dist[u] = nd
                size = spatial.heap_push(keys, vals, size, nd, u)
    return settled


@numba.njit(cache=True)
def _relative_weights(move_cost: FloatArray, beta: float, dist: FloatArray,
                      weight: FloatArray) -> None:
    """``weight[k, s] = exp(−β (cost[k, s] + V*(s + k) − V*(s)))`` into ``weight``, in (0, 1]
    (1 on a cheapest move; 0 where there is no move or the cell reaches no goal): the weights
    of the paths relative to the cheapest one, which keep the sums in range."""
    _, rows, cols = move_cost.shape
    for r in range(rows):
        for c in range(cols):
            ds = dist[r * cols + c]
            if not ds < math.inf:
                continue
            for k in range(8):
                w = move_cost[k, r, c]
                if not w < math.inf:
                    continue
                dn = dist[(r + MOVE_ROWS[k]) * cols + c + MOVE_COLS[k]]
                if dn < math.inf:
                    weight[k, r, c] = math.exp(-beta * (w + dn - ds))


@numba.njit(cache=True)
def _soft_values(weight: FloatArray, goal: npt.NDArray[np.uint8],  # noqa: PLR0917
                 order: npt.NDArray[np.int64], settled: int, z: FloatArray, tol: float,
                 max_sweeps: int) -> int:
    """Gauss-Seidel sweeps of ``z(s) = Σ_k weight[k, s] z(s + k)`` (``z = Z exp(β V*)``, 1 on
    the goal region; ``z`` comes holding 1 everywhere, the cheapest path alone, from which
    the sweeps rise) over the settled cells in ``order``, until no cell's ``z`` moves by more
    than ``tol`` of itself; returns the sweeps made (``max_sweeps + 1``: not converged, or
    a sum beyond 1e300)."""
    cols = weight.shape[2]
    for sweep in range(1, max_sweeps + 1):
        worst = 0.0
        for i in range(settled):
            s = order[i]
            r = s // cols
            c = s - r * cols
            if goal[r, c]:
                continue
            new = 0.0
            for k in range(8):
                w = weight[k, r, c]
                if w > 0.0:
                    new += w * z[(r + MOVE_ROWS[k]) * cols + c + MOVE_COLS[k]]
            worst = max(worst, abs(new - z[s]) / new)
            z[s] = new
            if new > 1e300:
                return max_sweeps + 1
        if worst <= tol:
            return sweep
    return max_sweeps + 1


@numba.njit(cache=True)
def _policy(weight: FloatArray, z: FloatArray, policy: FloatArray) -> None:
    """The maximum-entropy policy ``weight[k, s] z(s + k) / z(s)`` into ``policy`` ``(8, H,
    W)``, each row normalised to 1 (0 where there is no move)."""
    _, rows, cols = weight.shape
    for r in range(rows):
        for c in range(cols):
            total = 0.0
            for k in range(8):
                w = weight[k, r, c]
                if w > 0.0:
                    p = w * z[(r + MOVE_ROWS[k]) * cols + c + MOVE_COLS[k]]
                    policy[k, r, c] = p
                    total += p
            if total > 0.0:
                for k in range(8):
                    policy[k, r, c] /= total


@numba.njit(cache=True)
def _visits(policy: FloatArray, start: int, order: npt.NDArray[np.int64],  # noqa: PLR0917
            settled: int,
            counts: FloatArray, tol: float, max_sweeps: int) -> int:
    """Gauss-Seidel sweeps of the expected visit counts ``N(s) = [s = start] + Σ_k N(s − k)
    π[k, s − k]`` over the settled cells in reverse ``order`` into ``counts``; returns the
    sweeps made (``max_sweeps + 1``: not converged)."""
    _, rows, cols = policy.shape
    for sweep in range(1, max_sweeps + 1):
        worst = 0.0
        largest = 1.0
        for i in range(settled - 1, -1, -1):
            s = order[i]
            r = s // cols
            c = s - r * cols
            new = 1.0 if s == start else 0.0
            for k in range(8):
                ur = r - MOVE_ROWS[k]
                uc = c - MOVE_COLS[k]
                if ur < 0 or ur >= rows or uc < 0 or uc >= cols:
                    continue
                p = policy[k, ur, uc]
                if p > 0.0:
                    new += counts[ur * cols + uc] * p
            worst = max(worst, abs(new - counts[s]))
            largest = max(largest, new)
            counts[s] = new
        if worst <= tol * largest:
            return sweep
    return max_sweeps + 1


@numba.njit(cache=True)
def _metres(policy: FloatArray, counts: FloatArray, resolution_m: float,
            out: FloatArray) -> float:
    """Each move's expected number of passes x its length, half to each of its cells, into
    ``out`` ``(H, W)``; returns the expected length."""
    _, rows, cols = policy.shape
    total = 0.0
    for r in range(rows):
        for c in range(cols):
            n = counts[r * cols + c]
            if n == 0.0:
                continue
            for k in range(8):
                p = policy[k, r, c]
                if p == 0.0:
                    continue
                length = n * p * resolution_m * math.sqrt(abs(MOVE_ROWS[k]) + abs(MOVE_COLS[k]))
                out[r, c] += 0.5 * length
                out[r + MOVE_ROWS[k], c + MOVE_COLS[k]] += 0.5 * length
                total += length
    return total


def soft_visitations(move_cost: npt.ArrayLike, goal: npt.ArrayLike, start_rc: tuple[int, int],
                     beta: float, resolution_m: float, *, tol: float = DEFAULT_TOL,
                     max_sweeps: int = DEFAULT_MAX_SWEEPS) -> SoftVisitation:
    """The expected visitation of the paths from cell ``start_rc`` to the ``goal`` cells
    (bool ``(H, W)``) under the move costs ``move_cost`` (``(8, H, W)``, :func:`move_costs`'
    layout, ``inf`` for no move; every move > 0), at ``beta`` (module docstring).

    Raises :class:`ConfigError` on costs that are not positive and where the sums do not
    converge within ``max_sweeps`` (``beta`` too small for the costs)."""
    mc = np.ascontiguousarray(move_cost, dtype=np.float64)
    g = np.ascontiguousarray(np.asarray(goal, dtype=np.bool_).astype(np.uint8))
    if mc.ndim != 3 or mc.shape[0] != 8 or mc.shape[1:] != g.shape:
        raise ConfigError(f"soft visitations: move costs {mc.shape} must be (8, *{g.shape})")
    finite = mc[np.isfinite(mc)]
    if (finite.size and float(finite.min()) <= 0.0) or np.isnan(mc).any():
        raise ConfigError("soft visitations: every move must cost > 0")
    if not (math.isfinite(beta) and beta > 0):
        raise ConfigError(f"soft visitations: beta must be > 0, got {beta}")
    rows, cols = g.shape
    r0, c0 = start_rc
    empty = np.zeros((rows, cols))
    unsolved = SoftVisitation(empty, -math.inf, 0.0, 0.0, 0, 0, solved=False)
    if not (0 <= r0 < rows and 0 <= c0 < cols):
        return unsolved
    if g[r0, c0]:
        return SoftVisitation(empty, 0.0, 0.0, 1.0, 0, 0, solved=True)
    dist = np.full(rows * cols, np.inf)
    order = np.empty(rows * cols, np.int64)
    settled = _to_goal(mc, g, dist, order)
    start = r0 * cols + c0
    if not math.isfinite(dist[start]):
        return unsolved
    weight = np.zeros_like(mc)
    _relative_weights(mc, float(beta), dist, weight)
    z = np.ones(rows * cols)
    back = _soft_values(weight, g, order, settled, z, tol, max_sweeps)
    if back > max_sweeps:
        raise ConfigError(f"soft visitations: log Z did not converge in {max_sweeps} sweeps "
                          f"at beta {beta:g}: the sums over paths diverge where moves are "
                          f"this cheap (beta x cost per move must exceed about "
                          f"{CRITICAL_STEP_NATS:.2f} nats)")
    policy = np.zeros_like(mc)
    _policy(weight, z, policy)
    counts = np.zeros(rows * cols)
    fwd = _visits(policy, start, order, settled, counts, tol, max_sweeps)
    if fwd > max_sweeps:
        raise ConfigError(f"soft visitations: the visit counts did not converge in "
                          f"{max_sweeps} sweeps at beta {beta:g}")
    out = np.zeros((rows, cols))
    length = _metres(policy, counts, float(resolution_m), out)
    absorbed = float(counts.reshape(rows, cols)[g.astype(np.bool_)].sum())
    log_partition = math.log(z[start]) - beta * dist[start]
    return SoftVisitation(out, log_partition, float(length), absorbed, back, fwd,
                          solved=True)


def goal_region(problem: PlanningProblem, goal_radius_m: float,
                blocked: BoolGrid) -> BoolGrid:
    """The free cells whose centres lie within ``goal_radius_m`` of the problem's goal point,
    and always the goal point's own cell when free (the region RRT* stops in)."""
    grid = problem.grid
    rows, cols = grid.shape
    rr, cc = np.mgrid[0:rows, 0:cols]
    centres = grid.cell_centers(rr.ravel(), cc.ravel()).reshape(rows, cols, 2)
    near = ((centres - problem.goal_xy_m) ** 2).sum(axis=-1) <= goal_radius_m ** 2
    (gr,), (gc,) = grid.cells(problem.goal_xy_m)
    near[gr, gc] = True
    out: BoolGrid = near & ~blocked
    return out


def problem_visitations(problem: PlanningProblem, cell_cost: npt.ArrayLike, beta: float, *,
                        robot_radius_m: float, goal_radius_m: float,
                        people_as_obstacles: bool = True, tol: float = DEFAULT_TOL,
                        max_sweeps: int = DEFAULT_MAX_SWEEPS) -> SoftVisitation:
    """:func:`soft_visitations` of a planning problem: ``hapdata plan``'s blocked cells
    (:func:`hapdata.plan.blocked_cells`), the robot's cell as the start, the goal region
    (:func:`goal_region`), ``cell_cost`` per metre ``(H, W)``."""
    grid = problem.grid
    blocked = blocked_cells(problem, robot_radius_m, people_as_obstacles)
    goal = goal_region(problem, goal_radius_m, blocked)
    (sr,), (sc,) = grid.cells(problem.start_xy_m)
    if blocked[sr, sc] or not goal.any():
        rows, cols = grid.shape
        return SoftVisitation(np.zeros((rows, cols)), -math.inf, 0.0, 0.0, 0, 0, solved=False)
    mc = move_costs(cell_cost, blocked, goal, grid.resolution_m)
    return soft_visitations(mc, goal, (int(sr), int(sc)), beta, grid.resolution_m, tol=tol,
                            max_sweeps=max_sweeps)


def path_visitation(xy_m: npt.ArrayLike, grid: GridSpec, *,
                    until: BoolGrid | None = None) -> FloatArray:
    """A polyline's length inside each cell, metres ``(H, W)`` (the visitation
    :func:`soft_visitations` expects of a path; the parts outside the window are left out).
    With ``until``, the polyline stops at the end of its first piece inside an ``until`` cell
    (a goal region: where the model's paths stop).

    Each segment is cut at every grid line it crosses; each piece lies in the cell holding
    its midpoint. ``Σ_x out[x] · c[x]`` is the polyline's ``∫ c ds``
    (:func:`hapdata.plan.path_cost`)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    rows, cols = grid.shape
    out = np.zeros((rows, cols))
    res = grid.resolution_m
    gx = (grid.half_width_m + xy[:, 0]) / res
    gy = (grid.half_height_m - xy[:, 1]) / res
    for i in range(len(xy) - 1):
        g0 = np.array([gx[i], gy[i]])
        span = np.array([gx[i + 1], gy[i + 1]]) - g0
        length = float(np.hypot(*(xy[i + 1] - xy[i])))
        if length == 0.0:
            continue
        ts = [np.array([0.0, 1.0])]
        for k in range(2):
            if span[k] != 0.0:
                lo, hi = sorted((g0[k], g0[k] + span[k]))
                lines = np.arange(math.floor(lo) + 1, math.ceil(hi), dtype=np.float64)
                ts.append((lines - g0[k]) / span[k])
        t = np.unique(np.clip(np.concatenate(ts), 0.0, 1.0))
        mid = 0.5 * (t[:-1] + t[1:])
        cc = np.floor(g0[0] + mid * span[0]).astype(np.int64)
        rr = np.floor(g0[1] + mid * span[1]).astype(np.int64)
        pieces = np.diff(t) * length
        inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        stop = False
        if until is not None:
            hits = np.flatnonzero(inside & until[np.clip(rr, 0, rows - 1),
                                                 np.clip(cc, 0, cols - 1)])
            if len(hits):
                inside[hits[0] + 1:] = False
                stop = True
        np.add.at(out, (rr[inside], cc[inside]), pieces[inside])
        if stop:
            break
    return out
