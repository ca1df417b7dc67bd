"""The report as Markdown: one table per test set (metrics x approaches), the bootstrap
intervals of each approach, the paired comparison with the baseline (with its intervals and
p-values), the figures and the failures."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import pandas as pd

from hapdata.eval.bootstrap import DEFAULT_BOOTSTRAP, BootstrapOptions
from hapdata.eval.catalog import DEMONSTRATION, INTERVAL_METRICS, MARKDOWN_METRICS, metric
from hapdata.eval.summary import ordered


def number(value: float) -> str:
    """A value in 4 significant digits, whole above 10,000 ('–' for NaN)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if abs(value) >= 1e4:
        return f"{value:,.0f}"
    if value == 0 or abs(value) >= 1e-3:
        return f"{value:.4g}"
    return f"{value:.3e}"


def percent(share: float) -> str:
    """A share in whole percent ('–' for NaN)."""
    return "–" if math.isnan(share) else f"{100 * share:.0f} %"


def p_value(p: float) -> str:
    """A p-value in 2 significant digits ('–' for NaN)."""
    return "–" if math.isnan(p) else f"{p:.2g}"


def span(low: float, high: float, fmt: Callable[[float], str] = number) -> str:
    """``[low, high]`` ('' when the interval is NaN)."""
    if math.isnan(low) or math.isnan(high):
        return ""
    return f"[{fmt(low)}, {fmt(high)}]"


def cell(mean: float, se: float, median: float, n: int) -> str:
    """``mean ± se (median)``; '–' when nothing was measured."""
    if n == 0:
        return "–"
    text = number(mean)
    if not math.isnan(se):
        text += f" ± {number(se)}"
    return f"{text} ({number(median)})"


def set_table(summary: pd.DataFrame, test_set: str, baseline: str | None,
              metrics: Sequence[str] = MARKDOWN_METRICS) -> list[str]:
    """The Markdown table of one test set: a row per metric, a column per approach."""
    part = summary[summary["test_set"] == test_set]
    approaches = ordered(list(part["approach"]), baseline)
    counts = []
    for a in approaches:
        sel = part[(part["approach"] == a) & (part["metric"].isin(["success", "path_length_m"]))]
        counts.append(int(sel["n"].max()) if len(sel) else 0)
    head = ["metric", *(f"{a}{' (baseline)' if a == baseline else ''}" for a in approaches)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head),
             "| episodes | " + " | ".join(str(c) for c in counts) + " |"]
    for name in metrics:
        cells = []
        for a in approaches:
            row = part[(part["approach"] == a) & (part["metric"] == name)]
            if row.empty:
                cells.append("–" if a == DEMONSTRATION else "")
                continue
            r = row.iloc[0]
            cells.append(cell(r["mean"], r["se"], r["median"], int(r["n"])))
        lines.append(f"| {metric(name).label} | " + " | ".join(cells) + " |")
    return lines


def interval_table(spread: pd.DataFrame, test_set: str) -> list[str]:
    """The Markdown table of each approach's intervals in one test set: a row per approach,
    the mean and the median of each of :data:`INTERVAL_METRICS` with their intervals."""
    part = spread[spread["test_set"] == test_set]
    if part.empty:
        return []
    names = [n for n in INTERVAL_METRICS if n in set(part["metric"])]
    head = ["approach", "episodes"]
    for n in names:
        head += [f"mean {metric(n).label}", f"median {metric(n).label}"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for approach in dict.fromkeys(part["approach"]):
        rows = part[part["approach"] == approach].set_index("metric")
        cells = [approach, str(int(rows["n"].max()))]
        for n in names:
            r = rows.loc[n]
            cells += [f"{number(r['mean'])} {span(r['mean_lo'], r['mean_hi'])}".strip(),
                      f"{number(r['median'])} {span(r['median_lo'], r['median_hi'])}".strip()]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def paired_table(pairs: pd.DataFrame, test_set: str) -> list[str]:
    """The Markdown table of the paired differences of one test set."""
    part = pairs[pairs["test_set"] == test_set]
    if part.empty:
        return []
    lines = ["| approach | metric | episodes | mean Δ ± SE [95 % CI] | median Δ [95 % CI] | "
             "better [95 % CI] | worse | Wilcoxon p (Holm) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in part.to_dict("records"):
        mean = f"{number(r['mean_diff'])} ± {number(r['se'])} " \
               f"{span(r['mean_diff_lo'], r['mean_diff_hi'])}"
        median = f"{number(r['median_diff'])} {span(r['median_diff_lo'], r['median_diff_hi'])}"
        better = f"{percent(r['better_share'])} " \
                 f"{span(r['better_share_lo'], r['better_share_hi'], percent)}"
        p = p_value(r["p_value"])
        if not math.isnan(r["p_holm"]):
            p += f" ({p_value(r['p_holm'])})"
        lines.append(f"| {r['approach']} | {metric(str(r['metric'])).label} | {r['n']} | "
                     f"{mean.strip()} | {median.strip()} | {better.strip()} | "
                     f"{percent(r['worse_share'])} | {p} |")
    return lines


def statistics_note(bootstrap: BootstrapOptions, baseline: str | None) -> str:
    """What the intervals and p-values are, in one paragraph."""
    level = f"{100 * bootstrap.level:g} %"
    text = (f"Intervals: {level} {bootstrap.method} bootstrap intervals "
            f"({bootstrap.resamples:,} resamples, seed {bootstrap.seed})")
    if baseline is None:
        return text + ". Definitions: docs/eval.md."
    return (text + " of the mean and the median, for each approach's own values and for the "
            "per-episode differences to the baseline (the episodes resampled with both their "
            f"values); the share better, a Wilson {level} interval. p: the two-sided "
            "Wilcoxon signed-rank test of the differences (exact without ties or zero "
            "differences up to 50 episodes, else the normal approximation), and in brackets "
            "Holm-adjusted over the approaches of the set on that metric (not across "
            "metrics or sets). Definitions: docs/eval.md.")


def render(summary: pd.DataFrame, pairs: pd.DataFrame | None, *, baseline: str | None,
           descriptions: dict[str, str], figures: Sequence[tuple[str, str]],
           failures: Sequence[str], title: str = "hapdata evaluation",
           notes: str = "", intervals: pd.DataFrame | None = None,
           bootstrap: BootstrapOptions = DEFAULT_BOOTSTRAP) -> str:
    """The whole ``summary.md`` (``notes``: Markdown under the title; ``intervals``: the
    table of :func:`hapdata.eval.summary.intervals`)."""
    lines = [f"# {title}", "", *([notes.strip(), ""] if notes.strip() else []),
             "Cells: mean ± standard error (median) over the results where the metric is "
             "defined; path metrics over solved plans only. Definitions: docs/eval.md.", ""]
    if descriptions:
        lines += ["| approach | how it planned |", "|---|---|"]
        lines += [f"| {a} | {d or '–'} |" for a, d in descriptions.items()]
        lines += [f"| {DEMONSTRATION} | the demonstrated path, cut at the window's edge |", ""]
    if baseline is not None:
        lines += [f"Baseline: **{baseline}**, named by `--baseline` (`EvalOptions.baseline`): "
                  "every other approach is compared with it on the episodes both solved.", ""]
    lines += [statistics_note(bootstrap, baseline), ""]
    for test_set in dict.fromkeys(summary["test_set"]):
        lines += [f"## {test_set}", "", *set_table(summary, test_set, baseline), ""]
        table = interval_table(intervals, test_set) if intervals is not None else []
        if table:
            lines += [f"{100 * bootstrap.level:g} % bootstrap intervals of each approach's "
                      "mean and median (solved plans):", "", *table, ""]
        if pairs is not None and not pairs.empty:
            table = paired_table(pairs, test_set)
            if table:
                lines += [f"Per episode against **{baseline}** (episodes both solved; "
                          f"Δ = approach − baseline; better/worse: share of episodes):", "",
                          *table, ""]
    if figures:
        lines += ["## Figures", ""]
        lines += [f"![{caption}]({file})" for file, caption in figures]
        lines.append("")
    if failures:
        lines += [f"## Not evaluated ({len(failures)})", ""]
        lines += [f"- {f}" for f in failures]
        lines.append("")
    return "\n".join(lines)
