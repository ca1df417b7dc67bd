"""Dataset splits: schemes that assign episodes to parts, and the split files.

A split is a named assignment of episode ids to parts (``train``, ``val``, ``test``, ...),
written as ``DIR/splits/<name>.json`` next to the index::

    {"format": "hapdata.split", "version": 1, "name": "set1", "scheme": "list",
     "params": {...}, "group_by": "scenario",
     "parts": {"train": ["sc1-2017-08-11_10:36:59", ...], "test": [...]},
     "hapdata_version": "0.1.0"}

Episode ids in a part are sorted; parts never share an episode. ``load_split(dir, name)``
returns ``parts``; the train stage reads it (``hapdata train DIR --split NAME``).

Schemes: ``random`` (ratios, seeded), ``kfold`` (k folds, one split per fold), ``list``
(names from text files or a recipe). With ``group_by`` (an index column, e.g. ``scenario``)
``random`` and ``kfold`` move whole groups, so no group is in two parts; an episode with an
empty group value is a group of its own. Assignment is deterministic for a seed and
independent of the order of the episodes on disk.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hapdata import __version__
from hapdata.dataset.index import SPLITS_DIR
from hapdata.errors import ConfigError, FileError, UsageError
from hapdata.files import make_folder, read_text, write_json

SPLIT_FORMAT = "hapdata.split"
SPLIT_VERSION = 1
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")


@dataclass(frozen=True)
class Split:
    """A named assignment of episode ids to parts."""

    name: str
    """File stem under ``splits/`` (letters, digits, ``_ . + -``)."""
    parts: dict[str, tuple[str, ...]]
    """Part name to sorted episode ids."""
    scheme: str = "list"
    """``random``, ``kfold`` or ``list``."""
    params: dict[str, Any] = field(default_factory=dict)
    """The scheme's parameters (ratios, seed, k, fold, list files, recipe)."""
    group_by: str | None = None
    """Index column whose groups were kept whole, or None."""
    allow_overlap: bool = False
    """Accept an episode in two parts (only to reproduce published lists that do this)."""

    def __post_init__(self) -> None:
        check_name(self.name)
        seen: set[str] = set()
        parts: dict[str, tuple[str, ...]] = {}
        for part, ids in self.parts.items():
            if (both := seen.intersection(ids)) and not self.allow_overlap:
                raise ConfigError(f"split {self.name!r}: {sorted(both)[0]!r} is in two parts")
            seen.update(ids)
            parts[str(part)] = tuple(sorted(set(ids)))
        object.__setattr__(self, "parts", parts)

    @property
    def overlap(self) -> list[str]:
        """Episode ids in more than one part (empty unless ``allow_overlap``)."""
        count: dict[str, int] = {}
        for ids in self.parts.values():
            for eid in ids:
                count[eid] = count.get(eid, 0) + 1
        return sorted(e for e, n in count.items() if n > 1)

    def to_dict(self) -> dict[str, Any]:
        return {"format": SPLIT_FORMAT, "version": SPLIT_VERSION, "name": self.name,
                "scheme": self.scheme, "params": self.params, "group_by": self.group_by,
                "parts": {k: list(v) for k, v in self.parts.items()},
                "overlap": self.overlap, "hapdata_version": __version__}


def check_name(name: str) -> str:
    if not _NAME_RE.match(name):
        raise ConfigError(f"invalid split name {name!r} (letters, digits, '_', '.', '+', '-')")
    return name


# --- groups --------------------------------------------------------------------------------

def groups_of(table: pd.DataFrame, group_by: str | None) -> dict[str, list[str]]:
    """Group key to the sorted episode ids of that group (every episode its own group when
    ``group_by`` is None or its value is empty)."""
    if group_by is not None and group_by not in table.columns:
        raise ConfigError(f"--group-by {group_by!r}: not an index column "
                          f"({', '.join(map(str, table.columns))})")
    out: dict[str, list[str]] = {}
    for row in table.itertuples(index=False):
        eid = str(row.episode_id)
        value = "" if group_by is None else getattr(row, group_by)
        key = str(value) if value is not None and str(value) != "" else f"\0{eid}"
        out.setdefault(key, []).append(eid)
    return {k: sorted(v) for k, v in sorted(out.items())}


def _shuffled(keys: Sequence[str], seed: int) -> list[str]:
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(keys))
    return [keys[i] for i in order]


def _targets(n: int, ratios: Sequence[float]) -> list[int]:
    """Largest-remainder rounding of ``n * ratio``: the counts sum to ``n``."""
    total = math.fsum(ratios)
    raw = [n * r / total for r in ratios]
    counts = [math.floor(x) for x in raw]
    rest = sorted(range(len(raw)), key=lambda i: (-(raw[i] - counts[i]), i))
    for i in rest[: n - sum(counts)]:
        counts[i] += 1
    return counts


def _assign(groups: Mapping[str, list[str]], order: Sequence[str],
            targets: Sequence[int]) -> list[list[str]]:
    """Groups, in ``order``, each to the part furthest below its target (first on ties)."""
    parts: list[list[str]] = [[] for _ in targets]
    for key in order:
        deficit = [t - len(p) for t, p in zip(targets, parts, strict=True)]
        best = max(range(len(parts)), key=lambda i: (deficit[i], -i))
        parts[best].extend(groups[key])
    return parts


def default_part_names(n: int) -> tuple[str, ...]:
    if n == 2:
        return ("train", "test")
    if n == 3:
        return ("train", "val", "test")
    return tuple(f"part{i}" for i in range(n))


def split_random(table: pd.DataFrame, ratios: Sequence[float], *, seed: int = 0,
                 group_by: str | None = None, part_names: Sequence[str] | None = None,
                 name: str = "random") -> Split:
    """Parts of (about, with groups) ``ratios`` of the episodes, drawn with ``seed``."""
    if len(ratios) < 2 or any(not (r >= 0 and math.isfinite(r)) for r in ratios) \
            or math.fsum(ratios) <= 0:
        raise UsageError(f"--ratios: expected two or more non-negative numbers, got "
                         f"{list(ratios)}")
    names = tuple(part_names) if part_names else default_part_names(len(ratios))
    if twice := sorted({n for n in names if names.count(n) > 1}):
        raise UsageError(f"--parts {','.join(names)}: part {twice[0]!r} is named twice")
    if len(names) != len(ratios):
        raise UsageError(f"--parts {','.join(names)}: {len(names)} names for "
                         f"{len(ratios)} --ratios {list(ratios)}")
    groups = groups_of(table, group_by)
    targets = _targets(len(table), ratios)
    parts = _assign(groups, _shuffled(list(groups), seed), targets)
    return Split(name, dict(zip(names, map(tuple, parts), strict=True)), "random",
                 {"ratios": list(ratios), "seed": seed}, group_by)


def split_kfold(table: pd.DataFrame, k: int, *, seed: int = 0, group_by: str | None = None,
                name: str | None = None) -> list[Split]:
    """``k`` splits ``<name>-fold<i>``: fold ``i`` is ``test``, the other folds ``train``."""
    if k < 2:
        raise ConfigError(f"-k: expected at least 2 folds, got {k}")
    groups = groups_of(table, group_by)
    if len(groups) < k:
        raise ConfigError(f"-k {k}: only {len(groups)} groups to spread over {k} folds")
    # Largest groups first (ties in seeded random order), each to the emptiest fold: folds
    # as even as whole groups allow.
    order = sorted(_shuffled(list(groups), seed), key=lambda g: -len(groups[g]))
    folds = _assign(groups, order, _targets(len(table), [1.0] * k))
    base = name or f"kfold{k}"
    out = []
    for i in range(k):
        train = [e for j, f in enumerate(folds) if j != i for e in f]
        out.append(Split(f"{base}-fold{i}", {"train": tuple(train), "test": tuple(folds[i])},
                         "kfold", {"k": k, "fold": i, "seed": seed}, group_by))
    return out


MISSING_SHOWN = 5
"""Missing names a report lists before it says how many more there are."""


@dataclass(frozen=True)
class ListMatch:
    """How many of a part's listed names were found among the episodes."""

    part: str
    listed: int
    found: int
    missing: tuple[str, ...]

    def missing_text(self, shown: int = MISSING_SHOWN) -> str:
        """The missing names, the first ``shown`` of them and how many more (``""`` when
        none is missing): ``"missing: a.bag, b.bag and 3 more"``."""
        if not self.missing:
            return ""
        head = ", ".join(self.missing[:shown])
        more = len(self.missing) - shown
        return f"missing: {head}" + (f" and {more} more" if more > 0 else "")

    def describe(self) -> str:
        """One line: ``"train: 3 of 5 listed names present; missing: x, y"``."""
        text = f"{self.part}: {self.found} of {self.listed} listed names present"
        return text + (f"; {self.missing_text()}" if self.missing else "")


def check_lists(split: Split, matches: Sequence[ListMatch]) -> None:
    """Refuse a split made from lists that has an empty part (every name of its list
    missing, or an empty list): a :class:`~hapdata.errors.ConfigError` naming the split,
    the part and the first missing names."""
    for m in matches:
        if m.found == 0:
            why = (f"none of its {m.listed} listed names is an episode here ("
                   f"{m.missing_text()})" if m.listed else "its list is empty")
            raise ConfigError(f"split {split.name!r}: part {m.part!r} would be empty: {why}")


def name_lookup(table: pd.DataFrame) -> dict[str, str]:
    """Every name an episode answers to (id, source, file name and stem) to its episode id."""
    out: dict[str, str] = {}
    for row in table.itertuples(index=False):
        eid = str(row.episode_id)
        file = Path(str(row.file))
        for alias in (eid, str(row.source), file.name, file.stem):
            out.setdefault(alias, eid)
    return out


def split_lists(table: pd.DataFrame, lists: Mapping[str, Sequence[str]], *, name: str = "list",
                params: dict[str, Any] | None = None, group_by: str | None = None,
                allow_overlap: bool = False) -> tuple[Split, list[ListMatch]]:
    """Parts from lists of episode ids or source names; names not present are reported.

    A name listed in two parts is an error unless ``allow_overlap`` (then the split keeps it
    in both and its file lists it under ``overlap``).
    """
    lookup = name_lookup(table)
    parts: dict[str, tuple[str, ...]] = {}
    matches = []
    for part, names in lists.items():
        found = [lookup[n] for n in names if n in lookup]
        missing = tuple(n for n in names if n not in lookup)
        parts[part] = tuple(dict.fromkeys(found))
        matches.append(ListMatch(part, len(names), len(parts[part]), missing))
    return Split(name, parts, "list", params or {}, group_by, allow_overlap), matches


def read_name_list(path: Path) -> list[str]:
    """Names from a text file: one per line; blank lines and ``#`` comments ignored."""
    text = read_text(path, what="the list")
    names = [line.split("#", 1)[0].strip() for line in text.splitlines()]
    return [n for n in names if n]


def leaked_groups(split: Split, table: pd.DataFrame, group_by: str) -> list[str]:
    """Group values found in more than one part of a split."""
    value = dict(zip(table["episode_id"].astype(str), table[group_by].astype(str), strict=True))
    where: dict[str, set[str]] = {}
    for part, ids in split.parts.items():
        for eid in ids:
            if value.get(eid, ""):
                where.setdefault(value[eid], set()).add(part)
    return sorted(g for g, parts in where.items() if len(parts) > 1)


def part_counts(split: Split, table: pd.DataFrame,
                group_by: str | None) -> dict[str, tuple[int, int]]:
    """Part to ``(episodes, groups)``."""
    groups = groups_of(table, group_by)
    group_of = {e: g for g, ids in groups.items() for e in ids}
    return {part: (len(ids), len({group_of.get(e, e) for e in ids}))
            for part, ids in split.parts.items()}


# --- files ---------------------------------------------------------------------------------

def split_path(folder: str | Path, name: str) -> Path:
    return Path(folder) / SPLITS_DIR / f"{check_name(name)}.json"


def write_split(folder: str | Path, split: Split) -> Path:
    """Write ``folder/splits/<name>.json`` (atomically) and return its path."""
    path = split_path(folder, split.name)
    make_folder(path.parent, what="the splits folder")
    return write_json(path, split.to_dict(), what="the split")


def read_split(folder: str | Path, name: str) -> Split:
    """The split ``name`` of a dataset folder, checked."""
    path = split_path(folder, name)
    if not Path(folder).is_dir():
        raise FileError(folder, "no such dataset folder" if not Path(folder).exists()
                        else "not a folder (expected a dataset folder)")
    if not path.is_file():
        have = sorted(p.stem for p in path.parent.glob("*.json")) if path.parent.is_dir() else []
        raise ConfigError(f"{path}: no split {name!r} (splits: {', '.join(have) or 'none'})")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileError(path, f"cannot read the split: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != SPLIT_FORMAT:
        raise FileError(path, f"not a hapdata split file (no format {SPLIT_FORMAT!r})")
    if not isinstance(data.get("version"), int) or data["version"] > SPLIT_VERSION:
        raise FileError(path, f"split version {data.get('version')!r} is newer than this "
                              f"hapdata reads ({SPLIT_VERSION})")
    parts = data.get("parts")
    if not isinstance(parts, dict) or not all(
            isinstance(v, list) and all(isinstance(e, str) for e in v) for v in parts.values()):
        raise FileError(path, "'parts' must map part names to lists of episode ids")
    try:
        return Split(str(data.get("name", name)), {k: tuple(v) for k, v in parts.items()},
                     str(data.get("scheme", "list")), dict(data.get("params") or {}),
                     data.get("group_by"), allow_overlap=bool(data.get("overlap")))
    except ConfigError as exc:
        raise FileError(path, str(exc)) from exc


def load_split(folder: str | Path, name: str) -> dict[str, list[str]]:
    """Part name to episode ids of the split ``name`` in ``folder/splits/``."""
    return {k: list(v) for k, v in read_split(folder, name).parts.items()}
