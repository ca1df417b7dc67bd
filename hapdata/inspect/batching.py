"""Rows of many episodes sent as few chunks: :func:`batched`.

Each ``send_columns`` call is one chunk, and a web viewer's first render slows with the
number of chunks it has to take in far more than with their bytes (measured in headless
Chromium, ``benchmarks/inspect_scale.py``: 50 episodes x 8 approaches logged one call per
entity and episode are 3,299 chunks and drew in 126-220 s, against 16-22 s for one
episode; the same data in 163 chunks drew in 37 s, and a twelfth of its bytes in 3,000
chunks took as long as all of them). While :func:`batched` is active on a stream, the
:class:`~hapdata.inspect.placement.Sender` of every logger hands its columns to a
:class:`Batcher`, which joins the calls of consecutive episodes into one chunk per entity
and sends it when it is large, at :meth:`Batcher.flush` or at the end.

Order is what the viewer's ties are broken by: two rows of one entity at the same time
index show the later-sent one. Rows of different episodes never share an index (each slot
has its own indices on every timeline), so only one episode's rows must keep their order:
a batch is sent in the order its parts were first used, and a call that, within one
episode (:meth:`Batcher.next_slot`), would go to a part older than one already used for
that entity first sends what the entity holds.
"""

from __future__ import annotations

import contextlib
import weakref
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import pyarrow as pa
import rerun as rr

KEY_MAX_BYTES = 32 * 2**20
"""An entity's parts are sent at the end of the episode in which one of them reached this
much (a chunk a viewer takes in at once)."""
TOTAL_MAX_BYTES = 192 * 2**20
"""Everything held is sent at the end of the episode in which the parts reached this much
together (the memory bound, give or take one episode)."""

_ACTIVE: weakref.WeakKeyDictionary[rr.RecordingStream, Batcher] = weakref.WeakKeyDictionary()


class _Column(rr.ComponentColumn):
    """A component column from an already partitioned arrow list array (a joined batch)."""

    def __init__(self, descriptor: rr.ComponentDescriptor, array: pa.Array) -> None:
        self.descriptor = descriptor
        self._array = array

    def component_descriptor(self) -> rr.ComponentDescriptor:
        return self.descriptor

    def as_arrow_array(self) -> pa.Array:
        return self._array


@dataclass(frozen=True)
class _Index:
    name: str
    array: pa.Array

    def timeline_name(self) -> str:
        return self.name

    def as_arrow_array(self) -> pa.Array:
        return self.array


@dataclass
class _Part:
    """Rows of one entity with one set of timelines and components, in sending order."""

    entity: str
    rank: int
    timelines: list[str]
    descriptors: list[rr.ComponentDescriptor]
    indexes: list[list[pa.Array]] = field(default_factory=list)
    components: list[list[pa.Array]] = field(default_factory=list)
    nbytes: int = 0


class Batcher:
    """Holds the rows sent to ``stream`` and sends them joined (see the module)."""

    def __init__(self, stream: rr.RecordingStream, *, key_max_bytes: int = KEY_MAX_BYTES,
                 total_max_bytes: int = TOTAL_MAX_BYTES) -> None:
        self.stream = stream
        self.key_max_bytes = key_max_bytes
        self.total_max_bytes = total_max_bytes
        self._parts: dict[tuple[str, ...], _Part] = {}
        self._by_entity: dict[str, list[tuple[str, ...]]] = {}
        self._used: dict[str, int] = {}
        """Entity -> the newest part's rank used in this episode."""
        self._static: dict[str, dict[str, pa.Array]] = {}
        self._due: set[str] = set()
        """Entities with a part past ``key_max_bytes``, sent at the next episode."""
        self._rank = 0
        self._nbytes = 0
        self.chunks = 0
        """Chunks sent so far."""

    def send(self, entity: str, indexes: Sequence[rr.TimeColumn],
             columns: Sequence[rr.ComponentColumn]) -> None:
        """Hold one ``send_columns`` call (sent later, joined with the next ones)."""
        times = [(t.timeline_name(), t.as_arrow_array()) for t in indexes]
        comps = [(c.component_descriptor(), c.as_arrow_array()) for c in columns]
        key = (entity, *(f"{n}:{a.type}" for n, a in times),
               *(f"{d}:{a.type}" for d, a in comps))
        part = self._parts.get(key)
        if part is not None and part.rank < self._used.get(entity, -1):
            self._send_entity(entity)
            part = None
        if part is None:
            part = _Part(entity, self._rank, [n for n, _ in times], [d for d, _ in comps])
            self._rank += 1
            self._parts[key] = part
            self._by_entity.setdefault(entity, []).append(key)
        self._used[entity] = part.rank
        part.indexes.append([a for _, a in times])
        part.components.append([a for _, a in comps])
        size = sum(a.nbytes for _, a in times) + sum(a.nbytes for _, a in comps)
        part.nbytes += size
        self._nbytes += size
        if part.nbytes >= self.key_max_bytes:
            self._due.add(entity)

    def repeated_static(self, entity: str, archetype: rr.AsComponents) -> bool:
        """Whether ``entity`` already has exactly this static data (then it need not be
        sent again: static data has no time, so a second copy only adds a chunk)."""
        batches = {str(b.component_descriptor()): b.as_arrow_array()
                   for b in archetype.as_component_batches()}
        seen = self._static.get(entity, {})
        if all(k in seen and seen[k].equals(v) for k, v in batches.items()):
            return True
        self._static[entity] = seen | batches
        return False

    def next_slot(self) -> None:
        """The next calls are another episode's (whose rows never tie with this one's).

        What has grown past the limits is sent here, between episodes, never in the middle
        of one: a part begun after a send mid-episode would be older than the part that
        was sent, and the next episodes' rows would have to go in separate chunks to keep
        their order."""
        self._used.clear()
        if self._nbytes >= self.total_max_bytes:
            self.flush()
        for entity in sorted(self._due):
            self._send_entity(entity)
        self._due.clear()

    def flush(self) -> None:
        """Send everything held, each part as one chunk, in the order first used."""
        for part in sorted(self._parts.values(), key=lambda p: p.rank):
            self._send(part)
        self._parts.clear()
        self._by_entity.clear()
        self._used.clear()
        self._due.clear()
        self._nbytes = 0

    def _send_entity(self, entity: str) -> None:
        keys = self._by_entity.pop(entity, [])
        for part in sorted((self._parts.pop(k) for k in keys), key=lambda p: p.rank):
            self._send(part)
            self._nbytes -= part.nbytes
        self._used.pop(entity, None)

    def _send(self, part: _Part) -> None:
        indexes = [_Index(name, pa.concat_arrays([row[i] for row in part.indexes]))
                   for i, name in enumerate(part.timelines)]
        columns = [_Column(d, pa.concat_arrays([row[i] for row in part.components]))
                   for i, d in enumerate(part.descriptors)]
        self.stream.send_columns(part.entity, indexes, columns)
        self.chunks += 1


def active(stream: rr.RecordingStream) -> Batcher | None:
    """The batcher :func:`batched` made for ``stream``, while it is active."""
    return _ACTIVE.get(stream)


@contextlib.contextmanager
def batched(stream: rr.RecordingStream, **limits: int) -> Iterator[Batcher]:
    """Batch every :class:`~hapdata.inspect.placement.Sender`'s rows to ``stream`` until
    the block ends, where what is held is sent (also when the block raises: what was
    logged reaches the sinks, as without batching)."""
    if stream in _ACTIVE:
        yield _ACTIVE[stream]
        return
    batcher = Batcher(stream, **limits)
    _ACTIVE[stream] = batcher
    try:
        yield batcher
    finally:
        del _ACTIVE[stream]
        batcher.flush()
