"""Benchmark: the IRL learners (``hapdata irl fit``): the recovery check at full size, the
time of the authors' settings, and what the RRT* budget does to the learned weights.

- ``recovery``: :func:`hapdata.irl.weights_check.recovery_check` with 250 learning (25 carved out
  for validation) and 50 held-out synthetic demonstrations made by RRT* on known weights
  w*; the authors' 30 epochs and 3 plans per demonstration, batches of 25 (10 updates per
  epoch: the same 22,500 plans as the authors' batch of 250, ten times as many updates).
  Passes when the learned weights' cosine to w* is ≥ 0.95 and RRT* on them is within 10 %
  of RRT* on w* in mean μ to the held-out demonstrations.
- ``budget``: ``fit`` with the authors' settings on a split of real episodes
  (``--dataset DIR --split set1``), at each ``--iterations`` budget and ``--seeds``: the
  learned weights, their L1 distance and cosine to the first run's, the wall time and the
  CPU time of the plans in the workers (``history.csv``'s ``cpu_s``; on a quiet 2-core
  machine, wall ≈ that CPU / 2) and of this process.

Every run is a fresh run folder under ``--root`` (default a temporary folder). Measure on a
quiet machine (``uptime``), or read the CPU column.

    python -P benchmarks/irl.py recovery [--methods rtirl,rlt] [--learning 250] [--test 50]
    python -P benchmarks/irl.py budget --dataset episodes/upo --split set1 \\
        [--iterations 10000,40000] [--seeds 0,1] [--method rtirl]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np


def _cpu_s() -> float:
    """CPU time of this process, seconds (the workers' is in the run's history, ``cpu_s``:
    forkserver workers are not this process's children)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    return own.ru_utime + own.ru_stime


def _fmt(w: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in w) + ")"


def recovery(args: argparse.Namespace, root: Path) -> None:
    from hapdata.irl.weights_check import RecoveryOptions, recovery_check

    print("| method | demonstrations | w* | learned | initial cosine | cosine (≥ 0.95) | "
          "μ on w*, m | μ on learned, m | ratio (≤ 1.10) | learning: wall, s / CPU of the "
          "plans, s | pass |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for method in args.methods.split(","):
        options = RecoveryOptions(learning=args.learning, test=args.test, method=method,
                                  seed=args.seed, test_repetitions=3,
                                  irl={"epochs": args.epochs, "batch_size": args.batch_size,
                                       "iterations": args.iterations, "val_every": 10,
                                       "loss_weight": args.loss_weight})
        r = recovery_check(root / f"recovery-{method}-l{args.loss_weight:g}", options,
                           workers=args.workers,
                           progress="never")
        name = f"{method} (λ {args.loss_weight:g})" if method == "rlt" else method
        print(f"| {name} | {args.learning} + {args.test} | {_fmt(np.array(r.true_weights))} "
              f"| {_fmt(np.array(r.learned_weights))} | {r.initial_cosine:.3f} | "
              f"{r.cosine:.3f} | {r.mu_true_m:.3f} | {r.mu_learned_m:.3f} | "
              f"{r.mu_ratio:.3f} | {r.learn_seconds:.0f} / {r.run.cpu_s:.0f} | "
              f"{'yes' if r.passed() else 'NO'} |", flush=True)


def budget(args: argparse.Namespace, root: Path) -> None:
    from hapdata.irl import IRLConfig, fit
    from hapdata.irl.weights_check import cosine

    runs = [(int(b), int(s)) for b in args.iterations.split(",") for s in args.seeds.split(",")]
    print("| iterations | seed | learned (goal, obstacle, front, back, side) | L1 to first | "
          "cosine to first | final validation μ, m | updates | wall, s | CPU: plans (workers) "
          "+ main process, s |")
    print("|---|---|---|---|---|---|---|---|---|")
    first: np.ndarray | None = None
    for iterations, seed in runs:
        config = IRLConfig(dataset_dir=str(args.dataset), split=args.split,
                           run_dir=str(root / f"{args.method}-b{iterations}-s{seed}"),
                           method=args.method, iterations=iterations, seed=seed,
                           epochs=args.epochs)
        t0, c0 = time.perf_counter(), _cpu_s()
        result = fit(config, workers=args.workers, progress="never")
        wall, cpu = time.perf_counter() - t0, _cpu_s() - c0
        w = result.weights.as_array()
        first = w if first is None else first
        print(f"| {iterations} | {seed} | {_fmt(w)} | {np.abs(w - first).sum():.3f} | "
              f"{cosine(w, first):.4f} | {result.history[-1]['val_mu_m']:.3f} | "
              f"{result.updates_done} | {wall:.0f} | {result.cpu_s:.0f} + {cpu:.0f} |",
              flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=("recovery", "budget"))
    parser.add_argument("--root", type=Path, default=None, help="where the runs go")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0, help="recovery: seed")
    parser.add_argument("--methods", default="rtirl,rlt", help="recovery: methods")
    parser.add_argument("--learning", type=int, default=250, help="recovery: learning demos")
    parser.add_argument("--test", type=int, default=50, help="recovery: held-out demos")
    parser.add_argument("--batch-size", type=int, default=25, help="recovery: batch")
    parser.add_argument("--loss-weight", type=float, default=0.1,
                        help="recovery: RLT's loss weight λ (default 0.1, IRLConfig's)")
    parser.add_argument("--dataset", type=Path, help="budget: episode folder")
    parser.add_argument("--split", default="set1", help="budget: split")
    parser.add_argument("--method", default="rtirl", help="budget: method")
    parser.add_argument("--seeds", default="0,1", help="budget: seeds")
    parser.add_argument("--iterations", default=None,
                        help="RRT* iterations (recovery: one value, default 10000; budget: "
                             "a list, default 10000,40000)")
    args = parser.parse_args()
    print(f"# hapdata irl benchmark: {args.what}; load average "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory(prefix="hapdata-irl-bench-") as tmp:
        root = args.root or Path(tmp)
        if args.what == "recovery":
            args.iterations = int(args.iterations or 10000)
            recovery(args, root)
        else:
            if args.dataset is None:
                parser.error("budget needs --dataset")
            args.iterations = args.iterations or "10000,40000"
            budget(args, root)


if __name__ == "__main__":
    main()
