"""``index.parquet``: the episode table of a dataset folder, and its mergeable stats.

Every ``*.mcap`` episode under the folder (recursively; hidden folders and ``splits/``
skipped) becomes one row (:mod:`hapdata.dataset.rows`). Episodes are read without their
frames. A file that is not a readable episode is reported and left out; the table is
written anyway.
"""

from __future__ import annotations

import functools
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from hapdata.dataset.rows import COLUMNS, episode_row
from hapdata.dataset.stats import IndexStats
from hapdata.errors import ConfigError, FileError
from hapdata.executor import ExecutorKind, run_batch
from hapdata.mcapio import read_episode
from hapdata.mcapio.atomic import write_atomic
from hapdata.progress import ProgressMode

INDEX_FILE = "index.parquet"
SPLITS_DIR = "splits"


@dataclass(frozen=True)
class IndexResult:
    """What :func:`index_dataset` produced."""

    path: Path
    """The parquet file written."""
    table: pd.DataFrame
    """One row per episode, sorted by episode id."""
    stats: IndexStats
    failures: tuple[str, ...] = ()
    """One line per file that could not be indexed."""


def episode_files(folder: Path) -> list[Path]:
    """The ``.mcap`` files of a dataset folder (see the module docstring), sorted."""
    if not folder.is_dir():
        raise ConfigError(f"{folder}: not a folder")
    out = []
    for path in sorted(folder.rglob("*.mcap")):
        rel = path.relative_to(folder).parts
        if any(p.startswith(".") for p in rel) or rel[0] == SPLITS_DIR:
            continue
        out.append(path)
    return out


def _row_of(path: Path, folder: Path) -> dict[str, Any]:
    return episode_row(read_episode(path, frames=False), path.relative_to(folder).as_posix())


def index_dataset(folder: str | Path, *, workers: int | None = 1,
                  executor: ExecutorKind = "local", progress: ProgressMode = "auto",
                  ) -> IndexResult:
    """Index a dataset folder into ``folder/index.parquet`` and return the table and stats."""
    root = Path(folder)
    files = episode_files(root)
    report = run_batch(functools.partial(_row_of, folder=root), files, workers=workers,
                       executor=executor, desc="index", progress=progress)
    rows = report.ok
    failures = tuple(f.describe() for f in report.failures)
    dup: dict[str, str] = {}
    for r in rows:
        if r["episode_id"] in dup:
            failures += (f"{root / r['file']}: episode id {r['episode_id']!r} is also the id "
                         f"of {root / dup[r['episode_id']]}",)
        dup.setdefault(r["episode_id"], r["file"])
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    table = table.sort_values("episode_id", kind="stable").reset_index(drop=True)
    out = root / INDEX_FILE
    parquet = io.BytesIO()
    table.to_parquet(parquet, index=False)
    write_atomic(out, parquet.getvalue(), what="the index")
    return IndexResult(out, table, IndexStats.of_rows(rows), failures)


def load_index(folder: str | Path) -> pd.DataFrame:
    """The table written by :func:`index_dataset` (``ConfigError`` if there is none)."""
    path = Path(folder) / INDEX_FILE
    if not path.is_file():
        raise ConfigError(f"{path}: no index; run 'hapdata index {folder}' first")
    try:
        return pd.read_parquet(path)
    except (OSError, ValueError) as exc:
        raise FileError(path, f"cannot read the index: {exc}") from exc
