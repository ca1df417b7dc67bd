"""The loss curves of a run as a PNG (matplotlib, Agg backend, no display needed)."""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path

from hapdata.files import write_atomic
from hapdata.train.history import Row

PLOT_FILE = "loss.png"


def plot_history(path: Path, rows: Sequence[Row], title: str = "") -> None:
    """Train and validation loss (and MSE) per epoch, log scale, written atomically."""
    from matplotlib.figure import Figure  # no pyplot: no global backend, no display

    fig = Figure(figsize=(7, 4.2), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    epochs = [r["epoch"] for r in rows]
    for key, style in (("train_loss", "-"), ("val_loss", "-"), ("train_mse", ":"),
                       ("val_mse", ":")):
        values = [r.get(key, math.nan) for r in rows]
        if any(math.isfinite(v) and v > 0 for v in values):
            ax.plot(epochs, values, style, marker="o", markersize=3, label=key)
    positive = [v for r in rows for k, v in r.items()
                if k in ("train_loss", "val_loss") and math.isfinite(v) and v > 0]
    if positive:
        ax.set_yscale("log")
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    if title:
        ax.set_title(title)
    fig.tight_layout()
    png = io.BytesIO()
    fig.savefig(png, format="png")
    write_atomic(path, png.getvalue(), what="the plot")
