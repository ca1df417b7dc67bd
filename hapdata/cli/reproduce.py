"""``hapdata reproduce upo-real|synthetic-paper -o OUT``: the paper's comparison end to end."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hapdata.cli.options import add_progress_option, named_by_options, progress_mode
from hapdata.cli.output import emit, say

if TYPE_CHECKING:
    from hapdata.pipeline import PipelineResult, RunOptions


def _run_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--out", required=True, type=Path, metavar="OUT",
                        help="output root (episodes/, models/, results/, report/, steps/); "
                             "a second run resumes it, skipping finished steps")
    g = parser.add_argument_group("training and planning (paper defaults)")
    g.add_argument("--epochs", type=int, default=80, help="training epochs (default 80)")
    g.add_argument("--batch-size", type=int, default=10, help="batch size (default 10)")
    g.add_argument("--time", type=float, default=None, metavar="S",
                   help="time budget of each plan, seconds (default 1, or none with "
                        "--iterations)")
    g.add_argument("--iterations", type=int, default=0, metavar="N",
                   help="iteration budget of each plan (reproducible; default none)")
    g.add_argument("--bias", type=float, default=0.7,
                   help="FCN+RRT*: share of samples from the prediction (default 0.7)")
    g.add_argument("--prediction-scale", choices=("raw", "max"), default=None,
                   help="FCN+RRT*: the prediction as the network gives it (raw, the paper's "
                        "planner) or divided by its maximum (max); default: max for "
                        "upo-real, raw for synthetic-paper (docs/results.md)")
    g.add_argument("--alpha", type=float, default=None, metavar="A",
                   help="FCN+RRT*: the prediction cost 1 + A (1 - p) per metre (default: 30 "
                        "for upo-real, the paper's 3 for synthetic-paper)")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--device", choices=("auto", "cpu", "cuda"), default="auto",
                   help="training device (default auto); plans run on the CPU")
    g.add_argument("--threads", type=int, default=0, help="torch CPU threads for training")
    g.add_argument("--init-from", default=None, metavar="RUN|MODEL.h5|pretrained:NAME",
                   help="weights the FCN starts from ('none': random, as the paper; "
                        "default: upo-real pretrained:synthetic-paper-10k-ladder, "
                        "synthetic-paper none)")
    g.add_argument("--patience", type=int, default=None, metavar="N",
                   help="stop training N epochs after the best validation loss (0: never, "
                        "as the paper; default: upo-real 8, synthetic-paper 0)")
    g.add_argument("--select-by", choices=("loss", "mu"), default=None,
                   help="which training epoch the FCN keeps: loss (the lowest validation "
                        "loss, the paper) or mu (the lowest validation μ of RRT* plans on its "
                        "predictions, planned as the test plans are); default: upo-real mu, "
                        "synthetic-paper loss")
    g.add_argument("--workers", type=int, default=None,
                   help="parallel workers of ingest/synth, plan and eval (default: all CPUs)")
    g.add_argument("--medirl-epochs", type=int, default=30, metavar="N",
                   help="epochs of the medirl objective's cost map (default 30)")
    g.add_argument("--medirl-init-from", default=None, metavar="RUN|pretrained:NAME",
                   help="weights the medirl cost network starts from ('none': random; "
                        "default: upo-real pretrained:synthetic-paper-10k, synthetic-paper "
                        "none)")
    g.add_argument("--medirl-iterations", type=int, default=5000, metavar="N",
                   help="RRT* iterations per plan while the medirl cost map learns "
                        "(default 5000)")
    add_progress_option(g, help="no progress bars")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "reproduce", help="Reproduce the paper's comparison end to end",
        description="Ingest (or generate) the data, train the FCN per test set, plan on the "
                    "test episodes with FCN+RRT* (bias 0.7), uniform RRT* on the social cost "
                    "and on length (upo-real: also on the weights RTIRL and RLT learn), on "
                    "the cost map the medirl objective learns, and "
                    "write one report comparing them "
                    "(OUT/report/summary.md). Resumable: finished steps are skipped.")
    kinds = parser.add_subparsers(dest="dataset", metavar="DATASET", required=True)
    real = kinds.add_parser(
        "upo-real", help="the authors' real demonstrations (any subset of the 300 bags)",
        description="The paper's three sets of the real demonstrations (250 learning / 50 "
                    "test bags each, datasets/upo_real_trajs.toml), with the bags present.")
    real.add_argument("--bags", required=True, type=Path, nargs="+", metavar="DIR",
                      help="folder(s) or files of the authors' bags")
    real.add_argument("--sets", default="1,2,3",
                      help="the paper's sets to run, comma-separated (default 1,2,3)")
    real.add_argument("--recipe", type=Path, default=None,
                      help="split recipe (default datasets/upo_real_trajs.toml)")
    real.add_argument("--min-learning", type=int, default=2, metavar="N",
                      help="leave out a set with fewer learning bags present (default 2)")
    real.add_argument("--published", type=Path, default=None, metavar="DIR",
                      help="folder of the authors' published models (real_set1.h5 ...): "
                           "each set's is planned through the same planner as hapdata's "
                           "(approach published-rrtstar) and the report compares every "
                           "approach with it (needs the 'published' extra: h5py)")
    real.add_argument("--irl-epochs", type=int, default=30, metavar="N",
                      help="epochs of the RTIRL and RLT learners (default 30, the authors')")
    real.add_argument("--irl-iterations", type=int, default=10000, metavar="N",
                      help="RRT* iterations per plan while RTIRL and RLT learn (default "
                           "10000)")
    _run_options(real)
    real.set_defaults(handler=run_upo_real)
    syn = kinds.add_parser(
        "synthetic-paper", help="the paper's synthetic dataset, at any size",
        description="datasets/synthetic_paper.toml (10,500 scenes in the authors' maps, RRT* "
                    "expert on the social cost; --n shrinks it and its split in proportion).")
    syn.add_argument("--n", type=int, default=None,
                     help="episodes to generate (default the recipe's 10,500)")
    syn.add_argument("--recipe", type=Path, default=None,
                     help="synth recipe (default datasets/synthetic_paper.toml)")
    syn.add_argument("--map-dir", type=Path, default=None,
                     help="folder of the recipe's maps (default the recipe's map_dir)")
    syn.add_argument("--expert", choices=("rrtstar", "grid"), default=None,
                     help="expert planner (default the recipe's: rrtstar)")
    _run_options(syn)
    syn.set_defaults(handler=run_synthetic)


def run_options(args: argparse.Namespace, defaults: dict[str, Any] | None = None) -> RunOptions:
    """The run options of the command line; ``defaults`` holds the dataset's own defaults
    (``prediction_scale``, ``alpha``, ``init_from``, ``patience``, ``select_by``,
    ``medirl_init_from``; none:
    the paper's)."""
    from hapdata.pipeline import RunOptions

    time_s = args.time if args.time is not None else (0.0 if args.iterations else 1.0)
    def model(spec: str | None) -> str | None:
        return None if spec is None else "" if spec == "none" else spec

    given = {"prediction_scale": args.prediction_scale, "alpha": args.alpha,
             "init_from": model(args.init_from), "patience": args.patience,
             "select_by": args.select_by,
             "medirl_init_from": model(args.medirl_init_from)}
    chosen = {**(defaults or {}), **{k: v for k, v in given.items() if v is not None}}
    flags = {"epochs": "--epochs", "batch_size": "--batch-size", "time_s": "--time",
             "iterations": "--iterations", "bias": "--bias", "seed": "--seed",
             "device": "--device", "threads": "--threads", "workers": "--workers",
             "medirl_epochs": "--medirl-epochs", "medirl_iterations": "--medirl-iterations",
             **{k: "--" + k.replace("_", "-") for k, v in given.items() if v is not None}}
    with named_by_options(flags, ("RunOptions",)):
        return RunOptions(epochs=args.epochs, batch_size=args.batch_size, time_s=time_s,
                          iterations=args.iterations, bias=args.bias, seed=args.seed,
                          device=args.device, threads=args.threads, workers=args.workers,
                          progress=progress_mode(args), medirl_epochs=args.medirl_epochs,
                          medirl_iterations=args.medirl_iterations, **chosen)


def parse_sets(text: str) -> tuple[str, ...]:
    """``1,2`` (or ``set1,set2``) -> ``("set1", "set2")``."""
    names = [t.strip() for t in text.split(",") if t.strip()]
    return tuple(n if n.startswith("set") else f"set{n}" for n in names)


def run_upo_real(args: argparse.Namespace) -> int:
    from hapdata.pipeline import REAL_PLANNER, REAL_TRAINING, UpoRealOptions, reproduce_upo_real

    with named_by_options({"min_learning": "--min-learning", "irl_epochs": "--irl-epochs",
                           "irl_iterations": "--irl-iterations"},
                          ("UpoRealOptions", "RunOptions")):
        run = dataclasses.replace(run_options(args, {**REAL_PLANNER, **REAL_TRAINING}),
                                  irl_epochs=args.irl_epochs,
                                  irl_iterations=args.irl_iterations)
        options = UpoRealOptions(bags=tuple(args.bags), out=args.out,
                                 sets=parse_sets(args.sets), recipe=args.recipe,
                                 min_learning=args.min_learning, run=run,
                                 published=args.published)
    result = reproduce_upo_real(options, say=lambda line: say(args, line))
    _report(args, result)
    return 0


def run_synthetic(args: argparse.Namespace) -> int:
    from hapdata.pipeline import SyntheticOptions, reproduce_synthetic

    with named_by_options({"n": "--n"}, ("SyntheticOptions",)):
        options = SyntheticOptions(out=args.out, n=args.n, recipe=args.recipe,
                                   map_dir=args.map_dir, expert=args.expert,
                                   run=run_options(args))
    result = reproduce_synthetic(options, say=lambda line: say(args, line))
    _report(args, result)
    return 0


def _report(args: argparse.Namespace, result: PipelineResult) -> None:
    emit(args, [f"hapdata reproduce: {line}" for line in result.summary_lines()],
         ok=result.ok, failures=result.failures, out=result.layout.root,
         report=result.report, sets=list(result.sets), left_out=list(result.left_out),
         steps=[{"name": s.name, "skipped": s.skipped, "outputs": s.outputs}
                for s in result.steps])
