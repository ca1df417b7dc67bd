"""Classes and colours: the annotation context, and grids turned into class ids and RGBA.

The raster classes keep the order of :data:`hapdata.raster.encoding.CLASS_NAMES` (free 0, goal 1,
person 2, person front 3, obstacle 4, path 5); the viewer-only classes follow. The same ids
and colours serve the pixel views (a ``SegmentationImage`` of class ids) and the metre views
(a ``GridMap`` painted with these colours; GridMap has no class ids), and colour the points.
Planning results get a colour each (:func:`plan_color`, by their order in the recording), the
same in every view, chart and table; predictions are drawn in grey levels scaled to each
grid's own maximum (:func:`prediction_rgba`), so the coloured markers stay readable on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt

from hapdata.grid import RasterStyle
from hapdata.raster import CLASS_NAMES, classify_grey

UInt8Grid = npt.NDArray[np.uint8]
Rgb = tuple[int, int, int]


@dataclass(frozen=True)
class ClassInfo:
    """One class of the annotation context."""

    id: int
    name: str
    color: Rgb
    alpha: int = 255
    """Opacity of the class in class-id images (0: not drawn)."""


RASTER_COLORS: dict[str, Rgb] = {
    "free": (26, 30, 44),
    "goal": (60, 200, 90),
    "person": (240, 140, 40),
    "person_front": (250, 225, 70),
    "obstacle": (165, 165, 165),
    "path": (245, 245, 245),
}
"""Colour of each raster class (dark blue-grey free cells, so the markers stand out; no
other part of the viewer has that colour, which lets the screenshot tests find the grid).
The demonstration (``path``) is white: the reference every plan is compared with, in a
colour no plan uses; obstacles a mid grey, well apart from it."""

EXTRA_CLASSES: tuple[tuple[str, Rgb], ...] = (
    ("robot", (255, 0, 255)),
    ("laser", (235, 80, 80)),
    ("planned_path", (86, 180, 233)),
    ("tree", (120, 122, 135)),
    ("unlabelled", (0, 0, 0)),
)
"""Viewer-only classes: the robot (magenta: no plan, class or chart uses it), per-frame laser
points, a planned path (each drawn in its result's colour), a tree, and the label image's
cells off the path (transparent, so the input shows through)."""

CLASSES: tuple[ClassInfo, ...] = (
    *(ClassInfo(i, name, RASTER_COLORS[name]) for i, name in enumerate(CLASS_NAMES)),
    *(ClassInfo(len(CLASS_NAMES) + i, name, color, 0 if name == "unlabelled" else 255)
      for i, (name, color) in enumerate(EXTRA_CLASSES)),
)
"""Every class of the annotation context, by id."""

CLASS_ID: dict[str, int] = {c.name: c.id for c in CLASSES}
"""Class name -> id."""

COLOR: dict[str, Rgb] = {c.name: c.color for c in CLASSES}
"""Class name -> colour."""

PLAN_COLORS: tuple[Rgb, ...] = (
    (86, 180, 233),   # sky blue      (Okabe-Ito)
    (213, 94, 0),     # vermillion    (Okabe-Ito)
    (0, 158, 115),    # bluish green  (Okabe-Ito)
    (204, 121, 167),  # reddish purple (Okabe-Ito)
    (0, 114, 178),    # blue          (Okabe-Ito)
    (255, 190, 220),  # light pink
    (150, 230, 220),  # pale cyan
    (200, 200, 120),  # khaki
)
"""Colours of the approaches, in the order the results come (then round again): the same
for an approach in every view, chart and table. The first five are Okabe and Ito's colours
for readers with the common colour-vision deficiencies (their orange and yellow are left
out: they are the people's classes); the last three are light tints told apart by
lightness. None is within 40 of a class colour in every channel (the screenshot test's
tolerance), so a plan never reads as a person, the goal, the demonstration or the robot."""
PLAN_COLOR_NAMES: tuple[str, ...] = ("sky blue", "vermillion", "bluish green",
                                     "reddish purple", "blue", "light pink", "pale cyan",
                                     "khaki")

CURVE_COLORS: dict[str, Rgb] = {"train": (80, 170, 255), "val": (255, 160, 60)}
"""Colours of a training run's curves: train blue, validation orange, in the charts and in
the interactive plots alike."""

PREDICTION_LOW: Final[Rgb] = (0, 0, 0)
PREDICTION_HIGH: Final[Rgb] = (255, 255, 255)
"""A prediction's colour at 0 and at its grid's maximum (grey levels between)."""

_RGBA = np.array([(*c.color, c.alpha) for c in CLASSES], np.uint8)


def plan_color(index: int) -> Rgb:
    """The colour of the ``index``-th result of a recording (0-based)."""
    return PLAN_COLORS[index % len(PLAN_COLORS)]


def plan_color_name(index: int) -> str:
    """The name of :func:`plan_color` (for tables)."""
    return PLAN_COLOR_NAMES[index % len(PLAN_COLOR_NAMES)]


def prediction_rgb(fraction: float) -> Rgb:
    """The colour of a prediction value at ``fraction`` of its grid's maximum."""
    f = min(max(fraction, 0.0), 1.0)
    return tuple(round(lo + (hi - lo) * f)  # type: ignore[return-value]
                 for lo, hi in zip(PREDICTION_LOW, PREDICTION_HIGH, strict=True))


PREDICTION_PERCENTILE: Final = 99.0
"""The percentile of a prediction's values drawn white (higher values saturate). Not the
maximum: a weak prediction can peak at one blob (0.84 at the goal, measured on a real
episode) while its path stays at 0.01, which a maximum-scaled grid shows black; 1 % of the
grid is about the label's band."""


def prediction_scale(values: npt.ArrayLike) -> float:
    """The value drawn white: the :data:`PREDICTION_PERCENTILE` of the finite values; when
    that is 0 (under 1 % of the cells are above 0), the median of the values above 0; else
    1 (an empty prediction stays black rather than noise blown up)."""
    arr = np.asarray(values, np.float64)
    finite = arr[np.isfinite(arr)]
    if not finite.size:
        return 1.0
    top = float(np.percentile(finite, PREDICTION_PERCENTILE))
    if top > 0:
        return top
    positive = finite[finite > 0]
    return float(np.median(positive)) if positive.size else 1.0


def prediction_rgba(values: npt.ArrayLike, scale: float) -> UInt8Grid:
    """``(H, W, 4)`` opaque grey levels of ``values / scale`` (clipped to 0..1)."""
    arr = np.nan_to_num(np.asarray(values, np.float64), nan=0.0, posinf=scale, neginf=0.0)
    f = np.clip(arr / scale, 0.0, 1.0)
    lo = np.array(PREDICTION_LOW, np.float64)
    hi = np.array(PREDICTION_HIGH, np.float64)
    out = np.empty((*f.shape, 4), np.uint8)
    out[..., :3] = np.rint(lo + (hi - lo) * f[..., None]).astype(np.uint8)
    out[..., 3] = 255
    return out


def class_ids(grid_u8: npt.ArrayLike, style: RasterStyle) -> UInt8Grid:
    """Class id of every cell of a grey-level raster (values snapped to the nearest level)."""
    snapped = classify_grey(np.asarray(grid_u8), style)
    lut = np.zeros(256, np.uint8)
    for i, name in enumerate(CLASS_NAMES):
        lut[getattr(style, name)] = i
    out: UInt8Grid = lut[snapped]
    return out


def label_overlay(label_ids: UInt8Grid) -> UInt8Grid:
    """A label's class ids for drawing over its input: the path cells as ``path``, every
    other cell ``unlabelled`` (transparent)."""
    out: UInt8Grid = np.where(label_ids == CLASS_ID["path"], CLASS_ID["path"],
                              CLASS_ID["unlabelled"]).astype(np.uint8)
    return out


def class_rgba(ids: UInt8Grid) -> UInt8Grid:
    """``(H, W, 4)`` RGBA of a class-id grid, opaque."""
    out: UInt8Grid = _RGBA[ids]
    return out

