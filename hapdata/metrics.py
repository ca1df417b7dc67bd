"""Path metrics shared by plan (its tests and benchmark), dataset (the index) and eval.

μ is the paper's path distance: μ(ζ1, ζ2) = (D(ζ1, ζ2) + D(ζ2, ζ1)) / 2, where D is the
mean, over the points of ζ1, of the Euclidean distance to the closest point of ζ2. The
points are taken after resampling both polylines at a fixed spacing, so that a path drawn
with few long segments and one drawn with many short ones weigh their length equally.
Polylines are ``(K, 2)`` metres in any one frame (the scene frame in hapdata).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

DEFAULT_SPACING_M = 0.05
"""Resampling spacing of :func:`mu`: one cell of the paper's grid."""

_BLOCK = 2048
"""Points of ``a`` per block in :func:`mean_closest_distance` (bounds memory to ~block x |b|)."""


def resample_polyline(xy_m: npt.ArrayLike, spacing_m: float = DEFAULT_SPACING_M) -> FloatArray:
    """Points every ``spacing_m`` metres of arc length along a polyline, both ends included.

    The last point is always the polyline's end, so the final gap may be shorter. A single
    point (or a polyline of zero length) comes back as that one point.
    """
    if not spacing_m > 0:
        raise ValueError(f"spacing_m must be positive, got {spacing_m}")
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        raise ValueError("cannot resample an empty polyline")
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(arc[-1])
    if total == 0.0:
        return xy[:1].copy()
    n = max(1, math.ceil(total / spacing_m - 1e-9))
    s = np.minimum(np.arange(n + 1) * spacing_m, total)
    s[-1] = total
    out: FloatArray = np.stack([np.interp(s, arc, xy[:, 0]), np.interp(s, arc, xy[:, 1])],
                               axis=1)
    return out


def mean_closest_distance(a_xy_m: npt.ArrayLike, b_xy_m: npt.ArrayLike) -> float:
    """D(a, b): mean over the points of ``a`` of the distance to the closest point of ``b``."""
    a = np.asarray(a_xy_m, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b_xy_m, dtype=np.float64).reshape(-1, 2)
    if len(a) == 0 or len(b) == 0:
        raise ValueError("mean_closest_distance needs two non-empty point sets")
    total = 0.0
    for i in range(0, len(a), _BLOCK):
        blk = a[i:i + _BLOCK]
        d2 = ((blk[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)
        total += float(np.sqrt(d2.min(axis=1)).sum())
    return total / len(a)


def mu(path_a_xy_m: npt.ArrayLike, path_b_xy_m: npt.ArrayLike,
       spacing_m: float = DEFAULT_SPACING_M) -> float:
    """The paper's symmetric path distance μ, metres, after resampling at ``spacing_m``."""
    a = resample_polyline(path_a_xy_m, spacing_m)
    b = resample_polyline(path_b_xy_m, spacing_m)
    return 0.5 * (mean_closest_distance(a, b) + mean_closest_distance(b, a))


def path_length(xy_m: npt.ArrayLike) -> float:
    """Arc length of a polyline ``(K, 2)``, metres (0 for fewer than two points)."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    if len(xy) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())


def length_within(path_xy_m: npt.ArrayLike, centres_xy_m: npt.ArrayLike,
                  radius_m: float) -> float:
    """Length of a polyline ``(K, 2)`` that lies within ``radius_m`` of any centre ``(P, 2)``.

    Exact (no sampling): each segment is cut where it crosses a circle, the pieces inside
    the union of the discs are summed. Overlapping discs count once; a point on a circle
    counts as inside. 0 without centres or without a segment.
    """
    if not radius_m >= 0:
        raise ValueError(f"radius_m must be ≥ 0, got {radius_m}")
    xy = np.asarray(path_xy_m, dtype=np.float64).reshape(-1, 2)
    c = np.asarray(centres_xy_m, dtype=np.float64).reshape(-1, 2)
    if len(xy) < 2 or len(c) == 0:
        return 0.0
    a, d = xy[:-1], np.diff(xy, axis=0)                      # segments a + t d, t in [0, 1]
    seg = np.linalg.norm(d, axis=1)
    qa = (d * d).sum(axis=1)[:, None]                        # (K, 1)
    ac = a[:, None, :] - c[None, :, :]                       # (K, P, 2)
    qb = 2.0 * (ac * d[:, None, :]).sum(axis=2)              # (K, P)
    qc = (ac * ac).sum(axis=2) - radius_m ** 2
    disc = qb * qb - 4.0 * qa * qc
    hit = (disc >= 0.0) & (qa > 0.0)
    root = np.sqrt(np.where(hit, disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t0 = np.where(hit, (-qb - root) / (2.0 * qa), 1.0)
        t1 = np.where(hit, (-qb + root) / (2.0 * qa), 0.0)
    t0, t1 = np.clip(t0, 0.0, 1.0), np.clip(t1, 0.0, 1.0)
    # The union of the intervals [t0, t1] on each segment: cut [0, 1] at every interval end
    # and keep the pieces whose midpoint lies in some interval.
    cuts = np.sort(np.concatenate([np.zeros((len(a), 1)), t0, t1, np.ones((len(a), 1))],
                                  axis=1), axis=1)
    mid = 0.5 * (cuts[:, :-1] + cuts[:, 1:])                 # (K, 2P + 1)
    inside = ((t0[:, None, :] <= mid[:, :, None]) & (mid[:, :, None] <= t1[:, None, :])
              ).any(axis=2)
    frac = (np.diff(cuts, axis=1) * inside).sum(axis=1)
    return float((frac * seg).sum())


def polyline_point_distance(path_xy: FloatArray, points_xy: FloatArray) -> float:
    """Smallest distance from a polyline ``(K, 2)`` (its segments, exactly) to any of
    ``points_xy`` ``(N, 2)``; NaN when either is empty."""
    if len(path_xy) == 0 or len(points_xy) == 0:
        return math.nan
    if len(path_xy) == 1:
        return float(np.linalg.norm(points_xy - path_xy[0], axis=1).min())
    a, b = path_xy[:-1], path_xy[1:]
    ab = b - a
    denom = np.einsum("ij,ij->i", ab, ab)
    best = math.inf
    for start in range(0, len(points_xy), 512):  # bounded memory for large clouds
        p = points_xy[start:start + 512]
        ap = p[:, None, :] - a[None, :, :]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(denom > 0, np.einsum("nij,ij->ni", ap, ab) / denom, 0.0)
        t = np.clip(t, 0.0, 1.0)
        closest = a[None, :, :] + t[:, :, None] * ab[None, :, :]
        d = np.linalg.norm(p[:, None, :] - closest, axis=2)
        best = min(best, float(d.min()))
    return best
