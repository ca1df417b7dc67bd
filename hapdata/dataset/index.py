"""``index.parquet``: the episode table of a dataset folder, and its mergeable stats.

Every ``*.mcap`` episode under the folder (found by the rule of
:func:`hapdata.files.find_mcap_files`: recursively, hidden names skipped) becomes one row
(:mod:`hapdata.dataset.rows`). Episodes are read without their frames. A file that is not a
readable episode is reported and left out; the table is written anyway.
"""

from __future__ import annotations

import functools
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow.fs as pafs
import pyarrow.parquet as pq

from hapdata.command_report import Failure
from hapdata.dataset.rows import COLUMNS, episode_row
from hapdata.dataset.stats import IndexStats
from hapdata.errors import ConfigError, FileError
from hapdata.executor import ExecutorKind, run_batch
from hapdata.files import walk_mcap, write_atomic
from hapdata.mcapio import read_episode
from hapdata.progress import ProgressMode

INDEX_FILE = "index.parquet"
SPLITS_DIR = "splits"


SUMMARY_FIELDS = ("n_people", "path_length_m", "duration_s", "min_person_distance_m",
                  "min_obstacle_distance_m")
"""The stats fields :meth:`IndexResult.summary_lines` shows."""


@dataclass(frozen=True)
class IndexResult:
    """What :func:`index_dataset` produced (a :class:`hapdata.command_report.Report`)."""

    path: Path
    """The parquet file written."""
    table: pd.DataFrame
    """One row per episode, sorted by episode id."""
    stats: IndexStats
    failures: tuple[Failure, ...] = ()
    """Each file that could not be indexed (or whose episode id another file has)."""

    @property
    def ok(self) -> bool:
        """True when every file was indexed."""
        return not self.failures

    def summary_lines(self) -> list[str]:
        """Where the index is, the counts, and a few fields' mean, min and max."""
        s = self.stats
        kinds = ", ".join(f"{v} {k}" for k, v in s.by_kind.items()) or "none"
        named = {k: v for k, v in s.by_scenario.items() if k}
        lines = [f"wrote {self.path}",
                 f"{s.n_episodes} episodes ({kinds}), {s.n_with_scene} with a scene, "
                 f"{len(named)} scenarios"]
        for name in SUMMARY_FIELDS:
            f = s.fields.get(name)
            if f is not None and f.count:
                lines.append(f"  {name}: mean {f.mean:.3g}, min {f.min:.3g}, max {f.max:.3g} "
                             f"({f.count} episodes)")
        return lines


def episode_files(folder: Path) -> list[Path]:
    """The ``.mcap`` files of a dataset folder (see the module docstring), sorted."""
    if not folder.is_dir():
        raise ConfigError(f"{folder}: not a folder")
    return walk_mcap(folder)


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
    rows = report.done
    failures = list(report.failures)
    dup: dict[str, str] = {}
    for r in rows:
        if r["episode_id"] in dup:
            failures.append(Failure(str(root / r["file"]),
                                    f"{root / r['file']}: episode id {r['episode_id']!r} is "
                                    f"also the id of {root / dup[r['episode_id']]}"))
        dup.setdefault(r["episode_id"], r["file"])
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    table = table.sort_values("episode_id", kind="stable").reset_index(drop=True)
    out = root / INDEX_FILE
    parquet = io.BytesIO()
    table.to_parquet(parquet, index=False)
    write_atomic(out, parquet.getvalue(), what="the index")
    return IndexResult(out, table, IndexStats.of_rows(rows), tuple(failures))


def load_index(folder: str | Path) -> pd.DataFrame:
    """The table written by :func:`index_dataset` (``ConfigError`` if there is none)."""
    path = Path(folder) / INDEX_FILE
    if not path.is_file():
        raise ConfigError(f"{path}: no index; run 'hapdata index {folder}' first")
    try:
        # An absolute path on the local file system: pyarrow takes a path string for a URI when it
        # has a colon ("ds:1/index.parquet": "Unrecognized filesystem type"); a user's path
        # is a local path, whatever it holds. (Not a Python file object: reading parquet
        # through one, a process aborted at exit, "terminate called without an active
        # exception", in about 1 run of 10, measured.)
        table = pq.read_table(str(path.resolve()), filesystem=pafs.LocalFileSystem())
    except (OSError, ValueError) as exc:
        raise FileError(path, f"cannot read the index: {exc}") from exc
    frame: pd.DataFrame = table.to_pandas()
    return frame
