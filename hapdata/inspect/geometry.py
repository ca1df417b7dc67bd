"""Scene-frame geometry as Rerun archetypes: points, headings, outlines, grids in metres.

Everything lies in the plane z = 0 of the scene frame (x, y in metres). The z coordinate is
only a display layer, so that what is drawn later is not hidden by a grid: the input grid at
:data:`Z_GRID`, predictions at :data:`Z_PREDICTION`, points and lines at :data:`Z_MARKS`
(the planned paths a little higher, :data:`Z_PLANS`). Nothing is drawn as a grid over the
input grid: a grid map's "transparent" cells hid the whole input grid under the label
overlay in the web viewer's software renderer, so overlays are points and lines, which cover
only where they are. The layers are centimetres apart: at millimetres the
viewer's depth test let the input grid win over a prediction drawn above it (seen with the
web viewer's software rasteriser); seen from the default eye 13 m up, 5 cm of height moves a
point at the window's edge by 2 cm on screen.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.grid import GridSpec
from hapdata.inspect.compat import flat_picture
from hapdata.scene import Pose2D

FloatArray = npt.NDArray[np.float64]

Z_GRID = 0.0
"""Height of the input grid, metres."""
Z_PREDICTION = 0.02
"""Height of a prediction grid: it covers the input grid where both are shown."""
Z_MARKS = 0.05
"""Height of points, arrows and lines, above every grid."""
Z_PLANS = 0.08
"""Height of the planned paths, above the demonstration and the markers."""
Z_ROBOT = 0.13
"""Height of the robot's footprint: above every plan (eight of them reach 0.12)."""
Z_CAPTIONS = 0.15
"""Height of the pictures outside the window (the episode's name, a colour bar): above
everything, so the obstacle points beyond the window never cover them."""


def xyz(xy_m: npt.ArrayLike, z: float = Z_MARKS) -> FloatArray:
    """``(N, 2)`` scene-frame points as ``(N, 3)`` at height ``z``."""
    xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
    out: FloatArray = np.column_stack([xy, np.full(len(xy), z)])
    return out


def inside_window(xy_m: npt.ArrayLike, grid: GridSpec) -> npt.NDArray[np.bool_]:
    """Which of the ``(N, 2)`` scene-frame points lie inside the grid's window."""
    xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
    out: npt.NDArray[np.bool_] = ((np.abs(xy[:, 0]) <= grid.half_width_m)
                                  & (np.abs(xy[:, 1]) <= grid.half_height_m))
    return out


def headings(yaw_rad: npt.ArrayLike, length_m: float) -> FloatArray:
    """``(N, 3)`` vectors of ``length_m`` along each yaw (in the plane)."""
    yaw = np.asarray(yaw_rad, np.float64).reshape(-1)
    out: FloatArray = np.column_stack([np.cos(yaw) * length_m, np.sin(yaw) * length_m,
                                       np.zeros(len(yaw))])
    return out


def circles(centres_xy_m: npt.ArrayLike, radius_m: float, *, segments: int = 36,
            z: float = Z_MARKS) -> list[FloatArray]:
    """One closed ``(segments + 1, 3)`` polyline per centre: a circle of ``radius_m``."""
    centres = np.asarray(centres_xy_m, np.float64).reshape(-1, 2)
    angle = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    ring = np.column_stack([np.cos(angle), np.sin(angle)]) * radius_m
    return [xyz(ring + c, z) for c in centres]


def front_triangles(centres_xy_m: npt.ArrayLike, yaw_rad: npt.ArrayLike, *, base_m: float,
                    apex_m: float, z: float = Z_MARKS) -> list[FloatArray]:
    """One closed 4-point polyline per person: the raster's front triangle, its base across
    the body at +-90 deg of the heading at ``base_m`` from the centre, its apex ``apex_m``
    ahead (the shape :mod:`hapdata.raster` fills)."""
    centres = np.asarray(centres_xy_m, np.float64).reshape(-1, 2)
    yaws = np.asarray(yaw_rad, np.float64).reshape(-1)
    out = []
    for (x, y), yaw in zip(centres, yaws, strict=True):
        corners = [(x + base_m * math.cos(yaw + a), y + base_m * math.sin(yaw + a))
                   for a in (math.pi / 2, -math.pi / 2)]
        apex = (x + apex_m * math.cos(yaw), y + apex_m * math.sin(yaw))
        out.append(xyz([corners[0], apex, corners[1], corners[0]], z))
    return out


def planar_quaternions(yaw_rad: npt.ArrayLike) -> FloatArray:
    """``(N, 4)`` xyzw quaternions of rotations by ``yaw`` about z."""
    half = np.asarray(yaw_rad, np.float64).reshape(-1) / 2.0
    zeros = np.zeros(len(half))
    out: FloatArray = np.column_stack([zeros, zeros, np.sin(half), np.cos(half)])
    return out


def pose_arrays(poses: list[Pose2D]) -> tuple[FloatArray, FloatArray]:
    """``(N, 2)`` positions and ``(N,)`` yaws of poses."""
    if not poses:
        return np.zeros((0, 2)), np.zeros(0)
    arr = np.array([(p.x_m, p.y_m, p.yaw_rad) for p in poses], np.float64)
    return arr[:, :2], arr[:, 2]


def grid_map(pixels: npt.NDArray[np.uint8], grid: GridSpec, *, z: float = Z_GRID) -> Any:
    """A robot-centred ``(H, W, 4)`` RGBA grid placed in metres, in image order (row 0 at
    the top, largest y): a ``GridMap`` (or, before Rerun 0.41, a textured quad:
    :func:`hapdata.inspect.compat.flat_picture`) with its lower-left corner at
    ``(-half_width_m, -half_height_m)``, each cell ``resolution_m`` wide.

    Rerun 0.41 draws a GridMap's buffer as an image whose lower-left corner sits at
    ``translation`` (checked in the viewer: buffer row 0 is drawn at the +y edge), so the
    hapdata raster goes in as it is.
    """
    arr = np.ascontiguousarray(pixels)
    rows, cols = arr.shape[:2]
    if (rows, cols) != grid.shape or arr.ndim != 3 or arr.shape[2] != 4:
        raise ValueError(f"grid_map: pixels {arr.shape} are not RGBA of the grid {grid.shape}")
    return flat_picture(arr, left_m=-grid.half_width_m, bottom_m=-grid.half_height_m,
                        cell_m=grid.resolution_m, z=z)


def finite_or_nan(value: float) -> float:
    """``value`` when finite, else NaN (a gap in a plot rather than an infinite point)."""
    return value if math.isfinite(value) else math.nan


def picture(rgba: npt.NDArray[np.uint8], *, left_m: float, bottom_m: float, width_m: float,
            z: float = Z_CAPTIONS) -> Any:
    """An ``(H, W, 4)`` RGBA picture (text, a colour bar) laid flat in the scene, ``width_m``
    wide with its lower-left corner at ``(left_m, bottom_m)``: drawn in the scene, it
    scales with the view and reads the same on the viewer's light and dark themes."""
    arr = np.ascontiguousarray(rgba, np.uint8)
    return flat_picture(arr, left_m=left_m, bottom_m=bottom_m, cell_m=width_m / arr.shape[1],
                        z=z)
