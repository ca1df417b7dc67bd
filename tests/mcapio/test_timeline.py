"""hapdata.mcapio.timeline: frames that share a stamp get strictly increasing log times (a
viewer steps through them), their headers keep the source's stamps, and episodes written
before (frames logged at their stamps) read as they did."""

from __future__ import annotations

import dataclasses
import itertools
import subprocess
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import Writer

from hapdata.episode import Episode
from hapdata.mcapio import messages as msgs
from hapdata.mcapio import read_episode, topics, write_episode
from hapdata.mcapio.timeline import curve_log_time, frame_log_times
from tests.episodes import T0_NS, make_episode
from tests.mcapio.factories import assert_episode_exact

MS = 1_000_000
# Stamps as the authors' bags have them: 0.1 s resolution, repeated.
STAMPS = [T0_NS, T0_NS, T0_NS, T0_NS + 100 * MS, T0_NS + 300 * MS, T0_NS + 300 * MS,
          T0_NS + 400 * MS, T0_NS + 400 * MS]
PER_FRAME = (*topics.FRAME_TOPICS, topics.FRAME_PEOPLE_POINTS, topics.TF)


def test_a_run_of_one_stamp_spreads_over_the_interval_to_the_next() -> None:
    assert frame_log_times(STAMPS) == [
        T0_NS, T0_NS + 33_333_333, T0_NS + 66_666_666,  # 3 frames in the 100 ms to the next
        T0_NS + 100 * MS,
        T0_NS + 300 * MS, T0_NS + 350 * MS,             # 2 frames in 100 ms
        T0_NS + 400 * MS, T0_NS + 450 * MS,             # the last run: the median interval
    ]


def test_distinct_stamps_are_logged_as_they_are() -> None:
    stamps = [5, 17, 30, 1000]
    assert frame_log_times(stamps) == stamps
    assert frame_log_times([]) == []
    assert frame_log_times([7]) == [7]


def test_log_times_increase_whatever_the_stamps() -> None:
    assert frame_log_times([9, 9, 9]) == [9, 10, 11]  # no interval at all: 1 ns apart
    assert frame_log_times([100, 50, 50, 200]) == [100, 101, 125, 200]  # back in time
    assert frame_log_times([0, 1, 1, 1, 2]) == [0, 1, 2, 3, 4]  # too short for 1 ns apart
    for stamps in ([3, 1, 2, 2, 0], [0] * 5 + [10] * 3, list(range(10, 0, -1))):
        logs = frame_log_times(stamps)
        assert all(b > a for a, b in itertools.pairwise(logs)), stamps


def test_a_curve_point_is_at_the_stamp_plus_its_time() -> None:
    assert curve_log_time(T0_NS, 0.25) == T0_NS + 250 * MS
    assert curve_log_time(T0_NS, 0.0) == T0_NS
    assert curve_log_time(T0_NS, float("nan")) == T0_NS


def _repeating(episode: Episode) -> Episode:
    frames = tuple(dataclasses.replace(f, stamp_ns=s)
                   for f, s in zip(episode.frames, STAMPS, strict=True))
    return dataclasses.replace(episode, frames=frames)


def _per_frame(path: Path) -> dict[str, list[tuple[int, int, int]]]:
    """Per-frame topic -> ``(sequence, log_time, header stamp)`` of its messages (the header
    of a TFMessage is its transform's), decoded by rosbags."""
    out: dict[str, list[tuple[int, int, int]]] = {}
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(
                topics=list(PER_FRAME), log_time_order=False):
            assert schema is not None
            decoded = msgs.deserialize(message.data, schema.name)
            head = decoded.transforms[0].header if channel.topic == topics.TF else getattr(
                decoded, "header", None)
            stamp = msgs.stamp_of(head.stamp) if head is not None else -1
            out.setdefault(channel.topic, []).append((message.sequence, message.log_time, stamp))
    return out


def test_an_episode_steps_through_frames_that_share_a_stamp(tmp_path: Path) -> None:
    episode = _repeating(make_episode("rep", people=2, frames=len(STAMPS)))
    path = write_episode(episode, tmp_path / "rep.mcap")
    logs = frame_log_times(STAMPS)
    for topic, found in _per_frame(path).items():
        found.sort()
        assert [seq for seq, _, _ in found] == list(range(len(STAMPS))), topic
        assert [log for _, log, _ in found] == logs, topic  # one log time per frame
        if topic != topics.FRAME_PEOPLE_IDS:  # (an Int64MultiArray has no header)
            assert [stamp for _, _, stamp in found] == STAMPS, topic  # the source's stamps
    assert_episode_exact(episode, read_episode(path))


def _rewrite_at_stamps(src: Path, dst: Path) -> None:
    """``src`` as hapdata wrote it before (commit 485224e): every frame message logged and
    published at its frame's stamp."""
    stamps = [f.stamp_ns for f in read_episode(src).frames]
    with src.open("rb") as f_in, dst.open("wb") as f_out:
        reader = make_reader(f_in)
        writer = Writer(f_out)
        writer.start(profile=reader.get_header().profile, library="hapdata/0.1.0")
        for m in reader.iter_metadata():
            writer.add_metadata(m.name, m.metadata)
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert schema is not None
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                            schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id],
                    dict(channel.metadata))
            t = stamps[message.sequence] if channel.topic in PER_FRAME else message.log_time
            writer.add_message(channels[channel.id], log_time=t, publish_time=t,
                               data=message.data, sequence=message.sequence)
        writer.finish()  # type: ignore[no-untyped-call]


def test_episodes_written_before_still_read(tmp_path: Path) -> None:
    episode = _repeating(make_episode("old", people=3, frames=len(STAMPS)))
    new = write_episode(episode, tmp_path / "new.mcap")
    old = tmp_path / "old.mcap"
    _rewrite_at_stamps(new, old)
    assert sorted(log for _, log, _ in _per_frame(old)[topics.FRAME_ROBOT]) == STAMPS
    assert_episode_exact(episode, read_episode(old))


def test_rerun_puts_each_frame_at_its_own_time(tmp_path: Path) -> None:
    """``rerun mcap convert``: one distinct ``message_log_time`` per frame (before: 5 of the
    8 frames here share a time with the frame before)."""
    from tests.inspect.recording import Recording, rerun_exe

    path = write_episode(_repeating(make_episode("rep", frames=len(STAMPS))),
                         tmp_path / "rep.mcap")
    rrd = tmp_path / "rep.rrd"
    subprocess.run([rerun_exe(), "mcap", "convert", str(path), "-o", str(rrd)], check=True,
                   capture_output=True, timeout=60)
    rec = Recording(rrd)
    for entity, component in ((topics.FRAME_OBSTACLES, "Points3D:positions"),
                              (topics.FRAME_ROBOT, "InstancePoses3D:translations")):
        times = [int(r["message_log_time"]) for r in rec.rows(entity, component)]
        assert sorted(times) == frame_log_times(STAMPS), entity
