"""The network input and target of a batch of uint8 grids, on the fly, with torch.

The encodings themselves are :mod:`hapdata.raster.encoding`'s (``five``, ``six``, ``multi``,
...). A per-pixel encoding (the value of a cell depends on that cell's grey level only) is
applied as a 256-entry lookup table in torch (an embedding lookup, about 0.4 ms for a
batch of 10 grids of 200 x 200); the
table is read off the raster encoder itself (by encoding the 256 grey values) and checked
against it on real grids (:meth:`GridEncoder.check`). An encoding that is not per-pixel
(``multi_dist``: a distance-to-goal channel) falls back to calling the raster encoder on the
batch. Inputs come out ``(N, C, H, W)`` float32 in channels-last memory order (the lookup
naturally produces it), labels ``(N, 1, H, W)``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import torch
import torch.nn.functional as nnf

from hapdata.errors import ConfigError
from hapdata.raster.encoding import ENCODINGS, encode, encode_label

ENCODING_NAMES: tuple[str, ...] = tuple(ENCODINGS)
"""The encodings ``hapdata train --encoding`` accepts."""


def encoding_channels(name: str) -> int:
    """Number of input channels of the named encoding (``ConfigError`` if unknown)."""
    try:
        return ENCODINGS[name].channels
    except KeyError:
        raise ConfigError(f"--encoding: unknown encoding {name!r}; "
                          f"known: {', '.join(ENCODING_NAMES)}") from None


def _probe() -> npt.NDArray[np.uint8]:
    return np.arange(256, dtype=np.uint8).reshape(1, 256)


class GridEncoder:
    """Encodes batches of uint8 grids ``(N, H, W)`` for the network, by lookup when it can."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.channels = encoding_channels(name)
        table = encode(_probe(), name)  # (C, 1, 256)
        self._input_lut = torch.from_numpy(
            np.ascontiguousarray(table[:, 0, :].T, dtype=np.float32))  # (256, C)
        self._label_lut = torch.from_numpy(
            np.ascontiguousarray(encode_label(_probe())[0, 0, :, None], dtype=np.float32))
        self.pixelwise = True
        """Whether the input lookup table reproduces the raster encoder (see :meth:`check`)."""

    def check(self, grid_u8: npt.NDArray[np.uint8]) -> bool:
        """Compare the lookup table with the raster encoder on a real grid; fall back to the
        encoder for good if they differ. Returns :attr:`pixelwise`."""
        if self.pixelwise:
            grid = torch.from_numpy(np.ascontiguousarray(grid_u8)[None])
            fast = self.inputs(grid)[0].numpy()
            self.pixelwise = bool(np.array_equal(fast, encode(grid_u8, self.name)))
        return self.pixelwise

    def inputs(self, grids_u8: torch.Tensor) -> torch.Tensor:
        """``(N, H, W)`` uint8 -> ``(N, C, H, W)`` float32, channels-last."""
        if not self.pixelwise:
            arr = encode(grids_u8.numpy(), self.name)
            return torch.from_numpy(arr).contiguous(memory_format=torch.channels_last)
        # (N, H, W, C) contiguous is (N, C, H, W) channels-last. An embedding lookup with
        # int32 indices is ~30x faster than advanced indexing (lut[grids.long()]).
        return nnf.embedding(grids_u8.int(), self._input_lut).permute(0, 3, 1, 2)

    def labels(self, grids_u8: torch.Tensor) -> torch.Tensor:
        """``(N, H, W)`` uint8 -> ``(N, 1, H, W)`` float32 (1 on the path)."""
        return nnf.embedding(grids_u8.int(), self._label_lut).permute(0, 3, 1, 2)
