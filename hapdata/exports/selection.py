"""Which episodes of a dataset folder an export writes, in which parts, in which order.

The episodes are the rows of the folder's index (``hapdata index``), sorted by episode id.
Without a split they form one part, ``train`` (the name both ecosystems give data that has
no split); with one (``hapdata split``), each of its parts in the split file's order, its
episodes sorted by id. An episode of the split that the index lacks is a failure of the
export, reported like an unreadable file; index episodes in no part are left out.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from hapdata.command_report import Failure
from hapdata.dataset import INDEX_FILE, Split, load_index, read_split
from hapdata.errors import ConfigError, FileError

DEFAULT_PART = "train"
_PART_RE = re.compile(r"^\w+(\.\w+)*$")
"""The split names ``datasets`` accepts (``datasets.splits``): words joined by dots."""


@dataclass(frozen=True)
class Selection:
    """The episodes to export, by part."""

    root: Path
    """The dataset folder."""
    index: pd.DataFrame
    """Its index, one row per episode, sorted by episode id."""
    parts: dict[str, tuple[int, ...]]
    """Part name to the positions of its episodes in :attr:`index`, in export order."""
    split: Split | None = None
    """The split the parts come from, or None (one part, ``train``)."""
    missing: tuple[Failure, ...] = ()
    """Episodes of the split that the index lacks."""
    left_out: int = 0
    """Index episodes in no part of the split."""

    def path(self, position: int) -> Path:
        """The episode file of an index row."""
        return self.root / str(self.index.iloc[position]["file"])

    def episode_id(self, position: int) -> str:
        return str(self.index.iloc[position]["episode_id"])

    @property
    def n_episodes(self) -> int:
        return sum(len(v) for v in self.parts.values())


def select(folder: str | Path, split: str | None = None) -> Selection:
    """The episodes of ``folder`` (by its index), in the parts of ``split`` if given.

    Raises ``ConfigError`` for a folder without an index, an unknown split, or a part name
    that is not a word (the ecosystems' split names are ``\\w+(\\.\\w+)*``), and
    ``FileError`` for an index that lists no episode.
    """
    root = Path(folder)
    table = load_index(root).sort_values("episode_id", kind="stable").reset_index(drop=True)
    if table.empty:  # (its columns have no type either: say what is wrong, and where)
        raise FileError(root / INDEX_FILE, f"lists no episode: {root} holds no episode to "
                                           f"export (hapdata index found none there)")
    position = {str(eid): i for i, eid in enumerate(table["episode_id"])}
    if split is None:
        return Selection(root, table, {DEFAULT_PART: tuple(range(len(table)))})
    chosen = read_split(root, split)
    parts: dict[str, tuple[int, ...]] = {}
    missing: list[Failure] = []
    used: set[int] = set()
    for name, ids in chosen.parts.items():
        if not _PART_RE.match(name):
            raise ConfigError(f"split {split!r}: part name {name!r} is not a dataset split "
                              f"name (letters, digits and '_', joined by '.')")
        rows = []
        for eid in ids:
            if eid in position:
                rows.append(position[eid])
            else:
                missing.append(Failure(eid, f"{eid}: in part {name!r} of split {split!r} but "
                                            f"not in {root / INDEX_FILE}"))
        parts[name] = tuple(rows)
        used.update(rows)
    return Selection(root, table, parts, chosen, tuple(missing), len(table) - len(used))


def stale(path: str, found: str, expected: str) -> Failure:
    """The failure of an episode file whose id is not the index's (a stale index)."""
    return Failure(path, f"{path}: episode id {found!r}, the index says {expected!r}: run "
                         f"'hapdata index' again")


def left_out_lines(left_out: int) -> list[str]:
    """The report line about index episodes that no part of the split holds (none if 0)."""
    return [f"{left_out} indexed episodes are in no part of the split"] if left_out else []
