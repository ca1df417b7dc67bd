"""hapdata.eval: planned paths against their demonstrations, the paper's metrics and plots.

``evaluate_results(["results/set1/fcn-rrtstar", ...], EvalOptions(out_dir))`` measures every
result of every results directory (an approach each) against the episode it was planned
on and writes the report: ``metrics.csv`` (per result), ``summary.csv`` / ``summary.md``
(mean, standard error, median per approach and test set), ``paired.csv`` (against a
baseline, with bootstrap intervals and Wilcoxon signed-rank p-values), ``intervals.csv``
(bootstrap intervals of each approach's mean and median μ), the CDFs of μ and of the
feature-count difference, and the bar chart of mean μ. The statistics are hapdata's own
(:mod:`hapdata.eval.wilcoxon`, :mod:`hapdata.eval.bootstrap`; scipy is only the tests'
reference).
:func:`measure_result` is one result's metrics; the path metrics themselves (μ, the
resampling, lengths near people) are in :mod:`hapdata.metrics`, the feature counts in
:mod:`hapdata.social`. See docs/eval.md.
"""

from hapdata.eval.bootstrap import (
    BootstrapOptions,
    bootstrap_interval,
    bootstrap_intervals,
    wilson_interval,
)
from hapdata.eval.catalog import (
    DEMONSTRATION,
    INTIMATE_ZONE_M,
    PERSONAL_ZONE_M,
    SUMMARY_METRICS,
    Metric,
)
from hapdata.eval.collect import (
    SET_SOURCES,
    ResultsDir,
    SplitFilter,
    locate_episode,
    results_dir,
    results_dirs,
)
from hapdata.eval.evaluation import EvalOptions, EvalReport, evaluate_results, measure_file
from hapdata.eval.measure import (
    MeasureOptions,
    demonstration_measures,
    demonstration_path,
    grid_mse,
    measure_result,
    path_measures,
)
from hapdata.eval.plots import bar_figure, cdf_figure
from hapdata.eval.summary import describe, intervals, paired, summarize
from hapdata.eval.wilcoxon import SignedRankTest, holm, signed_rank_test

__all__ = [
    "DEMONSTRATION",
    "INTIMATE_ZONE_M",
    "PERSONAL_ZONE_M",
    "SET_SOURCES",
    "SUMMARY_METRICS",
    "BootstrapOptions",
    "EvalOptions",
    "EvalReport",
    "MeasureOptions",
    "Metric",
    "ResultsDir",
    "SignedRankTest",
    "SplitFilter",
    "bar_figure",
    "bootstrap_interval",
    "bootstrap_intervals",
    "cdf_figure",
    "demonstration_measures",
    "demonstration_path",
    "describe",
    "evaluate_results",
    "grid_mse",
    "holm",
    "intervals",
    "locate_episode",
    "measure_file",
    "measure_result",
    "paired",
    "path_measures",
    "results_dir",
    "results_dirs",
    "signed_rank_test",
    "summarize",
    "wilson_interval",
]
