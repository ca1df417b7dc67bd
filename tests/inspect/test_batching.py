"""``batched``: the rows of many episodes go out as few chunks, in the order they were sent."""

from __future__ import annotations

import contextlib
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.chunk import RrdReader

from hapdata.inspect import batching, inspect_paths, session
from hapdata.inspect import entities as ent
from hapdata.inspect.placement import Placement, Sender
from hapdata.mcapio import write_episode
from tests.episodes import make_episode
from tests.inspect.factories import write_pair
from tests.inspect.recording import verify


def _chunks(path: Path) -> list[tuple[str, bool, pa.RecordBatch]]:
    return [(c.entity_path, c.is_static, c.to_record_batch())
            for c in RrdReader(path).stream().to_chunks()]


Key = tuple[str, str, str, int]
"""``(entity, component, timeline, time)``."""


def _rows_in_order(path: Path) -> dict[Key, list[str]]:
    """Each entity's temporal values of each component at each time of each timeline, in
    the order the viewer breaks ties by (their row ids): what a query at any time returns,
    the winner of a tie included."""
    rows: dict[Key, list[tuple[bytes, str]]] = {}
    for entity, static, batch in _chunks(path):
        if static:
            continue
        ids = batch.column("rerun.controls.RowId").cast(pa.binary()).to_pylist()
        values = {}
        for n in batch.schema.names:
            column = batch.column(n)
            values[n] = (column.cast(pa.int64()) if pa.types.is_duration(column.type)
                         else column).to_pylist()
        times = [n for n in values if n in ("episode", "frame", "time")]
        for n in values:
            if n in times or n.startswith("rerun."):
                continue
            for i, row_id in enumerate(ids):
                for t in times:
                    if values[n][i] is not None and values[t][i] is not None:
                        rows.setdefault((entity, n, t, values[t][i]), []).append(
                            (row_id, str(values[n][i])))
    return {k: [v for _, v in sorted(rs)] for k, rs in rows.items()}


def _record(path: Path, folder: Path) -> None:
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(path)
    inspect_paths([folder], stream)
    stream.flush()
    stream.disconnect()
    verify(path)


@contextlib.contextmanager
def _unbatched(stream: rr.RecordingStream, **_: int) -> Iterator[batching.Batcher]:
    """In place of :func:`batching.batched`: a batcher never made active, so every call
    is sent at once."""
    yield batching.Batcher(stream)


def test_many_episodes_as_few_chunks_same_rows_same_order(tmp_path: Path,
                                                          monkeypatch: Any) -> None:
    folder = tmp_path / "set"
    for i in range(6):
        write_pair(folder, f"ep-{i}")
    write_episode(make_episode("ep-x", people=3, frames=4), folder / "episodes" / "ep-x.mcap")
    batched_rrd, plain_rrd = tmp_path / "batched.rrd", tmp_path / "plain.rrd"
    _record(batched_rrd, folder)
    monkeypatch.setattr(session, "batched", _unbatched)
    _record(plain_rrd, folder)
    plain, joined = _rows_in_order(plain_rrd), _rows_in_order(batched_rrd)
    assert plain.keys() == joined.keys()
    for key in plain:
        assert joined[key] == plain[key], key
    # Fewer chunks: the plain recording has one per entity and episode.
    per_entity = Counter(e for e, static, _ in _chunks(batched_rrd) if not static)
    plain_per_entity = Counter(e for e, static, _ in _chunks(plain_rrd) if not static)
    frames = "/world/frames/obstacles"
    assert plain_per_entity[frames] >= 7
    assert per_entity[frames] <= 4  # the first episode at once (2 parts), then the rest
    assert sum(per_entity.values()) * 2 < sum(plain_per_entity.values())
    # Static data logged once per entity, not once per episode.
    static = Counter(e for e, is_static, _ in _chunks(batched_rrd) if is_static)
    assert static["/timeseries/speed_m_s"] == 1


def test_a_part_used_out_of_order_in_one_episode_keeps_the_order(tmp_path: Path) -> None:
    """Two kinds of row of one entity at one index: the one sent last must stay last even
    when an earlier episode sent them the other way round."""
    path = tmp_path / "order.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(path)
    sender = Sender(stream)
    one = rr.Points3D.columns(positions=np.zeros((1, 3)))
    with batching.batched(stream) as batcher:
        for episode, (first, second) in enumerate([("a", "b"), ("b", "a"), ("a", "b")]):
            at = Placement(episode, episode, episode)
            for name in (first, second):
                indexes = at.on_episode() if name == "a" else \
                    [*at.on_episode(), rr.TimeColumn("frame", sequence=[episode])]
                sender.columns("/e", indexes, [*one, *rr.TextDocument.columns(text=[name])])
            batcher.next_slot()
    stream.flush()
    stream.disconnect()
    rows = _rows_in_order(path)
    texts = [rows[("/e", "TextDocument:text", "episode", e)] for e in range(3)]
    assert texts == [["['a']", "['b']"], ["['b']", "['a']"], ["['a']", "['b']"]]


def test_sizes_past_the_limit_are_sent_between_episodes(tmp_path: Path) -> None:
    path = tmp_path / "limit.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(path)
    sender = Sender(stream)
    with batching.batched(stream, key_max_bytes=2_000, total_max_bytes=10**9) as batcher:
        for episode in range(10):
            at = Placement(episode, episode, episode)
            sender.columns("/big", at.start(),
                           [*rr.Points3D.columns(positions=np.zeros((200, 3))).partition([200])])
            sender.columns("/small", at.start(),
                           [*rr.Points3D.columns(positions=np.zeros((1, 3)))])
            batcher.next_slot()
        assert batcher.chunks == 10  # /big: one per episode (200 points of 12 bytes > 2000)
    stream.flush()
    stream.disconnect()
    chunks = Counter(e for e, _, _ in _chunks(path) if e in ("/big", "/small"))
    assert chunks == {"/big": 10, "/small": 1}
