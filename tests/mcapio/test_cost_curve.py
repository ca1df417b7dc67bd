"""The planner's cost curve is a time series outside hapdata: one ``/result/cost_curve``
message per improvement, logged at the result's stamp plus its planning time, which the
``mcap`` reader (decoded with rosbags' deserialiser) and Rerun's MCAP converter read as a
series; hapdata's reader gives back the same ``PlanStats``, and reads the results written
before (one 2 x N table at the stamp) as it did."""

from __future__ import annotations

import dataclasses
import itertools
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from hapdata.errors import EpisodeFormatError
from hapdata.mcapio import messages as msgs
from hapdata.mcapio import read_result, topics, write_result
from hapdata.mcapio.metadata import result_record
from hapdata.mcapio.writer import McapOut
from hapdata.results import PlanResult
from tests.mcapio.factories import assert_result_exact, random_result

TIMES_S = (0.0031, 0.0125, 0.25, 0.4999999999, 0.91)
COSTS = (12.5, 9.75, 9.0, 8.125, 8.0)


def _result(times: tuple[float, ...] = TIMES_S, costs: tuple[float, ...] = COSTS) -> PlanResult:
    base = random_result(3)
    stats = dataclasses.replace(base.stats, cost_curve_time_s=np.array(times),
                                cost_curve_cost=np.array(costs))
    return dataclasses.replace(base, stats=stats)


def _curve_messages(path: Path) -> list[tuple[int, int, list[float]]]:
    """``(log_time, sequence, data)`` of each ``/result/cost_curve`` message, in log-time
    order, read with the ``mcap`` reader and decoded by rosbags from the file's own schema
    name (the CDR a ROS 2 tool reads)."""
    out = []
    with path.open("rb") as f:
        for schema, _, message in make_reader(f).iter_messages(
                topics=[topics.RESULT_COST_CURVE], log_time_order=True):
            assert schema is not None
            assert schema.name == "std_msgs/msg/Float64MultiArray"
            assert schema.encoding == "ros2msg"
            decoded = msgs.deserialize(message.data, schema.name)  # rosbags
            assert message.publish_time == message.log_time
            out.append((message.log_time, message.sequence, decoded.data.tolist()))
    return out


def test_the_curve_is_one_message_per_improvement_at_its_planning_time(tmp_path: Path) -> None:
    result = _result()
    path = write_result(result, tmp_path / "r.mcap")
    stamp = result.metadata.stamp_ns
    got = _curve_messages(path)
    assert [log for log, _, _ in got] == [stamp + round(t * 1e9) for t in TIMES_S]
    assert [seq for _, seq, _ in got] == list(range(len(TIMES_S)))
    assert [data for _, _, data in got] == [[c, t] for c, t in zip(COSTS, TIMES_S, strict=True)]
    assert all(b > a for (a, _, _), (b, _, _) in itertools.pairwise(got))
    back = read_result(path)
    assert back.stats.cost_curve_time_s.tolist() == list(TIMES_S)  # exact, not from log time
    assert back.stats.cost_curve_cost.tolist() == list(COSTS)
    assert_result_exact(result, back)


def test_an_infinite_cost_and_an_empty_curve_round_trip(tmp_path: Path) -> None:
    inf = _result((0.0, 0.5), (math.inf, 3.0))
    path = write_result(inf, tmp_path / "inf.mcap")
    assert [log for log, _, _ in _curve_messages(path)] == [
        inf.metadata.stamp_ns, inf.metadata.stamp_ns + 500_000_000]
    assert read_result(path).stats.cost_curve_cost.tolist() == [math.inf, 3.0]
    empty = write_result(_result((), ()), tmp_path / "empty.mcap")
    assert _curve_messages(empty) == []
    assert len(read_result(empty).stats.cost_curve_time_s) == 0


def test_a_file_missing_curve_points_is_refused(tmp_path: Path) -> None:
    """The record says how many points there are, so a stripped file is caught."""
    result = dataclasses.replace(_result(), path=None, prediction=None)
    path = tmp_path / "short.mcap"
    with path.open("wb") as f:
        out = McapOut(f)
        out.metadata(topics.RESULT_RECORD, result_record(result))
        t0 = result.metadata.stamp_ns
        out.write(topics.RESULT_TREE, topics.MARKER,
                  msgs.line_list(result.tree.segments_xy_m, t0), t0)
        for t, c in list(zip(TIMES_S, COSTS, strict=True))[:2]:
            out.write(topics.RESULT_COST_CURVE, topics.FLOAT64_MULTI_ARRAY,
                      msgs.curve_point(c, t), t0)
        out.finish()
    with pytest.raises(EpisodeFormatError, match=r"/result/cost_curve: expected messages "
                                                 r"with sequence 0..4, found 2"):
        read_result(path, tree=False)


def _write_old_layout(result: PlanResult, path: Path) -> None:
    """A result as hapdata wrote it before the curve was a series (the writer of commit
    485224e, line for line): the record without ``cost_curve_points``, the curve as one
    2 x N ``Float64MultiArray`` at the stamp."""
    record = result_record(result)
    del record["cost_curve_points"]
    t0 = result.metadata.stamp_ns
    with path.open("wb") as f:
        out = McapOut(f)
        out.metadata(topics.RESULT_RECORD, record)
        if result.prediction is not None:
            out.write(topics.RESULT_PREDICTION, topics.IMAGE,
                      msgs.image_32fc1(result.prediction.values, t0), t0)
        if result.path is not None:
            out.write(topics.RESULT_PATH, topics.PATH, msgs.path_msg(result.path, t0), t0)
        out.write(topics.RESULT_TREE, topics.MARKER,
                  msgs.line_list(result.tree.segments_xy_m, t0), t0)
        s = result.stats
        out.write(topics.RESULT_COST_CURVE, topics.FLOAT64_MULTI_ARRAY,
                  msgs.float64_table([s.cost_curve_time_s, s.cost_curve_cost],
                                     topics.COST_CURVE_LABELS), t0)
        out.finish()


@pytest.mark.parametrize("seed", [0, 1, 2, 5])
def test_results_written_before_still_read(tmp_path: Path, seed: int) -> None:
    result = random_result(seed)
    path = tmp_path / "old.mcap"
    _write_old_layout(result, path)
    assert len(_curve_messages(path)) == 1
    assert_result_exact(result, read_result(path))


def test_rerun_reads_the_curve_as_a_series(tmp_path: Path) -> None:
    """``rerun mcap convert`` turns each point into a row of ``Scalars`` on the log-time
    timeline (before: one row of 2N numbers), read back with ``rerun.chunk.RrdReader``."""
    from tests.inspect.recording import Recording, rerun_exe

    result = _result()
    path = write_result(result, tmp_path / "r.mcap")
    rrd = tmp_path / "r.rrd"
    subprocess.run([rerun_exe(), "mcap", "convert", str(path), "-o", str(rrd)], check=True,
                   capture_output=True, timeout=60)
    rec = Recording(rrd)
    rows = sorted(rec.rows(topics.RESULT_COST_CURVE, "Scalars:scalars"),
                  key=lambda r: int(r["message_log_time"]))
    stamp = result.metadata.stamp_ns
    assert [int(r["message_log_time"]) for r in rows] == [stamp + round(t * 1e9)
                                                         for t in TIMES_S]
    assert [r["Scalars:scalars"] for r in rows] == [[c, t] for c, t in zip(COSTS, TIMES_S,
                                                                             strict=True)]



def test_mcap_ros2_support_decodes_the_curve(tmp_path: Path) -> None:
    """Foxglove's Python decoder (``mcap-ros2-support``) reads the same series, where it is
    installed (not a dependency of hapdata)."""
    decoder = pytest.importorskip("mcap_ros2.decoder")
    result = _result()
    path = write_result(result, tmp_path / "r.mcap")
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[decoder.DecoderFactory()])
        got = [(m.log_time, list(ros.data), ros.layout.dim[0].label)
               for _, _, m, ros in reader.iter_decoded_messages(
                   topics=[topics.RESULT_COST_CURVE])]
    stamp = result.metadata.stamp_ns
    assert got == [(stamp + round(t * 1e9), [c, t], "cost,time_s")
                   for c, t in zip(COSTS, TIMES_S, strict=True)]
