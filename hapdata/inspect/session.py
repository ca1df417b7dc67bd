"""Everything ``hapdata inspect`` was given, into one recording: :func:`inspect_paths`.

One recording for all the paths: each episode gets a slot (``episode`` index, its frames on
``frame``, its clock on ``time``, end to end), its results are logged in the same slot, and
entities a slot does not log are cleared at its start, so a scrub never shows the previous
episode's leftovers. Training runs go under ``runs/<name>/`` on the ``epoch`` timeline.
Episodes are read (optionally by reader processes, a few slots ahead) and logged one at a
time. The rows of consecutive episodes go out joined, one chunk per entity for many
episodes (:mod:`hapdata.inspect.batching`: a web viewer's first render grows with the number
of chunks, far more than with their bytes); the first episode goes at once, so a watching
viewer shows it while the rest is read, and memory stays under the batches' bound (192 MiB
held) plus a few episodes whatever the number of files.

Why one recording rather than one per episode: Rerun 0.41 writes one recording per file
sink, and two recordings do not go into one ``.rrd`` by appending (concatenated ``.rrd``
streams fail ``rerun rrd verify`` and ``RrdReader``: their footers index one stream each;
measured). Merging per-episode files (``rerun rrd merge``) would hold them all in memory.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import rerun as rr

from hapdata.command_report import Failure
from hapdata.errors import HapdataError
from hapdata.inspect.batching import batched
from hapdata.inspect.blueprint import Contents, default_blueprint
from hapdata.inspect.comparison import Compared, log_comparison
from hapdata.inspect.context import log_context
from hapdata.inspect.entities import path_part
from hapdata.inspect.episode import log_episode
from hapdata.inspect.loading import SlotData, read_slots
from hapdata.inspect.overview import EpisodeRow, log_overview
from hapdata.inspect.palette import plan_color, plan_color_name
from hapdata.inspect.placement import Placement, Sender
from hapdata.inspect.result import log_result
from hapdata.inspect.run import log_run
from hapdata.inspect.sources import Slot, Sources, find_sources, plan_slots

TREES_MAX_EPISODES = 20
"""By default the planners' trees go in up to this many episodes: past it they are most of the
recording's bytes (22,000-edge trees of 8 approaches: 200 of 240 MB at 50 episodes) and the
web viewer's first render waits on them (``benchmarks/inspect_scale.py``, BENCHMARKS.md)."""


@dataclass(frozen=True)
class InspectReport:
    """What went into the recording, and what could not (a
    :class:`hapdata.command_report.Report`)."""

    episodes: int = 0
    results: int = 0
    runs: int = 0
    failures: tuple[Failure, ...] = ()
    """Each path or file that could not be used or read (``"<file>: <reason>"``)."""
    notes: tuple[str, ...] = ()
    """Things worth saying that are not failures (a run without sample predictions)."""
    contents: Contents = field(default_factory=Contents)
    """What the default blueprint was built for."""
    counts: dict[str, int] = field(default_factory=dict)
    """Totals of the loggers' counts (``frames``, ``people``, ``tree_segments``, ...)."""

    @property
    def ok(self) -> bool:
        """True when every path given was used and every file read."""
        return not self.failures

    def summary_lines(self) -> list[str]:
        """What went in: episodes (frames), results, runs, and how many failed."""
        return [f"{self.episodes} episodes ({self.counts.get('frames', 0)} frames), "
                f"{self.results} results, {self.runs} runs"
                + (f"; {len(self.failures)} failed" if self.failures else "")]


Progress = Callable[[str], None]
"""Called with each file's path as it is logged."""


def _add(total: dict[str, int], counts: dict[str, int]) -> None:
    for k, v in counts.items():
        total[k] = total.get(k, 0) + v


@dataclass
class _Session:
    stream: rr.RecordingStream
    frames: bool
    prefix: str
    trees: bool
    progress: Progress | None
    failures: list[Failure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    counts: dict[str, int] = field(default_factory=dict)
    plans: dict[str, int] = field(default_factory=dict)
    """Result name -> its colour index, in the order first seen."""
    predictions: dict[str, None] = field(default_factory=dict)
    """Result names with a prediction in some slot."""
    episodes: int = 0
    results: int = 0
    with_frames: bool = False
    at: Placement = field(default_factory=Placement)
    previous: frozenset[str] = frozenset()
    rows: list[EpisodeRow] = field(default_factory=list)
    """Each slot's episode and its results' measured values (the per-episode charts)."""
    sent_first: bool = False
    """Whether the first slot with data has been sent (not held for a batch)."""

    def tell(self, path: os.PathLike[str]) -> None:
        if self.progress is not None:
            self.progress(os.fspath(path))

    def slot(self, data: SlotData) -> None:
        self.failures.extend(data.failures)
        entities: set[str] = set()
        following = self.at.after(0, 0)
        if data.episode is not None:
            if data.slot.episode is not None:
                self.tell(data.slot.episode.path)
            logged = log_episode(data.episode, self.stream, prefix=self.prefix, at=self.at,
                                 frames=self.frames, context=False)
            entities |= logged.entities
            following = logged.next
            _add(self.counts, logged.counts)
            self.episodes += 1
            self.with_frames |= logged.counts.get("frames", 0) > 0
        compared = []
        for source, result in data.results:
            self.tell(source.path)
            index = self.plans.setdefault(source.name, len(self.plans))
            logged = log_result(result, self.stream, prefix=self.prefix, at=self.at,
                                name=source.name, color=plan_color(index), layer=index,
                                episode=data.episode, context=False, tree=self.trees)
            entities |= logged.entities
            _add(self.counts, logged.counts)
            if result.prediction is not None:
                self.predictions[source.name] = None
            compared.append(Compared(source.name, result, plan_color(index),
                                     plan_color_name(index), logged.metrics))
            self.results += 1
        episode_id = (data.episode.metadata.episode_id if data.episode is not None
                      else data.results[0][1].metadata.episode_id if data.results else "")
        entities |= log_comparison(compared, self.stream, episode_id=episode_id,
                                   prefix=self.prefix, at=self.at).entities
        if not entities:
            return
        self.rows.append(EpisodeRow(self.at.episode, episode_id,
                                    {c.name: dict(c.metrics) for c in compared}))
        start = self.at.start()
        clear = Sender(self.stream)
        for entity in sorted(self.previous - entities):
            clear.columns(entity, start, rr.Clear.columns(is_recursive=[False]))
        self.previous = frozenset(entities)
        self.at = following


def planned_contents(slots: Sequence[Slot], *, frames: bool = True,
                     trees: bool = True) -> Contents:
    """What the episode slots will hold, from the files' metadata and summaries alone (no
    messages read): the layout, sent before the data (:func:`inspect_sources`)."""
    plans: dict[str, None] = {}
    predictions: dict[str, None] = {}
    for slot in slots:
        for result in slot.results:
            plans.setdefault(result.name, None)
            if result.prediction:
                predictions.setdefault(result.name, None)
    return Contents(episodes=bool(slots),
                    frames=frames and any(s.episode is not None and s.episode.frames > 0
                                          for s in slots),
                    plans=tuple(plans), predictions=tuple(predictions), slots=len(slots),
                    trees=trees)


def log_sources(sources: Sources, stream: rr.RecordingStream, *, frames: bool = True,
                samples: int = 3, prefix: str = "", workers: int | None = None,
                progress: Progress | None = None, slots: Sequence[Slot] | None = None,
                trees: bool = True) -> InspectReport:
    """Log what :func:`~hapdata.inspect.sources.find_sources` found into ``stream``.

    A file that cannot be read is reported in :attr:`InspectReport.failures` and the others
    are logged. ``frames=False`` leaves out the episodes' time series, ``trees=False`` the
    results' planner trees (and the Trees tab); ``samples`` is the
    number of sample predictions per training run; ``workers`` the reader processes
    (:func:`~hapdata.inspect.loading.read_slots`; None: read in this process); ``slots``
    the episode slots when already planned (:func:`~hapdata.inspect.sources.plan_slots`).
    """
    log_context(stream, prefix=prefix)
    session = _Session(stream, frames, prefix, trees, progress,
                       failures=list(sources.failures))
    planned = plan_slots(sources) if slots is None else slots
    with batched(stream) as batcher:
        for data in read_slots(planned, frames=frames, workers=workers):
            session.slot(data)
            batcher.next_slot()
            if session.episodes + session.results and not session.sent_first:
                # The first episode at once: a viewer that is watching shows it while the
                # others are read and sent in larger batches.
                batcher.flush()
                session.sent_first = True
    approaches = [(name, plan_color(index)) for name, index in session.plans.items()]
    log_overview(session.rows, approaches, stream, prefix=prefix)
    runs: list[tuple[str, tuple[str, ...]]] = []
    charts: list[tuple[str, tuple[tuple[str, str], ...]]] = []
    for run in sources.runs:
        session.tell(run.path)
        name = path_part(run.path.resolve().name)
        if any(name == r for r, _ in runs):
            name = f"{name}_{len(runs) + 1}"
        try:
            logged = log_run(run.path, stream, prefix=prefix, samples=samples, name=name,
                             context=False)
        except HapdataError as exc:
            session.failures.append(Failure(str(run.path), str(exc)))
            continue
        if logged.counts.get("sample_errors"):
            session.notes.append(f"{run.path}: no sample predictions (see the run's summary)")
        runs.append((name, logged.titles))
        charts.append((name, logged.charts))
        _add(session.counts, logged.counts)
    contents = Contents(episodes=session.episodes + session.results > 0,
                        frames=session.with_frames, plans=tuple(session.plans),
                        slots=len(session.rows),
                        predictions=tuple(session.predictions), runs=tuple(runs),
                        run_charts=tuple(charts), trees=trees)
    return InspectReport(session.episodes, session.results, len(runs),
                         tuple(session.failures), tuple(session.notes), contents,
                         session.counts)


def inspect_sources(sources: Sources, stream: rr.RecordingStream, *, frames: bool = True,
                    samples: int = 3, prefix: str = "", blueprint: bool = True,
                    workers: int | None = None, progress: Progress | None = None,
                    opening: str = "scene", trees: bool | None = None) -> InspectReport:
    """:func:`log_sources` with (``blueprint``) the default layout
    (:func:`~hapdata.inspect.blueprint.default_blueprint`, open on ``opening``), made active.

    ``trees``: whether the results' planner trees go in; None (the default) includes them
    up to :data:`TREES_MAX_EPISODES` episodes and says so in the report's notes past that.

    The layout goes first, made from the files' summaries (:func:`planned_contents`): a
    viewer shows the first episode in it as soon as that episode has arrived, instead of
    its own guess at a layout until the whole recording has arrived (where a blueprint
    sent last leaves it). It is sent again at the end only where what was logged differs
    (training runs, files that failed)."""
    slots = plan_slots(sources)
    notes: tuple[str, ...] = ()
    if trees is None:
        trees = len(slots) <= TREES_MAX_EPISODES or opening == "trees"
        if not trees and any(slot.results for slot in slots):
            notes = (f"the planners' trees are left out: {len(slots)} episodes, more than "
                     f"{TREES_MAX_EPISODES} (--trees puts them in; the recording then opens "
                     "about twice as slowly, docs/inspect.md)",)
    planned = planned_contents(slots, frames=frames, trees=trees) if slots else None

    def send(contents: Contents) -> None:
        stream.send_blueprint(default_blueprint(contents, prefix=prefix, opening=opening),
                              make_active=True, make_default=True)

    if blueprint and planned is not None:
        send(planned)
    report = log_sources(sources, stream, frames=frames, samples=samples, prefix=prefix,
                         workers=workers, progress=progress, slots=slots, trees=trees)
    if blueprint and report.contents != planned:
        send(report.contents)
    return dataclasses.replace(report, notes=(*notes, *report.notes)) if notes else report


def inspect_paths(paths: Sequence[str | os.PathLike[str]], stream: rr.RecordingStream, *,
                  frames: bool = True, samples: int = 3, prefix: str = "",
                  blueprint: bool = True, workers: int | None = None,
                  progress: Progress | None = None) -> InspectReport:
    """Find, log and lay out ``paths`` (episodes, results, folders, run directories).

    What ``hapdata inspect`` does, for any recording stream (saving, spawned, served, or a
    notebook's): :func:`~hapdata.inspect.sources.find_sources` then
    :func:`inspect_sources`.
    """
    return inspect_sources(find_sources(paths), stream, frames=frames, samples=samples,
                           prefix=prefix, blueprint=blueprint, workers=workers,
                           progress=progress)
