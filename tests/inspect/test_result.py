"""``log_result``: a planning result written to an ``.rrd`` and read back."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from hapdata.inspect import Logged, Placement, log_result, result_name
from hapdata.inspect import entities as ent
from hapdata.inspect.result import cost_steps
from hapdata.mcapio import read_result, write_result
from hapdata.results import PlanResult
from tests.episodes import GOAL
from tests.inspect.factories import make_result
from tests.inspect.recording import Recording, verify


def _log(tmp_path: Path, result: PlanResult, *, at: Placement | None = None,
         name: str | None = None) -> tuple[Recording, Logged]:
    path = tmp_path / "res.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(path)
    logged = log_result(result, stream, at=at, name=name)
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
    # The prediction: float32 values, placed like the input grid, colour-mapped.
    pred = f"{base}/prediction"
    [fmt] = rec.one(pred, "GridMap:format")
    assert (fmt["width"], fmt["height"]) == (200, 200)
    values = np.frombuffer(bytes(rec.one(pred, "GridMap:data")[0]), np.float32)
    assert result.prediction is not None
    np.testing.assert_array_equal(values.reshape(200, 200), result.prediction.values)
    np.testing.assert_allclose(rec.one(pred, "GridMap:translation")[0][:2], [-5.0, -5.0])
    assert rec.one(pred, "GridMap:colormap") is not None
    # Stats: text, scalars at the slot, the cost curve as steps (the inf start left out).
    stats = "/stats/rrtstar_prediction_bias70"
    text = rec.one(f"{stats}/summary", "TextDocument:text")[0]
    assert "1,234" in text
    assert "rrtstar_prediction_bias70" in text
    row = rec.rows(f"{stats}/final_cost", "Scalars:scalars")[0]
    assert (row["episode"], row["frame"], row["time"]) == (2, 30, 5_000_000_000)
    assert row["Scalars:scalars"] == [4.5]
    curve = rec.one(f"{stats}/cost_curve", "BarChart:values")
    abscissa = rec.one(f"{stats}/cost_curve", "BarChart:abscissa")
    assert len(curve) == len(abscissa) == 1
    assert logged.counts == {"tree_segments": 25, "path_points": 9, "prediction": 1}
    assert logged.next == Placement(2, 30, 5_000_000_000)


def test_cost_steps() -> None:
    left, width, cost = cost_steps(make_result().stats)
    np.testing.assert_allclose(left, [0.01, 0.05, 0.2])
    np.testing.assert_allclose(width, [0.04, 0.15, 0.1])
    np.testing.assert_allclose(cost, [6.0, 5.0, 4.5])


def test_failed_result_without_prediction(tmp_path: Path) -> None:
    result = make_result(success=False, prediction=False, segments=0, cost="length", bias=0.0)
    rec, logged = _log(tmp_path, result, name="my plan")
    base = "/world/plans/my_plan"
    assert f"{base}/path" not in rec.entities
    assert f"{base}/prediction" not in rec.entities
    assert rec.one(f"{base}/tree", "LineStrips3D:strips") == []
    assert math.isnan(rec.one("/stats/my_plan/final_cost", "Scalars:scalars")[0])
    assert "**no**" in rec.one("/stats/my_plan/summary", "TextDocument:text")[0]
    assert logged.counts["tree_segments"] == 0


@pytest.mark.parametrize(("cost", "bias", "name"), [("length", 0.0, "rrtstar_length"),
                                                     ("social", 0.5, "rrtstar_social_bias50")])
def test_result_names(cost: str, bias: float, name: str) -> None:
    assert result_name(make_result(cost=cost, bias=bias)) == name
