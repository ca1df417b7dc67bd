"""Channel metadata as rosbag2 records it: each channel's ``offered_qos_profiles`` and
``topic_type_hash``.

The MCAP ``ros2`` profile requires ``offered_qos_profiles`` (a YAML list of QoS profiles)
on every channel; ``ros2 bag play`` offers each topic with it, so a latched topic replays
latched. hapdata writes it in rosbag2's current (metadata version 9) form, names for the
policies, as rosbags' own rosbag2 writer does, and ``topic_type_hash`` (the type's RIHS01
hash) as rosbag2 records it since Jazzy. The profiles:

- ``/tf_static``: reliable, **transient local**, keep last 1 (tf2_ros' static broadcaster),
  so a late subscriber of a replay still gets the transform;
- ``/tf``: reliable, volatile, keep last 100 (tf2_ros' dynamic broadcaster);
- the per-frame topics (``/frames/...``) and the cost curve (``/result/cost_curve``, one
  message per point): reliable, volatile, keep last 10 (rclcpp's default);
- the topics of one message per file (the grids, the scene, the paths, the other results
  topics):
  reliable, **transient local**, keep last 1, like map_server's ``/map``: a replay's late
  subscriber still gets the scene.

Durations (deadline, lifespan, liveliness lease) are 0: "the default", as rosbag2 records a
publisher that set none.
"""

from __future__ import annotations

import functools
from io import StringIO
from typing import Any, Final

from ruamel.yaml import YAML

from hapdata.mcapio import topics

QOS_KEY: Final = "offered_qos_profiles"
TYPE_HASH_KEY: Final = "topic_type_hash"

_DEFAULT_TIME: Final = {"sec": 0, "nsec": 0}


def profile(*, durability: str, depth: int) -> dict[str, Any]:
    """One QoS profile (reliable, keep last ``depth``) in rosbag2's version-9 form."""
    return {"history": "keep_last", "depth": depth, "reliability": "reliable",
            "durability": durability, "deadline": dict(_DEFAULT_TIME),
            "lifespan": dict(_DEFAULT_TIME), "liveliness": "automatic",
            "liveliness_lease_duration": dict(_DEFAULT_TIME),
            "avoid_ros_namespace_conventions": False}


LATCHED: Final = profile(durability="transient_local", depth=1)
"""One message per file, kept for late subscribers (``/tf_static``, the scene, results)."""
STREAM: Final = profile(durability="volatile", depth=10)
"""One message per frame (or per point of the cost curve)."""
TF_STREAM: Final = profile(durability="volatile", depth=100)
"""``/tf``, as tf2_ros' dynamic broadcaster offers it."""

_STREAMS: Final = frozenset((*topics.FRAME_TOPICS, topics.FRAME_PEOPLE_POINTS,
                             topics.RESULT_COST_CURVE))


def profile_of(topic: str) -> dict[str, Any]:
    """The QoS profile hapdata offers ``topic`` with (see the module docstring)."""
    if topic == topics.TF:
        return TF_STREAM
    if topic in _STREAMS:
        return STREAM
    return LATCHED


def _yaml(profiles: list[dict[str, Any]]) -> str:
    stream = StringIO()
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    yaml.dump(profiles, stream)
    return stream.getvalue().strip()


@functools.cache
def channel_metadata(topic: str, typename: str) -> dict[str, str]:
    """The channel metadata of ``topic`` (of ROS 2 type ``typename``)."""
    from hapdata.mcapio.messages import typestore

    return {QOS_KEY: _yaml([profile_of(topic)]),
            TYPE_HASH_KEY: typestore().hash_rihs01(typename)}
