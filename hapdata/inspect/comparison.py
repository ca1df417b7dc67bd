"""An episode's plans side by side: :func:`log_comparison`.

For one slot, what a researcher compares at a glance: a table of every result against the
demonstration (μ, length, the closest person, the share of the path in the personal and
intimate zones, the social cost, planning time), a row per approach headed by its name and
a swatch of its colour in the views (a picture: Markdown has no colour); the planners'
own numbers per approach, as Markdown (:func:`details_markdown`); and one chart of every
result's best cost against planning time, each relative to its own final cost (the
planners' objectives are not on one scale; relative, they share an axis and fall to 1).
All logged at the slot's start, so they follow the episode shown.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import rerun as rr

from hapdata.inspect import entities as ent
from hapdata.inspect.chart import (
    Cell,
    Series,
    draw_chart,
    draw_table,
    legend_strip,
    png,
    stacked,
)
from hapdata.inspect.palette import COLOR, Rgb
from hapdata.inspect.placement import Logged, Placement, Sender
from hapdata.inspect.result import cost_steps, details_rows
from hapdata.results import PlanResult

CHART_SIZE = (440, 270)
"""Size of the cost chart (its legend below), pixels."""


@dataclass(frozen=True)
class Compared:
    """One result of the slot, as logged."""

    name: str
    result: PlanResult
    color: Rgb
    color_name: str
    metrics: Mapping[str, float]


ROWS: tuple[tuple[str, str, str, float], ...] = (
    ("μ to the demonstration (m)", "mu_m", ".3f", 1.0),
    ("length (m)", "path_length_m", ".2f", 1.0),
    ("closest person (m)", "min_person_distance_m", ".2f", 1.0),
    ("in personal zones (%)", "personal_share", ".0f", 100.0),
    ("in intimate zones (%)", "intimate_share", ".0f", 100.0),
    ("social cost", "social_cost", ".3g", 1.0),
    ("planning time (s)", "planning_time_s", ".2f", 1.0),
)
"""Rows of the table: label, metric key, format, factor."""


def _cell(value: float, spec: str, factor: float) -> str:
    return f"{value * factor:{spec}}" if math.isfinite(value) else "-"


HEADER = ("", "μ (m)", "length (m)", "closest person (m)", "personal zones", "intimate zones",
          "social cost", "planning (s)")
"""Column headers of the table (the rows of :data:`ROWS`, in order)."""


def comparison_rows(compared: Sequence[Compared]) -> list[list[Cell]]:
    """The table's rows: the demonstration, then each result (its name and colour first)."""
    demo = compared[0].metrics if compared else {}
    rows: list[list[Cell]] = []
    values = []
    for _, key, spec, factor in ROWS:
        value = 0.0 if key == "mu_m" else demo.get(f"demo_{key}", math.nan)
        if key == "planning_time_s":
            value = math.nan
        values.append(_cell(value, spec, factor) + (" %" if factor == 100.0 and
                                                    math.isfinite(value) else ""))
    rows.append([("demonstration", COLOR["path"]), *((v, None) for v in values)])
    for c in compared:
        cells: list[Cell] = [(c.name + ("" if c.result.stats.success else " (no path)"),
                              c.color)]
        for _, key, spec, factor in ROWS:
            value = c.metrics.get(key, math.nan)
            cells.append((_cell(value, spec, factor)
                          + (" %" if factor == 100.0 and math.isfinite(value) else ""), None))
        rows.append(cells)
    return rows


def comparison_table(compared: Sequence[Compared], episode_id: str) -> bytes:
    """The table described in the module docstring, as a PNG."""
    title = f"Plans on {episode_id} against the demonstration" if episode_id else "Plans"
    return png(draw_table(title.replace("μ", "mu"), [h.replace("μ", "mu") for h in HEADER],
                          comparison_rows(compared)))


def comparison_markdown(compared: Sequence[Compared], episode_id: str) -> str:
    """The same table as Markdown, a column per approach headed by its name (and colour)."""
    head = ["", "demonstration"] + [f"{c.name} ({c.color_name})" for c in compared]
    lines = [f"### Plans on `{episode_id}`" if episode_id else "### Plans", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rows = comparison_rows(compared)
    for i, (label, *_rest) in enumerate(ROWS):
        cells = [row[i + 1][0] for row in rows]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    failed = [c.name for c in compared if not c.result.stats.success]
    if failed:
        lines += ["", f"no path within budget: {', '.join(failed)}"]
    return "\n".join(lines) + "\n"


def details_markdown(compared: Sequence[Compared]) -> str:
    """Each result's planner, parameters and stats: a column per approach, by name."""
    head = ["", *(f"{c.name} ({c.color_name})" for c in compared)]
    table = [details_rows(c.result) for c in compared]
    lines = ["### Planners", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i, (label, _) in enumerate(table[0] if table else []):
        lines.append(f"| {label} | " + " | ".join(t[i][1] for t in table) + " |")
    return "\n".join(lines) + "\n"


def relative_costs(compared: Compared) -> tuple[np.ndarray, np.ndarray]:
    """``(times s, best cost / final cost)`` of a result's cost curve: each planner's
    objective on its own scale (a length, a social cost, a predicted-path cost), so several
    share one axis, each falling to 1 (empty where there is no positive final cost)."""
    t, cost = cost_steps(compared.result.stats.cost_curve_time_s,
                         compared.result.stats.cost_curve_cost)
    if not len(cost) or not cost[-1] > 0:
        return np.zeros(0), np.zeros(0)
    return t, cost / cost[-1]


def cost_chart(compared: Sequence[Compared]) -> bytes:
    """Every result's best cost against planning time, one chart: step curves of
    :func:`relative_costs` in the approaches' colours, the legend under the chart."""
    series = []
    for c in compared:
        t, relative = relative_costs(c)
        end = c.result.stats.planning_time_s
        series.append(Series(c.name, t, relative, c.color, step=True,
                             until=end if math.isfinite(end) else None))
    chart = draw_chart(series, title="best cost / its final cost", x_label="planning time (s)",
                       y_label="cost / final cost", size=CHART_SIZE, legend=False)
    legend = legend_strip([(c.name, c.color) for c in compared], width=CHART_SIZE[0],
                          size=13)
    return png(stacked([chart, legend]))


def log_comparison(compared: Sequence[Compared], stream: rr.RecordingStream, *,
                   episode_id: str = "", prefix: str = "", at: Placement | None = None
                   ) -> Logged:
    """Log the table, the planners' details and the cost chart of ``compared`` (the results
    of one slot) at the slot's start (:data:`~hapdata.inspect.entities.COMPARISON`,
    :data:`~hapdata.inspect.entities.PLAN_DETAILS`,
    :data:`~hapdata.inspect.entities.COST_CHART`)."""
    at = at if at is not None else Placement()
    send = Sender(stream)
    if not compared:
        return Logged(frozenset(), at)
    start = at.start()
    send.row(ent.join(prefix, ent.COMPARISON), start, rr.EncodedImage(
        contents=comparison_table(compared, episode_id), media_type="image/png"))
    send.row(ent.join(prefix, ent.PLAN_DETAILS), start, rr.TextDocument(
        comparison_markdown(compared, episode_id) + "\n" + details_markdown(compared),
        media_type="text/markdown"))
    send.row(ent.join(prefix, ent.COST_CHART), start,
             rr.EncodedImage(contents=cost_chart(compared), media_type="image/png"))
    return Logged(frozenset(send.entities), at)

