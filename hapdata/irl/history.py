"""An IRL run's per-update table, ``RUN_DIR/history.csv`` (written by :mod:`hapdata.history`).

One row per weight update (row 0: the initial weights, before any update). Columns:

- ``update`` (0, 1, ...), ``epoch`` (1-based; 0 for row 0), ``batch`` (1-based in its
  epoch), ``stabilizer`` (the ``s`` the update's step was divided by);
- ``w_<name>``: the weights after the update (:data:`WEIGHT_NAMES`, feature order);
- ``dF_<name>``: the batch's mean ``F_demo - F_plan`` that made the update (the gradient of
  RTIRL; RLT adds the weights), and ``dF_l1`` its L1 norm (NaN in row 0);
- ``demos``: demonstrations of the batch with a solved plan, ``solved`` / ``plans``: plans
  that reached the goal / planned;
- ``val_mu_m`` / ``val_mu_median_m``: mean and median μ of one plan per validation
  demonstration on the row's weights, ``val_dF_l1``: their mean ``‖F_plan − F_demo‖₁`` (the
  report's feature-count difference), ``val_solved``: validation plans that reached the goal;
- ``seconds``: wall time of the update and its validation; ``cpu_s``: the CPU time their
  plans took in the workers (on a quiet machine with ``W`` workers, ``seconds`` ≈
  ``cpu_s / W``: what the update costs, whatever else shares the cores).

NaN is written ``nan``.
"""

from __future__ import annotations

from hapdata.history import Panel, Series, Table

HISTORY_FILE = "history.csv"
WEIGHT_NAMES = ("goal", "obstacle", "front", "back", "side")
"""The weights' names (:class:`hapdata.social.SocialWeights` fields), feature order."""
COLUMNS = ("update", "epoch", "batch", "stabilizer", *(f"w_{n}" for n in WEIGHT_NAMES),
           *(f"dF_{n}" for n in WEIGHT_NAMES), "dF_l1", "demos", "solved", "plans",
           "val_mu_m", "val_mu_median_m", "val_dF_l1", "val_solved", "seconds", "cpu_s")

IRL_TABLE = Table((COLUMNS,), "the history", "irl history")
"""An IRL run's table."""
PLOT_FILE = "history.png"
PANELS = (
    Panel(tuple(Series(f"w_{n}", n) for n in WEIGHT_NAMES), "weight (sum 1)", floor=True),
    Panel((Series("dF_l1", "learning batch: ‖F_demo − F_plan‖₁"),
           Series("val_dF_l1", "validation: ‖F_plan − F_demo‖₁")),
          "feature-count difference, m"),
    Panel((Series("val_mu_m", "mean"), Series("val_mu_median_m", "median")),
          "validation μ, m"),
)
"""The plot: the five weights; ``‖ΔF‖₁`` of the batch (learning) and of the validation
plans; the validation μ (mean and median), over the updates."""
