"""Slow, clear references for :mod:`hapdata.irl.visitations` (the exact expected visitations).

Two other ways to the same numbers, on grids small enough for them:

- :func:`reference_visitations`: dense linear algebra. With ``W[i, j] = exp(−β cost(i → j))``
  over the moves between cells, the sums over all paths are matrix series: the paths from the
  start that have not yet reached the goal region weigh ``Zf = e_startᵀ (I − W_TT)⁻¹`` at each
  transient cell, the paths from a cell to the goal region ``Zb = (I − W_TT)⁻¹ W_TG 1``, and a
  move ``i → j`` is expected ``Zf(i) W[i, j] Zb(j) / Zb(start)`` times (forward-backward, not
  the kernel's policy and forward pass). ``horizon`` truncates the series at paths of at most
  that many moves (matrix powers instead of the inverse).
- :func:`brute_force_visitations`: every path of at most ``horizon`` moves from the start,
  enumerated one by one, each weighed ``exp(−β C)``.

Both take the move costs in :func:`hapdata.irl.visitations.move_costs`' layout and the same
conventions (half of a move's length to each of its cells).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hapdata.irl.visitations import MOVE_COLS, MOVE_ROWS

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ReferenceVisitation:
    visitation_m: FloatArray
    log_partition: float
    expected_length_m: float


def _moves(move_cost: FloatArray) -> list[tuple[tuple[int, int], tuple[int, int], float, float]]:
    """Every move ``(from, to, cost, length in cells)``."""
    _, rows, cols = move_cost.shape
    out = []
    for k in range(8):
        for r in range(rows):
            for c in range(cols):
                if math.isfinite(move_cost[k, r, c]):
                    to = (r + int(MOVE_ROWS[k]), c + int(MOVE_COLS[k]))
                    out.append(((r, c), to, float(move_cost[k, r, c]),
                                math.hypot(MOVE_ROWS[k], MOVE_COLS[k])))
    return out


def reference_visitations(move_cost: FloatArray, goal: npt.NDArray[np.bool_],
                          start: tuple[int, int], beta: float, resolution_m: float, *,
                          horizon: int | None = None) -> ReferenceVisitation:
    """Dense forward-backward (module docstring); ``horizon``: paths of at most that many
    moves only (None: any number)."""
    rows, cols = goal.shape
    if goal[start]:
        return ReferenceVisitation(np.zeros((rows, cols)), 0.0, 0.0)
    moves = _moves(move_cost)
    cells = sorted({m[0] for m in moves} | {m[1] for m in moves} | {start})
    transient = [cell for cell in cells if not goal[cell]]
    ti = {cell: i for i, cell in enumerate(transient)}
    nt = len(transient)
    w_tt = np.zeros((nt, nt))
    w_g = np.zeros(nt)  # weight of stepping from each transient cell into the goal region
    for a, b, cost, _ in moves:
        if goal[b]:
            w_g[ti[a]] += math.exp(-beta * cost)
        else:
            w_tt[ti[a], ti[b]] += math.exp(-beta * cost)
    s = ti[start]
    # A path of n moves: n - 1 moves among the transient cells, then one into the goal region.
    if horizon is None:
        series = np.linalg.inv(np.eye(nt) - w_tt)  # Σ_m W_TT^m

        def before(m_max: int | None, i: int) -> float:  # paths start -> i, any length
            return float(series[s, i])

        def after(j: tuple[int, int], rest: int | None) -> float:  # paths j -> goal
            return 1.0 if goal[j] else float((series @ w_g)[ti[j]])

        positions: list[int | None] = [None]
    else:
        powers = [np.eye(nt)]
        for _ in range(horizon):
            powers.append(powers[-1] @ w_tt)
        # zb[q]: paths from each transient cell to the goal region in at most q moves
        zb = [sum((powers[p] @ w_g for p in range(q)), np.zeros(nt)) for q in range(horizon + 1)]

        def before(m_max: int | None, i: int) -> float:  # exactly m moves start -> i
            assert m_max is not None
            return float(powers[m_max][s, i])

        def after(j: tuple[int, int], rest: int | None) -> float:  # j -> goal in <= rest
            assert rest is not None
            return 1.0 if goal[j] else float(zb[rest][ti[j]])

        positions = list(range(horizon))  # the move is move m + 1 of its path
    z_start = after(start, horizon)
    out = np.zeros((rows, cols))
    expected = 0.0
    for a, b, cost, steps in moves:
        times = 0.0
        for m in positions:
            rest = None if m is None or horizon is None else horizon - m - 1
            times += before(m, ti[a]) * math.exp(-beta * cost) * after(b, rest)
        length = times / z_start * steps * resolution_m
        out[a] += 0.5 * length
        out[b] += 0.5 * length
        expected += length
    return ReferenceVisitation(out, math.log(z_start), expected)


def brute_force_visitations(move_cost: FloatArray, goal: npt.NDArray[np.bool_],
                            start: tuple[int, int], beta: float, resolution_m: float, *,
                            horizon: int) -> ReferenceVisitation:
    """Every path of at most ``horizon`` moves from ``start`` to its first goal cell, one by
    one (depth first): ``Z = Σ exp(−β C)``, and each path's per-cell lengths weighed by its
    probability."""
    rows, cols = goal.shape
    out = np.zeros((rows, cols))
    total = 0.0
    expected = 0.0

    def extend(cell: tuple[int, int], cost: float, path: list[tuple[tuple[int, int],
                                                                      tuple[int, int], float]],
               ) -> None:
        nonlocal total, expected
        if goal[cell]:
            weight = math.exp(-beta * cost)
            total += weight
            for a, b, length in path:
                out[a] += 0.5 * weight * length
                out[b] += 0.5 * weight * length
                expected += weight * length
            return
        if len(path) == horizon:
            return
        r, c = cell
        for k in range(8):
            move = move_cost[k, r, c]
            if not math.isfinite(move):
                continue
            to = (r + int(MOVE_ROWS[k]), c + int(MOVE_COLS[k]))
            length = math.hypot(MOVE_ROWS[k], MOVE_COLS[k]) * resolution_m
            path.append((cell, to, length))
            extend(to, cost + move, path)
            path.pop()

    extend(start, 0.0, [])
    return ReferenceVisitation(out / total, math.log(total), expected / total)
