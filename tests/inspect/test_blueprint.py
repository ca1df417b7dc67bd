"""``default_blueprint``: the layout for what a recording holds, read back from the file."""

from __future__ import annotations

from pathlib import Path

import pytest
import rerun as rr
import rerun.blueprint as rrb

from hapdata.inspect import Contents, default_blueprint
from hapdata.inspect import entities as ent
from hapdata.inspect.blueprint import FOV_RATIO, NEEDED_HEIGHT_M, NEEDED_WIDTH_M, eye_height
from tests.inspect.recording import Recording, verify


def _written(tmp_path: Path, contents: Contents, prefix: str = "") -> Recording:
    blueprint = default_blueprint(contents, prefix=prefix)
    assert isinstance(blueprint, rrb.Blueprint)
    path = tmp_path / "bp.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(path)
    stream.send_blueprint(blueprint, make_active=True, make_default=True)
    stream.log(f"{prefix}/world/scene/goal", rr.Points3D([[0.0, 0.0, 0.0]]))
    stream.flush()
    stream.disconnect()
    verify(path)
    rec = Recording(path)
    assert len(rec.blueprints) == 1
    return rec


@pytest.mark.parametrize("contents", [
    Contents(),
    Contents(episodes=True),
    Contents(episodes=True, frames=True, plans=("rrtstar_length", "rrtstar_prediction_bias70"),
             predictions=("rrtstar_prediction_bias70",)),
    Contents(runs=(("run", ()),)),
    Contents(episodes=True, frames=True, plans=("a", "b", "c"), predictions=("a", "b", "c"),
             runs=(("r1", ("s0", "s1", "s2")), ("r2", ("s0",)))),
])
def test_blueprints_are_written(tmp_path: Path, contents: Contents) -> None:
    _written(tmp_path, contents, prefix="p")


def test_episode_views(tmp_path: Path) -> None:
    """The scene view shows the grid, the scene, the robot and every plan's path but no
    tree; the pixel tab is next to it (never behind the tab strip's overflow: the trees
    have a tab of their own, one view each); only results with a prediction get a
    prediction view; the per-episode charts have a tab of their own."""
    rec = _written(tmp_path, Contents(episodes=True, frames=True, slots=5,
                                      plans=("fcn", "length"), predictions=("fcn",)))
    views = rec.views
    main = views["Scene and plans (m)"]
    assert main["class"] == "3D"
    for part in ("/world/input/grid/**", "/world/scene/**", "/world/demonstration/**",
                 "/world/plans/fcn/path/**", "/world/plans/length/path/**", "/world/robot/**"):
        assert f"+ {part}" in main["contents"]
    assert not any("tree" in c or "prediction" in c for c in main["contents"])
    assert views["Pixels: input, label over it"]["origin"] == "/grids"
    assert "+ /world/plans/length/tree/**" in views["Tree: length"]["contents"]
    predictions = [n for n in views if n.startswith("Prediction")]
    assert predictions == ["Prediction: fcn"]
    assert "+ /world/plans/fcn/legend/**" in views[predictions[0]]["contents"]
    # Looking straight down, high enough for the window, its title and its colour bar.
    eye = main["EyeControls3D:position"][0]
    assert eye[2] * FOV_RATIO >= NEEDED_HEIGHT_M - 1e-6
    # Charts (pictures) in front, the interactive series behind them; no time series of
    # the per-episode values (one static chart for the whole recording).
    assert views["Distances and speed"]["origin"] == "/info/series"
    assert views["Distances (m)"]["origin"] == "/timeseries/distance"
    assert views["Speed (m/s)"]["origin"] == "/timeseries/speed_m_s"
    per_episode = views["Per episode: every approach (episode on the x axis)"]
    assert (per_episode["class"], per_episode["origin"]) == ("2D", "/info/per_episode")
    assert views["Episodes"]["origin"] == "/info/episodes"
    assert not any(v["class"] == "TimeSeries" and "/stats/" in str(v["contents"])
                   for v in views.values())
    assert views["Best cost vs planning time"]["origin"] == "/info/cost_curves"
    assert views["Plans vs demonstration"]["origin"] == "/info/plans"
    assert views["Planners"]["origin"] == "/info/plan_details"
    # Five episodes: opens on the `episode` timeline (a step per episode), paused.
    assert rec.time_panel.get("TimePanelBlueprint:timeline") == ["episode"]
    states = rrb.components
    assert rec.time_panel["TimePanelBlueprint:play_state"] == [states.PlayState.Paused.value]
    assert rec.time_panel["TimePanelBlueprint:state"] == [states.PanelState.Collapsed.value]


def test_one_episode_opens_on_its_clock(tmp_path: Path) -> None:
    rec = _written(tmp_path, Contents(episodes=True, frames=True, slots=1))
    assert rec.time_panel.get("TimePanelBlueprint:timeline") == ["time"]
    assert "Per episode: every approach (episode on the x axis)" not in rec.views


@pytest.mark.parametrize("opening", ["scene", "pixels", "per-episode", "trees", "run"])
def test_openings(tmp_path: Path, opening: str) -> None:
    """``--open``: every choice makes a layout (the CLI's list is the blueprint's)."""
    from hapdata.cli import inspect as cli
    from hapdata.inspect.blueprint import OPENINGS

    assert opening in OPENINGS
    assert set(OPENINGS) == set(cli.OPENINGS)
    blueprint = default_blueprint(Contents(episodes=True, frames=True, slots=2,
                                           plans=("a",), runs=(("r", ()),)), opening=opening)
    assert isinstance(blueprint, rrb.Blueprint)
    with pytest.raises(ValueError, match="opening"):
        default_blueprint(Contents(episodes=True), opening="nowhere")


def test_run_views(tmp_path: Path) -> None:
    """A run's curves are charts (readable on any timeline) with the interactive plots
    behind them; its samples are named by episode and MSE."""
    rec = _written(tmp_path, Contents(episodes=True, runs=(("r", ("ep7 (MSE 0.0100)",)),)))
    views = rec.views
    assert views["Loss per epoch"]["origin"] == "/runs/r/charts/loss"
    assert views["MSE per epoch"]["origin"] == "/runs/r/charts/mse"
    assert views["Loss (interactive, timeline 'epoch')"]["class"] == "TimeSeries"
    assert "Input: ep7 (MSE 0.0100)" in views
    assert "+ /runs/r/samples/0/prediction/**" in \
        views["Prediction: ep7 (MSE 0.0100)"]["contents"]


def test_cost_map_views(tmp_path: Path) -> None:
    """A plan on a learned cost map and a medirl run's samples are named cost maps; the run's
    charts are its own (validation μ, visitation MSE), not a loss that means nothing."""
    from hapdata.inspect.run import MEDIRL_CHARTS

    rec = _written(tmp_path, Contents(
        episodes=True, plans=("rrtstar_costmap_bias50", "fcn"),
        predictions=("rrtstar_costmap_bias50", "fcn"),
        runs=(("m", ("ep7 (cost 1.20 on the path)",)),), run_charts=(("m", MEDIRL_CHARTS),)))
    views = rec.views
    assert "Cost map: rrtstar_costmap_bias50" in views
    assert "Prediction: fcn" in views
    assert "Cost map: ep7 (cost 1.20 on the path)" in views
    assert views["Validation μ to the demonstration (m) per epoch"]["origin"] == \
        "/runs/m/charts/mu_m"
    assert views["Visitation MSE per epoch"]["origin"] == "/runs/m/charts/mse"
    assert "Loss per epoch" not in views


def test_a_run_selected_by_mu_has_three_charts_and_predictions(tmp_path: Path) -> None:
    from hapdata.inspect.run import CHARTS, MU_CHART

    rec = _written(tmp_path, Contents(episodes=True, runs=(("r", ("ep7 (MSE 0.0100)",)),),
                                      run_charts=(("r", (*CHARTS, MU_CHART)),)))
    views = rec.views
    assert views["Loss per epoch"]["origin"] == "/runs/r/charts/loss"
    assert views["Validation μ to the demonstration (m) per epoch"]["origin"] == \
        "/runs/r/charts/mu_m"
    assert "Prediction: ep7 (MSE 0.0100)" in views  # a path predictor's, not a cost map


@pytest.mark.parametrize("aspect", [0.4, 0.8, 1.0, 2.0])
def test_eye_height_fits_the_window(aspect: float) -> None:
    """A narrower view gets a higher eye: the 10 m window is never cropped sideways."""
    h = eye_height(aspect)
    assert h * FOV_RATIO >= NEEDED_HEIGHT_M - 1e-9
    assert h * FOV_RATIO * aspect >= NEEDED_WIDTH_M - 1e-9
