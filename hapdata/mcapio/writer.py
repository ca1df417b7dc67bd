"""Write episodes and planning results as MCAP files (atomically).

Layout and reasons: ``docs/episode-format.md``. Messages are CDR-serialised with the rosbags
typestore and written with the ``mcap`` package's writer, in zstd-compressed chunks.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import BinaryIO

import mcap
import numpy as np
from mcap.exceptions import McapError
from mcap.writer import CompressionType, Writer
from rosbags.serde import SerdeError

from hapdata import __version__
from hapdata.episode import Episode
from hapdata.errors import EpisodeWriteError
from hapdata.files import WRITE_ERRORS, atomic_output
from hapdata.mcapio import messages as msgs
from hapdata.mcapio import qos, topics
from hapdata.mcapio.metadata import Record, episode_record, result_record
from hapdata.mcapio.timeline import curve_log_time, frame_log_times
from hapdata.results import PlanResult

COMPRESSION = CompressionType.ZSTD
"""Chunk compression (``zstandard`` is a dependency of ``mcap``; see the format doc)."""
CHUNK_SIZE = 1024 * 1024
"""Uncompressed bytes per chunk: the grids and the scene share the first chunk."""
LIBRARY = f"hapdata/{__version__}; mcap-python/{getattr(mcap, '__version__', '?')}"
"""The MCAP header's library string."""
MCAP_WRITE_ERRORS = (*WRITE_ERRORS, SerdeError, McapError)
"""Failures while writing that become :class:`~hapdata.errors.EpisodeWriteError` (others
propagate as they are, after the temporary file is removed)."""


class McapOut:
    """An MCAP writer for one stream: schemas and channels registered on first use.

    Each channel's messages get ``sequence`` 0, 1, 2, ... in write order (for the per-frame
    topics that is the frame index); each channel carries rosbag2's metadata
    (:mod:`hapdata.mcapio.qos`).
    """

    def __init__(self, stream: BinaryIO) -> None:
        self._writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=COMPRESSION)
        self._writer.start(profile=topics.PROFILE, library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequences: dict[str, int] = {}

    def metadata(self, name: str, record: Record) -> None:
        self._writer.add_metadata(name, record)

    def write(self, topic: str, typename: str, message: object, log_time_ns: int) -> None:
        channel = self._channels.get(topic)
        if channel is None:
            schema = self._schemas.get(typename)
            if schema is None:
                schema = self._writer.register_schema(
                    typename, topics.SCHEMA_ENCODING, msgs.schema_text(typename))
                self._schemas[typename] = schema
            channel = self._writer.register_channel(topic, topics.MESSAGE_ENCODING, schema,
                                                    qos.channel_metadata(topic, typename))
            self._channels[topic] = channel
        sequence = self._sequences.get(topic, 0)
        self._sequences[topic] = sequence + 1
        self._writer.add_message(channel, log_time=log_time_ns,
                                 data=msgs.serialize(message, typename),
                                 publish_time=log_time_ns, sequence=sequence)

    def finish(self) -> None:
        self._writer.finish()  # type: ignore[no-untyped-call]  # mcap leaves it unannotated


def write_episode_to(out: McapOut, episode: Episode) -> None:
    """Write all records and messages of ``episode`` (the caller finishes ``out``)."""
    t0 = msgs.check_stamp(episode.first_stamp_ns, "episode")
    out.metadata(topics.EPISODE_RECORD, episode_record(episode))
    source_frame = episode.metadata.source_frame
    out.write(topics.TF_STATIC, topics.TF_MESSAGE,
              msgs.tf_message([(source_frame, topics.SCENE_FRAME, episode.source_origin)], t0),
              t0)
    for topic, grid in ((topics.INPUT_GRID, episode.input_grid),
                        (topics.LABEL_GRID, episode.label_grid)):
        out.write(topic, topics.OCCUPANCY_GRID, msgs.occupancy_grid(grid, episode.grid, t0), t0)

    scene = episode.scene
    if scene is not None:
        points = scene.obstacles_xy_m
        out.write(topics.SCENE_OBSTACLES, topics.POINT_CLOUD2,
                  msgs.point_cloud(points, t0, float32=msgs.float32_exact(points)), t0)
        out.write(topics.SCENE_PEOPLE, topics.POSE_ARRAY, msgs.pose_array(scene.people, t0), t0)
        out.write(topics.SCENE_PEOPLE_IDS, topics.INT64_MULTI_ARRAY,
                  msgs.id_array(scene.people.ids), t0)
        out.write(topics.SCENE_ROBOT, topics.POSE_STAMPED, msgs.pose_stamped(scene.robot, t0), t0)
        out.write(topics.SCENE_GOAL, topics.POSE_STAMPED, msgs.pose_stamped(scene.goal, t0), t0)
        out.write(topics.SCENE_PEOPLE_POINTS, topics.POINT_CLOUD2,
                  msgs.view_points(scene.people.xy_m, t0), t0)
        out.write(topics.SCENE_GOAL_POINT, topics.POINT_CLOUD2,
                  msgs.view_points(np.array([[scene.goal.x_m, scene.goal.y_m]]), t0), t0)

    path = episode.path
    if path is not None:
        for i, stamp in enumerate(path.stamps_ns):
            msgs.check_stamp(int(stamp), f"path point {i}")
        t_path = int(path.stamps_ns[0]) if len(path) else t0
        out.write(topics.DEMO_PATH, topics.PATH, msgs.path_msg(path, t_path), t_path)
        out.write(topics.DEMO_PATH_POINTS, topics.POINT_CLOUD2,
                  msgs.view_points(path.xy_m, t_path), t_path)

    # One field layout for the whole channel (FLOAT32 only if every frame allows it).
    frames_float32 = all(msgs.float32_exact(f.obstacles_xy_m) for f in episode.frames)
    stamps = [msgs.check_stamp(f.stamp_ns, f"frame {i}") for i, f in enumerate(episode.frames)]
    # Headers keep the source's stamps; log times step through frames that share one.
    for frame, t, log in zip(episode.frames, stamps, frame_log_times(stamps), strict=True):
        out.write(topics.FRAME_ROBOT, topics.POSE_STAMPED, msgs.pose_stamped(frame.robot, t),
                  log)
        out.write(topics.FRAME_PEOPLE, topics.POSE_ARRAY, msgs.pose_array(frame.people, t), log)
        out.write(topics.FRAME_PEOPLE_IDS, topics.INT64_MULTI_ARRAY,
                  msgs.id_array(frame.people.ids), log)
        out.write(topics.FRAME_OBSTACLES, topics.POINT_CLOUD2,
                  msgs.point_cloud(frame.obstacles_xy_m, t, float32=frames_float32), log)
        out.write(topics.FRAME_PEOPLE_POINTS, topics.POINT_CLOUD2,
                  msgs.view_points(frame.people.xy_m, t), log)
        out.write(topics.TF, topics.TF_MESSAGE,
                  msgs.tf_message([(topics.SCENE_FRAME, topics.ROBOT_FRAME, frame.robot)], t),
                  log)


def write_result_to(out: McapOut, result: PlanResult) -> None:
    """Write all records and messages of ``result`` (the caller finishes ``out``).

    Every message is logged and stamped at ``result.metadata.stamp_ns`` (the episode's first
    stamp), the planned path's poses too: a result is one moment of its episode's timeline;
    only the cost curve's points are logged at that stamp plus their planning time.
    """
    t0 = msgs.check_stamp(result.metadata.stamp_ns, "result")
    out.metadata(topics.RESULT_RECORD, result_record(result))
    if result.prediction is not None:
        out.write(topics.RESULT_PREDICTION, topics.IMAGE,
                  msgs.image_32fc1(result.prediction.values, t0), t0)
    if result.path is not None:
        for i, stamp in enumerate(result.path.stamps_ns):
            msgs.check_stamp(int(stamp), f"path point {i}")
        out.write(topics.RESULT_PATH, topics.PATH, msgs.path_msg(result.path, t0), t0)
        out.write(topics.RESULT_PATH_POINTS, topics.POINT_CLOUD2,
                  msgs.view_points(result.path.xy_m, t0), t0)
    out.write(topics.RESULT_TREE, topics.MARKER, msgs.line_list(result.tree.segments_xy_m, t0),
              t0)
    stats = result.stats
    # One message per improvement, at its planning time: a series any plot panel draws.
    for time_s, cost in zip(stats.cost_curve_time_s.tolist(), stats.cost_curve_cost.tolist(),
                            strict=True):
        out.write(topics.RESULT_COST_CURVE, topics.FLOAT64_MULTI_ARRAY,
                  msgs.curve_point(cost, time_s), curve_log_time(t0, time_s))


def write_episode(episode: Episode, path: str | os.PathLike[str]) -> Path:
    """Write ``episode`` to ``path`` atomically; return the path.

    Raises :class:`~hapdata.errors.EpisodeWriteError` (naming the file) if it cannot be
    written, e.g. a stamp outside [0, 2**31 s) or an OS error; ``path`` is then untouched.
    """
    target = Path(path)
    with atomic_output(target, error=EpisodeWriteError, wrap=MCAP_WRITE_ERRORS) as stream:
        out = McapOut(stream)
        write_episode_to(out, episode)
        out.finish()
    return target


def write_result(result: PlanResult, path: str | os.PathLike[str]) -> Path:
    """Write a planning result to ``path`` atomically; return the path (errors as above)."""
    target = Path(path)
    with atomic_output(target, error=EpisodeWriteError, wrap=MCAP_WRITE_ERRORS) as stream:
        out = McapOut(stream)
        write_result_to(out, result)
        out.finish()
    return target
