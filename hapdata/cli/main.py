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
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import TextIO, cast

from hapdata import __version__, shutdown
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
from hapdata.cli.output import (
    GuardedStdout,
    add_global_options,
    emitted,
    json_error,
    logging_to_stderr,
    wants_json,
)
from hapdata.errors import HapdataError, UsageError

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
        # The innermost command's default wins (argparse copies a subcommand's namespace
        # over its parent's): "export hf", not "export".
        command.set_defaults(command_path=command.prog.removeprefix(parser.prog).strip())
    return parser


def command_path(args: argparse.Namespace) -> str:
    """The command as typed, subcommands included (``export hf``, ``ingest rosbag``): the
    prefix of every line the command prints on stderr."""
    return str(getattr(args, "command_path", None) or getattr(args, "command", "") or "")


def stopped(signum: int) -> str:
    """What a command stopped by ``signum`` says."""
    return "interrupted" if signum == signal.SIGINT else f"stopped by {signal.Signals(signum).name}"


def _line(command: str, message: str) -> str:
    return f"hapdata {command}: {message}" if command else f"hapdata: {message}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; return its exit code (see the module docstring)."""
    ran: dict[str, argparse.Namespace] = {}

    def announce(signum: int) -> None:
        # The watchdog ended the command (hapdata.shutdown): from its thread, no locks.
        args = ran.get("args")
        line = _line(command_path(args) if args is not None else "", stopped(signum))
        os.write(2, (line + "\n").encode("utf-8", "replace"))
        if args is not None and wants_json(args) and not emitted(args):
            os.write(1, json_error(args, stopped(signum)).encode("utf-8", "replace"))

    with shutdown.handling_signals(announce):
        parser = build_parser()
        args = parser.parse_args(argv)
        ran["args"] = args
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    handler: Callable[[argparse.Namespace], int] = args.handler
    name = command_path(args)
    code: int
    message: str
    try:
        with logging_to_stderr(args, name):
            code = handler(args)
            if sys.stdout is not None:  # a full disk or a closed stdout shows here
                sys.stdout.flush()
            shutdown.check()  # a request after the last check point: the outputs are whole
            return code
    except UsageError as exc:
        code, message = 2, f"error: {exc}"
    except HapdataError as exc:
        code, message = 1, f"error: {exc}"
    except KeyboardInterrupt:  # Stopped at a check point, or Ctrl-C where nothing handles it
        code, message = 128 + signal.SIGINT, stopped(signal.SIGINT)
    signum = shutdown.requested()
    if signum is not None:  # however it ended, a stopped command says so, and only that
        code, message = 128 + signum, stopped(signum)
    print(_line(name, message), file=sys.stderr)
    if wants_json(args) and not emitted(args):
        sys.stdout.write(json_error(args, message.removeprefix("error: ")))
    return code


def _guard_stdout() -> None:
    """``sys.stdout`` as a :class:`~hapdata.cli.output.GuardedStdout`. A closed descriptor 1
    (``>&-``: Python then sets ``sys.stdout`` to None) is held by ``/dev/null``, so that no
    file the command opens gets it and receives the report."""
    stream = sys.stdout
    try:
        os.fstat(1)
    except OSError:
        fd = os.open(os.devnull, os.O_WRONLY)
        if fd != 1:
            os.dup2(fd, 1)
            os.close(fd)
        stream = None
    sys.stdout = cast(TextIO, GuardedStdout(stream))


def entrypoint() -> None:
    """Console-script entry point."""
    _guard_stdout()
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
