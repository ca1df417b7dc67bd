"""The one shape of what a command reports: :class:`Report`, and :class:`Failure`.

Every report a stage returns (ingest, synth, index, export, plan's batch, eval, inspect, the
pipelines) follows :class:`Report`, so the same names mean the same thing everywhere:

- ``ok``: True when nothing failed (a batch command's exit code is 0 exactly then);
- ``failures``: one :class:`Failure` per item that could not be done, in input order;
- ``summary_lines()``: the summary the CLI prints at the end, one line each.

What did get done is under a name that says what it is (``written``, ``episodes``, ``done``,
``table``...). A report of no items is ``ok``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable


@dataclass(frozen=True)
class Failure:
    """One item that could not be done, and why."""

    item: str
    """The item as the user knows it: a file's path, an episode index."""
    error: str
    """What went wrong, on one line that names the item or the file at fault
    (``"a.bag: truncated before the footer (IngestError)"``)."""

    def __str__(self) -> str:
        return self.error


@runtime_checkable
class Report(Protocol):
    """What every report of hapdata has (see the module docstring)."""

    @property
    def ok(self) -> bool:
        """True when no item failed."""
        ...

    @property
    def failures(self) -> Sequence[Failure]:
        """The items that failed, in input order."""
        ...

    def summary_lines(self) -> list[str]:
        """The end-of-run summary the CLI prints, one line each."""
        ...
