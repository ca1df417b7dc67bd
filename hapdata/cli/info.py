"""``hapdata info FILE.mcap…``: an episode's or result's summary."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from hapdata.cli.output import emit, wants_json
from hapdata.command_report import Failure
from hapdata.errors import HapdataError
from hapdata.mcapio import format_summary, summarize


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("info", help="Print a summary of an episode or results MCAP",
                            description="Print channels, counts, metadata and scene stats "
                                        "(with --json: one JSON object, a 'files' list).")
    parser.add_argument("files", nargs="+", metavar="FILE.mcap")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Print each file's summary; a file that cannot be read gets one line on stderr.

    Exit 0 when every file was summarised, else 1. With ``--json``, one object whose
    ``files`` are the summaries (:meth:`~hapdata.mcapio.FileSummary.to_dict`).
    """
    files: list[str] = args.files
    summaries: list[dict[str, Any]] = []
    titles: list[str] = []
    failures: list[Failure] = []
    for i, name in enumerate(files):
        try:
            summary = summarize(name)
        except HapdataError as exc:
            failures.append(Failure(name, str(exc)))
            print(f"hapdata info: error: {exc}", file=sys.stderr)
            continue
        if wants_json(args):
            summaries.append(summary.to_dict())
            titles.append(format_summary(summary).split("\n", 1)[0])
            continue
        if i:
            print()
        print(format_summary(summary))
    if failures and len(files) > 1:
        print(f"hapdata info: {len(failures)} of {len(files)} files failed", file=sys.stderr)
    if wants_json(args):
        emit(args, titles, ok=not failures, failures=failures, files=summaries)
    return 1 if failures else 0
