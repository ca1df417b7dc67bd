"""The ``hapdata`` command: a thin argparse layer over the library functions.

Each command lives in its own module of this package with a ``register(subparsers)`` that
adds its parser and sets ``handler`` to a function ``(argparse.Namespace) -> int``.

Exit codes: 0 done, 1 a hapdata error (one line on stderr) or some items failed, 2 a usage
error, 130 interrupted by Ctrl-C (SIGINT), 143 stopped by SIGTERM (which every command
treats as Ctrl-C: a batch's workers are stopped and nothing partial is left), 141 when the
reader of stdout went away (``hapdata info FILE | head -1``: a quiet end, no traceback).

The global options ``-v``/``-q`` (hapdata's log on stderr, through ``logging``) and
``--json`` (the report as one JSON object on stdout) are :mod:`hapdata.cli.output`'s.
``python -m hapdata`` runs the same :func:`entrypoint`.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from types import FrameType

from hapdata import __version__
from hapdata.cli import (
    demo,
    ensemble,
    export,
    index,
    info,
    ingest,
    inspect,
    irl,
    plan,
    reproduce,
    split,
    synth,
    train,
)
from hapdata.cli import eval as eval_cmd
from hapdata.cli.output import add_global_options, logging_to_stderr
from hapdata.errors import HapdataError

Registrar = Callable[["argparse._SubParsersAction[argparse.ArgumentParser]"], None]

# Order is the order of `hapdata --help`: the pipeline, then the tools around it.
REGISTRARS: tuple[Registrar, ...] = (
    ingest.register,
    synth.register,
    index.register,
    split.register,
    train.register,
    ensemble.register,
    irl.register,
    plan.register,
    eval_cmd.register,
    inspect.register,
    export.register,
    reproduce.register,
    demo.register,
    info.register,
)


def _commands(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """Every command's parser below ``parser`` (``ingest rosbag`` too)."""
    for action in parser._actions:  # (argparse has no public way to walk its tree)
        if isinstance(action, argparse._SubParsersAction):
            for child in dict.fromkeys(action.choices.values()):
                yield child
                yield from _commands(child)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hapdata",
        description="Learning human-aware robot path planning from demonstrations.",
        epilog="-v, -q and --json work before or after the command (hapdata/cli/output.py).",
    )
    parser.add_argument("--version", action="version", version=f"hapdata {__version__}")
    add_global_options(parser, top=True)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for register in REGISTRARS:
        register(sub)
    for command in _commands(parser):
        add_global_options(command, top=False)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, as Ctrl-C's KeyboardInterrupt is: every
    ``finally`` block and batch shutdown that handles Ctrl-C handles it too."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def _terminate(signum: int, _frame: FrameType | None) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While the block runs (in the main thread), SIGTERM raises :class:`Terminated`."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; return its exit code (see the module docstring)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Callable[[argparse.Namespace], int] = args.handler
    try:
        with sigterm_as_interrupt(), logging_to_stderr(args):
            return handler(args)
    except HapdataError as exc:
        print(f"hapdata {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except Terminated as exc:
        print(f"hapdata {args.command}: stopped by {exc}", file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print(f"hapdata {args.command}: interrupted", file=sys.stderr)
        return 130


def entrypoint() -> None:
    """Console-script entry point."""
    try:
        code = main()
        sys.stdout.flush()  # a closed pipe shows here for output still buffered
    except BrokenPipeError:
        # The reader of stdout went away (`hapdata info FILE | head -1`): stop quietly, as
        # a command killed by SIGPIPE does. stdout now points at /dev/null, so that the
        # interpreter's own flush at exit does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        code = 128 + signal.SIGPIPE
    sys.exit(code)
