"""``hapdata synth -n N -o OUT_DIR --seed S``: synthetic episodes with an expert planner."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hapdata.cli.options import add_parallel_options, progress_mode
from hapdata.cli.output import emit

# Copies of hapdata.synth's EXPERTS and PROCEDURAL_KINDS (tests/synth/test_cli.py checks them),
# so that building the parser does not import numba (``hapdata --help`` stays fast).
EXPERTS = ("rrtstar", "grid")
PROCEDURAL_KINDS = ("rooms", "corridors", "open")


def _kinds(text: str) -> tuple[str, ...]:
    if text.strip().lower() in ("", "none"):
        return ()
    return tuple(k.strip() for k in text.split(",") if k.strip())


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "synth", help="Generate synthetic scenario episodes with an expert planner",
        description="Generate synthetic episodes (MCAP, as ingested ones): a scene in a map "
                    "(map_server YAML files, or procedural worlds), simulated laser points, "
                    "static people, a goal, and the expert's path on the social cost. "
                    "Deterministic for a seed whatever the number of workers. "
                    "See docs/synth.md.")
    parser.add_argument("-n", type=int, default=None, metavar="N",
                        help="number of episodes (required without --recipe)")
    parser.add_argument("-o", "--out", required=True, type=Path, metavar="OUT_DIR",
                        help="folder for the episode files (created if missing)")
    parser.add_argument("--seed", type=int, default=None, metavar="S",
                        help="the dataset's seed (default: the recipe's, else 0)")
    parser.add_argument("--map", action="append", default=None, metavar="M.yaml",
                        help="a ROS map_server map to draw scenes from; repeatable (default: "
                             "procedural worlds only)")
    parser.add_argument("--map-dir", type=Path, default=None, metavar="DIR",
                        help="folder that relative --map paths and a recipe's maps are in "
                             "(hapdata:maps: the authors' four maps shipped with hapdata, "
                             "e.g. --map-dir hapdata:maps --map upo_45.yaml)")
    parser.add_argument("--procedural", type=_kinds, default=None, metavar="KINDS",
                        help=f"procedural world kinds, comma-separated, or 'none' "
                             f"({','.join(PROCEDURAL_KINDS)}; default: all without --map, "
                             f"none with it)")
    parser.add_argument("--expert", choices=EXPERTS, default=None,
                        help="rrtstar: the plan stage's RRT* (as the paper); grid: optimal "
                             "8-connected Dijkstra (faster, smoother; the default)")
    parser.add_argument("--recipe", type=Path, default=None, metavar="FILE.toml",
                        help="build a dataset recipe (episodes, settings and split), e.g. "
                             "datasets/synthetic_paper.toml")
    parser.add_argument("--start", type=int, default=0, metavar="I",
                        help="index of the first episode (to build a dataset in pieces)")
    parser.add_argument("--preview", type=int, default=0, metavar="K",
                        help="also write OUT_DIR/preview.png: K episodes' input and label "
                             "rasters")
    add_parallel_options(parser, address_help="; OUT_DIR and the maps must be on a file "
                                              "system every node sees")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Generate, report (one line on stdout, failures on stderr), optionally preview.

    Exit 0 when every episode was written, else 1.
    """
    from hapdata.errors import UsageError
    from hapdata.synth import SynthConfig, generate_dataset
    from hapdata.synth.recipe import build_recipe, load_synth_recipe, with_overrides

    progress = progress_mode(args)
    maps = tuple(args.map) if args.map else None
    if args.n is not None and args.n < 0:
        raise UsageError(f"-n: expected an integer ≥ 0, got {args.n}")
    if args.preview < 0:
        raise UsageError(f"--preview: expected a number of episodes ≥ 0, got {args.preview}")
    split_line = ""
    split_path: Path | None = None
    if args.recipe is not None:
        if args.start:
            raise UsageError("--start: not with --recipe (a recipe builds the whole dataset)")
        recipe = load_synth_recipe(args.recipe)
        config = with_overrides(recipe.config, expert=args.expert, maps=maps,
                                procedural=args.procedural)
        # Maps named on the command line are relative to --map-dir, else to the working
        # folder; the recipe's own maps to --map-dir, else to the recipe's map_dir.
        map_dir = args.map_dir if args.map_dir is not None or maps is None else Path.cwd()
        build = build_recipe(recipe, args.out, n=args.n, seed=args.seed, config=config,
                             map_dir=map_dir,
                             workers=args.workers, executor=args.executor,
                             address=args.address, progress=progress)
        report = build.report
        if build.split is not None and build.split_path is not None:
            sizes = " / ".join(f"{k} {len(v)}" for k, v in build.split.parts.items())
            split_line = f"; split {build.split.name}: {sizes} -> {build.split_path}"
            split_path = build.split_path
        if report.ok and build.split is not None:
            # A recipe builds a dataset to train on: indexed too, so that `hapdata train
            # OUT --split NAME` runs right after it (a dataset in pieces, --start, is indexed
            # once all its pieces are there, with `hapdata index`).
            from hapdata.dataset import index_dataset

            index_dataset(args.out, workers=args.workers, executor=args.executor,
                          progress=progress)
            split_line += "; indexed"
    else:
        if args.n is None:
            raise UsageError("-n: the number of episodes is required (or give --recipe)")
        procedural = args.procedural
        if procedural is None:
            procedural = () if maps else PROCEDURAL_KINDS
        config = SynthConfig(maps=maps or (), procedural=procedural,
                             expert=args.expert or SynthConfig.expert)
        report = generate_dataset(args.out, args.n, seed=0 if args.seed is None else args.seed,
                                  config=config, start=args.start, workers=args.workers,
                                  executor=args.executor, address=args.address,
                                  progress=progress, map_base=args.map_dir)
    lines = [f"hapdata synth: {report.summary_lines()[0]}{split_line}."]
    for failure in report.failures:
        print(f"failed: {failure}", file=sys.stderr)
    preview = None
    if args.preview > 0 and report.episodes:
        preview = write_preview(report.out_dir, [e.file for e in report.episodes],
                                args.preview)
        lines.append(f"hapdata synth: preview of {min(args.preview, len(report.episodes))} "
                     f"episodes -> {preview}")
    emit(args, lines, ok=report.ok, failures=report.failures, out_dir=report.out_dir,
         episodes=len(report.episodes), seed=report.seed,
         split=split_path,
         preview=preview)
    return 0 if report.ok else 1


def write_preview(out_dir: Path, files: list[str], k: int) -> Path:
    from hapdata.mcapio import read_episode
    from hapdata.synth.preview import preview_indices, write_contact_sheet

    chosen = [files[i] for i in preview_indices(len(files), k)]
    episodes = [read_episode(out_dir / f, frames=False) for f in chosen]
    return write_contact_sheet(episodes, out_dir / "preview.png")
