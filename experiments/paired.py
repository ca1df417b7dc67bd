"""Paired statistics of any metric of a ``hapdata eval`` report, against its baseline.

    python -P experiments/paired.py REPORT_DIR BASELINE METRIC [METRIC ...]

``hapdata eval --baseline`` pairs μ and ‖F − F_demo‖₁ (and a few path metrics); this reads
``REPORT_DIR/metrics.csv`` and pairs the named metric columns (e.g. ``grid_mse``) the same
way, with hapdata's own functions (:func:`hapdata.eval.summary.paired`: the episodes both
approaches solved, the BCa bootstrap interval of the mean difference, the share better and
the Wilcoxon signed-rank p). Prints one line per approach and metric.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from hapdata.errors import HapdataError
from hapdata.eval.summary import paired

USAGE = "usage: python -P experiments/paired.py REPORT_DIR BASELINE METRIC [METRIC ...]"


def main(argv: list[str]) -> int:
    if len(argv) < 4:
        print(USAGE, file=sys.stderr)
        return 2
    report, baseline, metrics = Path(argv[1]), argv[2], argv[3:]
    path = report / "metrics.csv"
    try:
        table = pd.read_csv(path)
    except (OSError, pd.errors.ParserError) as err:
        print(f"{path}: cannot read the report's metrics: {err}", file=sys.stderr)
        return 1
    missing = [m for m in metrics if m not in table.columns]
    if missing:
        print(f"{path}: no metric {', '.join(missing)} (columns: "
              f"{', '.join(table.columns)})", file=sys.stderr)
        return 1
    try:
        rows = paired(table, baseline, metrics)
    except HapdataError as err:
        print(f"{path}: {err}", file=sys.stderr)
        return 1
    for r in rows.itertuples():
        print(f"{r.test_set} {r.approach} vs {r.baseline}, {r.metric}: {r.n} episodes, "
              f"mean Δ {r.mean_diff:+.5g} [{r.mean_diff_lo:+.5g}, {r.mean_diff_hi:+.5g}], "
              f"median Δ {r.median_diff:+.5g}, better {r.better_share:.0%} / worse "
              f"{r.worse_share:.0%}, Wilcoxon p {r.p_value:.2g}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
