"""``hapdata export images EPISODES... -o OUT`` and ``hapdata export onnx RUN_DIR -o OUT.onnx``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hapdata.cli.options import add_progress_option, progress_mode


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("export", help="Export episodes as image pairs, or a model as ONNX",
                            description="Export episodes as image pairs, or a model as ONNX.")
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


def run_images(args: argparse.Namespace) -> int:
    from hapdata.dataset import export_images

    report = export_images(args.episodes, args.out, workers=args.workers,
                           progress=progress_mode(args))
    print("\n".join(report.summary_lines()))
    for failure in report.failures:
        print(f"failed: {failure}", file=sys.stderr)
    return 0 if report.ok else 1


def run_onnx(args: argparse.Namespace) -> int:
    from hapdata.train import export_onnx  # torch is imported only when the command runs

    path = export_onnx(args.run_dir, args.out, checkpoint=args.checkpoint,
                       overwrite=args.overwrite)
    print(f"wrote {path}")
    return 0
