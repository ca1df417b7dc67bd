"""Cost-aware shortcutting (:func:`shortcut`) and corner rounding (:func:`round_corners`) of
a polyline over a cost grid (numba).

Shortcutting is greedy, from the start: from the current vertex, jump to the farthest later
vertex whose straight segment crosses only free cells and costs no more than the polyline it
replaces; repeat from there. Each replacement keeps the cost the same or lowers it, so the
result is never costlier than the input (and a free straight line start-goal that is no
costlier than the path replaces it entirely). Collision checks and costs are the planners'
own (:func:`hapdata.spatial.segment`: exact grid traversal, line integral of the cost), so
a smoothed path is feasible for the same definition as a planned one.
"""

from __future__ import annotations

import numba
import numpy as np
import numpy.typing as npt

from hapdata import spatial
from hapdata.grid import GridSpec
from hapdata.plan.cost import segment_costs

FloatArray = npt.NDArray[np.float64]
UInt8Grid = npt.NDArray[np.uint8]

_REL_TOL = 1e-12
"""A shortcut may cost this much more (relative) than the stretch it replaces: rounding."""


@numba.njit(cache=True)
def _shortcut(xy: FloatArray, blocked: UInt8Grid, cost: FloatArray,  # noqa: PLR0917
              use_cost: bool, hw: float, hh: float, res: float,
              keep: npt.NDArray[np.int64]) -> int:
    """Indices of the kept vertices into ``keep``; returns how many."""
    n = xy.shape[0]
    seg = spatial.segment_costs(xy, blocked, cost, use_cost, hw, hh, res)
    cum = np.zeros(n)
    for i in range(n - 1):
        cum[i + 1] = cum[i] + seg[i]
    m = 0
    keep[m] = 0
    m += 1
    i = 0
    while i < n - 1:
        nxt = i + 1
        for j in range(n - 1, i + 1, -1):
            along = cum[j] - cum[i]
            free, c = spatial.segment(xy[i, 0], xy[i, 1], xy[j, 0], xy[j, 1], blocked, cost,
                                      use_cost, hw, hh, res)
            if free and c <= along * (1.0 + _REL_TOL):
                nxt = j
                break
        keep[m] = nxt
        m += 1
        i = nxt
    return m


def _arrays(cost: npt.ArrayLike | None, grid: GridSpec,
            blocked: npt.ArrayLike | None) -> tuple[UInt8Grid, FloatArray]:
    """The kernels' blocked grid (uint8) and cost grid (a 1 x 1 dummy for length)."""
    b = np.zeros(grid.shape, np.uint8) if blocked is None else \
        np.ascontiguousarray(blocked, dtype=np.uint8)
    c = np.ones((1, 1)) if cost is None else np.ascontiguousarray(cost, dtype=np.float64)
    return b, c


def shortcut(xy_m: npt.ArrayLike, cost: npt.ArrayLike | None, grid: GridSpec, *,
             blocked: npt.ArrayLike | None = None) -> FloatArray:
    """The shortcut polyline (a subsequence of the vertices of ``xy_m``, ends kept).

    ``cost``: cost per metre per cell (None: the cost is the length); ``blocked``: the
    cells the robot may not enter (already inflated; None: none).
    """
    xy = np.ascontiguousarray(np.asarray(xy_m, dtype=np.float64).reshape(-1, 2))
    if len(xy) < 3:
        return xy.copy()
    b, c = _arrays(cost, grid, blocked)
    keep = np.empty(len(xy), np.int64)
    m = _shortcut(xy, b, c, cost is not None, grid.half_width_m, grid.half_height_m,
                  grid.resolution_m, keep)
    out: FloatArray = xy[keep[:m]]
    return out


ROUND_SAMPLES = 8
"""Points on each rounded corner's curve (its ends included)."""
ROUND_TRIES = 3
"""Times a corner's curve is halved in size before the corner is left sharp."""


def _bezier(q1: FloatArray, p: FloatArray, q2: FloatArray) -> FloatArray:
    t = np.linspace(0.0, 1.0, ROUND_SAMPLES)[:, None]
    out: FloatArray = (1 - t) ** 2 * q1 + 2 * (1 - t) * t * p + t ** 2 * q2
    return out


def round_corners(xy_m: npt.ArrayLike, cost: npt.ArrayLike | None, grid: GridSpec, *,
                  radius_m: float, blocked: npt.ArrayLike | None = None,
                  max_cost: float = np.inf) -> FloatArray:
    """The polyline with each interior corner replaced by a quadratic Bézier curve.

    The curve runs from ``d`` before the corner to ``d`` after it (control point: the
    corner), ``d = min(radius_m, half of each adjacent segment)``, so curves never overlap.
    A curve that is not free is halved (up to :data:`ROUND_TRIES` times), then the corner
    stays sharp. The ends stay where they are. If the rounded path costs more than
    ``max_cost``, the input is returned unchanged. ``cost`` and ``blocked`` as for
    :func:`shortcut`.
    """
    xy = np.ascontiguousarray(np.asarray(xy_m, dtype=np.float64).reshape(-1, 2))
    if len(xy) < 3 or radius_m <= 0:
        return xy.copy()
    b, _ = _arrays(cost, grid, blocked)
    pieces: list[FloatArray] = [xy[:1]]
    for i in range(1, len(xy) - 1):
        a, p, nxt = xy[i - 1], xy[i], xy[i + 1]
        la, lb = float(np.linalg.norm(a - p)), float(np.linalg.norm(nxt - p))
        d = min(radius_m, 0.5 * la, 0.5 * lb)
        curve = None
        for _ in range(ROUND_TRIES + 1):
            if d <= 0.0:
                break
            cand = _bezier(p + d * (a - p) / la, p, p + d * (nxt - p) / lb)
            if np.isfinite(segment_costs(cand, cost, grid, blocked=b)).all():
                curve = cand
                break
            d *= 0.5
        pieces.append(p[None, :] if curve is None else curve)
    pieces.append(xy[-1:])
    out = np.vstack(pieces)
    keep = np.ones(len(out), np.bool_)
    keep[1:] = np.any(np.diff(out, axis=0) != 0, axis=1)
    out = out[keep]
    seg = segment_costs(out, cost, grid, blocked=b)
    if not np.isfinite(seg).all() or float(seg.sum()) > max_cost:
        return xy.copy()
    return out
