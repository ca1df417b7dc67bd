"""``hapdata info FILE.mcap|MODEL…``: an episode's or result's summary, or what a model is."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hapdata.cli.options import shipped_models
from hapdata.cli.output import emit, wants_json
from hapdata.command_report import Failure
from hapdata.errors import HapdataError
from hapdata.mcapio import format_summary, summarize


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("info", help="Print a summary of an episode or results MCAP, or "
                                         "what a model is",
                            description="For an MCAP file: channels, counts, metadata and "
                                        "scene stats. For a model (a run folder, an "
                                        "ensemble, a published .h5, pretrained:NAME): its "
                                        "kind, network and parameters, encoding, what it "
                                        "was trained on, its scores, its licence. With "
                                        "--json: one JSON object, a 'files' list. Shipped "
                                        f"models: {shipped_models()}.")
    parser.add_argument("files", nargs="+", metavar="FILE.mcap|MODEL")
    parser.set_defaults(handler=run)


def is_model_argument(name: str) -> bool:
    """Whether an argument names a model rather than an MCAP file: ``pretrained:NAME``, a
    folder, or a Keras ``.h5`` / ``.hdf5`` file."""
    return (name.startswith("pretrained:") or Path(name).is_dir()
            or Path(name).suffix.lower() in (".h5", ".hdf5"))


def _model(name: str) -> tuple[dict[str, Any], str]:
    from hapdata.model.describe import describe_model, format_model

    info = describe_model(name)
    return info, format_model(info)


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
            if is_model_argument(name):
                record, text = _model(name)
            else:
                summary = summarize(name)
                record, text = summary.to_dict(), format_summary(summary)
        except HapdataError as exc:
            failures.append(Failure(name, str(exc)))
            print(f"hapdata info: error: {exc}", file=sys.stderr)
            continue
        if wants_json(args):
            summaries.append(record)
            titles.append(text.split("\n", 1)[0])
            continue
        if i:
            print()
        print(text)
    if failures and len(files) > 1:
        print(f"hapdata info: {len(failures)} of {len(files)} files failed", file=sys.stderr)
    if wants_json(args):
        emit(args, titles, ok=not failures, failures=failures, files=summaries)
    return 1 if failures else 0
