"""``hapdata ensemble``: several networks as one model (their mean prediction)."""

from __future__ import annotations

import argparse
from pathlib import Path

from hapdata.cli.output import emit


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "ensemble", help="Make an ensemble of networks (their mean prediction)",
        description="Write DIR/ensemble.json naming the member models (run folders, "
                    "published .h5 files, pretrained:NAME); plan --model DIR then plans on "
                    "the members' mean prediction. Each member is loaded once to check it. "
                    "See docs/training.md.")
    parser.add_argument("members", nargs="+", metavar="MODEL")
    parser.add_argument("-o", "--out", required=True, type=Path, metavar="DIR")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from hapdata.model.ensemble import write_ensemble

    target = write_ensemble(args.members, args.out)
    emit(args, [f"ensemble of {len(args.members)} models -> {target}"],
         ensemble=str(target), members=list(args.members))
    return 0
