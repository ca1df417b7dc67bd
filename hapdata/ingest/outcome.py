"""What an ingest run reports: one outcome per source, failures, and the summary."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from hapdata.command_report import Failure
from hapdata.errors import FileError
from hapdata.mcapio import McapFile

Status = Literal["written", "skipped"]


@dataclass(frozen=True)
class IngestOutcome:
    """What happened to one source that did not fail."""

    source: str
    """Path of the source."""
    output: str
    """Path of the episode file."""
    episode_id: str
    status: Status
    """``written`` or ``skipped`` (already there from the same source hash)."""
    warnings: tuple[str, ...] = ()
    """Allowed oddities, one line each (no obstacle points, goal outside the window)."""


@dataclass(frozen=True)
class IngestReport:
    """The outcome of a batch (a :class:`hapdata.command_report.Report`): one entry per source, in
    input order."""

    outcomes: tuple[IngestOutcome, ...]
    """The sources that did not fail."""
    failures: tuple[Failure, ...]
    """Each source that failed (its path) and the one-line reason."""
    wall_s: float = 0.0

    @property
    def written(self) -> list[IngestOutcome]:
        return [o for o in self.outcomes if o.status == "written"]

    @property
    def skipped(self) -> list[IngestOutcome]:
        return [o for o in self.outcomes if o.status == "skipped"]

    @property
    def ok(self) -> bool:
        """True when no source failed."""
        return not self.failures

    def summary_lines(self) -> list[str]:
        """The end-of-run summary: counts, then every warning and failure, one line each."""
        lines = [f"{len(self.written)} episodes written, {len(self.skipped)} skipped "
                 f"(already ingested), {len(self.failures)} failed in {self.wall_s:.1f} s"]
        lines += [f"warning: {Path(o.source).name}: {w}" for o in self.outcomes
                  for w in o.warnings]
        lines += [f"failed: {f.error}" for f in self.failures]
        return lines


def existing_source_hash(path: Path) -> str | None:
    """The source hash recorded in an existing episode file; None if unreadable."""
    try:
        with McapFile(path) as file:
            file.expect("episode")
            value = file.record.get("source_sha256")
    except (FileError, OSError):
        return None
    return value if isinstance(value, str) else None
