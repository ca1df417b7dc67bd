"""The default layout of a hapdata recording: :func:`default_blueprint`.

What it must answer without a click (issues 14 and 31): where are the people and which way
do they face, where is the goal, where is the robot and where did the demonstrator drive,
where did each approach go, how far apart are they. Episodes and results, top row: the
scene view (input grid, people, goal, the robot, demonstration and every plan in its
colour; the pixel view in a tab behind it), a prediction view for up to two results that
have one (with its colour bar; all of them in a tab of their own when there are more), and
the episode's info. Bottom row: the episode's distances and speed (a chart; the interactive
plots in tabs behind it), the plans against the demonstration (a table, a row per approach
named beside its colour; the planners' details behind it), and every result's best cost
against its planning time (one chart). Tabs beside: the per-episode charts of the whole
recording, the trees (one view per approach), the predictions. Training runs: one tab
each, the loss and MSE charts (readable on any timeline; the interactive plots on ``epoch``
are in tabs behind them) and the run's summary above its sample predictions.

All metre views look straight down on the scene frame (+x right, +y up); the eye height is
set for the view's expected shape (:func:`eye_height`), so the 10 m window, its title above
and the colour bar below fit. The time panel starts collapsed, paused on the first episode.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import rerun.blueprint as rrb

from hapdata.inspect import entities as ent
from hapdata.inspect.compat import eye_controls, time_panel
from hapdata.inspect.run import CHARTS, MEDIRL_CHARTS

FOV_RATIO = 1.04
"""Height of the scene seen by a top-down view, per metre of eye height (Rerun 0.41's
default field of view, measured in the web viewer: 13.5 m seen from 13 m)."""
NEEDED_HEIGHT_M = 13.0
"""Scene height a metre view must show: the 10 m window, its title (0.65 m above) and its
colour bar (1.25 m below), with a margin."""
NEEDED_WIDTH_M = 10.8
"""Scene width a metre view must show: the 10 m window and a margin."""
SCREEN_ASPECT = 1600 / 860
"""Width over height of the area the views share (a 1600 x 1000 browser window less the
viewer's top bar and collapsed time panel), for estimating each view's shape."""
TAB_BAR_SHARE = 0.03
"""Share of the screen's height a view's tab bar takes."""
MAX_SIDE_BY_SIDE = 2
"""Prediction views shown beside the scene; with more, all of them in a tab of their own."""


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
    slots: int = 0
    """Episode slots in the recording (several: the layout opens on the ``episode``
    timeline)."""
    trees: bool = True
    """Whether the results' trees are logged (``hapdata inspect --no-trees``: no Trees
    tab)."""
    run_charts: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = ()
    """``(run name, its charts' (metric, label))`` where a run's charts are not the FCN's
    loss and MSE (a medirl run: validation μ and visitation MSE, whose samples are cost
    maps)."""


SAMPLE_HEIGHT_M = 12.2
"""Scene height a run's sample view must show: the window and a colour bar, no title."""


def eye_height(aspect: float, needed_height_m: float = NEEDED_HEIGHT_M) -> float:
    """Eye height (m) at which a top-down view of width/height ``aspect`` shows
    :data:`NEEDED_WIDTH_M` x ``needed_height_m`` of the scene."""
    return max(needed_height_m, NEEDED_WIDTH_M / max(aspect, 0.1)) / FOV_RATIO


def _aspect(width_share: float, height_share: float) -> float:
    """Expected width/height of a view taking these shares of the screen."""
    return SCREEN_ASPECT * width_share / max(height_share - TAB_BAR_SHARE, 0.05)


def _top_down(name: str, contents: list[str], aspect: float, *,
              needed_height_m: float = NEEDED_HEIGHT_M, centre_y_m: float = -0.3
              ) -> rrb.Spatial3DView:
    height = eye_height(aspect, needed_height_m)
    return rrb.Spatial3DView(
        origin="/", contents=contents, name=name,
        eye_controls=eye_controls(position=(0.0, centre_y_m, height),
                                  look_target=(0.0, centre_y_m, 0.0), eye_up=(0.0, 1.0, 0.0)),
        line_grid=rrb.LineGrid3D(visible=False))


def _inc(prefix: str, path: str) -> str:
    return f"+ {ent.join(prefix, path)}/**"


def _markers(prefix: str) -> list[str]:
    """What every metre view of an episode shows over its grid: scene and demonstration."""
    return [_inc(prefix, p) for p in ("world/scene", "world/demonstration", ent.TITLE)]


TOP_SHARE = 0.6
"""Share of the screen's height of the episodes' top row."""
BOTTOM_WIDTHS = (0.34, 0.42, 0.24)
"""Shares of the bottom row's width: the time series, the plan table, the cost chart."""


def _prediction_kind(plan: str) -> str:
    """What a plan's prediction view shows: a learned cost map for a plan on one
    (:func:`hapdata.inspect.result.result_name` names it ``..._costmap...``), else the
    network's predicted path grid."""
    return "Cost map" if "costmap" in plan else "Prediction"


OPENINGS = ("scene", "pixels", "per-episode", "trees", "predictions", "run")
"""What the layout can open on (``hapdata inspect --open``): the scene view (the default),
the pixel tab, the per-episode charts, the trees, the predictions (with more than two), the
first training run."""


def _episode_views(c: Contents, prefix: str, opening: str = "scene") -> rrb.Container:
    predictions = [p for p in c.plans if p in c.predictions]
    beside = predictions[:MAX_SIDE_BY_SIDE]
    columns = 1 + len(beside)
    text_share = 0.8
    width = 1.0 / (columns + text_share)
    aspect = _aspect(width, TOP_SHARE)
    scene = _markers(prefix)
    paths = [_inc(prefix, f"{ent.PLANS}/{name}/path") for name in c.plans]
    main = _top_down("Scene and plans (m)", [
        _inc(prefix, ent.INPUT_GRID), _inc(prefix, ent.LABEL_GRID), *scene, *paths,
        _inc(prefix, ent.ROBOT), _inc(prefix, "world/frames")], aspect)
    pixels = rrb.Spatial2DView(origin=ent.join(prefix, "grids"),
                               name="Pixels: input, label over it")
    top: list[rrb.Container | rrb.View] = [
        rrb.Tabs(main, pixels, name="Scene", active_tab=1 if opening == "pixels" else 0)]
    top.extend(_prediction_view(prefix, name, aspect) for name in beside)
    top.append(rrb.TextDocumentView(origin=ent.join(prefix, ent.EPISODE_INFO),
                                    name="Episode"))
    shares = [1.0] * (len(top) - 1) + [text_share]

    # The bottom row: the pictures that need width (the table: 8 columns of numbers) get
    # it, each at about its own size in a 1600-pixel window, so their text stays readable.
    bottom: list[rrb.Container | rrb.View] = []
    widths: list[float] = []
    if c.frames:
        bottom.append(rrb.Tabs(
            rrb.Spatial2DView(origin=ent.join(prefix, ent.SERIES_CHART),
                              name="Distances and speed"),
            # (short names: the three tabs fit the view's tab strip, no overflow arrow)
            rrb.TimeSeriesView(origin=ent.join(prefix, ent.DISTANCES), name="Distances (m)",
                               plot_legend=rrb.PlotLegend(rrb.Corner2D.LeftTop)),
            rrb.TimeSeriesView(origin=ent.join(prefix, ent.SPEED), name="Speed (m/s)",
                               plot_legend=rrb.PlotLegend(visible=False)),
            name="Time series"))
        widths.append(BOTTOM_WIDTHS[0])
    if c.plans:
        bottom.append(rrb.Tabs(
            rrb.Spatial2DView(origin=ent.join(prefix, ent.COMPARISON),
                              name="Plans vs demonstration"),
            rrb.TextDocumentView(origin=ent.join(prefix, ent.PLAN_DETAILS), name="Planners"),
            name="Plans"))
        bottom.append(rrb.Spatial2DView(origin=ent.join(prefix, ent.COST_CHART),
                                        name="Best cost vs planning time"))
        widths += list(BOTTOM_WIDTHS[1:])
    if not bottom:
        return rrb.Vertical(rrb.Horizontal(*top, column_shares=shares), name="Episodes")
    return rrb.Vertical(rrb.Horizontal(*top, column_shares=shares),
                        rrb.Horizontal(*bottom, column_shares=widths),
                        row_shares=[TOP_SHARE, 1.0 - TOP_SHARE], name="Episodes")


def _prediction_view(prefix: str, name: str, aspect: float) -> rrb.Spatial3DView:
    return _top_down(f"{_prediction_kind(name)}: {name}", [
        _inc(prefix, f"{ent.PLANS}/{name}/prediction"),
        _inc(prefix, f"{ent.PLANS}/{name}/legend"),
        _inc(prefix, f"{ent.PLANS}/{name}/path"), *_markers(prefix)], aspect)


GRID_COLUMNS = 4
"""Columns of the tabs that show one view per approach (trees, predictions)."""


def _per_approach(names: Sequence[str], tab: str,
                  view: Callable[[str, float], rrb.View]) -> rrb.Container:
    """A tab of one view per approach, in a grid (every name shown whole)."""
    columns = min(len(names), GRID_COLUMNS)
    rows = -(-len(names) // columns)
    aspect = _aspect(1.0 / columns, 1.0 / rows)
    return rrb.Grid(*(view(name, aspect) for name in names), grid_columns=columns, name=tab)


def _tree_view(prefix: str) -> Callable[[str, float], rrb.View]:
    def view(name: str, aspect: float) -> rrb.View:
        return _top_down(f"Tree: {name}", [
            _inc(prefix, ent.INPUT_GRID), *_markers(prefix),
            _inc(prefix, f"{ent.PLANS}/{name}/tree"), _inc(prefix, f"{ent.PLANS}/{name}/path")],
            aspect)
    return view


def _overview(c: Contents, prefix: str) -> rrb.Container:
    """The whole recording: the per-episode charts beside the list of episodes."""
    listing = rrb.TextDocumentView(origin=ent.join(prefix, ent.EPISODE_LIST), name="Episodes")
    if not c.plans:
        return rrb.Horizontal(listing, name="Per episode")
    chart = rrb.Spatial2DView(origin=ent.join(prefix, ent.PER_EPISODE),
                              name="Per episode: every approach (episode on the x axis)")
    return rrb.Horizontal(chart, listing, column_shares=[3.0, 1.0], name="Per episode")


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
                                needed_height_m=SAMPLE_HEIGHT_M, centre_y_m=-0.65))
        predictions.append(_top_down(f"{'Cost map' if cost_map else 'Prediction'}: {title}",
                                     [f"+ {base}/prediction/**", *marks], aspect,
                                     needed_height_m=SAMPLE_HEIGHT_M, centre_y_m=-0.65))
    return rrb.Vertical(curves, rrb.Grid(*inputs, *predictions, grid_columns=n),
                        row_shares=[1.0 - SAMPLES_SHARE, SAMPLES_SHARE], name=f"Run {run}")


SAMPLES_SHARE = 0.6
"""Share of a run tab's height of its sample predictions."""


def default_blueprint(contents: Contents, *, prefix: str = "", opening: str = "scene"
                      ) -> rrb.Blueprint:
    """The layout described in the module docstring, for what ``contents`` says is there,
    open on ``opening`` (one of :data:`OPENINGS`; what the recording lacks opens the first
    tab)."""
    if opening not in OPENINGS:
        raise ValueError(f"opening: expected one of {', '.join(OPENINGS)}, got {opening!r}")
    tabs: list[rrb.Container | rrb.View] = []
    names: list[str] = []
    if contents.episodes:
        tabs.append(_episode_views(contents, prefix, opening))
        names += ["scene"]
        if contents.plans or contents.slots > 1:
            tabs.append(_overview(contents, prefix))
            names.append("per-episode")
        if contents.plans and contents.trees:
            tabs.append(_per_approach(contents.plans, "Trees", _tree_view(prefix)))
            names.append("trees")
        predictions = [p for p in contents.plans if p in contents.predictions]
        if len(predictions) > MAX_SIDE_BY_SIDE:
            tabs.append(_per_approach(predictions, "Predictions",
                                      lambda name, aspect: _prediction_view(prefix, name,
                                                                            aspect)))
            names.append("predictions")
    charts = dict(contents.run_charts)
    tabs.extend(_run_view(prefix, run, titles, charts.get(run, CHARTS))
                for run, titles in contents.runs)
    names += ["run"] * len(contents.runs)
    wanted = "scene" if opening == "pixels" else opening
    active = names.index(wanted) if wanted in names else 0
    # Several episodes open on `episode`: one step per episode (the arrow keys, a click on
    # the ruler), each shown alone; one episode on its own clock.
    timeline = (ent.EPISODE_TIMELINE if contents.slots > 1 else ent.TIME_TIMELINE) \
        if contents.episodes else ent.EPOCH_TIMELINE
    root: Sequence[rrb.Container | rrb.View] = (
        tabs if len(tabs) == 1 else [rrb.Tabs(*tabs, active_tab=active if tabs else None)])
    return rrb.Blueprint(*root, time_panel(state="collapsed", timeline=timeline,
                                           play_state="paused"),
                         rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"), collapse_panels=False)
