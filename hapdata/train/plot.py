"""The loss curves of a run as a PNG (matplotlib, Agg backend, no display needed)."""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hapdata.files import write_atomic
from hapdata.train.history import Row

PLOT_FILE = "loss.png"


def plot_history(path: Path, rows: Sequence[Row], title: str = "") -> None:
    """Train and validation loss (and MSE) per epoch, log scale, written atomically; beside
    it the validation μ of a run that selects by μ, its best epoch marked."""
    from matplotlib.figure import Figure  # no pyplot: no global backend, no display

    planned = any(math.isfinite(r.get("val_mu_m", math.nan)) for r in rows)
    fig = Figure(figsize=(12 if planned else 7, 4.2), dpi=100)
    ax = fig.add_subplot(1, 2 if planned else 1, 1)
    epochs = [r["epoch"] for r in rows]
    if planned:
        _plot_mu(fig.add_subplot(1, 2, 2), rows)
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
    if title and planned:
        fig.suptitle(title)
    elif title:
        ax.set_title(title)
    fig.tight_layout()
    png = io.BytesIO()
    fig.savefig(png, format="png")
    write_atomic(path, png.getvalue(), what="the plot")


def _plot_mu(ax: Any, rows: Sequence[Row]) -> None:
    """Validation μ (mean and median) per epoch, the best (lowest mean) epoch starred."""
    epochs = [r["epoch"] for r in rows]
    mean = [r.get("val_mu_m", math.nan) for r in rows]
    ax.plot(epochs, mean, "-", marker="o", markersize=3, label="val μ, mean")
    ax.plot(epochs, [r.get("val_mu_median_m", math.nan) for r in rows], ":", marker="o",
            markersize=3, label="val μ, median")
    finite = [(m, e) for m, e in zip(mean, epochs, strict=True) if math.isfinite(m)]
    if finite:
        m, e = min(finite)
        ax.plot([e], [m], "*", markersize=12, color="tab:red", label=f"best: epoch {e:.0f}")
    ax.set_xlabel("epoch")
    ax.set_ylabel("μ to the demonstration (m)")
    ax.grid(True, alpha=0.3)
    ax.legend()
