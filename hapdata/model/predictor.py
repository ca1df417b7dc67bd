"""A trained run as a ready predictor: ``load_model(RUN_DIR).predict(grid_u8)``.

What the planner calls. The predictor holds the network in eval mode, channels-last, on
the chosen device (CPU by default), and the run's input encoding; ``predict`` encodes a
uint8 grid in the authors' grey levels, runs the network under ``torch.inference_mode`` and
returns a :class:`~hapdata.results.PredictionGrid` (float32, about 0 off the path and 1 on
it). The time per grid is in BENCHMARKS.md (``benchmarks/train.py``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import numpy.typing as npt
import torch

from hapdata.errors import ConfigError
from hapdata.grid import PAPER_GRID, GridSpec
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.config import MODEL_DOWNSAMPLE
from hapdata.model.encoding import GridEncoder
from hapdata.model.ensemble import Ensemble, ensemble_members, is_ensemble
from hapdata.model.network import MSFCN8, build_model, set_memory_format
from hapdata.model.runtime import resolve_runtime, set_threads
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


def load_model(run_dir: str | os.PathLike[str], *, checkpoint: str = "best",
               device: str = "cpu", threads: int | None = None) -> Predictor:
    """The predictor of a run directory's ``best`` (or ``last``) checkpoint.

    ``threads`` sets torch's CPU thread count (process-wide; default: leave it). On a
    machine whose cores are busy with other work, 1 thread is much faster than 2 fighting
    for a core (BENCHMARKS.md, training and inference).

    Raises :class:`~hapdata.errors.CheckpointError` (naming the file) for a missing, corrupt
    or foreign checkpoint; nothing is unpickled.
    """
    if threads is not None:
        if threads < 1:
            raise ConfigError(f"load_model: threads must be >= 1, got {threads}")
        set_threads(threads)
    root = Path(run_dir)
    if is_ensemble(root):
        raise ConfigError(f"{root}: an ensemble of several networks, not one (load it "
                          f"with load_predictor; export its members one by one)")
    ckpt = load_checkpoint(root, checkpoint)
    model = build_model(ckpt.model_config)
    model.load_state_dict(ckpt.model_state)
    encoding = str(ckpt.train_config.get("encoding", "five"))
    runtime = resolve_runtime(device, "fp32", True)
    return Predictor(model, encoding, device=runtime.device, run_dir=root,
                     checkpoint=checkpoint, epoch=ckpt.epoch)


def load_predictor(path: str | os.PathLike[str], *, checkpoint: str = "best",
                   device: str = "cpu") -> Predictor | Ensemble:
    """What the planner predicts with: :func:`load_model` of a run, or of each member of an
    ensemble folder (:mod:`hapdata.model.ensemble`) and their mean."""
    if is_ensemble(path):
        return Ensemble([load_model(m, checkpoint=checkpoint, device=device)
                         for m in ensemble_members(path)], run_dir=Path(path))
    return load_model(path, checkpoint=checkpoint, device=device)
