"""The report's figures (matplotlib's Agg canvas, no display, no pyplot state).

- :func:`cdf_figure`: the empirical CDF of a metric per approach, one panel per test set
  (the paper's Fig. CDF_mu for ``mu_m``). The fraction is over **every** result of the
  approach in the set, so a failed plan never counts as close and a curve ends at the
  approach's success rate.
- :func:`bar_figure`: the mean of a metric per approach, grouped by test set, with
  standard-error bars (the paper's Fig. metric for ``mu_m``).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from hapdata.eval.summary import describe, ordered
from hapdata.files import write_atomic

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.figure import Figure

DPI = 110
PANEL_SIZE_IN = (4.6, 3.6)


def _figure(width_in: float, height_in: float) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), dpi=DPI)


def _colours(approaches: Sequence[str]) -> dict[str, str]:
    """One stable colour per approach (matplotlib's default cycle)."""
    cycle = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
             "#7f7f7f", "#bcbd22", "#17becf"]
    return {a: cycle[i % len(cycle)] for i, a in enumerate(approaches)}


def save_figure(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG, atomically."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return write_atomic(path, buffer.getvalue())


def cdf_figure(table: pd.DataFrame, column: str, xlabel: str, *,
               baseline: str | None = None, title: str = "") -> Figure:
    """The empirical CDF of ``column`` per approach, one panel per test set."""
    sets = list(dict.fromkeys(table["test_set"]))
    approaches = ordered(list(table["approach"]), baseline)
    colours = _colours(approaches)
    fig = _figure(PANEL_SIZE_IN[0] * len(sets), PANEL_SIZE_IN[1])
    axes = fig.subplots(1, len(sets), squeeze=False)[0]
    for ax, test_set in zip(axes, sets, strict=True):
        part = table[table["test_set"] == test_set]
        finite_max = 0.0
        for approach in approaches:
            values = part.loc[part["approach"] == approach, column].to_numpy(np.float64)
            if len(values) == 0:
                continue
            ok = np.sort(values[np.isfinite(values)])
            if len(ok):
                finite_max = max(finite_max, float(ok[-1]))
            frac = np.arange(1, len(ok) + 1) / len(values)
            xs = np.concatenate([[0.0], ok])
            ys = np.concatenate([[0.0], frac])
            ax.step(xs, ys, where="post", color=colours[approach], linewidth=1.8,
                    label=f"{approach} (n={len(values)})")
        ax.set_xlim(0.0, finite_max * 1.05 if finite_max > 0 else 1.0)
        ax.set_ylim(0.0, 1.02)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("fraction of test episodes")
        ax.set_title(test_set if not title else f"{title}: {test_set}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", fontsize="small")
    fig.tight_layout()
    return fig


def bar_figure(table: pd.DataFrame, column: str, ylabel: str, *,
               baseline: str | None = None, title: str = "") -> Figure:
    """Mean of ``column`` per approach (bars) and test set (groups), ± one standard error."""
    sets = list(dict.fromkeys(table["test_set"]))
    approaches = ordered(list(table["approach"]), baseline)
    colours = _colours(approaches)
    fig = _figure(max(5.0, 1.2 + 0.9 * len(sets) * len(approaches)), PANEL_SIZE_IN[1] + 0.4)
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / max(len(approaches), 1)
    x = np.arange(len(sets))
    for i, approach in enumerate(approaches):
        means, errors = [], []
        for test_set in sets:
            sel = (table["test_set"] == test_set) & (table["approach"] == approach)
            _, mean, se, _ = describe(table.loc[sel, column])
            means.append(mean)
            errors.append(0.0 if math.isnan(se) else se)
        ax.bar(x + (i - (len(approaches) - 1) / 2) * width, means, width * 0.92,
               yerr=errors, capsize=3, color=colours[approach], label=approach)
    ax.set_xticks(x, sets)
    ax.set_ylabel(ylabel)
    ax.set_xlabel("test set")
    if title:
        ax.set_title(title)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return fig
