"""Cost grids and the exact cost of a path over them.

A cost grid is a float64 array of the grid's shape holding a cost per metre for each cell
(dimensionless, ≥ :data:`MIN_CELL_COST`). The cost of a segment is its line integral over
the grid, ``Σ cell cost x length of the segment inside the cell``, computed exactly for the
piecewise-constant field (not by sampling) by the same cell walk the planners check their
edges with (:mod:`hapdata.spatial`). With no grid, the cost is the length in metres.

The prediction transform (documented choice): ``cost = 1 + α (1 − clip(p, 0, 1))``. The 1
keeps every metre at a positive price (RRT*'s rewiring needs strictly positive edge costs,
and a path along the prediction still prefers the shorter of two ways); α sets how much a
metre off the predicted path costs on top. α = 3 by default: a metre off the path costs 4x.
The 49 reference demonstrations are 1.01-2.19x (median 1.12x) longer than the straight
line to the goal region, so below 4x a faithful prediction is worth following all the way:
with the oracle prediction the planned path stays on it in all 49 (cost = length). A
larger α makes a wrong prediction costlier to leave; a smaller one lets length win.

The prediction's scale (``prediction_scale``): ``raw`` uses p as the network gives it (the
paper); ``max`` divides it by its maximum first, so the predicted path is worth the same
whatever the network's confidence. The authors' FCN, trained with MSE on a thin path, rarely
predicts more than ~0.5 on the path, so under ``raw`` even the best cell costs 1 + α/2 and the
cost barely separates the predicted route from the others; under ``max`` the peak costs 1.
Measured on validation folds of the real demonstrations (docs/results.md), ``max`` with
α = 30 brings the plans closer to the demonstrations than the paper's ``raw`` with α = 3.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from hapdata import spatial
from hapdata.errors import ConfigError
from hapdata.grid import GridSpec
from hapdata.results import PredictionGrid

FloatArray = npt.NDArray[np.float64]

MIN_CELL_COST = 0.01
"""Lowest cost per metre a cost grid may hold: a zero-cost cell would let paths wander
through it for free and make RRT*'s rewiring degenerate."""


PREDICTION_SCALES = ("raw", "max")
"""How a prediction is scaled before it becomes a cost and a sampling density: ``raw`` as the
network gives it, clipped to [0, 1] (the paper); ``max`` divided by its maximum."""


def scaled_prediction(prediction: PredictionGrid, scale: str = "raw") -> FloatArray:
    """The prediction's values in [0, 1] under ``scale`` (one of :data:`PREDICTION_SCALES`).

    ``max`` of an all-zero (or all-negative) prediction is all zeros.
    """
    if scale not in PREDICTION_SCALES:
        raise ConfigError(f"prediction scale must be one of {PREDICTION_SCALES}, got {scale!r}")
    p = np.clip(prediction.values.astype(np.float64), 0.0, 1.0 if scale == "raw" else None)
    if scale == "max":
        peak = float(p.max()) if p.size else 0.0
        if peak > 0.0:
            p /= peak
    out: FloatArray = p
    return out


def prediction_cost_grid(prediction: PredictionGrid, alpha: float,
                         scale: str = "raw") -> FloatArray:
    """The cost grid ``1 + α (1 − p)`` of a prediction scaled by ``scale`` (float64, ≥ 1)."""
    if not (math.isfinite(alpha) and alpha >= 0):
        raise ConfigError(f"prediction cost: alpha must be finite and ≥ 0, got {alpha}")
    out: FloatArray = 1.0 + alpha * (1.0 - scaled_prediction(prediction, scale))
    return out


def check_cost_grid(cost: npt.ArrayLike, grid: GridSpec, name: str = "cost grid") -> FloatArray:
    """A float64 copy of ``cost``, checked: the grid's shape, finite, ≥ :data:`MIN_CELL_COST`.

    This is the contract for any externally supplied cost (e.g. a social cost grid from
    :func:`hapdata.social.social_cost_grid`); a violation raises :class:`ConfigError`.
    """
    arr = np.asarray(cost)
    if arr.shape != grid.shape:
        raise ConfigError(f"{name}: expected shape {grid.shape}, got {arr.shape}")
    if not np.issubdtype(arr.dtype, np.floating):
        raise ConfigError(f"{name}: expected a float array, got {arr.dtype}")
    out = arr.astype(np.float64)
    if not np.isfinite(out).all():
        raise ConfigError(f"{name}: contains NaN or infinite values")
    low = float(out.min())
    if low < MIN_CELL_COST:
        raise ConfigError(f"{name}: cell costs must be ≥ {MIN_CELL_COST}, found {low}")
    out.setflags(write=False)
    return out


def segment_costs(xy_m: npt.ArrayLike, cost: npt.ArrayLike | None, grid: GridSpec, *,
                  blocked: npt.ArrayLike | None = None) -> FloatArray:
    """The cost of each segment of a polyline ``(K, 2)``: ``K - 1`` values.

    A segment's cost is its line integral over ``cost`` (its length when ``cost`` is None),
    computed exactly by walking the cells it crosses (:func:`hapdata.spatial.segment`, the
    planners' own check); ``inf`` where it enters a ``blocked`` cell (the cells the robot
    may not enter, already inflated; none when None) or leaves the grid.
    """
    xy = np.ascontiguousarray(np.asarray(xy_m, dtype=np.float64).reshape(-1, 2))
    b = np.zeros(grid.shape, np.uint8) if blocked is None else \
        np.ascontiguousarray(blocked, dtype=np.uint8)
    c = np.ones((1, 1)) if cost is None else np.ascontiguousarray(cost, dtype=np.float64)
    out: FloatArray = spatial.segment_costs(xy, b, c, cost is not None,
                                            float(grid.half_width_m), float(grid.half_height_m),
                                            float(grid.resolution_m))
    return out


def path_cost(xy_m: npt.ArrayLike, cost: npt.ArrayLike | None, grid: GridSpec, *,
              blocked: npt.ArrayLike | None = None) -> float:
    """The cost of a polyline ``(K, 2)``: the sum of its :func:`segment_costs` (``inf``
    when a segment enters a ``blocked`` cell); 0 for fewer than two points.

    With no cost and nothing blocked it is the length, wherever the path runs. Otherwise a
    segment leaving the grid raises ``ValueError`` (a cost is only defined inside).
    """
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    if cost is None and blocked is None:
        return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum()) if len(xy) > 1 else 0.0
    # The window is convex: a segment leaves it exactly when one of its ends lies outside.
    rows, cols = grid.cells(xy)
    outside = ~grid.inside(rows, cols)
    if len(xy) > 1 and (outside[:-1] | outside[1:]).any():
        i = int(np.flatnonzero(outside[:-1] | outside[1:])[0])
        raise ValueError(f"path segment {i} leaves the grid")
    return float(segment_costs(xy, cost, grid, blocked=blocked).sum())
