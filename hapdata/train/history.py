"""A training run's per-epoch table and plot, by objective (:mod:`hapdata.history` writes them).

FCN runs: ``RUN_DIR/metrics.csv`` (:data:`FCN_TABLE`) and ``loss.png``. Columns: ``epoch``
(1-based), ``train_loss, train_mse, train_mae, train_precision, train_recall`` (running
means over the epoch's batches, in training mode: dropout on, as Keras reports them), the
same five ``val_*`` (eval mode, after the epoch), ``lr`` and ``seconds`` (wall time of the
epoch); a run that selects by μ (:mod:`hapdata.train.planners`) adds ``val_mu_m``,
``val_mu_median_m`` and ``val_solved`` (its validation plans). The plot: train and
validation loss and MSE, log scale; beside it the validation μ of a run that selects by μ,
its best epoch starred. A run that selects by a smoothed μ (``selection.smooth`` > 1) adds
``val_mu_smooth_m``, its score (the mean ``val_mu_m`` of its last epochs), starred instead.

medirl runs: ``RUN_DIR/history.csv`` (:data:`MEDIRL_TABLE`) and ``history.png``. Columns:
``epoch``; ``train_loss`` (the maximum-entropy surrogate averaged over the epoch's samples:
the mean cost per visited cell of the demonstration minus that of the planned paths,
:func:`~hapdata.train.medirl.trainer.surrogate_loss`), ``train_mse`` (per-cell MSE of the
planned visitation against the label), ``train_solved`` (share of learning plans that
reached the goal); ``val_loss`` (mean μ of the validation plans to their demonstrations,
metres: what picks the best checkpoint), ``val_mu_median_m``, ``val_mse``, ``val_solved``;
``lr``; ``seconds`` (the epoch's wall time), ``plan_s`` (of it, waiting for the planner) and
``net_s`` (the network's forward and backward). The plot: the surrogate, and the validation
μ (mean and median).
"""

from __future__ import annotations

from dataclasses import dataclass

from hapdata.history import Panel, Row, Series, Table

__all__ = ["FCN", "FCN_SMOOTH", "FCN_TABLE", "MEDIRL", "MEDIRL_TABLE", "METRICS_FILE", "Row",
           "RunHistory"]

SCORE_NAMES = ("loss", "mse", "mae", "precision", "recall")
"""The scores of an epoch (:mod:`hapdata.train.scores`), each a ``train_`` and a ``val_``
column."""
METRICS_FILE = "metrics.csv"
HISTORY_FILE = "history.csv"

_FCN_COLUMNS = ("epoch", *(f"train_{n}" for n in SCORE_NAMES),
                *(f"val_{n}" for n in SCORE_NAMES), "lr", "seconds")
_MU_COLUMNS = (*_FCN_COLUMNS, "val_mu_m", "val_mu_median_m", "val_solved")
FCN_TABLE = Table((_FCN_COLUMNS, _MU_COLUMNS, (*_MU_COLUMNS, "val_mu_smooth_m")),
                  "the metrics", "metrics table")
"""An FCN run's table (the second layout: a run that selects by μ; the third: by a smoothed
μ, ``selection.smooth`` > 1)."""
MEDIRL_TABLE = Table((("epoch", "train_loss", "train_mse", "train_solved", "val_loss",
                       "val_mu_median_m", "val_mse", "val_solved", "lr", "seconds", "plan_s",
                       "net_s"),), "the history", "medirl history")
"""A medirl run's table."""


@dataclass(frozen=True)
class RunHistory:
    """Where an objective keeps its table and plot, and what the plot shows."""

    table: Table
    file: str
    plot_file: str
    panels: tuple[Panel, ...]


FCN = RunHistory(FCN_TABLE, METRICS_FILE, "loss.png", (
    Panel((Series("train_loss"), Series("val_loss"), Series("train_mse", style=":"),
           Series("val_mse", style=":")), "loss", log=True),
    Panel((Series("val_mu_m", "val μ, mean"), Series("val_mu_median_m", "val μ, median", ":")),
          "μ to the demonstration (m)", best="val_mu_m"),
))
"""The FCN objective's history."""
FCN_SMOOTH = RunHistory(FCN_TABLE, METRICS_FILE, "loss.png", (
    FCN.panels[0],
    Panel((Series("val_mu_m", "val μ, mean"), Series("val_mu_median_m", "val μ, median", ":"),
           Series("val_mu_smooth_m", "val μ, mean of the last epochs", "--")),
          "μ to the demonstration (m)", best="val_mu_smooth_m"),
))
"""The history of an FCN run that selects by a smoothed μ: its score is starred."""
MEDIRL = RunHistory(MEDIRL_TABLE, HISTORY_FILE, "history.png", (
    Panel((Series("train_loss", "train surrogate"),), "mean cell cost: demo − plans",
          zero_line=True),
    Panel((Series("val_loss", "validation μ mean"),
           Series("val_mu_median_m", "validation μ median", ":")),
          "μ to the demonstration, m", best="val_loss"),
))
"""The medirl objective's history."""
