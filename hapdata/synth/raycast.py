"""A simulated 2-D laser: beams ray-cast from the robot against the map and the people.

Obstacles reach the network the way they do in the real data: as the laser points the robot
sees, not as the filled map. Measured on the 89 bags in ``upo_real_trajs`` (first frame of
each; docs/synth.md has the details): 473-635 points per cloud (median 579) over the full
360° (the bags' ``index`` field is the 0.25° bin of the point's bearing, -180° at 0, and
bearings cover every 30° sector evenly), consecutive points 2.24 bins (0.56°) apart on
average, i.e. about 640 beams per turn of which the rest found nothing within range;
ranges up to 10.1 m (the authors' launch files: two lasers merged into ``scan360``,
``laser_max_range`` 10 m); walls show no range noise beyond the 5 cm pixel staircase of the
Stage simulator's bitmap world (straight runs of 9 points with < 1 mm RMS off a line), so
the default noise is 0. People are in the cloud: every tracked person has laser points
0.05-0.23 m from their centre, on an outline of about 0.12 m (along the heading) by 0.24 m
(across) half-axes, which the raster's 0.3 m person disc then covers.

The cast is exact on the grid: a beam is the planners' cell walk
(:func:`hapdata.spatial.walk`, Amanatides & Woo) of the segment to its maximum range, and
stops where it enters the first opaque cell, so every point lies on the boundary of an
opaque cell that borders the free cell the beam came from. Opaque: occupied cells and, by
default, unknown cells (outside the image too): in the authors' SLAM maps some walls are
unknown rather than occupied pixels, and a beam through such a gap would otherwise hit
nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any

import numba
import numpy as np
import numpy.typing as npt

from hapdata.config import (
    NonNegative,
    Positive,
    PositiveInt,
    check_fields,
    from_mapping,
    in_range,
    to_mapping,
)
from hapdata.errors import ConfigError, ConfigFieldError
from hapdata.scene import Pose2D
from hapdata.spatial import WALK_BLOCKED, WALK_OUTSIDE, walk
from hapdata.synth.maps import OccupancyMap

FloatArray = npt.NDArray[np.float64]
UInt8Grid = npt.NDArray[np.uint8]


@dataclass(frozen=True)
class LaserConfig:
    """The simulated laser (defaults measured on the real data, see the module docstring)."""

    beams: PositiveInt = 640
    """Beams per scan, evenly spread over the field of view."""
    fov_deg: Annotated[float, in_range(0, 360, low_open=True)] = 360.0
    """Field of view, degrees, centred on the robot's heading (360: all around)."""
    max_range_m: NonNegative = 10.0
    """Longest range that returns a point, metres (beams that hit nothing closer: none)."""
    min_range_m: NonNegative = 0.05
    """Shortest range that returns a point, metres."""
    range_noise_m: NonNegative = 0.0
    """Standard deviation of Gaussian noise added to each range, metres."""
    unknown_blocks: bool = True
    """Unknown map cells (and the outside of the map) stop beams as walls do."""
    see_people: bool = True
    """People stop beams (as the real laser's do); their points are in the cloud."""
    person_semi_axes_m: tuple[Positive, Positive] = (0.12, 0.24)
    """Half-axes of a person's outline as the laser sees it: along and across the heading."""
    float32: bool = True
    """Round the points to float32, as a laser driver publishes them."""

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.max_range_m > self.min_range_m:
            raise ConfigFieldError("max_range_m", f"must exceed min_range_m "
                                   f"({self.min_range_m}), got {self.max_range_m}",
                                   "LaserConfig")

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LaserConfig:
        return from_mapping(cls, data)

    def beam_angles(self) -> FloatArray:
        """Bearings of the beams relative to the heading, radians (360°: from -π)."""
        k = np.arange(self.beams, dtype=np.float64)
        if self.fov_deg >= 360.0:
            out: FloatArray = k * (2.0 * math.pi / self.beams) - math.pi
            return out
        fov = math.radians(self.fov_deg)
        if self.beams == 1:
            return np.zeros(1)
        spread: FloatArray = k * (fov / (self.beams - 1)) - fov / 2
        return spread


def opaque_grid(world: OccupancyMap, unknown_blocks: bool) -> UInt8Grid:
    """1 where a beam stops; rows bottom-up (row 0 is the image's last row), so that a
    cell's row grows with the image frame's ``v`` as :func:`hapdata.spatial.walk` needs."""
    mask = ~world.free if unknown_blocks else world.occupied
    return np.ascontiguousarray(mask[::-1], dtype=np.uint8)


_NO_COST = np.ones((1, 1))
"""The walk's cost grid, unused by a beam."""


@numba.njit(cache=True)
def _cast_grid(opaque: UInt8Grid, u0: float, v0: float, dx: float, dy: float,  # noqa: PLR0917
               res: float, max_t: float, outside_blocks: bool, no_cost: FloatArray) -> float:
    """Distance (metres) along the ray from image-frame (u0, v0) in the unit direction
    (dx, dy) to the first opaque cell, or inf within ``max_t``: the walk of the segment to
    the ray's end, ``t`` in metres."""
    status, t, _ = walk(u0 / res, v0 / res, (u0 + max_t * dx) / res, (v0 + max_t * dy) / res,
                        dx, dy, res, max_t, opaque, no_cost, False)
    if status == WALK_BLOCKED or (status == WALK_OUTSIDE and outside_blocks):
        return t
    return math.inf


@numba.njit(cache=True)
def _cast_ellipses(ox: float, oy: float, dx: float, dy: float,  # noqa: PLR0917
                   people: FloatArray, a: float, b: float) -> float:
    """Distance along the ray to the nearest person outline (inf when none is hit)."""
    best = math.inf
    for j in range(people.shape[0]):
        c = people[j, 2]
        s = people[j, 3]
        px = ox - people[j, 0]
        py = oy - people[j, 1]
        # The ray in the person's frame (x along the heading).
        qx = px * c + py * s
        qy = -px * s + py * c
        ex = dx * c + dy * s
        ey = -dx * s + dy * c
        aa = ex * ex / (a * a) + ey * ey / (b * b)
        bb = 2.0 * (qx * ex / (a * a) + qy * ey / (b * b))
        cc = qx * qx / (a * a) + qy * qy / (b * b) - 1.0
        if cc <= 0.0:  # the sensor inside a person: that person is not seen
            continue
        disc = bb * bb - 4.0 * aa * cc
        if disc < 0.0:
            continue
        t = (-bb - math.sqrt(disc)) / (2.0 * aa)
        if 0.0 <= t < best:
            best = t
    return best


@numba.njit(cache=True)
def _cast_all(opaque: UInt8Grid, u0: float, v0: float, ox: float, oy: float,  # noqa: PLR0917
              angles_img: FloatArray, angles_world: FloatArray, res: float, max_t: float,
              outside_blocks: bool, people: FloatArray, a: float, b: float,
              no_cost: FloatArray, out: FloatArray) -> None:
    for k in range(angles_img.shape[0]):
        t = _cast_grid(opaque, u0, v0, math.cos(angles_img[k]), math.sin(angles_img[k]), res,
                       max_t, outside_blocks, no_cost)
        if people.shape[0]:
            t = min(t, _cast_ellipses(ox, oy, math.cos(angles_world[k]),
                                      math.sin(angles_world[k]), people, a, b))
        out[k] = t


def cast_laser(world: OccupancyMap, sensor: Pose2D, people_xy_m: npt.ArrayLike,
               people_yaw_rad: npt.ArrayLike, config: LaserConfig, *,
               rng: np.random.Generator | None = None,
               opaque: UInt8Grid | None = None) -> FloatArray:
    """The laser points ``(N, 2)`` (world frame) seen from ``sensor``, in beam order.

    ``people_*`` are world-frame positions and headings (ignored unless
    ``config.see_people``). ``rng`` draws the range noise (needed when
    ``config.range_noise_m > 0``). ``opaque`` may pass a precomputed :func:`opaque_grid`.
    """
    grid = opaque_grid(world, config.unknown_blocks) if opaque is None else opaque
    rel = config.beam_angles()
    angles_world = sensor.yaw_rad + rel
    angles_img = angles_world - world.origin.yaw_rad
    uv = world.to_image_frame([[sensor.x_m, sensor.y_m]])[0]
    pxy = np.asarray(people_xy_m, dtype=np.float64).reshape(-1, 2)
    pyaw = np.asarray(people_yaw_rad, dtype=np.float64).reshape(-1)
    people = np.zeros((0, 4))
    if config.see_people and len(pxy):
        people = np.ascontiguousarray(np.column_stack([pxy, np.cos(pyaw), np.sin(pyaw)]))
    ranges = np.empty(len(rel))
    a, b = config.person_semi_axes_m
    _cast_all(grid, float(uv[0]), float(uv[1]), sensor.x_m, sensor.y_m,
              np.ascontiguousarray(angles_img), np.ascontiguousarray(angles_world),
              world.resolution_m, config.max_range_m, config.unknown_blocks, people,
              float(a), float(b), _NO_COST, ranges)
    if config.range_noise_m > 0:
        if rng is None:
            raise ConfigError("cast_laser: range noise needs a random generator")
        ranges = ranges + rng.normal(0.0, config.range_noise_m, len(ranges))
    keep = np.isfinite(ranges) & (ranges >= config.min_range_m) & (ranges <= config.max_range_m)
    r = ranges[keep]
    ang = angles_world[keep]
    out: FloatArray = np.column_stack([sensor.x_m + r * np.cos(ang),
                                       sensor.y_m + r * np.sin(ang)])
    return out
