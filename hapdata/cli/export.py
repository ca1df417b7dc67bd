"""``hapdata export images|onnx|hf|lerobot``: episodes as image pairs, a model as ONNX, a
dataset folder as a Hugging Face dataset or a LeRobot dataset."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hapdata.cli.options import (
    add_progress_option,
    positive_float,
    positive_int,
    progress_mode,
)
from hapdata.cli.output import emit, emit_report
from hapdata.command_report import Report


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "export", help="Export episodes as image pairs, a Hugging Face or LeRobot dataset, "
                       "or a model as ONNX",
        description="Export episodes as image pairs, a dataset folder as a Hugging Face "
                    "or LeRobot dataset, or a model as ONNX.")
    kinds = parser.add_subparsers(dest="kind", metavar="KIND", required=True)
    img = kinds.add_parser(
        "images", help="input/ and labels/ PNGs in the authors' grey levels",
        description="Write OUT/input/NAME.png and OUT/labels/NAME.png for each episode, "
                    "NAME being the episode's source (the published image-pair format).")
    img.add_argument("episodes", nargs="+", type=Path, metavar="EPISODE",
                     help="episode .mcap files, or folders searched recursively")
    img.add_argument("-o", "--out", required=True, type=Path, metavar="OUT_DIR")
    img.add_argument("--workers", type=int, default=1, help="parallel workers (default 1)")
    add_progress_option(img)
    img.set_defaults(handler=run_images)
    onnx = kinds.add_parser(
        "onnx", help="a trained model as ONNX",
        description="Write a run's best (or last) checkpoint as an ONNX model: input the "
                    "encoded grid float32 (N, C, 200, 200), output the prediction (N, 1, "
                    "200, 200); the encoding is in the model's metadata. Needs the onnx "
                    "extra.")
    onnx.add_argument("run_dir", type=Path, metavar="RUN_DIR")
    onnx.add_argument("-o", "--out", required=True, type=Path, metavar="OUT.onnx")
    onnx.add_argument("--checkpoint", choices=("best", "last"), default="best")
    onnx.add_argument("--overwrite", action="store_true",
                      help="replace an existing OUT that is not an .onnx file")
    onnx.set_defaults(handler=run_onnx)
    hf = kinds.add_parser(
        "hf", help="a Hugging Face datasets dataset (parquet shards and a dataset card)",
        description="Write the episodes of an indexed dataset folder as a dataset that "
                    "datasets.load_dataset(OUT) loads: parquet shards of the input and label "
                    "grids (PNG images) and the index's columns, one split per part of "
                    "--split (else one split, train), and a dataset card (README.md).")
    _dataset_arguments(hf)
    hf.add_argument("--shard-mb", type=positive_float, default=256, metavar="MB",
                    help="largest shard, MiB of examples (default 256)")
    hf.add_argument("--shard-rows", type=positive_int, default=None, metavar="N",
                    help="most examples in a shard (default: no bound)")
    hf.add_argument("--with-episodes", action="store_true",
                    help="copy the episodes' MCAP files into OUT_DIR/episodes/ (each at its "
                         "'file' path; default: not included, 'file' is relative to "
                         "DATASET_DIR)")
    hf.set_defaults(handler=run_hf)
    lr = kinds.add_parser(
        "lerobot", help="a LeRobot dataset (format v3.0) of the demonstrations' frames",
        description="Write the demonstrations of an indexed dataset folder as time series "
                    "in LeRobot's dataset format v3.0: per frame the robot's pose, the "
                    "frame's robot-centred raster, the people, and the velocity to the next "
                    "frame (derived from the poses) as the action; the goal is the task. "
                    "Each part of --split is a range of episodes (info.json's splits), or with "
                    "--dataset-per-part a dataset of its own.")
    _dataset_arguments(lr)
    lr.add_argument("--fps", type=positive_int, default=None,
                    help="the dataset's frame rate (default: the recording's, estimated)")
    lr.add_argument("--robot-type", default=None, help="info.json's robot_type (default "
                                                       "none)")
    lr.add_argument("--data-mb", type=positive_float, default=100, metavar="MB",
                    help="largest data file, MiB (default 100, LeRobot's)")
    lr.add_argument("--people-slots", type=int, default=None, metavar="N",
                    help="people slots of observation.environment_state (default: the most "
                         "people of an episode); exports to be merged need the same N, at "
                         "least the most people of any of them")
    lr.add_argument("--dataset-per-part", action="store_true",
                    help="with --split: write each part as a LeRobot dataset of its own, "
                         "OUT_DIR/PART (as lerobot-edit-dataset split does); without it the "
                         "parts are one dataset's episode ranges (info.json's splits)")
    lr.set_defaults(handler=run_lerobot)


def _dataset_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", type=Path, metavar="DATASET_DIR",
                        help="a dataset folder with its index (hapdata index)")
    parser.add_argument("-o", "--out", required=True, type=Path, metavar="OUT_DIR",
                        help="the folder to write (must not exist or be empty)")
    parser.add_argument("--split", default=None, metavar="NAME",
                        help="export the parts of this split (DATASET_DIR/splits/NAME.json)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace OUT_DIR if it exists (once the new export is complete)")
    parser.add_argument("--workers", type=int, default=1, help="parallel workers (default 1)")
    add_progress_option(parser)


def _finish(args: argparse.Namespace, report: Report) -> int:
    emit_report(args, report, out=args.out)
    for failure in report.failures:
        print(f"failed: {failure}", file=sys.stderr)
    return 0 if report.ok else 1


def _command(args: argparse.Namespace, extra: list[str]) -> str:
    from hapdata.exports.card import export_command

    return export_command(args.kind, args.dataset, args.out, split=args.split,
                          extra=tuple(extra))


def run_images(args: argparse.Namespace) -> int:
    from hapdata.dataset import export_images

    return _finish(args, export_images(args.episodes, args.out, workers=args.workers,
                                 progress=progress_mode(args)))


def run_onnx(args: argparse.Namespace) -> int:
    from hapdata.model.onnx_export import export_onnx

    path = export_onnx(args.run_dir, args.out, checkpoint=args.checkpoint,
                       overwrite=args.overwrite)
    emit(args, [f"wrote {path}"], out=path)
    return 0


def run_hf(args: argparse.Namespace) -> int:
    from hapdata.exports import export_hf

    extra = [] if args.shard_rows is None else ["--shard-rows", str(args.shard_rows)]
    if args.shard_mb != 256:
        extra += ["--shard-mb", f"{args.shard_mb:g}"]
    if args.with_episodes:
        extra += ["--with-episodes"]
    return _finish(args, export_hf(args.dataset, args.out, split=args.split, shard_mb=args.shard_mb,
                             shard_rows=args.shard_rows, with_episodes=args.with_episodes,
                             workers=args.workers,
                             progress=progress_mode(args), overwrite=args.overwrite,
                             command=_command(args, extra)))


def run_lerobot(args: argparse.Namespace) -> int:
    from hapdata.exports import export_lerobot

    extra = [] if args.fps is None else ["--fps", str(args.fps)]
    if args.robot_type is not None:
        extra += ["--robot-type", args.robot_type]
    if args.people_slots is not None:
        extra += ["--people-slots", str(args.people_slots)]
    if args.dataset_per_part:
        extra += ["--dataset-per-part"]
    return _finish(args, export_lerobot(args.dataset, args.out, split=args.split, fps=args.fps,
                                  robot_type=args.robot_type, data_mb=args.data_mb,
                                  people_slots=args.people_slots,
                                  dataset_per_part=args.dataset_per_part,
                                  workers=args.workers, progress=progress_mode(args),
                                  overwrite=args.overwrite, command=_command(args, extra)))
