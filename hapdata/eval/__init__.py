"""hapdata.eval: planned paths against their demonstrations, the paper's metrics and plots.

``evaluate_results(["results/set1/fcn-rrtstar", ...], EvalOptions(out_dir))`` measures every
result of every results directory (an approach each) against the episode it was planned
on and writes the report: ``metrics.csv`` (per result), ``summary.csv`` / ``summary.md``
(mean, standard error, median per approach and test set), ``paired.csv`` (against a
baseline), the CDFs of μ and of the feature-count difference, and the bar chart of mean μ.
:func:`measure_result` is one result's metrics; the path metrics themselves (μ, the
resampling, lengths near people) are in :mod:`hapdata.metrics`, the feature counts in
:mod:`hapdata.social`. See docs/eval.md.
"""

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
from hapdata.eval.summary import describe, paired, summarize

__all__ = [
    "DEMONSTRATION",
    "INTIMATE_ZONE_M",
    "PERSONAL_ZONE_M",
    "SET_SOURCES",
    "SUMMARY_METRICS",
    "EvalOptions",
    "EvalReport",
    "MeasureOptions",
    "Metric",
    "ResultsDir",
    "SplitFilter",
    "bar_figure",
    "cdf_figure",
    "demonstration_measures",
    "demonstration_path",
    "describe",
    "evaluate_results",
    "grid_mse",
    "locate_episode",
    "measure_file",
    "measure_result",
    "paired",
    "path_measures",
    "results_dir",
    "results_dirs",
    "summarize",
]
