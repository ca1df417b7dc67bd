"""Aggregates of the per-result table: mean, standard error, median per approach and set.

Statistics are over the results where a metric is defined (finite): ``n`` says how many.
The standard error is ``std / sqrt(n)`` with ``ddof = 1`` (NaN for ``n < 2``). ``success``
is 0/1, so its mean is the success rate over every result of the approach.

The **demonstration** rows (approach :data:`~hapdata.eval.catalog.DEMONSTRATION`) describe
the demonstrated paths themselves, once per episode of the set, for the metrics a path has
on its own (length, proximity to people, social cost).

A **paired** comparison against a baseline approach takes, per set, the episodes both
approaches solved, and the per-episode difference ``approach − baseline`` of each metric:
its mean, standard error and median, and the share of episodes where the approach is
better (lower, for metrics where lower is better) and where it is worse. How sure each of
these is: bootstrap intervals of the mean and the median difference (the episodes
resampled with both their values, :mod:`hapdata.eval.bootstrap`), the Wilson interval of
the share better, and the two-sided Wilcoxon signed-rank test of the differences
(:mod:`hapdata.eval.wilcoxon`) with its p-value, also Holm-adjusted over the approaches
compared on one metric in one set.

:func:`intervals` gives the bootstrap intervals of each approach's own mean and median of
:data:`~hapdata.eval.catalog.INTERVAL_METRICS`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import pandas as pd

from hapdata.errors import ConfigError
from hapdata.eval.bootstrap import (
    DEFAULT_BOOTSTRAP,
    BootstrapOptions,
    bootstrap_intervals,
    wilson_interval,
)
from hapdata.eval.catalog import (
    DEMONSTRATION,
    INTERVAL_METRICS,
    PAIRED_METRICS,
    SUMMARY_METRICS,
    metric,
)
from hapdata.eval.wilcoxon import holm, signed_rank_test

KEY_COLUMNS = ("test_set", "approach")
SUMMARY_COLUMNS = ("test_set", "approach", "metric", "n", "mean", "se", "median")
"""The columns of :func:`summarize`'s table, in order."""
PAIRED_COLUMNS = ("test_set", "approach", "baseline", "metric", "n", "mean_diff", "se",
                  "median_diff", "better_share", "worse_share", "mean_diff_lo",
                  "mean_diff_hi", "median_diff_lo", "median_diff_hi", "better_share_lo",
                  "better_share_hi", "wilcoxon_n", "wilcoxon_statistic", "wilcoxon_method",
                  "p_value", "p_holm")
"""The columns of :func:`paired`'s table, in order (``_lo``/``_hi``: the interval's ends;
``wilcoxon_n``: the nonzero differences the test ranked)."""
INTERVAL_COLUMNS = ("test_set", "approach", "metric", "n", "mean", "mean_lo", "mean_hi",
                    "median", "median_lo", "median_hi")
"""The columns of :func:`intervals`' table, in order."""


def describe(values: npt.ArrayLike) -> tuple[int, float, float, float]:
    """``(n, mean, standard error, median)`` of the finite values."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    n = len(v)
    if n == 0:
        return 0, math.nan, math.nan, math.nan
    se = float(np.std(v, ddof=1) / math.sqrt(n)) if n >= 2 else math.nan
    return n, float(np.mean(v)), se, float(np.median(v))


def demonstration_rows(table: pd.DataFrame) -> pd.DataFrame:
    """One row per (set, episode): the ``demo_*`` columns as approach ``demonstration``."""
    cols = [c for c in table.columns if c.startswith("demo_")]
    if table.empty or not cols:
        return pd.DataFrame(columns=[*KEY_COLUMNS, "episode_id"])
    first = table.drop_duplicates(["test_set", "episode_id"])
    out = first[["test_set", "episode_id", *cols]].rename(
        columns={c: c.removeprefix("demo_") for c in cols})
    out.insert(1, "approach", DEMONSTRATION)
    return out.reset_index(drop=True)


def ordered(names: Sequence[str], baseline: str | None = None) -> list[str]:
    """Approach names in first-seen order, the baseline first and the demonstration last."""
    out = list(dict.fromkeys(names))
    if baseline in out:
        out.remove(baseline)
        out.insert(0, baseline)
    if DEMONSTRATION in out:
        out.remove(DEMONSTRATION)
        out.append(DEMONSTRATION)
    return out


def summarize(table: pd.DataFrame, *, baseline: str | None = None) -> pd.DataFrame:
    """The summary table (:data:`SUMMARY_COLUMNS`): one row per set, approach and metric,
    the demonstration's rows included."""
    rows: list[dict[str, object]] = []
    demo = demonstration_rows(table)
    for test_set in dict.fromkeys(table["test_set"]):
        part = table[table["test_set"] == test_set]
        dpart = demo[demo["test_set"] == test_set]
        for approach in ordered([*part["approach"], *dpart["approach"]], baseline):
            is_demo = approach == DEMONSTRATION
            sub = dpart if is_demo else part[part["approach"] == approach]
            for m in SUMMARY_METRICS:
                if is_demo and not m.of_demonstration:
                    continue
                n, mean, se, median = describe(sub[m.name]) if m.name in sub else (
                    0, math.nan, math.nan, math.nan)
                rows.append({"test_set": test_set, "approach": approach, "metric": m.name,
                             "n": n, "mean": mean, "se": se, "median": median})
    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))


def paired(table: pd.DataFrame, baseline: str,
           metrics: Sequence[str] = PAIRED_METRICS,
           bootstrap: BootstrapOptions = DEFAULT_BOOTSTRAP) -> pd.DataFrame:
    """Per-episode comparison of every approach with ``baseline`` (:data:`PAIRED_COLUMNS`)."""
    if baseline not in set(table["approach"]):
        names = ", ".join(ordered(list(table["approach"])))
        raise ConfigError(f"--baseline {baseline!r}: no such approach (approaches: {names})")
    rows: list[dict[str, object]] = []
    solved = table[table["success"] == 1.0]
    for test_set in dict.fromkeys(table["test_set"]):
        part = solved[solved["test_set"] == test_set]
        base = part[part["approach"] == baseline].set_index("episode_id")
        for approach in ordered(list(part["approach"]), baseline):
            if approach == baseline:
                continue
            other = part[part["approach"] == approach].set_index("episode_id")
            common = other.index.intersection(base.index)
            for name in metrics:
                d = (other.loc[common, name] - base.loc[common, name]).to_numpy(np.float64)
                d = d[np.isfinite(d)]
                rows.append({"test_set": test_set, "approach": approach, "baseline": baseline,
                             "metric": name, **differences(d, metric(name).lower_is_better,
                                                           bootstrap)})
    out = pd.DataFrame(rows, columns=list(PAIRED_COLUMNS))
    if not out.empty:
        # Holm over the approaches compared on one metric in one set: the family a reader
        # scans when asking "which of these beat the baseline on μ?".
        out["p_holm"] = out.groupby(["test_set", "metric"], sort=False)["p_value"].transform(
            lambda p: pd.Series(holm(p.to_numpy(np.float64)), index=p.index))
    return out


def differences(d: npt.NDArray[np.float64], lower_is_better: bool | None,
                bootstrap: BootstrapOptions) -> dict[str, object]:
    """The paired statistics of the finite per-episode differences ``d`` (every column of
    :data:`PAIRED_COLUMNS` after the metric's name; ``p_holm`` is set over the family)."""
    n, mean, se, median = describe(d)
    better = worse = math.nan
    better_ci = (math.nan, math.nan)
    if n and lower_is_better is not None:
        sign = -1.0 if lower_is_better else 1.0
        k = int(np.count_nonzero(sign * d > 0))
        better = k / n
        worse = float(np.mean(sign * d < 0))
        better_ci = wilson_interval(k, n, bootstrap.level)
    ci = bootstrap_intervals(d, ("mean", "median"), bootstrap)
    test = signed_rank_test(d)
    return {"n": n, "mean_diff": mean, "se": se, "median_diff": median,
            "better_share": better, "worse_share": worse,
            "mean_diff_lo": ci["mean"][0], "mean_diff_hi": ci["mean"][1],
            "median_diff_lo": ci["median"][0], "median_diff_hi": ci["median"][1],
            "better_share_lo": better_ci[0], "better_share_hi": better_ci[1],
            "wilcoxon_n": test.n, "wilcoxon_statistic": test.statistic,
            "wilcoxon_method": test.method, "p_value": test.p_value, "p_holm": math.nan}


def intervals(table: pd.DataFrame, *, baseline: str | None = None,
              metrics: Sequence[str] = INTERVAL_METRICS,
              bootstrap: BootstrapOptions = DEFAULT_BOOTSTRAP) -> pd.DataFrame:
    """Bootstrap intervals of each approach's mean and median of ``metrics``, per set, over
    the results where the metric is finite (:data:`INTERVAL_COLUMNS`)."""
    rows: list[dict[str, object]] = []
    for test_set in dict.fromkeys(table["test_set"]):
        part = table[table["test_set"] == test_set]
        for approach in ordered(list(part["approach"]), baseline):
            sub = part[part["approach"] == approach]
            for name in metrics:
                values = sub[name].to_numpy(np.float64) if name in sub else np.empty(0)
                values = values[np.isfinite(values)]
                n, mean, _, median = describe(values)
                ci = bootstrap_intervals(values, ("mean", "median"), bootstrap)
                rows.append({"test_set": test_set, "approach": approach, "metric": name,
                             "n": n, "mean": mean, "mean_lo": ci["mean"][0],
                             "mean_hi": ci["mean"][1], "median": median,
                             "median_lo": ci["median"][0], "median_hi": ci["median"][1]})
    return pd.DataFrame(rows, columns=list(INTERVAL_COLUMNS))
