"""The metrics of an evaluation: their names (units in the names), labels and directions.

One row of ``metrics.csv`` holds every metric of one planning result against its
demonstration; :data:`SUMMARY_METRICS` are those the report's tables summarise, in order.
The definitions are in :mod:`hapdata.eval.measure` and docs/eval.md.
"""

from __future__ import annotations

from dataclasses import dataclass

from hapdata.social import FEATURE_NAMES

INTIMATE_ZONE_M = 0.45
"""Radius of a person's intimate zone (Hall's proxemics), metres from the person's centre."""
FAR_MU_M = 0.6
"""μ above which a plan counts as having gone another way than the demonstration (metres).
Read off plans of the real episodes: above it they pass the people on the other side, or
take another route, than the demonstrator did; below it they follow the same way."""
PERSONAL_ZONE_M = 1.2
"""Radius of a person's personal zone (Hall's proxemics), metres from the person's centre."""

DEMONSTRATION = "demonstration"
"""Approach name of the rows that describe the demonstrated paths themselves."""


@dataclass(frozen=True)
class Metric:
    """One summarised metric."""

    name: str
    """Column name in ``metrics.csv`` (unit suffix: ``_m``, ``_s``; none: dimensionless)."""
    label: str
    """Short human name for tables and plot axes."""
    lower_is_better: bool | None
    """Direction of "better" (None: neither, e.g. a path length)."""
    of_demonstration: bool = False
    """Also defined for the demonstration itself (its row in the tables)."""


FEATURE_COUNT_COLUMNS = tuple(f"F_{name}_m" for name in FEATURE_NAMES)
"""The planned path's feature counts ``F(ζ)``, one column per social feature."""
FEATURE_DIFF_COLUMNS = tuple(f"dF_{name}_m" for name in FEATURE_NAMES)
"""``F(ζ) − F(ζ_demo)`` per feature (signed)."""

SUMMARY_METRICS: tuple[Metric, ...] = (
    Metric("success", "success rate", False),
    Metric("mu_m", "μ to the demonstration (m)", True),
    Metric("mu_far", f"share with μ > {FAR_MU_M} m", True),
    Metric("feature_diff_m", "‖F − F_demo‖₁ (m)", True),
    Metric("grid_mse", "grid MSE", True),
    Metric("length_ratio", "length / demonstration", None),
    Metric("path_length_m", "path length (m)", None, of_demonstration=True),
    Metric("min_person_distance_m", "min. distance to a person (m)", False,
           of_demonstration=True),
    Metric("intimate_share", f"share within {INTIMATE_ZONE_M} m of a person", True,
           of_demonstration=True),
    Metric("personal_share", f"share within {PERSONAL_ZONE_M} m of a person", True,
           of_demonstration=True),
    Metric("social_cost", "social cost ∫c ds", True, of_demonstration=True),
    Metric("planning_time_s", "planning time (s)", True),
    Metric("time_to_first_solution_s", "time to first solution (s)", True),
    Metric("iterations", "iterations", None),
    *(Metric(c, f"ΔF {n.replace('_', ' ')} (m)", None) for c, n in
      zip(FEATURE_DIFF_COLUMNS, FEATURE_NAMES, strict=True)),
)
"""Every metric the summary tables carry, in table order."""

PAIRED_METRICS = ("mu_m", "feature_diff_m", "path_length_m", "intimate_share",
                  "personal_share", "social_cost")
"""Metrics compared episode by episode against a baseline (``--baseline``)."""

INTERVAL_METRICS = ("mu_m", "feature_diff_m")
"""Metrics whose mean and median per approach get bootstrap intervals (``intervals.csv``)."""

MARKDOWN_METRICS = tuple(m.name for m in SUMMARY_METRICS
                         if m.name not in FEATURE_DIFF_COLUMNS)
"""The metrics of the Markdown tables (the per-feature differences stay in the CSV)."""


def metric(name: str) -> Metric:
    """The :class:`Metric` named ``name`` (``KeyError`` if unknown)."""
    for m in SUMMARY_METRICS:
        if m.name == name:
            return m
    raise KeyError(name)
