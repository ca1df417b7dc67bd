"""A run's per-epoch metrics table, ``RUN_DIR/metrics.csv``, rewritten whole each epoch.

Columns: ``epoch`` (1-based), ``train_loss, train_mse, train_mae, train_precision,
train_recall`` (running means over the epoch's batches, in training mode: dropout on, as
Keras reports them), the same five ``val_*`` (eval mode, after the epoch), ``lr`` and
``seconds`` (wall time of the epoch); a run that selects by μ (:mod:`hapdata.train.selection`)
adds ``val_mu_m``, ``val_mu_median_m`` and ``val_solved`` (its validation plans). NaN is
written as ``nan``.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from hapdata.errors import FileError
from hapdata.files import write_atomic
from hapdata.train.scores import SCORE_NAMES

METRICS_FILE = "metrics.csv"
COLUMNS = ("epoch", *(f"train_{n}" for n in SCORE_NAMES), *(f"val_{n}" for n in SCORE_NAMES),
           "lr", "seconds")
MU_COLUMNS = (*COLUMNS, "val_mu_m", "val_mu_median_m", "val_solved")
"""The columns of a run that selects by μ."""

Row = dict[str, float]


def _fmt(value: float) -> str:
    if isinstance(value, int) or (isinstance(value, float) and value.is_integer()
                                  and abs(value) < 2**53 and not math.isnan(value)):
        return str(int(value))
    return repr(float(value))


def write_history(path: Path, rows: Sequence[Row]) -> None:
    """Write all rows (atomically)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    columns = MU_COLUMNS if any("val_mu_m" in r for r in rows) else COLUMNS
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_fmt(row.get(c, math.nan)) for c in columns])
    write_atomic(path, buf.getvalue().encode("utf-8"), what="the metrics")


def read_history(path: Path) -> list[Row]:
    """The rows of a metrics CSV (``FileError`` if it is not one)."""
    try:
        with path.open(encoding="utf-8", newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames is None or tuple(reader.fieldnames) not in (COLUMNS,
                                                                             MU_COLUMNS):
                raise FileError(path, f"not a hapdata metrics table (columns "
                                      f"{reader.fieldnames})")
            return [{k: float(v) for k, v in row.items()} for row in reader]
    except (OSError, ValueError, csv.Error) as exc:
        raise FileError(path, f"cannot read the metrics: {exc}") from exc
