"""A network ready to predict: what the planner calls (``loading.load_predictor`` makes it).

A :class:`Predictor` holds the network in eval mode, channels-last, on the chosen device (CPU by
default), and its input encoding; ``predict`` encodes a uint8 grid in the authors' grey
levels, runs the network under ``torch.inference_mode`` and returns a
:class:`~hapdata.results.PredictionGrid`: a path prediction (float32, about 0 off the path and
1 on it) or a cost map (per metre), as its ``kind`` says. The time per grid is in
BENCHMARKS.md (``benchmarks/train.py``). An :class:`Ensemble` predicts its members' mean
(path grids with path grids, cost maps with cost maps: :mod:`hapdata.model.ensemble`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import torch

from hapdata.errors import ConfigError
from hapdata.grid import PAPER_GRID, GridSpec
from hapdata.model.config import COST_HEADS, MODEL_DOWNSAMPLE
from hapdata.model.encoding import GridEncoder
from hapdata.model.network import MSFCN8, set_memory_format
from hapdata.model.reference import ModelKind
from hapdata.results import PredictionGrid

Float32Array = npt.NDArray[np.float32]


class Predictor:
    """A trained network and its input encoding, ready to predict path grids."""

    def __init__(self, model: MSFCN8, encoding: str, *, device: torch.device | None = None,
                 run_dir: Path | None = None, checkpoint: str = "", epoch: int = 0) -> None:
        self.device = device if device is not None else torch.device("cpu")
        self.model = set_memory_format(model.eval().to(self.device))
        self.encoder = GridEncoder(encoding)
        self.run_dir = run_dir
        """The run it was loaded from (None when built directly)."""
        self.checkpoint = checkpoint
        """``best`` or ``last``."""
        self.epoch = epoch
        """Epochs the weights had trained."""
        self.kind: ModelKind = "cost-map" if model.config.head in COST_HEADS \
            else "path-prediction"
        """What ``predict`` returns: a path prediction, or a cost map (its head's)."""

    @property
    def encoding(self) -> str:
        return self.encoder.name

    def predict_batch(self, grids_u8: npt.ArrayLike) -> Float32Array:
        """``(N, H, W)`` uint8 grids -> ``(N, H, W)`` float32 predictions."""
        arr = np.asarray(grids_u8)
        if arr.dtype != np.uint8 or arr.ndim != 3:
            raise ConfigError(f"predict: expected uint8 grids (N, H, W), got {arr.dtype} "
                              f"{arr.shape}")
        if arr.shape[1] % MODEL_DOWNSAMPLE or arr.shape[2] % MODEL_DOWNSAMPLE:
            raise ConfigError(f"predict: grid sides must be multiples of {MODEL_DOWNSAMPLE}, "
                              f"got {arr.shape[1:]}")
        if not self.encoder.pixelwise:
            self.encoder.check(arr[0])
        with torch.inference_mode():
            x = self.encoder.inputs(torch.from_numpy(np.require(arr, requirements=["C", "W"])))
            out = self.model.predict_tensor(x.to(self.device))
            result: Float32Array = out[:, 0].float().cpu().numpy().copy()
        return result

    def predict(self, grid_u8: npt.ArrayLike, grid: GridSpec | None = None) -> PredictionGrid:
        """One uint8 grid ``(H, W)`` -> its predicted path grid (float32 ``(H, W)``).

        ``grid`` is the geometry to attach (default: the paper's grid when the shape is 200
        x 200, else a grid of that shape at 0.05 m).
        """
        arr = np.asarray(grid_u8)
        if arr.ndim != 2:
            raise ConfigError(f"predict: expected one grid (H, W), got shape {arr.shape}")
        values = self.predict_batch(arr[None])[0]
        if grid is None:
            grid = PAPER_GRID if arr.shape == PAPER_GRID.shape else GridSpec(*arr.shape)
        return PredictionGrid(values, grid)


class Ensemble:
    """The members' mean output (each member encodes the grid its own way)."""

    def __init__(self, members: Sequence[Any], *, kind: ModelKind = "path-prediction",
                 run_dir: Path | None = None) -> None:
        if not members:
            raise ConfigError("an ensemble needs at least one member")
        self.members = list(members)
        self.kind = kind
        self.run_dir = run_dir
        self.checkpoint = "best"
        self.epoch = max(int(getattr(m, "epoch", 0)) for m in self.members)

    @property
    def encoding(self) -> str:
        return "+".join(str(m.encoding) for m in self.members)

    def predict_batch(self, grids_u8: npt.ArrayLike) -> npt.NDArray[np.float32]:
        """``(N, H, W)`` uint8 grids -> the members' mean ``(N, H, W)`` float32 output."""
        total = np.asarray(self.members[0].predict_batch(grids_u8), np.float32).copy()
        for m in self.members[1:]:
            total += m.predict_batch(grids_u8)
        total /= np.float32(len(self.members))
        return total

    def predict(self, grid_u8: npt.ArrayLike, grid: GridSpec | None = None) -> PredictionGrid:
        """One uint8 grid ``(H, W)`` -> the mean output grid."""
        arr = np.asarray(grid_u8)
        if arr.ndim != 2:
            raise ConfigError(f"predict: expected one grid (H, W), got shape {arr.shape}")
        values = self.predict_batch(arr[None])[0]
        if grid is None:
            grid = PAPER_GRID if arr.shape == PAPER_GRID.shape else GridSpec(*arr.shape)
        return PredictionGrid(values, grid)
