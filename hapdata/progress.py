"""A progress bar for batches of items, on stderr, with the failure count in its postfix.

A thin wrapper over tqdm so that every stage shows progress the same way (and stops the same
way: each update is a check point of :mod:`hapdata.shutdown`), and so that a batch can be
run silently (``mode="never"``), only where someone is watching (``"auto"``:
when the stream is a terminal), or always (``"always"``: e.g. a log file or a test that
captures stderr).
"""

from __future__ import annotations

import sys
from types import TracebackType
from typing import Literal, TextIO

from tqdm import tqdm

from hapdata import shutdown
from hapdata.errors import ConfigError

#: When to draw the bar: ``"auto"`` only when the stream is a terminal, ``"always"`` even
#: when it is not, ``"never"`` not at all. ``True`` and ``False`` mean ``"auto"`` and
#: ``"never"`` (so ``progress=False`` reads naturally at a call site).
ProgressMode = Literal["auto", "always", "never"] | bool

PROGRESS_MODES = ("auto", "always", "never")


def progress_enabled(mode: ProgressMode, stream: TextIO) -> bool:
    """Whether a bar in ``mode`` is drawn on ``stream``."""
    if mode is True or mode == "auto":
        isatty = getattr(stream, "isatty", None)
        return bool(isatty is not None and isatty())
    if mode is False or mode == "never":
        return False
    if mode == "always":
        return True
    raise ConfigError(f"progress: expected one of {PROGRESS_MODES} or a bool, got {mode!r}")


class Progress:
    """Counts finished items, of which some failed; draws a tqdm bar when enabled.

    Use as a context manager (or call :meth:`close`). ``total`` is the number of items when
    known (``None`` for a stream of unknown length: the bar shows a count and a rate). The
    stream defaults to ``sys.stderr`` as it is when the bar is made (so a test that captures
    stderr sees it).
    """

    def __init__(
        self,
        total: int | None = None,
        *,
        desc: str | None = None,
        mode: ProgressMode = "auto",
        stream: TextIO | None = None,
        unit: str = "item",
    ) -> None:
        self.stream: TextIO = sys.stderr if stream is None else stream
        self.enabled = progress_enabled(mode, self.stream)
        self.done = 0  # items finished, failed ones included
        self.failed = 0  # of which failed
        self._bar = tqdm(
            total=total,
            desc=desc,
            unit=unit,
            file=self.stream,
            disable=not self.enabled,
            dynamic_ncols=True,
            leave=True,
        )

    def update(self, done: int = 1, *, failed: int = 0) -> None:
        """Count ``done`` more finished items, ``failed`` of them failures."""
        if failed < 0 or done < failed:
            raise ValueError(f"Progress.update: need 0 <= failed <= done, got {done=}, {failed=}")
        self.done += done
        self.failed += failed
        if failed:
            # refresh=False: the update below redraws (rate-limited by tqdm's mininterval).
            self._bar.set_postfix_str(f"{self.failed} failed", refresh=False)
        self._bar.update(done)
        # A check point (hapdata.shutdown): every batch and every training step passes here.
        shutdown.check()

    def close(self) -> None:
        """Draw the final state of the bar and release it (idempotent)."""
        self._bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
