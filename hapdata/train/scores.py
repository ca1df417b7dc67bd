"""Per-epoch scores of a prediction against the label, summed over batches exactly.

MSE and MAE are per-cell means over every cell of every grid (the paper's MSE). Path-pixel
precision and recall count a cell as path in the label when its value is at least 0.5 and in
the prediction when it is at least the threshold (``OptimConfig.threshold``, default 0.5):
precision = TP / (TP + FP), recall = TP / (TP + FN), NaN when the denominator is 0. The loss
is the mean of the batches' losses weighted by their sizes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

LABEL_PATH = 0.5
"""Label value at or above which a cell is path."""


@dataclass
class Scores:
    """Running sums of one epoch's batches (train or validation)."""

    threshold: float = 0.5
    """Prediction value at or above which a cell counts as path."""
    samples: int = 0
    """Grids counted."""
    cells: int = 0
    """Cells counted (grids x H x W)."""
    loss_sum: float = 0.0
    """Sum of batch losses times batch sizes."""
    sq_sum: float = 0.0
    """Sum of squared errors."""
    abs_sum: float = 0.0
    """Sum of absolute errors."""
    tp: int = 0
    """Path cells predicted as path."""
    fp: int = 0
    """Other cells predicted as path."""
    fn: int = 0
    """Path cells not predicted as path."""

    @torch.no_grad()
    def add(self, loss: torch.Tensor, pred: torch.Tensor, label: torch.Tensor) -> None:
        """Count one batch: its mean loss, predictions and labels ``(B, 1, H, W)``."""
        pred = pred.detach().float()
        n = pred.shape[0]
        self.samples += n
        self.cells += pred.numel()
        self.loss_sum += float(loss.detach()) * n
        diff = pred - label
        self.sq_sum += float(diff.square().sum(dtype=torch.float64))
        self.abs_sum += float(diff.abs().sum(dtype=torch.float64))
        on_path = label >= LABEL_PATH
        predicted = pred >= self.threshold
        tp = int((predicted & on_path).sum())
        self.tp += tp
        self.fp += int(predicted.sum()) - tp
        self.fn += int(on_path.sum()) - tp

    def _ratio(self, a: int, b: int) -> float:
        return a / b if b else math.nan

    def summary(self) -> dict[str, float]:
        """``loss``, ``mse``, ``mae``, ``precision``, ``recall`` (NaN when nothing counted)."""
        return {
            "loss": self.loss_sum / self.samples if self.samples else math.nan,
            "mse": self.sq_sum / self.cells if self.cells else math.nan,
            "mae": self.abs_sum / self.cells if self.cells else math.nan,
            "precision": self._ratio(self.tp, self.tp + self.fp),
            "recall": self._ratio(self.tp, self.tp + self.fn),
        }
