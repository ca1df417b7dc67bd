"""``log_result``: a planning result written to an ``.rrd`` and read back."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from hapdata.episode import Episode
from hapdata.eval import measure_result
from hapdata.inspect import Logged, Placement, log_result, result_name
from hapdata.inspect import entities as ent
from hapdata.inspect.palette import plan_color, prediction_rgba, prediction_scale
from hapdata.inspect.result import cost_steps
from hapdata.mcapio import read_result, write_result
from hapdata.results import PlanResult, PredictionGrid
from tests.episodes import GOAL, make_episode
from tests.inspect.factories import make_result
from tests.inspect.recording import Recording, verify


def _log(tmp_path: Path, result: PlanResult, *, at: Placement | None = None,
         name: str | None = None, episode: Episode | None = None
         ) -> tuple[Recording, Logged]:
    path = tmp_path / "res.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(path)
    logged = log_result(result, stream, at=at, name=name, episode=episode,
                        color=plan_color(1))
    stream.flush()
    stream.disconnect()
    verify(path)
    return Recording(path), logged


def test_result_in_metres(tmp_path: Path) -> None:
    result = read_result(write_result(make_result(), tmp_path / "r.mcap"))
    assert result_name(result) == "rrtstar_prediction_bias70"
    rec, logged = _log(tmp_path, result, at=Placement(2, 30, 5_000_000_000))
    base = "/world/plans/rrtstar_prediction_bias70"
    tree = rec.one(f"{base}/tree", "LineStrips3D:strips")
    assert len(tree) == 25
    assert all(len(edge) == 2 for edge in tree)
    np.testing.assert_allclose(np.array(tree[3])[:, :2], [[0.3, 0.0], [0.3, 0.5]], atol=1e-6)
    path = rec.one(f"{base}/path", "LineStrips3D:strips")
    assert len(path) == 1
    assert len(path[0]) == 9
    np.testing.assert_allclose(np.array(path[0])[-1, :2], [GOAL.x_m, GOAL.y_m], atol=1e-6)
    assert rec.one(f"{base}/path", "LineStrips3D:colors") == [
        int.from_bytes(bytes([*plan_color(1), 255]), "big")]
    # The tree: hairlines (negative radii are UI points).
    assert rec.one(f"{base}/tree", "LineStrips3D:radii")[0] < 0
    # The prediction: grey levels scaled to its range, placed like the input grid, opaque.
    pred = f"{base}/prediction"
    [fmt] = rec.one(pred, "GridMap:format")
    assert (fmt["width"], fmt["height"]) == (200, 200)
    rgba = np.frombuffer(bytes(rec.one(pred, "GridMap:data")[0]), np.uint8)
    assert result.prediction is not None
    scale = prediction_scale(result.prediction.values)
    np.testing.assert_array_equal(rgba.reshape(200, 200, 4),
                                  prediction_rgba(result.prediction.values, scale))
    np.testing.assert_allclose(rec.one(pred, "GridMap:translation")[0][:2], [-5.0, -5.0])
    # Its colour bar, under the window.
    legend = rec.one(f"{base}/legend", "GridMap:translation")[0]
    assert legend[1] < -5.0
    # Stats: text at the slot, no time series (the per-episode charts draw the values once
    # for the whole recording); without the episode, no μ.
    stats = "/stats/rrtstar_prediction_bias70"
    row = rec.rows(f"{stats}/summary", "TextDocument:text")[0]
    assert (row["episode"], row["frame"], row["time"]) == (2, 30, 5_000_000_000)
    text = row["TextDocument:text"][0]
    assert "1,234" in text
    assert "rrtstar_prediction_bias70" in text
    assert not any(rec.has(e, "Scalars:scalars") for e in rec.entities)
    assert logged.metrics["final_cost"] == 4.5
    assert math.isnan(logged.metrics["mu_m"])
    assert logged.counts == {"tree_segments": 25, "path_points": 9, "prediction": 1}
    assert logged.next == Placement(2, 30, 5_000_000_000)


def test_metrics_with_the_episode(tmp_path: Path) -> None:
    """Given its episode, a result's stats carry eval's μ and social metrics."""
    episode = make_episode()
    result = make_result()
    rec, logged = _log(tmp_path, result, episode=episode)
    expected = measure_result(result, episode).values
    stats = "/stats/rrtstar_prediction_bias70"
    for key in ("mu_m", "min_person_distance_m", "personal_share", "social_cost"):
        assert math.isfinite(expected[key])
        assert logged.metrics[key] == pytest.approx(expected[key])
    text = rec.one(f"{stats}/summary", "TextDocument:text")[0]
    assert f"{expected['mu_m']:.3f} m" in text


def test_prediction_scaled_to_its_range() -> None:
    """A weak prediction (the path at 0.02, one blob at 0.8) is drawn white at its 99th
    percentile, so its path is not black; an empty one stays black."""
    values = np.zeros((200, 200), np.float32)
    values[100, :] = 0.02   # 200 cells: 0.5 % of the grid
    values[50, 50] = 0.8
    scale = prediction_scale(values)
    assert scale == pytest.approx(0.02)
    rgba = prediction_rgba(values, scale)
    assert tuple(rgba[100, 10, :3]) == (255, 255, 255)
    assert tuple(rgba[0, 0, :3]) == (0, 0, 0)
    assert prediction_scale(np.zeros((4, 4))) == 1.0
    assert prediction_scale(PredictionGrid(values).values) == pytest.approx(0.02)


def test_cost_steps() -> None:
    stats = make_result().stats
    t, cost = cost_steps(stats.cost_curve_time_s, stats.cost_curve_cost)
    np.testing.assert_allclose(t, [0.01, 0.05, 0.2])
    np.testing.assert_allclose(cost, [6.0, 5.0, 4.5])


def test_failed_result_without_prediction(tmp_path: Path) -> None:
    result = make_result(success=False, prediction=False, segments=0, cost="length", bias=0.0)
    rec, logged = _log(tmp_path, result, name="my plan")
    base = "/world/plans/my_plan"
    assert f"{base}/path" not in rec.entities
    assert f"{base}/prediction" not in rec.entities
    assert rec.one(f"{base}/tree", "LineStrips3D:strips") == []
    assert math.isinf(logged.metrics["final_cost"])
    assert "**no**" in rec.one("/stats/my_plan/summary", "TextDocument:text")[0]
    assert logged.counts["tree_segments"] == 0


@pytest.mark.parametrize(("cost", "bias", "name"), [("length", 0.0, "rrtstar_length"),
                                                     ("social", 0.5, "rrtstar_social_bias50")])
def test_result_names(cost: str, bias: float, name: str) -> None:
    assert result_name(make_result(cost=cost, bias=bias)) == name
