"""Where an episode goes on the recording's timelines, and column-wise sending.

An episode occupies a *slot*: one index on the ``episode`` timeline, a run of indices on the
``frame`` timeline (one per frame) and a span on the ``time`` timeline (its own clock, from
its first frame). Everything about the episode that does not change over its frames (the
grids, the first-frame scene, its results) is logged once at the slot's start, so scrubbing
any of the three timelines shows the episode the cursor is in. :class:`Placement` is the
slot's start; :meth:`Logged.next` the start of the following one.

Data is sent with ``send_columns`` and explicit time columns, never with ``set_time``: the
loggers leave the stream's own time cursor alone (what a notebook user set stays set), and
a whole time series goes in one call.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import rerun as rr

from hapdata.inspect import batching
from hapdata.inspect.entities import (
    EPISODE_GAP_NS,
    EPISODE_TIMELINE,
    FRAME_TIMELINE,
    TIME_TIMELINE,
)

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class Placement:
    """The start of an episode's slot on the three timelines."""

    episode: int = 0
    """Index on the ``episode`` timeline."""
    frame: int = 0
    """Index of the slot's first frame on the ``frame`` timeline."""
    time_ns: int = 0
    """Start of the slot on the ``time`` timeline, nanoseconds."""

    def start(self) -> list[rr.TimeColumn]:
        """Time columns of one row at the slot's start."""
        return self.rows(np.zeros(1, np.int64), np.zeros(1, np.int64))

    def on_episode(self) -> list[rr.TimeColumn]:
        """One row on the ``episode`` timeline only: what the slot shows when the cursor is
        on its episode there (logged after its frames, which share that index, it wins the
        tie), and nothing on ``frame`` or ``time``, where the frames are."""
        return [rr.TimeColumn(EPISODE_TIMELINE, sequence=np.full(1, self.episode))]

    def rows(self, frame_index: npt.ArrayLike, offset_ns: npt.ArrayLike) -> list[rr.TimeColumn]:
        """Time columns of rows at frame ``frame_index`` and ``offset_ns`` after the start."""
        frames = np.asarray(frame_index, np.int64)
        offsets = np.asarray(offset_ns, np.int64)
        return [
            rr.TimeColumn(EPISODE_TIMELINE, sequence=np.full(len(frames), self.episode)),
            rr.TimeColumn(FRAME_TIMELINE, sequence=self.frame + frames),
            rr.TimeColumn(TIME_TIMELINE,
                          duration=(self.time_ns + offsets).astype("timedelta64[ns]")),
        ]

    def after(self, frames: int, duration_ns: int) -> Placement:
        """The slot that follows one of ``frames`` frames lasting ``duration_ns``."""
        return Placement(self.episode + 1, self.frame + max(frames, 1),
                         self.time_ns + max(duration_ns, 0) + EPISODE_GAP_NS)


@dataclass(frozen=True)
class Logged:
    """What one logger call sent: its entity paths, counts, and the next free slot."""

    entities: frozenset[str] = frozenset()
    """Every entity path the call logged data to (static context excluded)."""
    next: Placement = field(default_factory=Placement)
    """The slot after this one (for the next episode of the same recording)."""
    counts: dict[str, int] = field(default_factory=dict)
    """What was logged, by name (``people``, ``path_points``, ``tree_segments``, ...)."""
    metrics: dict[str, float] = field(default_factory=dict)
    """A result's measured values (μ, social metrics, stats), by name; {} otherwise."""
    titles: tuple[str, ...] = ()
    """A run's sample predictions, as their views name them (``<episode id> (MSE x)``)."""
    charts: tuple[tuple[str, str], ...] = ()
    """A run's per-epoch charts, ``(metric, label)`` (``runs/<run>/charts/<metric>``)."""


class Sender:
    """Sends archetypes and columns to one stream, and remembers the paths it touched."""

    def __init__(self, stream: rr.RecordingStream) -> None:
        self.stream = stream
        self.entities: set[str] = set()

    def row(self, entity: str, indexes: Sequence[rr.TimeColumn],
            archetype: rr.AsComponents) -> None:
        """One row of ``archetype`` at the single time point of ``indexes``."""
        columns = []
        for batch in archetype.as_component_batches():
            n = len(batch.as_arrow_array())
            columns.append(rr.ComponentColumn(batch.component_descriptor(), batch, lengths=[n]))
        self.columns(entity, indexes, columns)

    def columns(self, entity: str, indexes: Sequence[rr.TimeColumn],
                columns: Iterable[rr.ComponentColumn]) -> None:
        """Columns (one row per index value) sent in one call, or held by the stream's
        :class:`~hapdata.inspect.batching.Batcher` while one is active."""
        batcher = batching.active(self.stream)
        if batcher is not None:
            batcher.send(entity, indexes, list(columns))
        else:
            self.stream.send_columns(entity, indexes, list(columns))
        self.entities.add(entity)

    def put(self, entity: str, indexes: Sequence[rr.TimeColumn] | None,
            archetype: rr.AsComponents) -> None:
        """:meth:`row` at ``indexes``, or :meth:`static` when they are None."""
        if indexes is None:
            self.static(entity, archetype)
            self.entities.add(entity)
        else:
            self.row(entity, indexes, archetype)

    def static(self, entity: str, archetype: rr.AsComponents) -> None:
        """Static data (the annotation context, view coordinates, series styles), not sent
        again while a batcher is active and the entity already has exactly it."""
        batcher = batching.active(self.stream)
        if batcher is not None and batcher.repeated_static(entity, archetype):
            return
        self.stream.log(entity, archetype, static=True)
