"""What a training run and an evaluation report: plain records, torch-free.

:class:`EpochRecord` is what a run reports after each epoch (to its ``on_epoch`` callback),
:class:`TrainResult` what it did, :class:`EvalResult` a run's scores on a part of a split
(``eval-<split>-<part>.json``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hapdata.dataset.parts import Parts
from hapdata.history import Row

EVAL_FORMAT = "hapdata.train-eval"


@dataclass(frozen=True)
class EvalResult:
    """One run's scores on one part of a split."""

    run_dir: Path
    split: str
    part: str
    checkpoint: str
    """``best`` or ``last``."""
    epoch: int
    """Epochs the checkpoint had trained."""
    episodes: int
    scores: dict[str, float]
    """``loss``, ``mse``, ``mae``, ``precision``, ``recall``."""
    path: Path | None
    """The JSON written, if any."""
    precision: str = ""
    """How it was computed (``fp32``, ``bf16``, ...)."""

    def to_dict(self) -> dict[str, Any]:
        return {"format": EVAL_FORMAT, "version": 1, "split": self.split, "part": self.part,
                "checkpoint": self.checkpoint, "epoch": self.epoch, "episodes": self.episodes,
                "precision": self.precision,
                "scores": {k: (None if math.isnan(v) else v) for k, v in self.scores.items()}}


@dataclass(frozen=True)
class EpochRecord:
    """What :func:`hapdata.train.train` reports after each epoch (to its ``on_epoch`` callback)."""

    row: Row
    """The epoch's ``metrics.csv`` row."""
    epochs: int
    """Total epochs of the run."""
    best: bool
    """Whether this epoch is the new best (lowest selection score)."""


@dataclass(frozen=True)
class TrainResult:
    """What a run did."""

    run_dir: Path
    epochs_done: int
    """Epochs completed (all of them, with those of earlier sessions of a resumed run)."""
    best_epoch: int
    """Epoch (1-based) of the best checkpoint."""
    best_val_loss: float
    """The best epoch's selection score: its validation loss, or its validation μ (metres)
    with ``selection.by = 'mu'``."""
    stopped_early: bool
    history: tuple[Row, ...]
    parts: Parts
    runtime: str
    """Device and precision, in words."""
    test: EvalResult | None
    """Scores of the best checkpoint on the test part, if the split has one."""
    notes: tuple[str, ...] = ()
    """What the user should know of the run (resumed from another checkpoint than
    ``last``...), one line each."""
    rank: int = 0
    """The rank that returned it: 0, but for the other ranks of a ``torchrun`` run (each
    returns its own, rank 0's is the one that writes)."""
