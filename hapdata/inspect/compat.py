"""The Rerun versions hapdata supports, and the few places where they differ.

LeRobot pins a narrow rerun-sdk range in every release (0.4.4, the newest for Python 3.11:
``>=0.24,<0.27``), so hapdata works with the range the ecosystem pins, 0.24 through 0.41
(:data:`SUPPORTED`), rather than one version of its own: one environment holds both.
What differs across that range, and what each version gets:

- ``GridMap`` (a picture laid flat in metres: the input grid, predictions, titles, colour
  bars) is new in 0.41; before it, the same picture is a textured quad (``Mesh3D`` with an
  albedo texture), placed the same way (:func:`flat_picture`);
- ``SegmentationImage``'s ``draw_order`` (the label over the input in the pixel tab) is new
  after 0.26; before it the label is logged after the input and left to the viewer's order;
- the time panel's ``timeline`` (0.26) and ``play_state`` (0.41) are passed where the
  installed blueprint has them (:func:`time_panel`);
- a 3D view's eye (position, target, up) can be set in the blueprint from 0.41 only: before
  it the views open on the viewer's own default eye (:func:`eye_controls`).

Everything else hapdata logs (points, lines, transforms, images, text, scalars; columns with
``send_columns``) is the same from 0.24 on. :func:`check_rerun` is the one line a command
says when rerun is absent or outside the range.
"""

from __future__ import annotations

import inspect
from importlib import metadata
from typing import Any

import numpy as np
import numpy.typing as npt

SUPPORTED = ((0, 24), (0, 42))
"""rerun-sdk versions supported: from 0.24 (inclusive) up to 0.42 (exclusive)."""
REQUIREMENT = "rerun-sdk>=0.24,<0.42"
"""The same, as pyproject.toml states it."""


def installed_version() -> str | None:
    """The installed rerun-sdk's version, or None when it is not installed."""
    try:
        return metadata.version("rerun-sdk")
    except metadata.PackageNotFoundError:
        return None


def _tuple(version: str) -> tuple[int, int]:
    parts = version.split(".")
    try:
        return int(parts[0]), int(parts[1])
    except (IndexError, ValueError):
        return (0, 0)


def problem(version: str | None) -> str:
    """Why ``version`` of rerun-sdk cannot be used ('' when it can)."""
    if version is None:
        return f"rerun-sdk is not installed: pip install '{REQUIREMENT}'"
    low, high = SUPPORTED
    if not low <= _tuple(version) < high:
        return (f"rerun-sdk {version} is installed; hapdata needs {REQUIREMENT}: "
                f"pip install '{REQUIREMENT}'")
    return ""


def check_rerun(what: str) -> None:
    """Raise a :class:`~hapdata.errors.HapdataError` of one line, naming ``what`` needs Rerun
    and why it cannot be used, when rerun-sdk is absent or outside :data:`SUPPORTED`."""
    from hapdata.errors import HapdataError

    reason = problem(installed_version())
    if reason:
        raise HapdataError(f"{what} needs Rerun: {reason}")


def _rr() -> Any:
    import rerun as rr

    return rr


def has_grid_map() -> bool:
    """Whether this Rerun has the ``GridMap`` archetype (0.41)."""
    return hasattr(_rr(), "GridMap")


def flat_picture(rgba: npt.NDArray[np.uint8], *, left_m: float, bottom_m: float,
                 cell_m: float, z: float) -> Any:
    """An ``(H, W, 4)`` RGBA picture (row 0 at the top) laid flat at height ``z``, each
    pixel ``cell_m`` wide, its lower-left corner at ``(left_m, bottom_m)``: a ``GridMap``
    where Rerun has one, else a quad textured with the picture."""
    rr = _rr()
    arr = np.ascontiguousarray(rgba, np.uint8)
    rows, cols = arr.shape[:2]
    if has_grid_map():
        fmt = rr.components.ImageFormat(width=cols, height=rows, color_model="RGBA",
                                        channel_datatype="U8")
        return rr.GridMap(data=arr.tobytes(), format=fmt, cell_size=cell_m,
                          translation=[left_m, bottom_m, z])
    right, top = left_m + cols * cell_m, bottom_m + rows * cell_m
    return rr.Mesh3D(
        vertex_positions=[[left_m, bottom_m, z], [right, bottom_m, z], [right, top, z],
                          [left_m, top, z]],
        triangle_indices=[[0, 1, 2], [0, 2, 3]],
        # Texture coordinates: (0, 0) is the picture's top-left pixel.
        vertex_texcoords=[[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        albedo_texture=arr)


def segmentation_image(ids: npt.NDArray[np.uint8], *, opacity: float | None = None,
                       draw_order: float | None = None) -> Any:
    """A ``SegmentationImage``, with ``draw_order`` where this Rerun takes one."""
    rr = _rr()
    kwargs: dict[str, Any] = {"opacity": opacity}
    if draw_order is not None and "draw_order" in inspect.signature(
            rr.SegmentationImage.__init__).parameters:
        kwargs["draw_order"] = draw_order
    return rr.SegmentationImage(ids, **kwargs)


def time_panel(**fields: Any) -> Any:
    """``rrb.TimePanel(**fields)`` with the fields this Rerun's blueprint has."""
    import rerun.blueprint as rrb

    known = inspect.signature(rrb.TimePanel.__init__).parameters
    return rrb.TimePanel(**{k: v for k, v in fields.items() if k in known})


def eye_controls(position: tuple[float, float, float], look_target: tuple[float, float, float],
                 eye_up: tuple[float, float, float]) -> Any:
    """A 3D view's eye where this Rerun's blueprint places one (0.41: a top-down view of
    the window), else None (the viewer's own default eye)."""
    import rerun.blueprint as rrb

    if "position" not in inspect.signature(rrb.EyeControls3D.__init__).parameters:
        return None
    return rrb.EyeControls3D(position=position, look_target=look_target, eye_up=eye_up)
