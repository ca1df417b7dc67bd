"""One planning result into a Rerun recording: :func:`log_result`.

Under ``world/plans/<name>/`` (scene frame, metres): the prediction as a grid of grey levels
scaled to its own range (white at its 99th percentile,
:func:`~hapdata.inspect.palette.prediction_scale`: a weak prediction, whose path stays
near 0.01, is as readable as a confident one) with its legend, a colour bar under the
window labelled with the range;
the planner's tree as thin, faint line segments (shown in a view of its own: 100k edges
bury everything else); the planned path in the result's colour. Under ``stats/<name>/``:
the stats as a Markdown table, including μ and the social metrics against the
demonstration when the episode is given (across a recording they are drawn per episode by
:mod:`hapdata.inspect.overview`, once, rather than as a time series per result).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import rerun as rr

from hapdata.episode import Episode
from hapdata.grid import GridSpec
from hapdata.inspect import entities as ent
from hapdata.inspect.chart import colour_bar
from hapdata.inspect.context import log_context
from hapdata.inspect.geometry import (
    Z_MARKS,
    Z_PLANS,
    Z_PREDICTION,
    grid_map,
    picture,
    xyz,
)
from hapdata.inspect.palette import (
    CLASS_ID,
    COLOR,
    Rgb,
    plan_color,
    prediction_rgb,
    prediction_rgba,
    prediction_scale,
)
from hapdata.inspect.placement import Logged, Placement, Sender
from hapdata.results import PlanResult

TREE_RADIUS_UI = -0.3
"""Half the width of a tree edge: 0.3 UI points (Rerun reads negative radii as screen
units), so 100k edges stay hairlines at any zoom rather than a grey carpet."""
PLANNED_PATH_RADIUS_UI = -3.0
"""Half the width of the first result's planned path: 3 UI points (6 wide)."""
LAYER_THINNING_UI = 1.0
LAYER_HEIGHT_M = 0.005
"""Each later result's path is this much thinner and higher than the one before (down to
0.6 UI points): two planners that took the same way show as nested lines, a rim of the
lower one's colour a point wide on each side of the upper one (seen in Chromium: with
0.4-point steps, a plan under an identical one did not show at all). The first three
results nest so (6, 4 and 2 points wide); from the fourth on every path is 1.2 points
wide, and a fourth path identical to a fifth is hidden under it (measured: with the first
path 4 points wide, the second of the demo's two identical plans was hidden under the
third's 1.2)."""


def path_radius_ui(layer: int) -> float:
    """Half the width (negative: UI points) of the path of the ``layer``-th result."""
    return min(PLANNED_PATH_RADIUS_UI + LAYER_THINNING_UI * layer, -0.6)
LEGEND_GAP_M = 0.1
"""Gap between the window's bottom edge and the prediction's colour bar, metres."""

Metrics = Mapping[str, float]


def result_name(result: PlanResult) -> str:
    """The default sub-tree name of a result (:func:`hapdata.inspect.entities.plan_name`);
    a plan on a learned cost map (``hapdata train --objective medirl``) is ``costmap``, its
    prediction view then the cost map itself."""
    md = result.metadata
    cost = "costmap" if md.params.get("cost_map") else md.cost
    return ent.plan_name(md.planner, cost, md.bias)


def prediction_legend(scale: float, top: float, grid: GridSpec) -> Any:
    """The colour bar under a prediction's window: black 0 on the left to white ``scale``
    on the right (the values are clipped there), labelled, with the grid's maximum
    ``top``."""
    colors = np.array([prediction_rgb(f) for f in np.linspace(0.0, 1.0, 64)], np.uint8)
    bar = colour_bar(colors, ["0", f"white: {scale:.2g} and above (max {top:.2g})"])
    width = 2 * grid.half_width_m
    height = width * bar.shape[0] / bar.shape[1]
    return picture(bar, left_m=-grid.half_width_m,
                   bottom_m=-grid.half_height_m - LEGEND_GAP_M - height, width_m=width)


def cost_steps(stats_time_s: np.ndarray, stats_cost: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """``(times s, costs)`` of the finite part of a cost curve (the infinite start, before
    the first solution, left out)."""
    t = np.asarray(stats_time_s, np.float64)
    c = np.asarray(stats_cost, np.float64)
    keep = np.isfinite(c) & np.isfinite(t)
    return t[keep], c[keep]


def _fmt(value: float, spec: str, unit: str = "") -> str:
    return f"{value:{spec}}{unit}" if math.isfinite(value) else "-"


def details_rows(result: PlanResult) -> list[tuple[str, str]]:
    """The result's planner, parameters and stats, as ``(label, text)`` rows."""
    md, st = result.metadata, result.stats
    return [("planner", md.planner), ("cost", md.cost),
            ("bias", f"{md.bias:g}"), ("seed", str(md.seed)), ("model", md.model or "-"),
            ("success", "yes" if st.success else "**no**"),
            ("iterations", f"{st.iterations:,}"),
            ("planning time", f"{st.planning_time_s:.3f} s"),
            ("first solution", _fmt(st.time_to_first_solution_s, ".4f", " s")),
            ("final cost", _fmt(st.final_cost, ".4g")),
            ("path length", _fmt(st.path_length_m, ".3f", " m")),
            ("path points", str(len(result.path) if result.path is not None else 0)),
            ("tree edges", f"{len(result.tree):,}")]


def result_markdown(result: PlanResult, name: str, metrics: Metrics | None = None) -> str:
    """The result's metadata and stats (and its metrics, when measured) as Markdown."""
    rows = [("episode", f"`{result.metadata.episode_id}`"), *details_rows(result)]
    if metrics is not None:
        rows += [("μ to the demonstration", _fmt(metrics.get("mu_m", math.nan), ".3f", " m")),
                 ("closest person", _fmt(metrics.get("min_person_distance_m", math.nan),
                                         ".2f", " m")),
                 ("in personal zones", _fmt(100 * metrics.get("personal_share", math.nan),
                                            ".0f", " %")),
                 ("social cost", _fmt(metrics.get("social_cost", math.nan), ".3g"))]
    body = "\n".join(f"| {k} | {v} |" for k, v in rows)
    return f"### Plan `{name}`\n\n| | |\n|---|---|\n{body}\n"


DEMONSTRATION_MEASURES = ("path_length_m", "min_person_distance_m", "personal_share",
                          "intimate_share", "social_cost")
"""What :func:`measure` also says of the demonstration (as ``demo_<key>``)."""
MEASURED = (*ent.STAT_SCALARS, "success", "length_ratio", "intimate_share",
            *(f"demo_{k}" for k in DEMONSTRATION_MEASURES))
"""What :func:`measure` returns."""


def measure(result: PlanResult, episode: Episode | None) -> dict[str, float]:
    """μ, the social metrics and the stats of ``result`` (:data:`MEASURED`: eval's
    :func:`~hapdata.eval.measure_result` against ``episode``); without the episode, only the
    planner's own stats (the rest NaN)."""
    st = result.stats
    values = dict.fromkeys(MEASURED, math.nan) | {
        "path_length_m": st.path_length_m, "planning_time_s": st.planning_time_s,
        "time_to_first_solution_s": st.time_to_first_solution_s,
        "iterations": float(st.iterations), "final_cost": st.final_cost,
        "success": float(st.success)}
    if episode is None or (result.prediction is not None
                           and result.prediction.grid.shape != episode.grid.shape):
        return values  # (a prediction on another grid was not made on this episode)
    from hapdata.eval import measure_result  # pandas and the plots: only when measuring

    measured = measure_result(result, episode).values
    values.update({k: float(measured[k]) for k in MEASURED if k in measured})
    return values


def log_result(result: PlanResult, stream: rr.RecordingStream, *, prefix: str = "",
               at: Placement | None = None, name: str | None = None,
               color: Rgb | None = None, layer: int = 0, episode: Episode | None = None,
               context: bool = True, tree: bool = True) -> Logged:
    """Log one planning result to ``stream`` in the slot ``at`` (its episode's slot).

    ``name`` (default :func:`result_name`, e.g. ``rrtstar_prediction_bias70``) names the
    sub-trees ``world/plans/<name>/`` and ``stats/<name>/``, so results of several planners
    on one episode sit side by side; ``color`` is the planned path's (default: the first
    plan colour) and ``layer`` its place among the slot's results (:func:`path_radius_ui`);
    with ``episode`` (the one it was planned on) the stats include μ and the
    social metrics. The returned :attr:`~hapdata.inspect.placement.Logged.next` is ``at``
    itself: a result does not take a slot of its own;
    :attr:`~hapdata.inspect.placement.Logged.metrics` holds the measured values.
    """
    at = at if at is not None else Placement()
    name = ent.path_part(name) if name is not None else result_name(result)
    color = color if color is not None else plan_color(0)
    send = Sender(stream)
    if context:
        log_context(stream, prefix=prefix)
    start = at.start()
    counts = {"tree_segments": len(result.tree) if tree else 0, "path_points": 0,
              "prediction": 0}
    if result.prediction is not None:
        pred = result.prediction
        scale = prediction_scale(pred.values)
        send.row(ent.plan_entity(prefix, name, "prediction"), start,
                 grid_map(prediction_rgba(pred.values, scale), pred.grid, z=Z_PREDICTION))
        send.row(ent.plan_entity(prefix, name, "legend"), start,
                 prediction_legend(scale, float(np.nanmax(pred.values)), pred.grid))
        counts["prediction"] = 1
    if tree:  # (``tree=False``: a test set's trees are most of its recording, unseen)
        segments = result.tree.segments_xy_m
        strips = np.concatenate([segments, np.full((len(segments), 2, 1), Z_MARKS)], axis=2)
        send.row(ent.plan_entity(prefix, name, "tree"), start, rr.LineStrips3D(
            strips, radii=TREE_RADIUS_UI, class_ids=CLASS_ID["tree"],
            colors=[COLOR["tree"]], show_labels=False))
    if result.path is not None:
        send.row(ent.plan_entity(prefix, name, "path"), start, rr.LineStrips3D(
            [xyz(result.path.xy_m, Z_PLANS + LAYER_HEIGHT_M * layer)],
            radii=path_radius_ui(layer),
            class_ids=CLASS_ID["planned_path"], colors=[color], labels=[name],
            show_labels=False))
        counts["path_points"] = len(result.path)

    values = measure(result, episode)
    send.row(ent.stats_entity(prefix, name, "summary"), start, rr.TextDocument(
        result_markdown(result, name, values if episode is not None else None),
        media_type="text/markdown"))
    return Logged(frozenset(send.entities), at, counts, values)
