"""What an evaluation reads: results directories (one approach each), their results files,
and the episode each result was planned on.

An **approach** is one results directory, as ``hapdata plan -o DIR`` writes it: its name is
the folder's name (or the ``name`` key of its ``plan.json``, where one is set), its
description comes from ``plan.json`` (cost, bias, model). A **test set** label groups
results: by default the name of the folder that holds the results directory
(``results/set1/fcn-rrtstar`` is approach ``fcn-rrtstar`` of set ``set1``, the layout
``hapdata reproduce`` writes), or one label for everything (``sets="none"``: ``all``), or a
split's name when results are filtered by a split part (:class:`SplitFilter`).

The demonstration of a result is the episode its metadata names (:mod:`hapdata.references`):
with ``episodes_dir``, the file of that name there; else the path recorded in
``episode_file``, relative to the result's folder (results written since hapdata recorded
relative paths), else as written (older results: absolute, or relative to the working
folder). Where the result records the episode's SHA-256, a candidate with that hash is
preferred; when none has it, the first one found is used and a warning says the episode
changed since it was planned on.
"""

from __future__ import annotations

import functools
import json
import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from hapdata.errors import ConfigError, FileError
from hapdata.files import walk_mcap
from hapdata.references import resolve_from, sha256_file

log = logging.getLogger(__name__)

SetSource = Literal["parent", "none"]
SET_SOURCES: tuple[SetSource, ...] = ("parent", "none")
ALL_SET = "all"
"""Test-set label of every result with ``sets="none"``."""
PLAN_FILE = "plan.json"


@dataclass(frozen=True)
class SplitFilter:
    """Keep only results whose episode is in one part of a split; label them by the split."""

    dataset_dir: Path
    """The dataset folder (holding ``splits/<name>.json``)."""
    name: str
    """The split's name."""
    part: str = "test"
    """The part whose episodes are kept."""

    @classmethod
    def from_file(cls, split_file: str | os.PathLike[str], part: str = "test") -> SplitFilter:
        """From the path of a split file, ``DATASET_DIR/splits/NAME.json``."""
        p = Path(split_file)
        if p.suffix != ".json" or p.parent.name != "splits":
            raise ConfigError(f"--split {p}: expected a split file DATASET_DIR/splits/NAME.json")
        return cls(p.parent.parent, p.stem, part)

    def episode_ids(self) -> frozenset[str]:
        from hapdata.dataset import load_split

        parts = load_split(self.dataset_dir, self.name)
        if self.part not in parts:
            raise ConfigError(f"split {self.name!r} has no part {self.part!r} "
                              f"(parts: {', '.join(sorted(parts))})")
        return frozenset(parts[self.part])


@dataclass(frozen=True)
class ResultsDir:
    """One approach's results directory."""

    path: Path
    approach: str
    """The approach's name (the folder's, or ``plan.json``'s ``name``)."""
    test_set: str
    """The test-set label of its results."""
    description: str
    """How it planned, from ``plan.json`` ('' without one)."""
    files: tuple[Path, ...]
    """Its results files: every ``*.mcap`` under it, by the rule of
    :func:`hapdata.files.find_mcap_files` (recursive, hidden names skipped, sorted)."""


def describe_plan(plan: dict[str, object]) -> str:
    """One line from a ``plan.json`` record: its ``description`` (what the approach is, in
    words, where the planner was given one), then cost, bias, budget and model."""
    config = plan.get("config")
    if not isinstance(config, dict):
        return ""
    said = plan.get("description")
    prefix = f"{said}: " if isinstance(said, str) and said else ""
    cost = "the learned map's" if plan.get("cost_map") else config.get("cost", "?")
    words = [f"RRT* on {cost} cost"]
    bias = config.get("bias", 0.0)
    words.append(f"bias {bias}" if bias else "uniform sampling")
    if config.get("max_iterations"):
        words.append(f"{config['max_iterations']} iterations")
    if config.get("max_time_s"):
        words.append(f"{config['max_time_s']} s")
    if plan.get("model"):
        words.append(f"model {Path(str(plan['model'])).name}")
    return prefix + ", ".join(words)


def read_plan_record(folder: Path) -> dict[str, object]:
    """``folder/plan.json`` as a dict ({} without one; a bad one is a ``FileError``)."""
    path = folder / PLAN_FILE
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileError(path, f"cannot read the planning record: {exc}") from exc
    if not isinstance(data, dict):
        raise FileError(path, "not a planning record (expected a JSON object)")
    return data


def results_dir(path: str | os.PathLike[str], *, sets: SetSource = "parent",
                test_set: str | None = None) -> ResultsDir:
    """The :class:`ResultsDir` at ``path`` (``ConfigError`` if it is not a folder)."""
    folder = Path(path)
    if not folder.is_dir():
        raise ConfigError(f"{folder}: not a results directory (no such folder)")
    if sets not in SET_SOURCES:
        raise ConfigError(f"--sets {sets!r}: expected one of {', '.join(SET_SOURCES)}")
    plan = read_plan_record(folder)
    name = plan.get("name")
    approach = name if isinstance(name, str) and name else folder.resolve().name
    if test_set is None:
        test_set = folder.resolve().parent.name if sets == "parent" else ALL_SET
    files = tuple(walk_mcap(folder))
    return ResultsDir(folder, approach, test_set, describe_plan(plan), files)


def results_dirs(paths: Sequence[str | os.PathLike[str]], *, sets: SetSource = "parent",
                 test_set: str | None = None) -> list[ResultsDir]:
    """The results directories of ``paths``, checked: every (test set, approach) once."""
    if not paths:
        raise ConfigError("no results directories given")
    found = [results_dir(p, sets=sets, test_set=test_set) for p in paths]
    seen: dict[tuple[str, str], Path] = {}
    for d in found:
        key = (d.test_set, d.approach)
        if key in seen:
            raise ConfigError(f"{d.path}: approach {d.approach!r} of set {d.test_set!r} is "
                              f"also {seen[key]}; rename one folder")
        seen[key] = d.path
    return found


@functools.lru_cache(maxsize=64)
def _file_sha256(key: tuple[str, int, int]) -> str:
    return sha256_file(key[0])


def _sha256_of(path: Path) -> str:
    """The file's SHA-256, once per (path, size, mtime); '' if it cannot be read (the
    reader then says why)."""
    try:
        st = path.stat()
        return _file_sha256((str(path), st.st_size, st.st_mtime_ns))
    except OSError:
        return ""


def episode_candidates(episode_file: str, result_file: Path,
                       episodes_dir: Path | None = None) -> list[Path]:
    """Where the episode a result names may be, in the order of the module docstring."""
    named = Path(episode_file)
    out = [episodes_dir / named.name] if episodes_dir is not None else []
    # (links resolved: ``results/set/fcn/../../../episodes/a.mcap`` reads as the file it is)
    out.append(Path(os.path.realpath(resolve_from(episode_file, result_file.parent))))
    out.append(named)
    unique: dict[Path, Path] = {}
    for c in out:
        unique.setdefault(c, c)
    return list(unique)


def locate_episode(episode_file: str, result_file: Path,
                   episodes_dir: Path | None = None, sha256: str = "") -> Path:
    """The episode file a result names (see the module docstring)."""
    if not episode_file:
        raise FileError(result_file, "the result names no episode file (episode_file is empty)")
    found = [c for c in episode_candidates(episode_file, result_file, episodes_dir)
             if c.is_file()]
    if not found:
        where = f" (nor in {episodes_dir})" if episodes_dir is not None else ""
        raise FileError(result_file, f"its episode {episode_file} (relative to this result, "
                                     f"or as written) is not there{where}; pass "
                                     f"--episodes DIR")
    if sha256:
        same = next((c for c in found if _sha256_of(c) == sha256), None)
        if same is not None:
            return same
        log.warning("%s: its episode %s has changed since it was planned on (SHA-256 "
                    "differs); measuring against the file as it is now", result_file, found[0])
    return found[0]
