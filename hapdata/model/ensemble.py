"""Several trained networks as one model: the mean of their predictions.

An ensemble is a folder holding ``ensemble.json``::

    {"format": "hapdata.ensemble", "version": 1, "members": ["../runs/a", "pretrained:x"]}

(members relative to the folder, or ``pretrained:<name>``, or published ``.h5`` files).
:func:`hapdata.train.load_model` loads such a folder wherever a run is accepted (``plan
--model``, ``inspect``), so the planner sees one prediction grid. Made with
:func:`write_ensemble`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.errors import CheckpointError, ConfigError
from hapdata.files import make_folder, write_json
from hapdata.grid import PAPER_GRID, GridSpec
from hapdata.references import relative_reference, resolve_entry
from hapdata.results import PredictionGrid

ENSEMBLE_FILE = "ensemble.json"
ENSEMBLE_FORMAT = "hapdata.ensemble"


def is_ensemble(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is an ensemble folder."""
    return (Path(path) / ENSEMBLE_FILE).is_file()


class Ensemble:
    """The members' mean prediction (each member encodes the grid its own way)."""

    def __init__(self, members: Sequence[Any], *, run_dir: Path | None = None) -> None:
        if not members:
            raise ConfigError("an ensemble needs at least one member")
        self.members = list(members)
        self.run_dir = run_dir
        self.checkpoint = "best"
        self.epoch = max(int(getattr(m, "epoch", 0)) for m in self.members)

    @property
    def encoding(self) -> str:
        return "+".join(str(m.encoding) for m in self.members)

    def predict_batch(self, grids_u8: npt.ArrayLike) -> npt.NDArray[np.float32]:
        """``(N, H, W)`` uint8 grids -> the members' mean ``(N, H, W)`` float32 prediction."""
        total = np.asarray(self.members[0].predict_batch(grids_u8), np.float32).copy()
        for m in self.members[1:]:
            total += m.predict_batch(grids_u8)
        total /= np.float32(len(self.members))
        return total

    def predict(self, grid_u8: npt.ArrayLike, grid: GridSpec | None = None) -> PredictionGrid:
        """One uint8 grid ``(H, W)`` -> the mean predicted path grid."""
        arr = np.asarray(grid_u8)
        if arr.ndim != 2:
            raise ConfigError(f"predict: expected one grid (H, W), got shape {arr.shape}")
        values = self.predict_batch(arr[None])[0]
        if grid is None:
            grid = PAPER_GRID if arr.shape == PAPER_GRID.shape else GridSpec(*arr.shape)
        return PredictionGrid(values, grid)


def ensemble_members(folder: str | os.PathLike[str]) -> list[str]:
    """The member references of an ensemble folder, resolved against it."""
    path = Path(folder) / ENSEMBLE_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(path, f"cannot read the ensemble: {exc}") from exc
    members = data.get("members") if isinstance(data, dict) else None
    if (not isinstance(data, dict) or data.get("format") != ENSEMBLE_FORMAT
            or not isinstance(members, list) or not members
            or not all(isinstance(m, str) for m in members)):
        raise CheckpointError(path, f"not a {ENSEMBLE_FORMAT} file with a list of members")
    return [resolve_entry(m, Path(folder)) for m in members]


def write_ensemble(members: Sequence[str | os.PathLike[str]],
                   out_dir: str | os.PathLike[str]) -> Path:
    """Write an ensemble folder of ``members`` (run folders, ``.h5`` files,
    ``pretrained:<name>``), each checked to load; returns ``out_dir/ensemble.json``."""
    from hapdata.model.predictor import load_model

    if len(members) < 2:
        raise ConfigError(f"an ensemble needs two members or more, got {len(members)}")
    for m in members:
        load_model(m)  # a member that does not load is refused now, not at planning time
    out = make_folder(Path(out_dir))
    record = {"format": ENSEMBLE_FORMAT, "version": 1,
              "members": [relative_reference(m, out) for m in members]}
    target = out / ENSEMBLE_FILE
    write_json(target, record, what="the ensemble")
    return target
