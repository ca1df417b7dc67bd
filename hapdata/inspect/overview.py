"""The whole recording at a glance: per-episode charts and the list of episodes.

A researcher's question over a test set is the paper's comparison: for every episode, how
close each approach came to the demonstration (μ), how long its path was, how near it went
to people, its social cost, its planning time and iterations. :func:`per_episode_chart`
draws one panel per quantity with the episode (its index on the ``episode`` timeline, from
0) on the x axis and one mark per episode and approach, the approaches side by side at each
episode in their colours, the legend below the panels (never over the marks).
:func:`episodes_markdown` lists the episodes with each approach's μ. Both are computed once,
after every slot is logged, and logged static: opening or switching does not redraw them
from a time series per episode and approach.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

from hapdata.inspect import entities as ent
from hapdata.inspect.chart import Series, draw_chart, grid_of, legend_strip, png, stacked
from hapdata.inspect.palette import Rgb
from hapdata.inspect.placement import Logged, Sender

PANELS: tuple[tuple[str, str], ...] = (
    ("mu_m", "μ to the demonstration (m)"), ("path_length_m", "path length (m)"),
    ("min_person_distance_m", "closest person (m)"), ("social_cost", "social cost"),
    ("planning_time_s", "planning time (s)"), ("iterations", "iterations"))
"""The per-episode panels: metric and axis title (one quantity each, so metres never share
an axis with iterations)."""
PANEL_SIZE = (600, 270)
COLUMNS = 2
SPREAD = 0.6
"""Width, in episodes, over which one episode's marks are spread (one per approach)."""


@dataclass(frozen=True)
class EpisodeRow:
    """One slot of the recording: its episode and each result's measured values."""

    index: int
    """The slot's index on the ``episode`` timeline."""
    episode_id: str
    metrics: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    """Approach name -> its measured values (:data:`hapdata.inspect.result.MEASURED`)."""


Approach = tuple[str, Rgb]
"""An approach's name and colour."""


def _offsets(n: int) -> list[float]:
    if n <= 1:
        return [0.0]
    return [SPREAD * (k / (n - 1) - 0.5) for k in range(n)]


def per_episode_chart(rows: Sequence[EpisodeRow], approaches: Sequence[Approach]) -> bytes:
    """The panels of the module docstring with their legend, as a PNG."""
    x = np.array([r.index for r in rows], np.float64)
    offsets = _offsets(len(approaches))
    # Smaller marks when many episodes share the axis (50 x 8 marks in a 530-pixel panel).
    radius = 3.5 if len(rows) <= 10 else 2.5 if len(rows) <= 30 else 2.0
    panels = []
    for key, title in PANELS:
        series = [Series(name, x, [r.metrics.get(name, {}).get(key, math.nan) for r in rows],
                         color, markers=True, offset=offsets[k], marker_px=radius)
                  for k, (name, color) in enumerate(approaches)]
        text = title.replace("μ", "mu")  # (PIL's built-in font has no Greek letters)
        panels.append(draw_chart(series, title=text, x_label="episode", y_label=text,
                                 size=PANEL_SIZE, legend=False, x_integer=True))
    chart = grid_of(panels, COLUMNS)
    legend = legend_strip(list(approaches), width=chart.width)
    return png(stacked([chart, legend]))


def _mu(value: float) -> str:
    return f"{value:.3f}" if math.isfinite(value) else "-"


def episodes_markdown(rows: Sequence[EpisodeRow], approaches: Sequence[Approach]) -> str:
    """Every episode (index, id) with each approach's μ (m), Markdown."""
    names = [name for name, _ in approaches]
    head = ["episode", "id", *(f"μ {n}" for n in names)]
    lines = ["### Episodes (μ to the demonstration, m)", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [str(r.index), f"`{r.episode_id}`",
                 *(_mu(r.metrics.get(n, {}).get("mu_m", math.nan)) for n in names)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def log_overview(rows: Sequence[EpisodeRow], approaches: Sequence[Approach],
                 stream: rr.RecordingStream, *, prefix: str = "") -> Logged:
    """Log the per-episode chart (when there are results) and the episode list, static."""
    send = Sender(stream)
    if approaches and rows:
        send.put(ent.join(prefix, ent.PER_EPISODE), None, rr.EncodedImage(
            contents=per_episode_chart(rows, approaches), media_type="image/png"))
    if rows:
        send.put(ent.join(prefix, ent.EPISODE_LIST), None, rr.TextDocument(
            episodes_markdown(rows, approaches), media_type="text/markdown"))
    return Logged(frozenset(send.entities))
