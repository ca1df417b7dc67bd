"""``hapdata plan EPISODES… -o OUT_DIR``: prediction-biased RRT*, one results MCAP each."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hapdata.cli.options import (
    add_parallel_options,
    named_by_options,
    progress_mode,
    shipped_models,
)
from hapdata.cli.output import emit
from hapdata.results import COST_KINDS

# Copies of hapdata.plan's PREDICTION_SCALES and DEFAULT_PREDICTION_ALPHA
# (tests/plan/test_batch.py checks them), so that building the parser does not import numba.
PREDICTION_SCALES = ("raw", "max")
DEFAULT_PREDICTION_ALPHA = 3.0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "plan", help="Plan with prediction-biased RRT* and write results MCAPs",
        description="Plan on episodes (.mcap files, or folders searched recursively) and write "
                    "OUT_DIR/<episode>.mcap results: the prediction, the path, the tree, the "
                    "stats. With --model: the paper's FCN + RRT* (prediction cost, bias 0.7), or "
                    "uniform RRT* on an IRL run's learned social cost (RTIRL, RLT). Without: "
                    "uniform RRT* on --cost social|length (the paper's baselines).")
    parser.add_argument("episodes", nargs="+", type=Path, metavar="EPISODES")
    parser.add_argument("-o", "--out", required=True, type=Path, metavar="OUT_DIR")
    parser.add_argument("--model", default=None, metavar="MODEL",
                        help="a model; its kind says how it plans: a `hapdata train` run, "
                             "an ensemble, a published .h5 or shipped weights (a path "
                             "prediction: the cost and 70 %% of the samples), a `--objective "
                             "medirl` run (a cost map), an `irl fit` run (learned social-cost "
                             f"weights, uniform sampling); shipped: {shipped_models()}; "
                             f"`hapdata info MODEL` says what one is")
    parser.add_argument("--cost-model", default=None, metavar="MODEL",
                        help="both learned signals in one planner: with a path-predicting "
                             "--model (the sampling density, bias 0.7), a learned cost map "
                             "(a medirl run) or learned social-cost weights (an irl fit run) "
                             "whose output is the cost (docs/plan.md)")
    parser.add_argument("--bias", type=float, default=None,
                        help="share of samples from the prediction (default 0.7 with a model, "
                             "0 without)")
    parser.add_argument("--cost", choices=COST_KINDS, default=None,
                        help="edge cost (default: prediction with a model, else length)")
    parser.add_argument("--prediction-scale", choices=PREDICTION_SCALES, default="raw",
                        help="how the prediction becomes a cost and a sampling density: raw "
                             "(the paper, default) or max (divided by its maximum; "
                             "docs/results.md)")
    parser.add_argument("--alpha", type=float, default=DEFAULT_PREDICTION_ALPHA, metavar="A",
                        help="the prediction cost 1 + A (1 - p) per metre (default "
                             f"{DEFAULT_PREDICTION_ALPHA:g}, the paper's planner)")
    parser.add_argument("--iterations", type=int, default=0, metavar="N",
                        help="iteration budget (reproducible; 0 = none)")
    parser.add_argument("--time", type=float, default=None, metavar="S",
                        help="time budget in seconds (default 1, or none with --iterations)")
    parser.add_argument("--robot-radius", type=float, default=0.2, metavar="M",
                        help="robot radius for collision checking, metres (default 0.2)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--device", default="cpu", help="device of the model (cpu or cuda)")
    add_parallel_options(parser)
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from hapdata.plan.batch import make_options, plan_episodes

    flags = {"bias": "--bias", "cost": "--cost", "max_iterations": "--iterations",
             "max_time_s": "--time", "robot_radius_m": "--robot-radius", "seed": "--seed",
             "prediction_scale": "--prediction-scale", "prediction_alpha": "--alpha"}
    with named_by_options(flags, ("RRTStarConfig", "PlanOptions")):
        options = make_options(args.out, model=args.model, cost_model=args.cost_model,
                               cost=args.cost, bias=args.bias,
                               iterations=args.iterations, time_s=args.time, seed=args.seed,
                               device=args.device, robot_radius_m=args.robot_radius,
                               prediction_scale=args.prediction_scale,
                               prediction_alpha=args.alpha)
    report = plan_episodes(args.episodes, options, workers=args.workers,
                           executor=args.executor, address=args.address,
                           progress=progress_mode(args))
    solved = sum(planned.success for planned in report.done)
    line = (f"planned {len(report)} episodes into {options.out_dir}: {solved} solved, "
            f"{report.n_done - solved} without a path in budget, {report.n_failed} failed "
            f"({report.wall_s:.1f} s)")
    emit(args, [line], ok=report.ok, failures=report.failures, out_dir=options.out_dir,
         planned=len(report), solved=solved, no_path=report.n_done - solved,
         failed=report.n_failed, wall_s=report.wall_s,
         results=[{"episode_file": p.episode_file, "result_file": p.result_file,
                   "success": p.success, "final_cost": p.final_cost,
                   "iterations": p.iterations} for p in report.done])
    for failure in report.failures:
        print(f"  failed: {failure}", file=sys.stderr)
    return 0 if report.ok else 1
