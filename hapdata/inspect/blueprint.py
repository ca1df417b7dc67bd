"""The default layout of a hapdata recording: :func:`default_blueprint`.

What it must answer without a click (issue 14): where are the people and which way do they
face, where is the goal, where did the demonstrator drive, where did each planner go, how
far apart are they. Episodes and results, top row: the scene view (input grid, people,
goal, demonstration and every plan in its colour; each result's tree in a tab of its own),
one prediction view per result that has a prediction (scaled to its maximum, with its
colour bar; a result without one gets no prediction view), and a column with the plans
compared against the demonstration (μ, social metrics) above the episode's info. Bottom
row: the episodes (each a named lane at its place on the timeline: which one is shown, and
where each is), the distances (m) and the speed (m/s) over the episode; and in tabs, each result's
best cost against planning time, the per-episode stats (one plot per quantity, so metres
and iterations never share an axis) and each result's stats. Training runs: one tab each,
the loss and MSE charts (readable on any timeline; the interactive plots on ``epoch`` are
in tabs behind them) and the run's summary above its sample predictions.

All metre views look straight down on the scene frame (+x right, +y up); the eye height is
set for the view's expected shape (:func:`eye_height`), so the 10 m window, its title above
and the colour bar below fit. The time panel starts collapsed, paused on the first episode.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import rerun.blueprint as rrb

from hapdata.inspect import entities as ent
from hapdata.inspect.run import CHARTS, MEDIRL_CHARTS

FOV_RATIO = 1.04
"""Height of the scene seen by a top-down view, per metre of eye height (Rerun 0.41's
default field of view, measured in the web viewer: 13.5 m seen from 13 m)."""
NEEDED_HEIGHT_M = 12.6
"""Scene height a metre view must show: the 10 m window, its title and its colour bar."""
NEEDED_WIDTH_M = 10.8
"""Scene width a metre view must show: the 10 m window and a margin."""
SCREEN_ASPECT = 1600 / 860
"""Width over height of the area the views share (a 1600 x 1000 browser window less the
viewer's top bar and collapsed time panel), for estimating each view's shape."""
TAB_BAR_SHARE = 0.03
"""Share of the screen's height a view's tab bar takes."""
MAX_SIDE_BY_SIDE = 2
"""Prediction views shown side by side; more go into tabs."""


@dataclass(frozen=True)
class Contents:
    """What a recording holds, as far as the layout cares."""

    episodes: bool = False
    """Any episode (or result) slots."""
    frames: bool = False
    """Any episode with a time series."""
    plans: tuple[str, ...] = ()
    """Names of the result sub-trees (``world/plans/<name>``), in colour order."""
    predictions: tuple[str, ...] = ()
    """The names among :attr:`plans` that have a prediction in some slot."""
    runs: tuple[tuple[str, tuple[str, ...]], ...] = ()
    """``(run name, sample titles)`` per training run."""
    run_charts: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = ()
    """``(run name, its charts' (metric, label))`` where a run's charts are not the FCN's
    loss and MSE (a medirl run: validation μ and visitation MSE, whose samples are cost
    maps)."""


SAMPLE_HEIGHT_M = 11.4
"""Scene height a run's sample view must show: the window and a colour bar, no title."""


def eye_height(aspect: float, needed_height_m: float = NEEDED_HEIGHT_M) -> float:
    """Eye height (m) at which a top-down view of width/height ``aspect`` shows
    :data:`NEEDED_WIDTH_M` x ``needed_height_m`` of the scene."""
    return max(needed_height_m, NEEDED_WIDTH_M / max(aspect, 0.1)) / FOV_RATIO


def _aspect(width_share: float, height_share: float) -> float:
    """Expected width/height of a view taking these shares of the screen."""
    return SCREEN_ASPECT * width_share / max(height_share - TAB_BAR_SHARE, 0.05)


def _top_down(name: str, contents: list[str], aspect: float, *,
              needed_height_m: float = NEEDED_HEIGHT_M, centre_y_m: float = -0.2
              ) -> rrb.Spatial3DView:
    height = eye_height(aspect, needed_height_m)
    return rrb.Spatial3DView(
        origin="/", contents=contents, name=name,
        eye_controls=rrb.EyeControls3D(position=(0.0, centre_y_m, height),
                                       look_target=(0.0, centre_y_m, 0.0),
                                       eye_up=(0.0, 1.0, 0.0)),
        line_grid=rrb.LineGrid3D(visible=False))


def _inc(prefix: str, path: str) -> str:
    return f"+ {ent.join(prefix, path)}/**"


def _markers(prefix: str) -> list[str]:
    """What every metre view of an episode shows over its grid: scene and demonstration."""
    return [_inc(prefix, p) for p in ("world/scene", "world/demonstration", ent.TITLE)]


TOP_SHARE = 0.6
"""Share of the screen's height of the episodes' top row."""


def _prediction_kind(plan: str) -> str:
    """What a plan's prediction view shows: a learned cost map for a plan on one
    (:func:`hapdata.inspect.result.result_name` names it ``..._costmap...``), else the
    network's predicted path grid."""
    return "Cost map" if "costmap" in plan else "Prediction"


def _episode_views(c: Contents, prefix: str) -> rrb.Container:
    predictions = [p for p in c.plans if p in c.predictions]
    beside = predictions if len(predictions) <= MAX_SIDE_BY_SIDE else []
    columns = 1 + (len(beside) if beside else (1 if predictions else 0))
    text_share = 0.8 if c.plans else 1.0
    width = 1.0 / (columns + text_share)
    aspect = _aspect(width, TOP_SHARE)
    scene = _markers(prefix)
    paths = [_inc(prefix, f"{ent.PLANS}/{name}/path") for name in c.plans]
    main = _top_down("Scene and plans (m)", [
        _inc(prefix, ent.INPUT_GRID), _inc(prefix, ent.LABEL_GRID), *scene, *paths,
        _inc(prefix, ent.ROBOT), _inc(prefix, "world/frames")], aspect)
    trees = [_top_down(f"Tree: {name}", [
        _inc(prefix, ent.INPUT_GRID), *scene, _inc(prefix, f"{ent.PLANS}/{name}/tree"),
        _inc(prefix, f"{ent.PLANS}/{name}/path")], aspect) for name in c.plans]
    pixels = rrb.Spatial2DView(origin=ent.join(prefix, "grids"), name="Input grid (pixels)")
    pred_views = [_top_down(f"{_prediction_kind(name)}: {name} (scaled to its range)", [
        _inc(prefix, f"{ent.PLANS}/{name}/prediction"),
        _inc(prefix, f"{ent.PLANS}/{name}/legend"),
        _inc(prefix, f"{ent.PLANS}/{name}/path"), *scene], aspect) for name in predictions]
    top: list[rrb.Container | rrb.View] = [rrb.Tabs(main, *trees, pixels, name="Scene")]
    if beside:
        top.extend(pred_views)
    elif pred_views:
        top.append(rrb.Tabs(*pred_views, name="Predictions"))
    info = rrb.TextDocumentView(origin=ent.join(prefix, ent.EPISODE_INFO), name="Episode")
    if c.plans:
        top.append(rrb.Vertical(
            rrb.TextDocumentView(origin=ent.join(prefix, ent.COMPARISON),
                                 name="Plans vs demonstration"), info,
            row_shares=[1.3, 1.0]))
    else:
        top.append(info)
    shares = [1.0] * (len(top) - 1) + [text_share]

    left: list[rrb.View] = [rrb.StateTimelineView(
        origin=ent.join(prefix, ent.EPISODE_NAME), name="Episodes")]
    if c.frames:
        left += [rrb.TimeSeriesView(origin=ent.join(prefix, ent.DISTANCES),
                                    name="Distances (m)",
                                    plot_legend=rrb.PlotLegend(rrb.Corner2D.RightTop)),
                 rrb.TimeSeriesView(origin=ent.join(prefix, ent.SPEED), name="Speed (m/s)",
                                    plot_legend=rrb.PlotLegend(visible=False))]
    bottom: list[rrb.Container | rrb.View] = [
        rrb.Vertical(*left, row_shares=[0.65] + [1.0] * (len(left) - 1))]
    if c.plans:
        bottom.append(rrb.Tabs(
            rrb.Spatial2DView(origin=ent.join(prefix, ent.COST_CHART),
                              name="Best cost vs planning time"),
            _per_episode(c, prefix),
            *(rrb.TextDocumentView(origin=ent.stats_entity(prefix, name, "summary"),
                                   name=f"Stats: {name}") for name in c.plans),
            name="Stats"))
    return rrb.Vertical(rrb.Horizontal(*top, column_shares=shares),
                        rrb.Horizontal(*bottom),
                        row_shares=[TOP_SHARE, 1.0 - TOP_SHARE], name="Episodes")


PER_EPISODE: tuple[tuple[str, str], ...] = (
    ("mu_m", "μ to the demonstration (m)"), ("path_length_m", "Path length (m)"),
    ("min_person_distance_m", "Closest person (m)"), ("social_cost", "Social cost"),
    ("planning_time_s", "Planning time (s)"), ("iterations", "Iterations"))
"""The per-episode plots: one quantity (and unit) each."""


def _per_episode(c: Contents, prefix: str) -> rrb.Container:
    views = [rrb.TimeSeriesView(
        origin="/", contents=[f"+ {ent.stats_entity(prefix, name, key)}" for name in c.plans],
        name=title, plot_legend=rrb.PlotLegend(rrb.Corner2D.RightTop,
                                               visible=len(c.plans) > 1))
        for key, title in PER_EPISODE]
    return rrb.Grid(*views, grid_columns=3, name="Stats per episode")


def _run_view(prefix: str, run: str, samples: Sequence[str],
              charts: Sequence[tuple[str, str]] = CHARTS) -> rrb.Container:
    cost_map = tuple(charts) == MEDIRL_CHARTS  # (a medirl run: its samples are cost maps)

    def chart(metric: str, title: str) -> rrb.Tabs:
        return rrb.Tabs(
            rrb.Spatial2DView(origin=ent.run_entity(prefix, run, f"charts/{metric}"),
                              name=f"{title} per epoch"),
            rrb.TimeSeriesView(origin=ent.run_entity(prefix, run, metric),
                               name=f"{title} (interactive, timeline 'epoch')"))

    curves = rrb.Horizontal(
        *(chart(metric, label[:1].upper() + label[1:]) for metric, label in charts),
        rrb.TextDocumentView(origin=ent.run_entity(prefix, run, "summary"), name="Run"),
        column_shares=[*(1.0 for _ in charts), 0.8])
    if not samples:
        return rrb.Vertical(curves, name=f"Run {run}")
    n = len(samples)
    aspect = _aspect(1.0 / n, SAMPLES_SHARE / 2)
    inputs, predictions = [], []
    for k, title in enumerate(samples):
        base = ent.run_entity(prefix, run, f"samples/{k}")
        marks = [f"+ {base}/path/**", f"+ {base}/scene/**"]
        inputs.append(_top_down(f"Input: {title}", [f"+ {base}/input/**", *marks], aspect,
                                needed_height_m=SAMPLE_HEIGHT_M, centre_y_m=-0.3))
        predictions.append(_top_down(f"{'Cost map' if cost_map else 'Prediction'}: {title}",
                                     [f"+ {base}/prediction/**", *marks], aspect,
                                     needed_height_m=SAMPLE_HEIGHT_M, centre_y_m=-0.3))
    return rrb.Vertical(curves, rrb.Grid(*inputs, *predictions, grid_columns=n),
                        row_shares=[1.0 - SAMPLES_SHARE, SAMPLES_SHARE], name=f"Run {run}")


SAMPLES_SHARE = 0.6
"""Share of a run tab's height of its sample predictions."""


def default_blueprint(contents: Contents, *, prefix: str = "") -> rrb.Blueprint:
    """The layout described in the module docstring, for what ``contents`` says is there."""
    tabs: list[rrb.Container | rrb.View] = []
    if contents.episodes:
        tabs.append(_episode_views(contents, prefix))
    charts = dict(contents.run_charts)
    tabs.extend(_run_view(prefix, run, titles, charts.get(run, CHARTS))
                for run, titles in contents.runs)
    timeline = ent.TIME_TIMELINE if contents.episodes else ent.EPOCH_TIMELINE
    root: Sequence[rrb.Container | rrb.View] = tabs if len(tabs) == 1 else [rrb.Tabs(*tabs)]
    return rrb.Blueprint(*root, rrb.TimePanel(state="collapsed", timeline=timeline,
                                              play_state="paused"),
                         rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"), collapse_panels=False)
