"""Slow, clear references for the compiled primitives of :mod:`hapdata.spatial`.

Each one computes the same thing another way: a segment is cut at every grid line (instead
of walking cells), distances are brute force over all sites or points.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from hapdata.grid import GridSpec

FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]


def segment_cells(a_xy_m: npt.ArrayLike, b_xy_m: npt.ArrayLike,
                  grid: GridSpec) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64],
                                           FloatArray]:
    """The cells a segment crosses, in order, with the length of the segment in each.

    Returns ``rows, cols, lengths_m``. The segment is cut at every crossing of a grid line;
    each piece's cell is the one containing its midpoint. Cells may lie outside the grid.
    """
    a = np.asarray(a_xy_m, dtype=np.float64).reshape(2)
    b = np.asarray(b_xy_m, dtype=np.float64).reshape(2)
    res = grid.resolution_m
    # Continuous column / row coordinates of the ends (row grows downwards, as in GridSpec).
    g0 = np.array([(grid.half_width_m + a[0]) / res, (grid.half_height_m - a[1]) / res])
    g1 = np.array([(grid.half_width_m + b[0]) / res, (grid.half_height_m - b[1]) / res])
    ts = [np.array([0.0, 1.0])]
    for k in range(2):
        lo, hi = sorted((g0[k], g1[k]))
        lines = np.arange(math.floor(lo) + 1, math.ceil(hi), dtype=np.float64)
        if len(lines) and g1[k] != g0[k]:
            ts.append((lines - g0[k]) / (g1[k] - g0[k]))
    t = np.unique(np.clip(np.concatenate(ts), 0.0, 1.0))
    mid = 0.5 * (t[:-1] + t[1:])
    cols = np.floor(g0[0] + mid * (g1[0] - g0[0])).astype(np.int64)
    rows = np.floor(g0[1] + mid * (g1[1] - g0[1])).astype(np.int64)
    lengths: FloatArray = np.diff(t) * float(np.linalg.norm(b - a))
    return rows, cols, lengths



def segment_reference(a: tuple[float, float], b: tuple[float, float], blocked: BoolGrid,
                      cost: FloatArray | None, grid: GridSpec) -> tuple[bool, float]:
    """``(free, cost)`` of a segment: free when the cells it crosses and the cells holding
    its ends (even where it only touches them) are inside and unblocked; cost = ∫ cost ds,
    or the length when ``cost`` is None; ``inf`` when not free."""
    rows, cols, lengths = segment_cells(a, b, grid)
    er, ec = grid.cells([a, b])
    rows_all, cols_all = np.concatenate([rows, er]), np.concatenate([cols, ec])
    if not grid.inside(rows_all, cols_all).all() or blocked[rows_all, cols_all].any():
        return False, math.inf
    if cost is None:
        return True, math.dist(a, b)
    return True, float((cost[rows, cols] * lengths).sum())


def entry_reference(a: tuple[float, float], b: tuple[float, float], blocked: BoolGrid,
                    grid: GridSpec) -> float:
    """Distance from ``a`` along the segment at which it enters its first blocked cell or
    leaves the grid; inf when neither happens before ``b``."""
    rows, cols, lengths = segment_cells(a, b, grid)
    starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    for r, c, s in zip(rows, cols, starts, strict=True):
        if not grid.inside(np.array([r]), np.array([c]))[0] or blocked[r, c]:
            return float(s)
    return math.inf


def distance_reference(mask: BoolGrid) -> FloatArray:
    """Distance in cells from each cell's centre to the nearest ``True`` cell's, brute force."""
    sites = np.argwhere(mask)
    if len(sites) == 0:
        return np.full(mask.shape, np.inf)
    cells = np.indices(mask.shape).transpose(1, 2, 0)
    out: FloatArray = np.sqrt(((cells[:, :, None, :] - sites[None, None]) ** 2)
                              .sum(-1)).min(-1)
    return out


def nearest_reference(q: FloatArray, points: FloatArray) -> tuple[int, float]:
    """Index of the point closest to ``q`` (the lowest on ties) and its distance."""
    d2 = ((points - q) ** 2).sum(axis=1)
    i = int(np.argmin(d2))  # argmin: the first, lowest index
    return i, math.sqrt(float(d2[i]))
