"""Reading the slots' files: in this process, or ahead of the logging in worker processes.

Decoding an episode's messages (the MCAP reader) costs about twice what logging it to
Rerun does. With ``workers`` > 1 the files are read by :func:`hapdata.executor.iter_batch`
workers while this process logs: outcomes come back in order, at most ``2 * workers`` slots
ahead, so memory stays bounded. The default is to read in this process: on the project's
2 shared cores the pool's start-up (each worker imports rerun and numba) and the pickling
cost more than the overlap saves (``benchmarks/inspect.py``: 100 real episodes in 6.5-9.8 s
in one process, 10-12 s with two readers, at a load average of 5); on an idle machine with
more cores, ``--workers 2`` or more pays.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from hapdata.command_report import Failure
from hapdata.episode import Episode
from hapdata.errors import HapdataError
from hapdata.executor import Done, default_workers, iter_batch
from hapdata.inspect.sources import ResultSource, Slot
from hapdata.mcapio import read_episode, read_result
from hapdata.results import PlanResult


@dataclass(frozen=True)
class SlotJob:
    """What to read for one slot."""

    slot: Slot
    frames: bool


@dataclass(frozen=True)
class SlotData:
    """A slot's files, read: its episode (None when absent or unreadable), its readable
    results, and each file that could not be read."""

    slot: Slot
    episode: Episode | None
    results: tuple[tuple[ResultSource, PlanResult], ...] = ()
    failures: tuple[Failure, ...] = ()


def read_slot(job: SlotJob) -> SlotData:
    """Read one slot's episode and results; unreadable files become failure lines."""
    failures: list[Failure] = []
    episode = None
    if job.slot.episode is not None:
        try:
            episode = read_episode(job.slot.episode.path, frames=job.frames)
        except HapdataError as exc:
            failures.append(Failure(str(job.slot.episode.path), str(exc)))
    results = []
    for source in job.slot.results:
        try:
            results.append((source, read_result(source.path)))
        except HapdataError as exc:
            failures.append(Failure(str(source.path), str(exc)))
    return SlotData(job.slot, episode, tuple(results), tuple(failures))


def read_slots(slots: Sequence[Slot], *, frames: bool, workers: int | None = None
               ) -> Iterator[SlotData]:
    """The slots' data, in order. ``workers``: reader processes (None or 1: read in this
    process; never more than the slots or the CPUs this process may use)."""
    workers = min(workers or 1, len(slots), default_workers())
    jobs = [SlotJob(slot, frames) for slot in slots]
    if workers <= 1:
        yield from map(read_slot, jobs)
        return
    for outcome in iter_batch(read_slot, jobs, workers=workers, max_in_flight=2 * workers,
                              progress="never"):
        if isinstance(outcome, Done):
            yield outcome.value
        else:  # a worker died under the slot, or a bug: report it as the slot's failure
            failure = outcome.failure(_first_file(outcome.item.slot))
            yield SlotData(outcome.item.slot, None, (), (failure,))


def _first_file(slot: Slot) -> str:
    """The slot's episode file, else its first result's (what a failure of it names)."""
    if slot.episode is not None:
        return str(slot.episode.path)
    return str(slot.results[0].path) if slot.results else ""
