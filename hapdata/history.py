"""A learning run's per-epoch (or per-update) table and its plot: written once for every run.

A training run (``metrics.csv``, ``loss.png``), a medirl run (``history.csv``,
``history.png``) and an IRL run (``history.csv``, ``history.png``) each keep one row per
epoch or update, rewritten whole after each one, and a PNG of chosen columns. What differs
is data — a :class:`Table` (the file, its columns) and the :class:`Panel` list of its plot —
so the writing, reading and drawing are here, once:

- :meth:`Table.write`: atomically (:func:`hapdata.files.write_atomic`), a header and one line
  per row, whole numbers without a fraction, NaN as ``nan``; a column a row lacks is NaN.
- :meth:`Table.read`: the rows as floats; a file whose header is not one of the table's
  layouts is a :class:`~hapdata.errors.FileError` naming it.
- :func:`plot_panels`: side by side, one panel per :class:`Panel` that has a finite value
  to draw (a run that does not select by μ has no μ panel), only the finite points of each
  series (validation may run every few updates), written atomically.

Ground floor: numpy-free, matplotlib imported when a plot is drawn.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hapdata.errors import FileError
from hapdata.files import write_atomic

Row = dict[str, float]
"""One row: column name -> value."""


def _fmt(value: float) -> str:
    if isinstance(value, int) or (isinstance(value, float) and value.is_integer()
                                  and abs(value) < 2**53):
        return str(int(value))
    return repr(float(value))


@dataclass(frozen=True)
class Table:
    """A per-epoch table: its layouts (the column lists it may have) and what it is."""

    layouts: tuple[tuple[str, ...], ...]
    """The column lists a file of it may have; :meth:`write` writes the first that holds
    every column the rows have."""
    what: str
    """What it is, in messages (``"the metrics"``)."""
    kind: str
    """Its kind, for the error of a foreign file (``"metrics table"``)."""

    @property
    def columns(self) -> tuple[str, ...]:
        """The first (smallest) layout."""
        return self.layouts[0]

    def layout_of(self, rows: Sequence[Row]) -> tuple[str, ...]:
        """The layout :meth:`write` writes ``rows`` in."""
        keys = {k for r in rows for k in r}
        return next((lay for lay in self.layouts if keys <= set(lay)), self.layouts[-1])

    def write(self, path: Path, rows: Sequence[Row]) -> None:
        """Write all rows (atomically)."""
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        columns = self.layout_of(rows)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_fmt(row.get(c, math.nan)) for c in columns])
        write_atomic(path, buf.getvalue().encode("utf-8"), what=self.what)

    def read(self, path: Path) -> list[Row]:
        """The rows of a file of this table (``FileError`` naming it if it is not one)."""
        try:
            with path.open(encoding="utf-8", newline="") as f:
                reader = csv.DictReader(f)
                if reader.fieldnames is None or tuple(reader.fieldnames) not in self.layouts:
                    raise FileError(path, f"not a hapdata {self.kind} (columns "
                                          f"{reader.fieldnames})")
                return [{k: float(v) for k, v in row.items()} for row in reader]
        except (OSError, ValueError, csv.Error) as exc:
            raise FileError(path, f"cannot read {self.what}: {exc}") from exc


@dataclass(frozen=True)
class Series:
    """One curve of a panel: a column, its legend label and its line style."""

    key: str
    label: str = ""
    """Legend label ('' : the column's name)."""
    style: str = "-"


@dataclass(frozen=True)
class Panel:
    """One plot of a run's figure."""

    series: tuple[Series, ...]
    ylabel: str
    log: bool = False
    """A log y axis (when every drawn value is positive)."""
    best: str = ""
    """A column whose minimum is starred, with its epoch ('' : none)."""
    floor: bool = False
    """The y axis starts at 0."""
    zero_line: bool = False
    """A grey line at y = 0."""


def _finite(rows: Sequence[Row], x: str, key: str) -> list[tuple[float, float]]:
    return [(r[x], v) for r in rows if math.isfinite(v := r.get(key, math.nan))]


def _draw(ax: Any, rows: Sequence[Row], x: str, panel: Panel) -> None:
    drawn: list[float] = []
    for s in panel.series:
        points = _finite(rows, x, s.key)
        if points:
            ax.plot(*zip(*points, strict=True), s.style, marker="o", markersize=3,
                    label=s.label or s.key)
            drawn.extend(v for _, v in points)
    if panel.best and (points := _finite(rows, x, panel.best)):
        e, m = min(points, key=lambda p: (p[1], p[0]))
        ax.plot([e], [m], "*", markersize=12, color="tab:red", label=f"best: {x} {e:.0f}")
    if panel.log and drawn and min(drawn) > 0:
        ax.set_yscale("log")
    if panel.floor:
        ax.set_ylim(bottom=0.0)
    if panel.zero_line:
        ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xlabel(x)
    ax.set_ylabel(panel.ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")


def plot_panels(path: Path, rows: Sequence[Row], x: str, panels: Sequence[Panel], *,
                title: str = "") -> None:
    """The panels that have a finite value to draw, side by side, over column ``x``
    (``epoch``, ``update``), written atomically to ``path`` as a PNG."""
    from matplotlib.figure import Figure  # no pyplot: no global backend, no display

    shown = [p for p in panels if any(_finite(rows, x, s.key) for s in p.series)] \
        or list(panels[:1])
    fig = Figure(figsize=(max(7.0, 4.2 * len(shown)), 4.2), dpi=100)
    axes = fig.subplots(1, len(shown), squeeze=False)[0]
    for ax, panel in zip(axes, shown, strict=True):
        _draw(ax, rows, x, panel)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    png = io.BytesIO()
    fig.savefig(png, format="png")
    write_atomic(path, png.getvalue(), what="the plot")
