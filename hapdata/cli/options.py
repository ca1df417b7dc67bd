"""Command-line options shared by several commands: parallel batches, progress bars, and
bad values named by their option."""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Collection, Iterator, Mapping
from typing import TYPE_CHECKING

from hapdata.errors import ConfigFieldError, UsageError
from hapdata.executor import EXECUTORS

if TYPE_CHECKING:
    from hapdata.progress import ProgressMode


def add_progress_option(parser: argparse.ArgumentParser | argparse._ArgumentGroup, *,
                        help: str = "no progress bar") -> None:
    """``--no-progress``; :func:`progress_mode` reads it."""
    parser.add_argument("--no-progress", action="store_true", help=help)


def progress_mode(args: argparse.Namespace) -> ProgressMode:
    """The library's ``progress`` argument for ``--no-progress`` (or ``-q``): ``never``, else
    ``auto`` (a bar on stderr when it is a terminal)."""
    from hapdata.cli.output import is_quiet

    return "never" if args.no_progress or is_quiet(args) else "auto"


def add_parallel_options(parser: argparse.ArgumentParser, *, address_help: str = "") -> None:
    """``--workers``, ``--executor``, ``--address`` and ``--no-progress``."""
    parser.add_argument("--workers", type=int, default=None,
                        help="parallel workers (default: the CPUs this process may use)")
    parser.add_argument("--executor", choices=EXECUTORS, default="local",
                        help="local process pool, or Ray (pip install 'hapdata[ray]')")
    parser.add_argument("--address", default=None,
                        help="Ray cluster address (with --executor ray)" + address_help)
    add_progress_option(parser)


@contextlib.contextmanager
def named_by_options(flags: Mapping[str, str], owners: Collection[str]) -> Iterator[None]:
    """Within the block, a bad value of a configuration field that came from an option is
    named by that option (``--epochs: expected an integer ≥ 1, got 0``) rather than by the
    field (``TrainConfig.epochs: ...``), as a :class:`~hapdata.errors.UsageError` (exit 2,
    as argparse's own errors).

    ``flags`` maps the fields given on the command line to their options; ``owners`` are the
    configuration classes built from them. Other errors pass unchanged.
    """
    try:
        yield
    except ConfigFieldError as exc:
        flag = flags.get(exc.field)
        if flag is None or exc.owner not in owners:
            raise
        raise UsageError(f"{flag}: {exc.reason}") from exc


def shipped_models() -> str:
    """The shipped models' names, for help texts (``pretrained:NAME, ...``)."""
    from hapdata.model.pretrained import PRETRAINED_PREFIX, pretrained_names

    return ", ".join(PRETRAINED_PREFIX + n for n in pretrained_names()) or "none"


def positive_int(text: str) -> int:
    """An argparse ``type``: an integer ≥ 1 (else a usage error naming the option)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer ≥ 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer ≥ 1, got {value}")
    return value


def positive_float(text: str) -> float:
    """An argparse ``type``: a finite number > 0 (else a usage error naming the option)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
    return value
