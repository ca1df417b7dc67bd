"""A medirl run's per-epoch table, ``RUN_DIR/history.csv``, rewritten whole each epoch, and
its plot ``history.png``.

Columns: ``epoch`` (1-based); ``train_loss`` (the maximum-entropy surrogate averaged over the
epoch's samples: the mean cost per visited cell of the demonstration minus that of the planned
paths, :func:`~hapdata.train.medirl.trainer.surrogate_loss`), ``train_mse`` (per-cell MSE
of the planned visitation against the label), ``train_solved`` (share of learning plans that
reached the goal); ``val_loss`` (mean μ of the validation plans to their demonstrations,
metres: what picks the best checkpoint), ``val_mu_median_m``, ``val_mse``, ``val_solved``;
``lr``; ``seconds`` (the epoch's wall time), ``plan_s`` (of it, waiting for the planner) and
``net_s`` (the network's forward and backward).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from hapdata.errors import FileError
from hapdata.files import write_atomic

HISTORY_FILE = "history.csv"
PLOT_FILE = "history.png"
COLUMNS = ("epoch", "train_loss", "train_mse", "train_solved", "val_loss", "val_mu_median_m",
           "val_mse", "val_solved", "lr", "seconds", "plan_s", "net_s")

Row = dict[str, float]


def _fmt(value: float) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 2**53:
        return str(int(value))
    return repr(float(value))


def write_history(path: Path, rows: Sequence[Row]) -> None:
    """Write all rows (atomically)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow([_fmt(float(row.get(c, math.nan))) for c in COLUMNS])
    write_atomic(path, buf.getvalue().encode("utf-8"), what="the history")


def read_history(path: Path) -> list[Row]:
    """The rows of a medirl history (``FileError`` if it is not one)."""
    try:
        with path.open(encoding="utf-8", newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames is None or tuple(reader.fieldnames) != COLUMNS:
                raise FileError(path, f"not a hapdata medirl history (columns "
                                      f"{reader.fieldnames})")
            return [{k: float(v) for k, v in row.items()} for row in reader]
    except (OSError, ValueError, csv.Error) as exc:
        raise FileError(path, f"cannot read the history: {exc}") from exc


def plot_history(path: Path, rows: Sequence[Row], title: str = "") -> None:
    """The surrogate loss and the validation μ per epoch, written atomically."""
    from matplotlib.figure import Figure  # no pyplot: no global backend, no display

    fig = Figure(figsize=(8, 4.2), dpi=100)
    epochs = [r["epoch"] for r in rows]
    left = fig.add_subplot(1, 2, 1)
    left.plot(epochs, [r["train_loss"] for r in rows], marker="o", markersize=3,
              label="train surrogate")
    left.axhline(0.0, color="grey", lw=0.8)
    left.set_xlabel("epoch")
    left.set_ylabel("mean cell cost: demo − plans")
    left.grid(True, alpha=0.3)
    left.legend()
    right = fig.add_subplot(1, 2, 2)
    right.plot(epochs, [r["val_loss"] for r in rows], marker="o", markersize=3,
               label="validation μ mean")
    right.plot(epochs, [r["val_mu_median_m"] for r in rows], ":", marker="o", markersize=3,
               label="validation μ median")
    right.set_xlabel("epoch")
    right.set_ylabel("μ to the demonstration, m")
    right.grid(True, alpha=0.3)
    right.legend()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    png = io.BytesIO()
    fig.savefig(png, format="png")
    write_atomic(path, png.getvalue(), what="the plot")
