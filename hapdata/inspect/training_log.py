"""Optional Rerun logging of a training run (``hapdata train --rerun FILE.rrd``).

rerun lives in the inspect stage only: the trainer imports this module lazily, when a run
asks for a recording, so training never needs rerun otherwise. Per epoch (timeline
``epoch``): the scalars ``loss/train``, ``loss/val``, ``mse/train``, ``mse/val``, and one
validation sample as images ``sample/input`` (the uint8 grid), ``sample/label`` and
``sample/prediction`` (0..1 scaled to 0..255).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.errors import FileError, MissingDependencyError
from hapdata.files import RERUN_RECORDING, check_output_file


class RerunLog:
    """Streams a run's curves and samples to an ``.rrd`` file."""

    def __init__(self, path: str | Path, run_name: str) -> None:
        try:
            import rerun as rr
        except ImportError as exc:
            raise MissingDependencyError("rerun-sdk", "rerun", "--rerun") from exc
        self._rr: Any = rr
        self.path = check_output_file(path, kind=RERUN_RECORDING)
        try:
            self._rec = rr.RecordingStream("hapdata_train", recording_id=run_name)
            self._rec.save(str(self.path))
        except (OSError, RuntimeError) as exc:
            raise FileError(self.path, f"cannot write the Rerun recording: {exc}") from exc

    def epoch(self, epoch: int, row: dict[str, float], grid_u8: npt.NDArray[np.uint8] | None,
              label_u8: npt.NDArray[np.uint8] | None,
              prediction: npt.NDArray[np.float32] | None) -> None:
        """Log one epoch's scores and (optionally) a sample prediction."""
        rr = self._rr
        self._rec.set_time("epoch", sequence=epoch)
        for key, entity in (("train_loss", "loss/train"), ("val_loss", "loss/val"),
                            ("train_mse", "mse/train"), ("val_mse", "mse/val")):
            value = row.get(key, math.nan)
            if math.isfinite(value):
                self._rec.log(entity, rr.Scalars(value))
        if grid_u8 is not None:
            self._rec.log("sample/input", rr.Image(grid_u8))
        if label_u8 is not None:
            self._rec.log("sample/label", rr.Image(label_u8))
        if prediction is not None:
            img = (np.clip(prediction, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
            self._rec.log("sample/prediction", rr.Image(img))

    def close(self) -> None:
        self._rec.flush()
        self._rec.disconnect()
