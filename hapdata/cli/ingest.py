"""``hapdata ingest rosbag SRC… -o OUT`` and ``hapdata ingest images INPUT LABELS -o OUT``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hapdata.cli.options import add_parallel_options, named_by_options, progress_mode
from hapdata.cli.output import emit
from hapdata.command_report import Report


def _batch_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--out", required=True, type=Path, metavar="OUT_DIR",
                        help="folder for the episode files (created if missing)")
    add_parallel_options(parser)
    parser.add_argument("--overwrite", action="store_true",
                        help="redo episodes already written from the same source")
    parser.add_argument("--licence", default=None, help="licence recorded in each episode")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("ingest", help="Turn ROS bags or image pairs into MCAP episodes",
                            description="Turn ROS bags or image pairs into MCAP episodes.")
    kinds = parser.add_subparsers(dest="kind", metavar="KIND", required=True)

    bag = kinds.add_parser(
        "rosbag", help="ROS 1 .bag files, ROS 2 bag folders, .mcap or .db3",
        description="Ingest ROS bags (files and/or folders, searched recursively): one "
                    "episode per bag, OUT_DIR/<bag name without suffix>.mcap.")
    bag.add_argument("sources", nargs="+", metavar="SRC", type=Path)
    bag.add_argument("--profile", default="upo",
                     help="built-in profile name (upo) or a profile TOML file "
                          "(docs/ingest-profiles.md); default: upo")
    bag.add_argument("--msg-dir", action="append", default=[], type=Path, metavar="DIR",
                     help=".msg files (PKG/msg/Name.msg) for types a bag does not embed; "
                          "repeatable")
    _batch_options(bag)
    bag.set_defaults(handler=run_rosbag)

    img = kinds.add_parser(
        "images", help="the authors' published image pairs (grid-only episodes)",
        description="Import same-named input and label images (the authors' published "
                    "datasets) as grid-only episodes.")
    img.add_argument("input_dir", type=Path, metavar="INPUT_DIR")
    img.add_argument("labels_dir", type=Path, metavar="LABELS_DIR")
    img.add_argument("--resolution", type=float, default=0.05, metavar="M",
                     help="metres per pixel (default 0.05)")
    img.add_argument("--scenario-regex", default=r"^(sc\d+)-",
                     help="regex on the image name; group 1 is the scenario id")
    _batch_options(img)
    img.set_defaults(handler=run_images)


def _print_report(args: argparse.Namespace, report: Report) -> None:
    """The first summary line on stdout (or the JSON report), the per-bag lines on stderr."""
    lines = report.summary_lines()
    emit(args, lines[:1], ok=report.ok, failures=report.failures, out_dir=args.out)
    for line in lines[1:]:
        print(line, file=sys.stderr)


def run_rosbag(args: argparse.Namespace) -> int:
    from hapdata.ingest import IngestOptions, ingest_rosbags, load_msg_dirs, load_profile

    options = IngestOptions(out_dir=args.out, profile=load_profile(args.profile),
                            extra_types=load_msg_dirs(args.msg_dir), licence=args.licence,
                            overwrite=args.overwrite)
    report = ingest_rosbags(args.sources, options, workers=args.workers,
                            executor=args.executor, address=args.address,
                            progress=progress_mode(args))
    _print_report(args, report)
    return 0 if report.ok else 1


def run_images(args: argparse.Namespace) -> int:
    from hapdata.ingest import ImageOptions, ingest_images

    with named_by_options({"resolution_m": "--resolution"}, ("ImageOptions",)):
        options = ImageOptions(out_dir=args.out, resolution_m=args.resolution,
                               scenario_regex=args.scenario_regex, licence=args.licence or "",
                               overwrite=args.overwrite)
    report = ingest_images(args.input_dir, args.labels_dir, options, workers=args.workers,
                           executor=args.executor, address=args.address,
                           progress=progress_mode(args))
    _print_report(args, report)
    return 0 if report.ok else 1
