"""A result lies on its episode's timeline: read back from the MCAP, every message of a
result is logged and stamped at the episode's first stamp (docs/episode-format.md)."""

from __future__ import annotations

from pathlib import Path

from mcap.reader import make_reader

from hapdata.mcapio import messages as msgs
from hapdata.mcapio import read_result, topics, write_episode
from hapdata.plan.batch import make_options, plan_episode
from tests.episodes import FRAME_NS, T0_NS, make_episode


def _log_and_header_stamps(path: Path, *, curve: bool = True) -> tuple[list[int], list[int]]:
    """Log times of every message (``curve=False``: but the cost curve's), and every header
    stamp inside them (nested poses too)."""
    logs, headers = [], []
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert schema is not None
            if not curve and channel.topic == topics.RESULT_COST_CURVE:
                continue
            logs.append(message.log_time)
            decoded = msgs.deserialize(message.data, schema.name)
            if hasattr(decoded, "header"):
                headers.append(msgs.stamp_of(decoded.header.stamp))
            headers.extend(msgs.stamp_of(pose.header.stamp)
                           for pose in getattr(decoded, "poses", []) if hasattr(pose, "header"))
    return logs, headers


def test_a_result_is_stamped_at_its_episodes_first_stamp(tmp_path: Path) -> None:
    episode = write_episode(make_episode("ep-a", frames=5), tmp_path / "ep-a.mcap")
    planned = plan_episode(episode, make_options(tmp_path / "res", cost="social",
                                                 iterations=800))
    logs, headers = _log_and_header_stamps(planned.result_file, curve=False)
    assert len(logs) == 3  # path, its points, tree (no model: no prediction)
    assert set(logs) == {T0_NS}
    assert headers
    assert set(headers) == {T0_NS}  # the path's header and each of its poses, the tree's
    result = read_result(planned.result_file)
    assert result.metadata.stamp_ns == T0_NS
    # the cost curve's points: at the stamp plus their planning time (tests/mcapio)
    curve_logs = sorted(set(_log_and_header_stamps(planned.result_file)[0]) - {T0_NS})
    assert curve_logs == sorted({T0_NS + round(t * 1e9)
                                 for t in result.stats.cost_curve_time_s if t > 0})
    assert curve_logs
    assert max(curve_logs) <= T0_NS + round(result.stats.planning_time_s * 1e9)
    assert result.path is not None
    assert set(result.path.stamps_ns.tolist()) == {T0_NS}

    # Together, the episode and its result span the episode's own time (the curve: the
    # plan's few milliseconds after its first stamp).
    episode_logs, _ = _log_and_header_stamps(episode)
    assert (min(episode_logs), max(episode_logs)) == (T0_NS, T0_NS + 4 * FRAME_NS)
    assert min(episode_logs + logs) == T0_NS
    assert max(episode_logs + logs) == T0_NS + 4 * FRAME_NS


def test_a_grid_only_episodes_results_are_at_zero(tmp_path: Path) -> None:
    """A grid-only episode (imported image pairs) has no time: its messages and its
    results are at 0."""
    episode = write_episode(make_episode("img", scene=False), tmp_path / "img.mcap")
    planned = plan_episode(episode, make_options(tmp_path / "res", iterations=300))
    logs, _ = _log_and_header_stamps(planned.result_file, curve=False)
    assert set(logs) == {0}  # (the cost curve's points at their planning time, from 0)
    episode_logs, _ = _log_and_header_stamps(episode)
    assert set(episode_logs) == {0}
