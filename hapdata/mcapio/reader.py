"""Read episodes and planning results back from MCAP, refusing what is not one.

:class:`McapFile` opens and checks a file (MCAP magic at both ends, a readable summary, a
hapdata metadata record, a schema version this code knows); :func:`read_episode` and
:func:`read_result` turn its messages back into core types, bit for bit. Every refusal is
an :class:`~hapdata.errors.EpisodeFormatError` subclass whose message is
``"<file>: <reason>"``.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO, Literal

import numpy as np
import numpy.typing as npt
import zstandard
from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Schema
from mcap.summary import Summary
from rosbags.serde import SerdeError

from hapdata.episode import Episode
from hapdata.errors import (
    EpisodeFormatError,
    FileError,
    MissingChannelError,
    NotAnEpisodeError,
    NotMcapError,
    SchemaVersionError,
    TruncatedFileError,
)
from hapdata.files import require_regular_file
from hapdata.mcapio import messages as msgs
from hapdata.mcapio import topics
from hapdata.mcapio.metadata import (
    Record,
    check_schema_version,
    episode_of_record,
    result_of_record,
    schema_version_of,
    stats_of,
)
from hapdata.results import PlanResult, PredictionGrid, Tree
from hapdata.scene import IDENTITY, Frame, Pose2D, Scene

FloatArray = npt.NDArray[np.float64]

MAGIC = b"\x89MCAP0\r\n"
MIN_MCAP_SIZE = 8 + 17 + 29 + 8
"""Magic, the smallest header record, the footer record, magic."""

READ_ERRORS = (McapError, SerdeError, struct.error, EOFError, ValueError, KeyError,
               IndexError, zstandard.ZstdError, RuntimeError)
"""Third-party failures on a damaged file (lz4 raises RuntimeError); wrapped with the file."""

Kind = Literal["episode", "result"]
_RECORDS: dict[str, Kind] = {topics.EPISODE_RECORD: "episode", topics.RESULT_RECORD: "result"}


@dataclass(frozen=True)
class ChannelInfo:
    """One channel of a file: topic, schema name and message count."""

    topic: str
    schema: str
    message_count: int


@dataclass(frozen=True)
class RawMessage:
    """A decoded message with its channel's topic and the MCAP record's fields."""

    topic: str
    sequence: int
    log_time_ns: int
    message: Any


class McapFile:
    """A hapdata MCAP file (episode or results): ``open()`` checks it, ``close()`` ends.

    Use as a context manager. After ``open()``: ``kind``, ``record`` (the hapdata
    metadata record), ``library`` (who wrote it), :meth:`channels`, :meth:`messages`.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._stream: BinaryIO | None = None
        self._reader: SeekingReader | None = None
        self._summary: Summary | None = None
        self.kind: Kind = "episode"
        self.record: Record = {}
        self.library = ""
        self.size_bytes = 0
        self._metadata: dict[str, Record] = {}

    # --- lifecycle -------------------------------------------------------------------------

    def open(self) -> None:
        """Open and check the file; raise the specific error if it is not a hapdata file."""
        if self.path.exists():  # (a missing file is the open's error below)
            require_regular_file(self.path)
        try:
            stream: BinaryIO = self.path.open("rb")
        except OSError as exc:
            raise FileError(self.path, f"cannot open: {exc.strerror or exc}") from exc
        self._stream = stream
        try:
            self._check_ends(stream)
            self._read_summary(stream)
            self._find_record()
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()
        self._stream = None
        self._reader = None

    def __enter__(self) -> McapFile:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # --- checks ----------------------------------------------------------------------------

    def _check_ends(self, stream: BinaryIO) -> None:
        size = os.fstat(stream.fileno()).st_size
        self.size_bytes = size
        if size == 0:
            raise NotMcapError(self.path, "empty file, not an MCAP file")
        head = stream.read(len(MAGIC))
        if head != MAGIC:
            if len(head) < len(MAGIC) and MAGIC.startswith(head):
                raise TruncatedFileError(self.path, f"truncated MCAP file ({size} bytes)")
            raise NotMcapError(self.path, "not an MCAP file (no MCAP magic at the start)")
        stream.seek(-len(MAGIC), os.SEEK_END)
        if size < MIN_MCAP_SIZE or stream.read(len(MAGIC)) != MAGIC:
            raise TruncatedFileError(
                self.path, f"truncated: the file ({size} bytes) ends before its MCAP footer "
                           "(interrupted write or partial copy)")
        stream.seek(0)

    def _read_summary(self, stream: BinaryIO) -> None:
        try:
            reader = SeekingReader(stream, validate_crcs=True)
            self.library = reader.get_header().library
            self._summary = reader.get_summary()
            self._metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        except READ_ERRORS as exc:
            raise EpisodeFormatError(self.path, f"corrupt MCAP file: {exc}") from exc
        self._reader = reader

    def _find_record(self) -> None:
        found = [name for name in _RECORDS if name in self._metadata]
        if not found:
            raise NotAnEpisodeError(
                self.path, "a valid MCAP file that hapdata did not write (no "
                           f"'{topics.EPISODE_RECORD}' or '{topics.RESULT_RECORD}' "
                           "metadata record)")
        name = found[0]
        self.kind = _RECORDS[name]
        self.record = self._metadata[name]
        problem = check_schema_version(schema_version_of(self.record))
        if problem is not None:
            raise SchemaVersionError(self.path, problem)

    def expect(self, kind: Kind) -> None:
        """Refuse a file of the other kind (a result where an episode is wanted, or back)."""
        if self.kind != kind:
            other = "an episode" if self.kind == "episode" else "a planning result"
            wanted = "an episode" if kind == "episode" else "a planning result"
            raise NotAnEpisodeError(self.path, f"is {other}, not {wanted}")

    def _open_reader(self) -> SeekingReader:
        if self._reader is None:
            raise FileError(self.path, "is not open")
        return self._reader

    # --- contents --------------------------------------------------------------------------

    def channels(self) -> dict[str, ChannelInfo]:
        """Every channel by topic, with its schema name and message count."""
        reader = self._open_reader()
        try:
            summary = self._summary
            if summary is None or summary.statistics is None:
                return self._count_channels(reader)
            counts = summary.statistics.channel_message_counts
            return {
                ch.topic: ChannelInfo(ch.topic, _schema_name(summary.schemas, ch),
                                      counts.get(ch.id, 0))
                for ch in summary.channels.values()
            }
        except READ_ERRORS as exc:
            raise EpisodeFormatError(self.path, f"corrupt MCAP file: {exc}") from exc

    def frame_count(self) -> int:
        """An episode file's frames (messages on its per-frame robot topic), from the
        summary: what a viewer lays out before reading the frames."""
        found = self.channels().get(topics.FRAME_ROBOT)
        return found.message_count if found is not None else 0

    def has_prediction(self) -> bool:
        """Whether a result file holds a prediction grid (from the summary)."""
        found = self.channels().get(topics.RESULT_PREDICTION)
        return found is not None and found.message_count > 0

    def _count_channels(self, reader: SeekingReader) -> dict[str, ChannelInfo]:
        """Channels of a file without a summary: read every message."""
        counts: dict[str, ChannelInfo] = {}
        for schema, channel, _ in reader.iter_messages(log_time_order=False):
            name = schema.name if schema is not None else ""
            prev = counts.get(channel.topic)
            counts[channel.topic] = ChannelInfo(channel.topic, name,
                                                (prev.message_count if prev else 0) + 1)
        return counts

    def require(self, wanted: dict[str, str], why: str) -> None:
        """Raise :class:`MissingChannelError` unless every ``topic: type`` is present."""
        present = self.channels()
        missing = [t for t in wanted if t not in present or present[t].message_count == 0]
        if missing:
            raise MissingChannelError(self.path, f"missing channel {', '.join(missing)} "
                                                 f"({why})")
        for topic, typename in wanted.items():
            if present[topic].schema != typename:
                raise EpisodeFormatError(self.path, f"{topic} has type "
                                                    f"{present[topic].schema!r}, expected "
                                                    f"{typename!r}")

    def messages(self, wanted: Iterable[str]) -> Iterator[RawMessage]:
        """Decoded messages of the given topics, in file order."""
        reader = self._open_reader()
        try:
            for schema, channel, message in reader.iter_messages(list(wanted),
                                                                 log_time_order=False):
                if schema is None:
                    raise EpisodeFormatError(self.path, f"{channel.topic} has no schema")
                yield RawMessage(channel.topic, message.sequence, message.log_time,
                                 msgs.deserialize(message.data, schema.name))
        except READ_ERRORS as exc:
            raise EpisodeFormatError(self.path, f"corrupt message data: {exc}") from exc

    def collect(self, wanted: dict[str, int]) -> dict[str, list[Any]]:
        """The messages of each ``topic: count``, indexed by sequence 0..count-1."""
        found: dict[str, dict[int, Any]] = {topic: {} for topic in wanted}
        for raw in self.messages(wanted):
            found[raw.topic][raw.sequence] = raw.message
        out: dict[str, list[Any]] = {}
        for topic, count in wanted.items():
            by_seq = found[topic]
            if sorted(by_seq) != list(range(count)):
                raise EpisodeFormatError(self.path, f"{topic}: expected messages with sequence "
                                                    f"0..{count - 1}, found {len(by_seq)}")
            out[topic] = [by_seq[i] for i in range(count)]
        return out

    def fail(self, what: str, exc: BaseException) -> EpisodeFormatError:
        """An error naming the file, for a message or record that does not parse."""
        return EpisodeFormatError(self.path, f"{what}: {exc}")


def _schema_name(schemas: dict[int, Schema], channel: Channel) -> str:
    schema = schemas.get(channel.schema_id)
    return schema.name if schema is not None else ""


# --- episodes ------------------------------------------------------------------------------


def _source_origin(tf_static: Any, source_frame: str) -> Pose2D:
    found = msgs.tf_pose_of(tf_static, source_frame, topics.SCENE_FRAME)
    if found is None:
        raise ValueError(f"no transform {source_frame} -> {topics.SCENE_FRAME}")
    return found


def episode_from(file: McapFile, *, frames: bool = True) -> Episode:
    """The episode in an open :class:`McapFile` (``frames=False``: without the time series)."""
    file.expect("episode")
    try:
        metadata, grid, style, contents = episode_of_record(file.record)
    except (KeyError, ValueError, TypeError) as exc:
        raise file.fail(f"malformed '{topics.EPISODE_RECORD}' record", exc) from exc

    single = [topics.INPUT_GRID, topics.LABEL_GRID]
    if contents.has_scene:
        single += topics.SCENE_TOPICS
    if contents.has_path:
        single.append(topics.DEMO_PATH)
    file.require({t: topics.EPISODE_TOPICS[t] for t in single}, "declared by the metadata")
    wanted = dict.fromkeys(single, 1)
    n_frames = contents.frame_count if frames else 0
    if n_frames:
        file.require({t: topics.EPISODE_TOPICS[t] for t in topics.FRAME_TOPICS},
                     f"the metadata declares {n_frames} frames")
        wanted.update(dict.fromkeys(topics.FRAME_TOPICS, n_frames))
    has_tf = topics.TF_STATIC in file.channels()
    if has_tf:
        wanted[topics.TF_STATIC] = 1
    got = file.collect(wanted)

    topic = ""
    try:
        topic = topics.INPUT_GRID
        input_grid = msgs.grid_of(got[topic][0], grid)
        topic = topics.LABEL_GRID
        label_grid = msgs.grid_of(got[topic][0], grid)
        scene = None
        if contents.has_scene:
            topic = topics.SCENE_ROBOT
            robot, stamp = msgs.pose_stamped_of(got[topic][0])
            topic = topics.SCENE_GOAL
            goal, _ = msgs.pose_stamped_of(got[topic][0])
            topic = topics.SCENE_PEOPLE
            people = msgs.people_of(got[topic][0], got[topics.SCENE_PEOPLE_IDS][0])
            topic = topics.SCENE_OBSTACLES
            scene = Scene(msgs.points_of(got[topic][0]), people, goal, robot, stamp)
        path = None
        if contents.has_path:
            topic = topics.DEMO_PATH
            path = msgs.path_of(got[topic][0])
        frame_list = []
        for i in range(n_frames):
            topic = f"{topics.FRAME_ROBOT} (frame {i})"
            robot, stamp = msgs.pose_stamped_of(got[topics.FRAME_ROBOT][i])
            people = msgs.people_of(got[topics.FRAME_PEOPLE][i], got[topics.FRAME_PEOPLE_IDS][i])
            points = msgs.points_of(got[topics.FRAME_OBSTACLES][i])
            frame_list.append(Frame(stamp, robot, people, points))
        origin = IDENTITY
        if has_tf:
            topic = topics.TF_STATIC
            origin = _source_origin(got[topic][0], metadata.source_frame)
        return Episode(metadata=metadata, input_grid=input_grid, label_grid=label_grid,
                       scene=scene, path=path, frames=tuple(frame_list), grid=grid, style=style,
                       source_origin=origin)
    except ValueError as exc:
        raise file.fail(topic, exc) from exc


def read_episode(path: str | os.PathLike[str], *, frames: bool = True) -> Episode:
    """Read an episode MCAP; ``frames=False`` skips the time series (training needs grids).

    Raises an :class:`~hapdata.errors.EpisodeFormatError` subclass naming the file:
    :class:`~hapdata.errors.NotMcapError`, :class:`~hapdata.errors.TruncatedFileError`,
    :class:`~hapdata.errors.NotAnEpisodeError`, :class:`~hapdata.errors.SchemaVersionError`,
    :class:`~hapdata.errors.MissingChannelError`.
    """
    with McapFile(path) as file:
        return episode_from(file, frames=frames)


# --- results -------------------------------------------------------------------------------


def result_from(file: McapFile, tree: bool = True) -> PlanResult:
    """The planning result in an open :class:`McapFile`; ``tree=False`` leaves the search
    tree undecoded (an empty :class:`Tree`): the slowest part, and metrics never use it."""
    file.expect("result")
    try:
        metadata, scalars, contents, grid = result_of_record(file.record)
    except (KeyError, ValueError, TypeError) as exc:
        raise file.fail(f"malformed '{topics.RESULT_RECORD}' record", exc) from exc
    single = [topics.RESULT_TREE]
    points = contents.curve_points
    if points is None or points > 0:  # (an empty curve of a new result has no message)
        single.append(topics.RESULT_COST_CURVE)
    if contents.has_path:
        single.append(topics.RESULT_PATH)
    if contents.has_prediction:
        single.append(topics.RESULT_PREDICTION)
    file.require({t: topics.RESULT_TOPICS[t] for t in single}, "required for a result")
    wanted = dict.fromkeys([t for t in single if tree or t != topics.RESULT_TREE], 1)
    if points is not None and points > 0:
        wanted[topics.RESULT_COST_CURVE] = points
    got = file.collect(wanted)
    topic = ""
    try:
        topic = topics.RESULT_COST_CURVE
        stats = stats_of(scalars, *_cost_curve(got.get(topic, []), points))
        topic = topics.RESULT_TREE
        search_tree = Tree(msgs.segments_of(got[topic][0])) if tree else Tree()
        path = None
        if contents.has_path:
            topic = topics.RESULT_PATH
            path = msgs.path_of(got[topic][0])
        prediction = None
        if grid is not None and contents.has_prediction:
            topic = topics.RESULT_PREDICTION
            prediction = PredictionGrid(msgs.image_values_of(got[topic][0], grid), grid)
        return PlanResult(metadata=metadata, stats=stats, path=path, tree=search_tree,
                          prediction=prediction)
    except ValueError as exc:
        raise file.fail(topic, exc) from exc


def _cost_curve(messages: list[Any], points: int | None) -> tuple[FloatArray, FloatArray]:
    """``(time_s, cost)`` of the ``/result/cost_curve`` messages: one ``[cost, time_s]`` per
    point, or (``points`` None: results written before) one 2 x N table."""
    if points is None:
        table = msgs.float64_table_of(messages[0], 2)
        return table[0], table[1]
    pairs = [msgs.curve_point_of(m) for m in messages]
    return (np.array([t for _, t in pairs], np.float64),
            np.array([c for c, _ in pairs], np.float64))


def read_result(path: str | os.PathLike[str], tree: bool = True) -> PlanResult:
    """Read a results MCAP written by :func:`~hapdata.mcapio.write_result` (errors as above;
    ``tree=False``: see :func:`result_from`)."""
    with McapFile(path) as file:
        return result_from(file, tree)
