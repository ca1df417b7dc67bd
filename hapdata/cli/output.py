"""What every command prints, and how: the global ``-v``/``-q`` and ``--json`` options.

- **stdout** carries the command's report: its summary lines, or with ``--json`` one JSON
  object and nothing else, so that a script can read it (``hapdata --json info F | jq``).
  The object is the same shape for every command::

      {"command": "plan", "ok": true, "summary": ["planned 3 episodes into ..."],
       "failures": [{"item": "a.mcap", "error": "a.mcap: ..."}], ...the command's own keys}

  ``summary`` holds the text lines the command prints without ``--json``; the command's own
  keys (documented in ``docs/cli.md``) hold the same facts as data.
- **stderr** carries everything else: per-item failure lines, progress bars, and hapdata's
  log (the ``logging`` module, logger ``hapdata``): warnings always, notes (``INFO``) by
  default, details (``DEBUG``) with ``-v``; ``-q`` keeps warnings and errors only and turns
  progress bars off, ``-qq`` errors only.

The options are accepted before the command (``hapdata -q plan ...``) and after it
(``hapdata plan ... -q``).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
from collections.abc import Iterator, Sequence
from typing import Any, NoReturn, TextIO

from hapdata.command_report import Failure, Report
from hapdata.errors import StdoutError
from hapdata.files import json_text

LOGGER = "hapdata"
"""The logger every module's ``logging.getLogger(__name__)`` is under."""

_LEVELS = {-2: logging.ERROR, -1: logging.WARNING, 0: logging.INFO, 1: logging.DEBUG}


def add_global_options(parser: argparse.ArgumentParser, *, top: bool) -> None:
    """``-v``, ``-q`` and ``--json`` on ``parser``: with their defaults on the top-level
    parser, without (``SUPPRESS``) on a command's, so that an option given before the command
    is not reset by the command's defaults. Options a command defines itself are kept."""
    taken = parser._option_string_actions  # (argparse has no public way to ask)
    default: Any = argparse.SUPPRESS
    if "-v" not in taken:
        parser.add_argument("-v", "--verbose", action="count", dest="verbose",
                            default=0 if top else default,
                            help="more detail on stderr (-vv: debugging)")
    if "-q" not in taken:
        parser.add_argument("-q", "--quiet", action="count", dest="quiet",
                            default=0 if top else default,
                            help="warnings and errors only on stderr, no progress bars "
                                 "(-qq: errors only)")
    if "--json" not in taken:
        parser.add_argument("--json", action="store_true", dest="json",
                            default=False if top else default,
                            help="print the report as one JSON object on stdout "
                                 "(docs/cli.md)")


def verbosity(args: argparse.Namespace) -> int:
    """``-v`` count minus ``-q`` count (0: the default)."""
    return int(getattr(args, "verbose", 0) or 0) - int(getattr(args, "quiet", 0) or 0)


def is_quiet(args: argparse.Namespace) -> bool:
    return verbosity(args) < 0


class _Formatter(logging.Formatter):
    def __init__(self, command: str) -> None:
        super().__init__()
        self.command = command

    def format(self, record: logging.LogRecord) -> str:
        level = "" if record.levelno == logging.INFO else f"{record.levelname.lower()}: "
        return f"hapdata {self.command}: {level}{record.getMessage()}"


@contextlib.contextmanager
def logging_to_stderr(args: argparse.Namespace, command: str | None = None) -> Iterator[None]:
    """While the command runs, hapdata's log goes to stderr at the level ``-v``/``-q`` ask
    for (one handler on the ``hapdata`` logger, removed afterwards: ``main`` may run many
    times in one process). ``command``: the prefix of its lines (default the command's
    name)."""
    logger = logging.getLogger(LOGGER)
    level = _LEVELS[max(-2, min(1, verbosity(args)))]
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_Formatter(command or str(getattr(args, "command", ""))))
    previous = (logger.level, logger.propagate)
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(previous[0])
        logger.propagate = previous[1]


def wants_json(args: argparse.Namespace) -> bool:
    return bool(getattr(args, "json", False))


_EMITTED = "emitted_report"  # (set on the namespace once emit has written the report)


def emitted(args: argparse.Namespace) -> bool:
    """Whether :func:`emit` has written the command's report."""
    return bool(getattr(args, _EMITTED, False))


def json_error(args: argparse.Namespace, error: str) -> str:
    """The JSON object of a command that ended on a fatal error or a signal (``--json``):
    ``{"command": ..., "ok": false, "error": "...", "summary": [], "failures": []}``, so a
    script always has one object to read."""
    return json_text({"command": getattr(args, "command", ""), "ok": False, "error": error,
                      "summary": [], "failures": []})


def emit(args: argparse.Namespace, lines: Sequence[str], *, ok: bool = True,
         failures: Sequence[Failure] = (), **data: Any) -> None:
    """Print a command's report on stdout: ``lines``, or with ``--json`` the JSON object of
    the module docstring (``data`` its command-specific keys)."""
    if not wants_json(args):
        if lines:
            print("\n".join(lines))
        return
    record = {"command": getattr(args, "command", ""), "ok": ok, "summary": list(lines),
              "failures": [{"item": f.item, "error": f.error} for f in failures], **data}
    setattr(args, _EMITTED, True)
    sys.stdout.write(json_text(record))


def emit_report(args: argparse.Namespace, report: Report, **data: Any) -> None:
    """:func:`emit` of a :class:`~hapdata.command_report.Report`: its summary lines, ``ok`` and
    failures."""
    emit(args, report.summary_lines(), ok=report.ok, failures=report.failures, **data)


def say(args: argparse.Namespace, line: str) -> None:
    """A line of a command's running commentary (a pipeline's steps, training's epochs):
    stdout as text; with ``--json`` a note on stderr, so stdout holds the JSON alone."""
    if wants_json(args):
        logging.getLogger(LOGGER).info(line)
    else:
        print(line, flush=True)  # (seen as it happens, through a pipe too)


class GuardedStdout:
    """``sys.stdout`` of the ``hapdata`` process: a report that cannot be written (``> /dev/full``:
    no space left; ``>&-``: stdout closed) is a :class:`~hapdata.errors.StdoutError`, one
    line on stderr and exit 1, instead of a traceback at the interpreter's last flush.

    After the first failure, what is written is dropped and the descriptor points at
    ``/dev/null``, so that nothing fails again at exit. A reader that went away
    (``BrokenPipeError``) passes through: :func:`hapdata.cli.main.entrypoint` ends quietly
    on it."""

    def __init__(self, stream: TextIO | None) -> None:
        self._stream = stream
        self._failed = False

    def _fail(self, reason: str) -> NoReturn:
        self._failed = True
        if self._stream is not None:
            with contextlib.suppress(OSError, ValueError):
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, self._stream.fileno())
                os.close(devnull)
        raise StdoutError(f"cannot write the report to stdout: {reason}")

    def write(self, text: str) -> int:
        if self._failed:
            return len(text)
        if self._stream is None:
            self._fail("stdout is closed")
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            raise
        except OSError as exc:
            self._fail(exc.strerror or str(exc))

    def flush(self) -> None:
        if self._failed or self._stream is None:
            return
        try:
            self._stream.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            self._fail(exc.strerror or str(exc))

    def __getattr__(self, name: str) -> Any:
        if self._stream is None:
            raise AttributeError(name)
        return getattr(self._stream, name)
