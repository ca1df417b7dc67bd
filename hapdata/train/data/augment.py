"""Symmetries of a robot-centred grid that keep a scene's meaning, for data augmentation.

The window is square with the robot at its centre, so turning the grids by a multiple of 90°
about the centre maps cells onto cells exactly: a scene and its demonstration turned
together are another valid scene (people keep the side the path passes them on, since a
rotation keeps handedness). A mirror image does not: it swaps left and right, and with them
any side the demonstrators prefer to pass people on, so the mirrored symmetries are a
separate choice to be measured, not a default.

``rot90``: each training sample is turned by ``k · 90°``, ``k`` drawn uniformly per sample
and epoch. ``dihedral``: the eight symmetries of the square (the four turns, each with and
without a mirror). The draws come from the epoch's seed, so runs stay deterministic and
resume exactly.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError

AUGMENTS = ("none", "rot90", "dihedral")
"""The augmentations ``hapdata train --augment`` accepts."""

_GROUP_SIZE = {"none": 1, "rot90": 4, "dihedral": 8}


def group_size(kind: str) -> int:
    """Number of symmetries of ``kind`` (1 for ``none``)."""
    try:
        return _GROUP_SIZE[kind]
    except KeyError:
        raise ConfigError(f"--augment: expected one of {AUGMENTS}, got {kind!r}") from None


def check_shape(kind: str, rows: int, cols: int) -> None:
    """Refuse a turning augmentation on a grid that is not square."""
    if group_size(kind) > 1 and rows != cols:
        raise ConfigError(f"--augment {kind} turns the grid by 90°, which needs a square "
                          f"grid; this one is {rows} x {cols}")


def draw(kind: str, n: int, rng: np.random.Generator) -> npt.NDArray[np.int64]:
    """A symmetry code per sample: ``0..group_size(kind) - 1`` (0 is the identity)."""
    size = group_size(kind)
    if size == 1:
        return np.zeros(n, np.int64)
    return rng.integers(0, size, n).astype(np.int64)


def transform(grids: npt.NDArray[np.generic], code: int) -> npt.NDArray[np.generic]:
    """Symmetry ``code`` applied to the last two axes: ``code % 4`` quarter turns
    (counter-clockwise in the picture), mirrored left-right first when ``code >= 4``."""
    g = grids[..., ::-1] if code >= 4 else grids
    return np.rot90(g, code % 4, axes=(-2, -1))


def inverse(grids: npt.NDArray[np.generic], code: int) -> npt.NDArray[np.generic]:
    """The inverse of :func:`transform` with the same code."""
    g = np.rot90(grids, -(code % 4), axes=(-2, -1))
    return g[..., ::-1] if code >= 4 else g


def apply(raw: npt.NDArray[np.uint8], codes: npt.NDArray[np.int64]) -> npt.NDArray[np.uint8]:
    """Each sample ``raw[i]`` (any leading channel axes, then rows, cols) turned by
    ``codes[i]``; a new contiguous array."""
    out = np.empty_like(raw)
    for i, code in enumerate(codes.tolist()):
        out[i] = transform(raw[i], code)
    return out
