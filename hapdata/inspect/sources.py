"""What ``hapdata inspect PATH...`` was given: episodes, results and runs, and their slots.

:func:`find_sources` classifies each path without reading its messages (an MCAP file's
hapdata metadata record says whether it is an episode or a result; a folder with
``metrics.csv`` and ``config.json`` is a training run; any other folder is searched for
both, by the rule every command follows: :func:`hapdata.files.find_mcap_files`). A path
that is none of these, or an MCAP file that does not open, becomes one failure line; the
rest are kept.

:func:`plan_slots` puts each episode in a slot, in the order found, with the results made on
it (matched by the episode file they name, else by episode id). A result whose episode was
not given is placed with the episode its metadata names when that file can be found (as
recorded, relative to the current folder, the result's folder or the folder above it; or by
its file name next to the result or one folder up), else alone.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from hapdata.command_report import Failure
from hapdata.errors import HapdataError
from hapdata.files import walk_mcap
from hapdata.inspect.entities import path_part, plan_name
from hapdata.inspect.run import is_run_dir
from hapdata.mcapio import McapFile


@dataclass(frozen=True)
class EpisodeSource:
    """An episode file."""

    path: Path
    episode_id: str
    frames: int = 0
    """Its frames, from the file's summary (what the layout is made for before reading)."""


@dataclass(frozen=True)
class ResultSource:
    """A planning-result file and what its metadata says about it."""

    path: Path
    episode_id: str
    episode_file: str
    """The episode file the plan was made on, as recorded (may be relative or gone)."""
    name: str
    """Sub-tree name: the approach's folder (``fcn-rrtstar``) or the planner's name
    (``rrtstar_prediction_bias70``), unique within its slot (:func:`approach_names`)."""
    prediction: bool = False
    """Whether the file holds a prediction grid (from its summary)."""


@dataclass(frozen=True)
class RunSource:
    """A training run directory."""

    path: Path


@dataclass(frozen=True)
class Sources:
    """Everything found, in order, and one line per path that could not be used."""

    episodes: tuple[EpisodeSource, ...] = ()
    results: tuple[ResultSource, ...] = ()
    runs: tuple[RunSource, ...] = ()
    failures: tuple[Failure, ...] = ()
    """Each path that could not be used."""

    def __bool__(self) -> bool:
        return bool(self.episodes or self.results or self.runs)


@dataclass(frozen=True)
class Slot:
    """One episode slot of the recording: an episode (or none) and its results."""

    episode: EpisodeSource | None
    results: tuple[ResultSource, ...] = field(default_factory=tuple)


@dataclass
class _Found:
    episodes: list[EpisodeSource] = field(default_factory=list)
    results: list[ResultSource] = field(default_factory=list)
    runs: list[RunSource] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)
    seen: set[Path] = field(default_factory=set)

    def add(self, path: Path) -> None:
        key = path.resolve()
        if key in self.seen:
            return
        self.seen.add(key)
        if path.is_dir():
            self.runs.append(RunSource(path))
            return
        try:
            with McapFile(path) as file:
                record = file.record
                if file.kind == "episode":
                    self.episodes.append(EpisodeSource(path, record.get("episode_id", ""),
                                                       file.frame_count()))
                    return
                prediction = file.has_prediction()
                bias = float(record.get("bias", "0") or 0)
        except HapdataError as exc:
            self.failures.append(Failure(str(path), str(exc)))
            return
        except ValueError as exc:  # a bias that is not a number
            self.failures.append(Failure(str(path), f"{path}: malformed result metadata: {exc}"))
            return
        cost = "costmap" if _cost_map(record) else record.get("cost", "")
        name = plan_name(record.get("planner", ""), cost, bias)
        self.results.append(ResultSource(path, record.get("episode_id", ""),
                                         record.get("episode_file", ""), name, prediction))


def _cost_map(record: dict[str, str]) -> bool:
    """Whether a result was planned on a learned cost map (its params say so; the name is
    then ``..._costmap``, as :func:`hapdata.inspect.result.result_name` gives it)."""
    try:
        params = json.loads(record.get("params", "{}"))
    except json.JSONDecodeError:
        return False
    return isinstance(params, dict) and params.get("cost_map") is True


def find_sources(paths: Sequence[str | os.PathLike[str]]) -> Sources:
    """Classify ``paths`` (files and folders) as described in the module docstring."""
    found = _Found()
    for raw in paths:
        path = Path(raw)
        if not path.exists():
            found.failures.append(Failure(str(path), f"{path}: no such file or folder"))
        elif path.is_dir() and not is_run_dir(path):
            items = walk_mcap(path, claim=is_run_dir)
            if not items:
                found.failures.append(Failure(str(path), f"{path}: no episodes, results or "
                                                         "training runs in this folder"))
            for item in items:
                found.add(item)
        else:
            found.add(path)
    return Sources(tuple(found.episodes), tuple(approach_names(found.results)),
                   tuple(found.runs), tuple(found.failures))


def approach_names(results: Sequence[ResultSource]) -> list[ResultSource]:
    """The results named by their approach where the folders say it: results laid out one
    folder per approach (``hapdata reproduce``'s ``results/<set>/<approach>/``, the demo's)
    take their folder's name (``fcn-rrtstar``), which is what the report calls them: when
    they lie in two or more sibling folders and nowhere else. Otherwise (one folder, or
    folders that are not siblings) each keeps the planner's name
    (``rrtstar_prediction_bias70``)."""
    folders = {r.path.parent.resolve() for r in results}
    names = {path_part(f.name) for f in folders}
    siblings = len({f.parent for f in folders}) == 1
    if len(folders) < 2 or not siblings or len(names) < len(folders):
        return list(results)
    return [replace(r, name=path_part(r.path.parent.resolve().name)) for r in results]


def _candidates(result: ResultSource) -> list[Path]:
    recorded = Path(result.episode_file)
    here = result.path.parent
    out = [recorded, here / recorded, here.parent / recorded, here / recorded.name,
           here.parent / recorded.name]
    return [p for p in out if result.episode_file and p.is_file()]


def _episode_for(result: ResultSource, by_path: dict[Path, int], by_id: dict[str, int]
                 ) -> int | None:
    for path in _candidates(result):
        index = by_path.get(path.resolve())
        if index is not None:
            return index
    return by_id.get(result.episode_id)


def _unique_names(results: list[ResultSource]) -> tuple[ResultSource, ...]:
    taken: dict[str, int] = {}
    out = []
    for r in results:
        n = taken.get(r.name, 0) + 1
        taken[r.name] = n
        name = r.name if n == 1 else f"{r.name}_{n}"
        out.append(replace(r, name=name))
    return tuple(out)


def _open_episode(path: Path) -> EpisodeSource | None:
    try:
        with McapFile(path) as file:
            if file.kind == "episode":
                return EpisodeSource(path, file.record.get("episode_id", ""),
                                     file.frame_count())
    except HapdataError:
        return None
    return None


def plan_slots(sources: Sources) -> list[Slot]:
    """The recording's episode slots, as described in the module docstring."""
    episodes = list(sources.episodes)
    attached: list[list[ResultSource]] = [[] for _ in episodes]
    by_path = {e.path.resolve(): i for i, e in enumerate(episodes)}
    by_id: dict[str, int] = {}
    for i, e in enumerate(episodes):
        by_id.setdefault(e.episode_id, i)
    alone: list[ResultSource] = []
    for result in sources.results:
        index = _episode_for(result, by_path, by_id)
        if index is None:
            found = next((e for e in map(_open_episode, _candidates(result)) if e), None)
            if found is not None:
                index = len(episodes)
                episodes.append(found)
                attached.append([])
                by_path[found.path.resolve()] = index
                by_id.setdefault(found.episode_id, index)
        if index is None:
            alone.append(result)
        else:
            attached[index].append(result)
    slots = [Slot(e, _unique_names(rs)) for e, rs in zip(episodes, attached, strict=True)]
    slots += [Slot(None, _unique_names([r])) for r in alone]
    return slots
