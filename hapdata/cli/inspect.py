"""``hapdata inspect PATH… [--save OUT.rrd] [--spawn] [--web]``: open it all in Rerun.

A thin layer over :func:`hapdata.inspect.inspect_paths` and
:func:`hapdata.inspect.open_stream`; rerun is imported only when the command runs.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from hapdata import shutdown
from hapdata.cli.output import emit, verbosity, wants_json
from hapdata.files import (
    RERUN_RECORDING,
    check_output_file,
    release_temporary,
    temporary_path,
    write_problem,
)

if TYPE_CHECKING:
    from hapdata.inspect import Sources


OPENINGS = ("scene", "pixels", "per-episode", "trees", "predictions", "run")
"""``--open``'s choices: :data:`hapdata.inspect.blueprint.OPENINGS` (not imported here: rerun
loads only when the command runs; a test keeps the two the same)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "inspect", help="Open episodes, results and runs in the Rerun viewer",
        description="Log episodes, planning results, folders of them and training run "
                    "directories into one Rerun recording (an episode slot each, in the "
                    "scene frame, in metres) with a default layout, and save it, open the "
                    "viewer or serve the web viewer. Without --save or --web, --spawn is "
                    "implied. See docs/inspect.md.")
    parser.add_argument("paths", nargs="+", metavar="PATH",
                        help="episode or results .mcap, a folder of them, a run directory")
    parser.add_argument("--save", type=Path, default=None, metavar="OUT.rrd",
                        help="write the recording to this file (written whole or not at all; "
                             "an existing .rrd recording is replaced)")
    parser.add_argument("--overwrite", action="store_true",
                        help="let --save replace an existing file that is not a recording")
    parser.add_argument("--spawn", action="store_true",
                        help="open the native Rerun viewer (default without --save/--web)")
    parser.add_argument("--web", action="store_true",
                        help="serve the web viewer and print its URL; runs until Ctrl-C")
    parser.add_argument("--open", default="scene", metavar="VIEW", dest="opening",
                        choices=OPENINGS,
                        help="what the layout opens on: scene (default), pixels, "
                             "per-episode, trees, predictions or run")
    parser.add_argument("--no-frames", action="store_true",
                        help="leave out the episodes' time series (first-frame scene only)")
    trees = parser.add_mutually_exclusive_group()
    trees.add_argument("--trees", action="store_true", dest="with_trees",
                       help="put the planners' trees in whatever the number of episodes "
                            "(default: up to 20 episodes, or with --open trees)")
    trees.add_argument("--no-trees", action="store_true",
                       help="leave out the planners' trees (and the Trees tab): most of a "
                            "test set's recording, so it opens sooner (docs/inspect.md)")
    parser.add_argument("--samples", type=int, default=3, metavar="N",
                        help="sample predictions per training run (default 3; 0: none)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="processes reading the files ahead of the logging (default 1: "
                             "read in this process; more pays on an idle multi-core machine)")
    parser.add_argument("--grpc-port", type=_port, default=None, metavar="PORT",
                        help="port of the spawned viewer or of the served recording "
                             "(default 9876)")
    parser.add_argument("--web-port", type=_port, default=None, metavar="PORT",
                        help="HTTP port of the web viewer (default 9090)")
    parser.add_argument("--bind", default=None, metavar="ADDRESS",
                        help="address the web viewer and the recording are served on "
                             "(default 127.0.0.1: this machine only). 0.0.0.0 serves them "
                             "to every network interface: anyone who reaches the machine "
                             "can read the recording")
    parser.add_argument("--server-memory", default=None, metavar="SIZE",
                        help="recording kept by the web server for late viewers, e.g. 2GiB "
                             "or 25%% (default 2GiB)")
    parser.set_defaults(handler=run)


def _port(text: str) -> int:
    """A port option: 1 to 65535 (a usage error otherwise, exit 2). 0 is refused rather than
    taken for "any free port": the URL printed must name the port."""
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port number from 1 to 65535, got "
                                         f"{port}")
    return port


def _name(paths: list[str]) -> str:
    first = Path(paths[0]).name or paths[0]
    return first if len(paths) == 1 else f"{first} and {len(paths) - 1} more"


def run(args: argparse.Namespace) -> int:
    """Log the paths; exit 0 when every file was logged, 1 when some could not be read
    (the others are in the recording). With ``--web``, return after Ctrl-C."""
    if verbosity(args) <= 0:
        # Rerun's own log lines (colour-coded ERROR and WARN lines of its Rust code, from
        # its writer threads) are off: hapdata says what failed, in one line. -v shows them.
        # (Read when rerun is first imported, just below.)
        os.environ.setdefault("RUST_LOG", "off")
    from hapdata.errors import FileError, HapdataError, UsageError
    from hapdata.inspect import find_sources

    paths: list[str] = args.paths
    if args.samples < 0:
        raise UsageError(f"--samples: expected an integer ≥ 0, got {args.samples}")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: expected an integer ≥ 1, got {args.workers}")
    sources = find_sources(paths)
    if not sources:
        for failure in sources.failures:
            print(f"hapdata inspect: error: {failure}", file=sys.stderr)
        raise HapdataError("nothing to inspect: no readable episode, result or run")
    save: Path | None = None  # the recording goes to a hidden file renamed onto --save
    if args.save is not None:
        inputs: list[str | Path] = [*paths, *(e.path for e in sources.episodes),
                  *(r.path for r in sources.results)]
        check_output_file(args.save, inputs=inputs, kind=RERUN_RECORDING, overwrite=args.overwrite)
        save = temporary_path(args.save)
    try:
        return _log(args, sources, save)
    except HapdataError as exc:
        # Rerun's file writer stops without saying why ("File-writer thread shut down
        # prematurely"); a full disk is the usual reason: say it, naming the file.
        problem = write_problem(args.save.parent) if save is not None else None
        if problem is None or isinstance(exc, FileError):
            raise
        raise FileError(args.save, f"cannot write the recording: {problem}") from exc
    finally:
        if save is not None:
            save.unlink(missing_ok=True)
            release_temporary(save)


def _log(args: argparse.Namespace, sources: Sources, save: Path | None) -> int:
    """Log ``sources`` to the sinks; the recording to ``save``, renamed onto ``--save`` once
    it is complete."""
    from hapdata.errors import UsageError
    from hapdata.inspect import ViewerOptions, inspect_sources, open_stream, serve_forever
    from hapdata.inspect import viewer as defaults

    paths: list[str] = args.paths
    options = ViewerOptions(
        save=save, spawn=args.spawn or not (args.save or args.web), web=args.web,
        grpc_port=defaults.DEFAULT_GRPC_PORT if args.grpc_port is None else args.grpc_port,
        web_port=defaults.DEFAULT_WEB_PORT if args.web_port is None else args.web_port,
        server_memory_limit=args.server_memory or defaults.DEFAULT_SERVER_MEMORY,
        bind=args.bind or defaults.DEFAULT_BIND)
    if args.bind is not None and not args.web:
        raise UsageError("--bind is for --web (the served viewer's address)")
    if options.exposed:
        print(f"hapdata inspect: warning: serving on {options.bind}: anyone who can reach "
              f"this machine on ports {options.grpc_port} and {options.web_port} can read "
              "the recording (the dataset)", file=sys.stderr)
    viewer = open_stream(options, recording_name=_name(paths))

    def progress(path: str) -> None:
        shutdown.check()  # (a check point between files: hapdata.shutdown)
        if not args.quiet:
            print(f"  {path}", file=sys.stderr)

    try:
        report = inspect_sources(sources, viewer.stream, frames=not args.no_frames,
                                 samples=args.samples, workers=args.workers,
                                 progress=progress, opening=args.opening,
                                 trees=True if args.with_trees else
                                 False if args.no_trees else None)
        viewer.flush()
    except BaseException:
        viewer.stream.disconnect()
        viewer.stop_server()
        raise
    for failure in report.failures:
        print(f"hapdata inspect: error: {failure}", file=sys.stderr)
    for line in report.notes:
        print(f"hapdata inspect: note: {line}", file=sys.stderr)
    status = 0 if report.ok else 1
    facts = {"ok": report.ok, "failures": report.failures, "episodes": report.episodes,
             "results": report.results, "runs": report.runs, "saved": args.save,
             "url": viewer.url or None}
    if viewer.url:  # (the report first: serving lasts until Ctrl-C)
        emit(args, report.summary_lines(), **facts)
        # Everything is in the server now (flushed above), which keeps it for the viewers:
        # serving needs no stream, and a server that ends while serving (killed, or its
        # turn at Ctrl-C) then makes the SDK print no ERROR lines of its own.
        viewer.stream.disconnect()
        try:
            serve_forever(f"web viewer: {viewer.url}  (Ctrl-C to stop)", viewer.server)
        finally:
            viewer.stop_server()
    viewer.close()
    if save is not None:
        save.replace(args.save)
    if not viewer.url:
        saved = [f"saved {args.save}"] if save is not None else []
        emit(args, [*report.summary_lines(), *saved], **facts)
    elif save is not None and not wants_json(args):
        print(f"saved {args.save}")
    return status
