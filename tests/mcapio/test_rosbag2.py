"""ROS 2 conventions, checked with rosbags' rosbag2 reader on hapdata's own .mcap files: every
channel offers its QoS as rosbag2 records it (``/tf_static`` latched), every message reads."""

from __future__ import annotations

from pathlib import Path

from mcap.reader import make_reader
from rosbags.interfaces import (
    ConnectionExtRosbag2,
    Qos,
    QosDurability,
    QosHistory,
    QosReliability,
)
from rosbags.rosbag2 import Reader

from hapdata.mcapio import messages as msgs
from hapdata.mcapio import topics as t
from hapdata.mcapio import write_episode, write_result
from hapdata.mcapio.qos import QOS_KEY, TYPE_HASH_KEY
from tests.episodes import make_episode
from tests.mcapio.factories import random_result

PER_FRAME = {*t.FRAME_TOPICS, t.FRAME_PEOPLE_POINTS}


def _read(path: Path) -> dict[str, tuple[str, list[Qos], int]]:
    """topic -> (type, its offered QoS profiles, messages read and deserialised)."""
    out: dict[str, tuple[str, list[Qos], int]] = {}
    with Reader(path) as reader:
        counts = dict.fromkeys((c.topic for c in reader.connections), 0)
        for connection, _, raw in reader.messages():
            msgs.deserialize(raw, connection.msgtype)
            counts[connection.topic] += 1
        for c in reader.connections:
            assert isinstance(c.ext, ConnectionExtRosbag2)
            out[c.topic] = (c.msgtype, list(c.ext.offered_qos_profiles), counts[c.topic])
    return out


def test_episode_channels_offer_qos_as_rosbag2_records_it(tmp_path: Path) -> None:
    path = write_episode(make_episode("ep-a", frames=4), tmp_path / "ep.mcap")
    found = _read(path)
    assert set(found) == set(t.EPISODE_TOPICS)
    for topic, (msgtype, profiles, count) in found.items():
        assert msgtype == t.EPISODE_TOPICS[topic]
        assert count == (4 if topic in {*PER_FRAME, t.TF} else 1), topic
        assert len(profiles) == 1, topic
        qos = profiles[0]
        assert qos.history == QosHistory.KEEP_LAST
        assert qos.reliability == QosReliability.RELIABLE
        latched = topic not in {*PER_FRAME, t.TF}
        assert qos.durability == (QosDurability.TRANSIENT_LOCAL if latched
                                  else QosDurability.VOLATILE), topic
    tf_static = found[t.TF_STATIC][1][0]
    assert (tf_static.durability, tf_static.depth) == (QosDurability.TRANSIENT_LOCAL, 1)
    assert found[t.TF][1][0].depth == 100


def test_result_channels_are_latched_and_name_their_type_hash(tmp_path: Path) -> None:
    result = random_result(3)
    path = write_result(result, tmp_path / "r.mcap")
    found = _read(path)
    assert set(found) <= set(t.RESULT_TOPICS)
    for topic, (_, profiles, count) in found.items():
        if topic == t.RESULT_COST_CURVE:  # one message per point, a stream
            assert count == len(result.stats.cost_curve_time_s) > 1
            assert profiles[0].durability == QosDurability.VOLATILE
            continue
        assert count == 1
        assert profiles[0].durability == QosDurability.TRANSIENT_LOCAL
    with path.open("rb") as f:
        channels = make_reader(f).get_summary().channels.values()  # type: ignore[union-attr]
        for channel in channels:
            assert set(channel.metadata) == {QOS_KEY, TYPE_HASH_KEY}
            typename = t.RESULT_TOPICS[channel.topic]
            assert channel.metadata[TYPE_HASH_KEY] == msgs.typestore().hash_rihs01(typename)
            assert channel.metadata[TYPE_HASH_KEY].startswith("RIHS01_")
