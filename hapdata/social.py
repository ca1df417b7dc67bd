"""The social cost: the paper's five navigation features and their linear combination.

One implementation for every stage: synth plans its expert paths on it, plan uses it as the
``social`` cost, eval counts features along paths with it (``F(ζ)``). Everything is in the
scene frame (robot at (0, 0) facing +x, y to the left), metres. This docstring is the
specification (docs/synth.md points here).

The five features of a point ``x`` (each in [0, 1]), after the authors' published code
(``navigation_features/src/nav_features.cpp`` of robotics-upo/upo_robot_navigation, feature
set ``upo_featureset: 1``, the five-feature set of Pérez-Higueras, Caballero, Merino,
"Teaching robot navigation behaviors to optimal RRT planners", IJSR 2018, which the ICRA 2018
paper's synthetic expert used):

1. **goal distance**: ``min(|x - goal| / goal_scale_m, 1)``; the authors normalise by their
   planning window's diagonal (``max_planning_dist_`` = sqrt((2·5)² + (2·5)²) = 14.14 m for
   the 10 m x 10 m window).
2. **obstacle distance**: ``d`` = distance to the closest obstacle point (the scene's laser
   points), less the robot radius (0 inside it): ``f = offset / (d + offset)`` with
   ``offset`` = 0.2 m, the authors' ``INVERSE_DEC`` function ``2 / (d + 0.2)`` normalised by
   its value at 0. Laser points near a person are the person, not an obstacle: the authors
   clear a 25 x 25-cell box (±0.6 m) around each person before their distance transform;
   here points within ``people_clear_radius_m`` (0.6 m) of a person are ignored.
3. **person front**: ``exp(-(x'²/(2σx²) + y'²/(2σy²)))`` in each person's frame (x' along
   the heading), only ahead (x' ≥ 0), σ = (1.2, 0.8) m (``stddev_person_front`` 1.2,
   ``stddev_person_aside`` 1.2/1.5 = 0.8); the maximum over people.
4. **person back**: the same Gaussian turned by π, σ = (0.8, 0.8) m, only behind the person.
5. **person side**: the Gaussian turned by -π/2 (the person's right), σ = (0.8, 0.8/2.5 =
   0.32) m (``stddev_person_right`` 0.8), only on that side.

Cost (per metre, dimensionless): ``c(x) = Σ_i w_i f_i(x)`` with the authors' weights for
this feature set (``upo_launchers/params_sim/navigation_params.yaml``): goal 0.1, obstacle
0.2, front 0.25, back 0.15, side 0.3 (they sum to 1). A path's cost is the line integral
``∫ c ds`` (what the planners minimise, exactly; the authors used the mean of the end costs
times the edge length, the same in the limit).

Choices made here, each a :class:`SocialShape` field:

- The side Gaussian is on the person's right only, as in the authors' feature set (passing
  on a person's right costs more; the real demonstrations pass people on the left 80 times,
  on the right 66). ``sides="both"`` adds the mirrored left Gaussian to the same feature
  (the maximum of the two) for a left/right-symmetric cost.
- Where the obstacle feature is 1 (the robot would touch an obstacle point) the cost is the
  sum of the weights, as the authors return 1 there (their weights sum to 1).
- The cost is floored at ``min_cost`` = 0.01 (``hapdata.plan.MIN_CELL_COST``), also as a
  float32: near the goal, far from everything, the sum tends to 0 and a free metre would
  let paths wander.
- Robot radius 0.30 m (the authors' robot: 0.345 m): the paper's published synthetic labels
  keep their 5-px band 0.22 m from the nearest obstacle pixel, i.e. ~0.32 m for the path's
  centre line; 0.345 m would not fit its own labels.

The grid version (:func:`social_cost_grid`) is the point function at the cell centres; its
nearest-obstacle search runs row by row over the lattice
(:func:`hapdata.spatial.lattice_nearest`, a lower envelope of distance parabolas) instead of
the point queries' bucket grid: the same distances (tested to 1e-12), and faster
(BENCHMARKS.md, geometry kernels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any

import numba
import numpy as np
import numpy.typing as npt

from hapdata import spatial
from hapdata.config import NonNegative, Positive, check_fields, from_mapping, one_of, to_mapping
from hapdata.grid import PAPER_GRID, GridSpec
from hapdata.scene import Scene

FloatArray = npt.NDArray[np.float64]
Float32Grid = npt.NDArray[np.float32]

FEATURE_NAMES = ("goal_distance", "obstacle_distance", "person_front", "person_back",
                 "person_side")
"""The five features, in column order of :func:`social_features`."""

N_FEATURES = len(FEATURE_NAMES)

SIDES = ("right", "both")
"""Where the side Gaussian sits: the person's right (the authors) or both sides."""

_WINDOW_DIAGONAL_M = math.sqrt(200.0)
"""Diagonal of the paper's 10 m x 10 m window, metres."""

_BUCKET_M = 0.5
"""Edge of the buckets that index the obstacle points for nearest-point queries, metres."""


@dataclass(frozen=True)
class SocialWeights:
    """Weights ``w_i`` of the five features (the authors' feature set 1 defaults)."""

    goal: NonNegative = 0.1
    """Weight of the goal-distance feature (``w1``)."""
    obstacle: NonNegative = 0.2
    """Weight of the obstacle-distance feature (``w2``)."""
    front: NonNegative = 0.25
    """Weight of the Gaussian in front of people (``w3``)."""
    back: NonNegative = 0.15
    """Weight of the Gaussian behind people (``w4``)."""
    side: NonNegative = 0.3
    """Weight of the Gaussian at the side of people (``w5``)."""

    def __post_init__(self) -> None:
        check_fields(self)

    def as_array(self) -> FloatArray:
        """The weights in feature order (:data:`FEATURE_NAMES`)."""
        return np.array([self.goal, self.obstacle, self.front, self.back, self.side])

    @property
    def total(self) -> float:
        """Sum of the weights: the cost where the robot would touch an obstacle."""
        return math.fsum(self.as_array().tolist())

    def to_dict(self) -> dict[str, float]:
        out: dict[str, float] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SocialWeights:
        return from_mapping(cls, data)


@dataclass(frozen=True)
class SocialShape:
    """Shapes of the features (the authors' defaults; see the module docstring)."""

    goal_scale_m: Positive = _WINDOW_DIAGONAL_M
    """Distance that makes the goal feature 1: the 10 m x 10 m window's diagonal."""
    obstacle_offset_m: Positive = 0.2
    """``offset`` of the obstacle feature ``offset / (d + offset)``, metres."""
    robot_radius_m: NonNegative = 0.30
    """Subtracted from the obstacle distance (the authors' inscribed radius, 0.345 m for their
    robot; 0.30 m here, the clearance of the paper's synthetic labels: module docstring)."""
    front_sigma_m: tuple[Positive, Positive] = (1.2, 0.8)
    """σ along and across the heading of the Gaussian in front of a person, metres."""
    back_sigma_m: tuple[Positive, Positive] = (0.8, 0.8)
    """σ of the Gaussian behind a person (along the reversed heading, across), metres."""
    side_sigma_m: tuple[Positive, Positive] = (0.8, 0.32)
    """σ of the side Gaussian: outwards from the side, and along the heading, metres."""
    sides: Annotated[str, one_of(SIDES)] = "right"
    """``right`` (the authors: the person's right side only) or ``both``."""
    people_clear_radius_m: NonNegative = 0.6
    """Obstacle points this close to a person are ignored (they are the person), metres."""
    min_cost: NonNegative = 0.01
    """Floor of the cost (``hapdata.plan.MIN_CELL_COST``)."""

    def __post_init__(self) -> None:
        check_fields(self)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SocialShape:
        return from_mapping(cls, data)


DEFAULT_WEIGHTS = SocialWeights()
"""The authors' weights."""
DEFAULT_SHAPE = SocialShape()
"""The authors' shapes (robot radius: see :class:`SocialShape`)."""


# --- the obstacle index: exact nearest-point distances -------------------------------------


def _nearest_distances(q: FloatArray, points: FloatArray) -> FloatArray:
    """Distance from each query ``(N, 2)`` to the closest of ``points`` (inf: none), through
    a bucket grid of :data:`_BUCKET_M` over the points (:func:`hapdata.spatial.bucket_nearest`)."""
    out = np.full(len(q), np.inf)
    if len(points) == 0 or len(q) == 0:
        return out
    x0 = float(points[:, 0].min())
    y0 = float(points[:, 1].min())
    nbx = math.floor((float(points[:, 0].max()) - x0) / _BUCKET_M) + 1
    nby = math.floor((float(points[:, 1].max()) - y0) / _BUCKET_M) + 1
    xs = np.ascontiguousarray(points[:, 0])
    ys = np.ascontiguousarray(points[:, 1])
    bhead = np.full(nbx * nby, -1, np.int64)
    bnext = np.full(len(points), -1, np.int64)
    ccount = np.zeros(spatial.coarse_cells(nbx, nby), np.int64)
    spatial.bucket_rebuild(len(points), xs, ys, bhead, bnext, ccount, x0, y0, _BUCKET_M, nbx, nby)
    _nearest_all(q, xs, ys, bhead, bnext, ccount, x0, y0, _BUCKET_M, nbx, nby, out)
    return out


@numba.njit(cache=True)
def _nearest_all(q: FloatArray, xs: FloatArray, ys: FloatArray,  # noqa: PLR0917
                 bhead: npt.NDArray[np.int64], bnext: npt.NDArray[np.int64],
                 ccount: npt.NDArray[np.int64], x0: float, y0: float, bsize: float, nbx: int,
                 nby: int, out: FloatArray) -> None:
    for i in range(q.shape[0]):
        j = spatial.bucket_nearest(q[i, 0], q[i, 1], xs, ys, bhead, bnext, ccount, x0, y0,
                                   bsize, nbx, nby)
        dx = xs[j] - q[i, 0]
        dy = ys[j] - q[i, 1]
        out[i] = math.sqrt(dx * dx + dy * dy)


_EXP_CUTOFF = 60.0
"""Gaussian exponents beyond this give 0 (``exp(-60)`` ≈ 1e-26: below any float sum)."""


@numba.njit(cache=True)
def _gauss(x: float, y: float, sx: float, sy: float) -> float:
    e = x * x / (2.0 * sx * sx) + y * y / (2.0 * sy * sy)
    return math.exp(-e) if e < _EXP_CUTOFF else 0.0


@numba.njit(cache=True)
def _features_kernel(q: FloatArray, dist: FloatArray, goal_x: float,  # noqa: PLR0917
                     goal_y: float, goal_scale: float, robot_radius: float, offset: float,
                     people: FloatArray, sigmas: FloatArray, both_sides: bool,
                     out: FloatArray) -> None:
    """Fill ``out[i]`` with the five features of point ``q[i]`` whose nearest obstacle is
    ``dist[i]`` away (see the module doc)."""
    sfx, sfy, sbx, sby = sigmas[0], sigmas[1], sigmas[2], sigmas[3]
    ssx, ssy = sigmas[4], sigmas[5]
    for i in range(q.shape[0]):
        qx = q[i, 0]
        qy = q[i, 1]
        gd = math.sqrt((qx - goal_x) ** 2 + (qy - goal_y) ** 2) / goal_scale
        out[i, 0] = min(gd, 1.0)
        d = dist[i]
        out[i, 1] = 0.0 if d == math.inf else offset / (max(d - robot_radius, 0.0) + offset)
        front = 0.0
        back = 0.0
        side = 0.0
        for j in range(people.shape[0]):
            dx = qx - people[j, 0]
            dy = qy - people[j, 1]
            c = people[j, 2]
            s = people[j, 3]
            xr = dx * c + dy * s  # along the heading
            yr = -dx * s + dy * c  # to the person's left
            if xr >= 0.0:
                front = max(front, _gauss(xr, yr, sfx, sfy))
            if -xr > 0.0:
                back = max(back, _gauss(-xr, -yr, sbx, sby))
            if -yr > 0.0:  # the person's right: heading - pi/2
                side = max(side, _gauss(-yr, xr, ssx, ssy))
            if both_sides and yr > 0.0:
                side = max(side, _gauss(yr, -xr, ssx, ssy))
        out[i, 2] = front
        out[i, 3] = back
        out[i, 4] = side


def _obstacle_points(scene: Scene, shape: SocialShape) -> FloatArray:
    """The scene's obstacle points that count as obstacles (not people)."""
    pts = scene.obstacles_xy_m
    people = scene.people.xy_m
    if len(pts) == 0 or len(people) == 0 or shape.people_clear_radius_m <= 0:
        return np.ascontiguousarray(pts, dtype=np.float64)
    r2 = shape.people_clear_radius_m ** 2
    keep = np.ones(len(pts), np.bool_)
    for p in people:
        keep &= ((pts - p) ** 2).sum(axis=1) > r2
    return np.ascontiguousarray(pts[keep], dtype=np.float64)


def obstacle_distances(xy_m: npt.ArrayLike, scene: Scene,
                       shape: SocialShape = DEFAULT_SHAPE) -> FloatArray:
    """Distance from points ``(N, 2)`` to the closest obstacle point (``inf``: none)."""
    q = np.ascontiguousarray(np.asarray(xy_m, dtype=np.float64).reshape(-1, 2))
    return _nearest_distances(q, _obstacle_points(scene, shape))


def _features(q: FloatArray, dist: FloatArray, scene: Scene, shape: SocialShape) -> FloatArray:
    people = scene.people
    yaw = people.yaw_rad
    pp = np.ascontiguousarray(np.column_stack([people.xy_m, np.cos(yaw), np.sin(yaw)])
                              .reshape(-1, 4), dtype=np.float64)
    sigmas = np.array([*shape.front_sigma_m, *shape.back_sigma_m, *shape.side_sigma_m])
    out = np.empty((len(q), N_FEATURES))
    _features_kernel(q, np.ascontiguousarray(dist, dtype=np.float64), scene.goal.x_m,
                     scene.goal.y_m, shape.goal_scale_m, shape.robot_radius_m,
                     shape.obstacle_offset_m, pp, sigmas, shape.sides == "both", out)
    return out


def social_features(xy_m: npt.ArrayLike, scene: Scene,
                    shape: SocialShape = DEFAULT_SHAPE) -> FloatArray:
    """The five features (:data:`FEATURE_NAMES`) of points ``(N, 2)``: ``(N, 5)`` float64."""
    q = np.ascontiguousarray(np.asarray(xy_m, dtype=np.float64).reshape(-1, 2))
    if not np.isfinite(q).all():
        raise ValueError("social_features: points contain NaN or infinite values")
    return _features(q, obstacle_distances(q, scene, shape), scene, shape)


def grid_features(scene: Scene, grid: GridSpec = PAPER_GRID,
                  shape: SocialShape = DEFAULT_SHAPE) -> FloatArray:
    """The five features at every cell centre: ``(rows, cols, 5)`` float64.

    The same values as :func:`social_features` at the cell centres (to rounding: the
    nearest obstacle comes from a per-row lower envelope instead of a bucket search, the
    same distance whenever both pick the same point).
    """
    pts = _obstacle_points(scene, shape)
    rows, cols = np.indices(grid.shape)
    centres = grid.cell_centers(rows.reshape(-1), cols.reshape(-1))
    col_x = grid.cell_centers(np.zeros(grid.cols), np.arange(grid.cols))[:, 0]
    row_y = grid.cell_centers(np.arange(grid.rows), np.zeros(grid.rows))[:, 1]
    dist = np.full(grid.shape, np.inf)
    if len(pts):
        order = np.argsort(pts[:, 0], kind="stable")
        spatial.lattice_nearest(np.ascontiguousarray(pts[order, 0]),
                                np.ascontiguousarray(pts[order, 1]),
                                np.ascontiguousarray(col_x), np.ascontiguousarray(row_y), dist)
    feats = _features(centres, dist.reshape(-1), scene, shape)
    return feats.reshape(*grid.shape, N_FEATURES)


def combine(features: npt.ArrayLike, weights: SocialWeights = DEFAULT_WEIGHTS,
            shape: SocialShape = DEFAULT_SHAPE) -> FloatArray:
    """The cost ``(N,)`` of features ``(N, 5)``: weighted sum, collision rule, floor."""
    f = np.asarray(features, dtype=np.float64).reshape(-1, N_FEATURES)
    cost: FloatArray = f @ weights.as_array()
    cost[f[:, 1] >= 1.0] = weights.total
    np.maximum(cost, shape.min_cost, out=cost)
    return cost


def social_cost(xy_m: npt.ArrayLike, scene: Scene, weights: SocialWeights = DEFAULT_WEIGHTS,
                shape: SocialShape = DEFAULT_SHAPE) -> FloatArray:
    """The cost per metre ``(N,)`` at points ``(N, 2)``, float64."""
    return combine(social_features(xy_m, scene, shape), weights, shape)


def float32_floor(value: float) -> np.float32:
    """The smallest float32 ≥ ``value`` (``np.float32(0.01)`` is below 0.01)."""
    f = np.float32(value)
    return f if float(f) >= value else np.nextafter(f, np.float32(np.inf))


def social_cost_grid(scene: Scene, grid: GridSpec = PAPER_GRID,
                     weights: SocialWeights = DEFAULT_WEIGHTS,
                     shape: SocialShape = DEFAULT_SHAPE) -> Float32Grid:
    """The cost per metre at every cell centre of ``grid``: float32 ``grid.shape``.

    Every value is ≥ ``shape.min_cost`` also as a float32 (rounded up where float32 would
    fall below it), so the grid passes ``hapdata.plan.check_cost_grid``.
    """
    return combine_grid(grid_features(scene, grid, shape), weights, shape)


def combine_grid(features: npt.ArrayLike, weights: SocialWeights = DEFAULT_WEIGHTS,
                 shape: SocialShape = DEFAULT_SHAPE) -> Float32Grid:
    """:func:`combine` over a feature grid ``(rows, cols, 5)`` (:func:`grid_features`): the
    cost grid, float32 ``(rows, cols)``, floored as :func:`social_cost_grid` floors it (a
    learner computes the features once and combines them with every new set of weights)."""
    f = np.asarray(features, dtype=np.float64)
    if f.ndim != 3 or f.shape[2] != N_FEATURES:
        raise ValueError(f"combine_grid: expected features (rows, cols, {N_FEATURES}), "
                         f"got {f.shape}")
    cost = combine(f.reshape(-1, N_FEATURES), weights, shape).astype(np.float32)
    cost = cost.reshape(f.shape[:2])
    np.maximum(cost, float32_floor(shape.min_cost), out=cost)
    return cost


def feature_count(path_xy_m: npt.ArrayLike, scene: Scene,
                  shape: SocialShape = DEFAULT_SHAPE) -> FloatArray:
    """The paper's feature count ``F(ζ) = Σ_i (f(ζ_i) + f(ζ_{i+1})) / 2 · |ζ_{i+1} − ζ_i|``
    of a polyline ``(K, 2)``: ``(5,)`` (zeros for fewer than two points)."""
    xy = np.asarray(path_xy_m, dtype=np.float64).reshape(-1, 2)
    if len(xy) < 2:
        return np.zeros(N_FEATURES)
    f = social_features(xy, scene, shape)
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    out: FloatArray = (0.5 * (f[:-1] + f[1:]) * seg[:, None]).sum(axis=0)
    return out
