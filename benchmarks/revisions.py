"""Benchmark: this checkout against an earlier revision, the same workloads alternated.

A refactor should cost no speed. This script checks out ``--base`` (a git revision, default
the commit before the model layer, ``485224e``) into a temporary folder, and runs each
workload on both source trees in fresh processes (``PYTHONPATH`` set to the tree, so the
same interpreter and packages run both), alternating base / head ``--repeat`` times, and
prints the median time of each and the ratio head / base (< 1: the head is faster). The
workloads use only interfaces both revisions share (``hapdata.plan.plan`` and the CLI):

- ``plan``: RRT* iterations per second (``plan()`` on the paper's grid, 20,000 iterations, on
  path length and on a grid cost, after a warm-up that compiles the kernels);
- ``train``: one ``hapdata train`` run of 2 epochs on 24 episodes of the paper's grid
  (``--threads 1``, fp32), its wall time, process start included;
- ``plan-model``: ``hapdata plan --model pretrained:synthetic-paper`` of 6 episodes (1
  worker, 3,000 iterations): loading the model and planning with it;
- ``reproduce``: ``hapdata reproduce synthetic-paper --n 40 --epochs 1`` (grid expert,
  3,000 iterations, 1 worker, every approach but the IRL ones): the pipeline end to end.

Run on a quiet machine (ratios in BENCHMARKS.md)::

    python -P benchmarks/revisions.py                      # every workload, 3 rounds
    python -P benchmarks/revisions.py plan train --repeat 5
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORKLOADS = ("plan", "train", "plan-model", "reproduce")

PLAN_CODE = r"""
import json, time
import numpy as np
from hapdata.grid import PAPER_GRID
from hapdata.plan import PlanningProblem, RRTStarConfig, plan
rng = np.random.default_rng(3)
obstacles = np.zeros(PAPER_GRID.shape, np.bool_)
for _ in range(40):
    r, c = rng.integers(10, 190, 2)
    obstacles[r - 3:r + 3, c - 3:c + 3] = True
obstacles[95:105, 95:105] = False
cost = 1.0 + rng.random(PAPER_GRID.shape)
problem = PlanningProblem(obstacles=obstacles, start_xy_m=np.zeros(2),
                          goal_xy_m=np.array([4.0, 3.5]), social_cost=cost)
out = {}
for name in ("length", "social"):
    config = RRTStarConfig(cost=name, max_iterations=20000, max_time_s=0.0)
    plan(problem, RRTStarConfig(cost=name, max_iterations=500, max_time_s=0.0), seed=0)
    t = time.perf_counter()
    for seed in range(3):
        plan(problem, config, seed=seed)
    out[name] = 3 * 20000 / (time.perf_counter() - t)
print(json.dumps(out))
"""


def _checkout(base: str, into: Path) -> Path:
    """``base``'s tree (its ``hapdata`` package and ``datasets`` recipes) under ``into``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", base, "hapdata", "datasets"],
                             capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


CACHES: dict[Path, Path] = {}
"""numba's cache folder of each tree (compiled kernels are kept apart)."""


def _env(tree: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    env["OMP_NUM_THREADS"] = "1"
    if tree in CACHES:
        env["NUMBA_CACHE_DIR"] = str(CACHES[tree])
    return env


def _run(tree: Path, args: list[str], cwd: Path) -> float:
    """Seconds of one command on ``tree`` (``python -m hapdata ARGS``); its stderr's end
    printed when it fails."""
    t = time.perf_counter()
    done = subprocess.run([sys.executable, "-P", "-m", "hapdata", *args], cwd=cwd,
                          env=_env(tree), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                          text=True, check=False)
    if done.returncode:
        raise SystemExit(f"{tree}: hapdata {' '.join(args[:2])} failed: "
                         f"{done.stderr.strip()[-2000:]}")
    return time.perf_counter() - t


def _dataset(work: Path, n: int) -> Path:
    """``n`` synthetic episodes with a split ``s`` (made with this checkout; the episode
    format is the same in both revisions)."""
    out = work / f"episodes-{n}"
    if not out.exists():
        env = _env(ROOT)
        subprocess.run([sys.executable, "-P", "-m", "hapdata", "synth", "-o", str(out),
                        "-n", str(n), "--seed", "5", "--expert", "grid", "--workers", "1",
                        "-q"], env=env, check=True)
        subprocess.run([sys.executable, "-P", "-m", "hapdata", "index", str(out), "-q"],
                       env=env, check=True)
        subprocess.run([sys.executable, "-P", "-m", "hapdata", "split", str(out), "--name",
                        "s", "--scheme", "random", "--ratios", "0.8,0.1,0.1", "--parts",
                        "train,val,test", "--seed", "0", "-q"], env=env, check=True)
    return out


def workload(name: str, tree: Path, work: Path, round_: int) -> float:
    """One measurement of ``name`` on ``tree``: seconds (``plan``: seconds per 10,000
    iterations, the mean of the length and cost rates)."""
    run = work / f"{name}-{tree.name}-{round_}"
    if name == "plan":
        out = subprocess.run([sys.executable, "-P", "-c", PLAN_CODE], env=_env(tree),
                             capture_output=True, text=True, check=True).stdout
        rates: dict[str, float] = json.loads(out.strip().splitlines()[-1])
        return float(statistics.mean(10000 / r for r in rates.values()))
    if name == "train":
        data = _dataset(work, 24)
        return _run(tree, ["train", str(data), "--split", "s", "-o", str(run), "--epochs",
                           "2", "--batch-size", "4", "--threads", "1", "--device", "cpu",
                           "--precision", "fp32", "--no-progress"], work)
    if name == "plan-model":
        data = _dataset(work, 24)
        episodes = sorted(data.glob("*.mcap"))[:6]
        return _run(tree, ["plan", *map(str, episodes), "-o", str(run), "--model",
                           "pretrained:synthetic-paper", "--iterations", "3000",
                           "--workers", "1", "--no-progress"], work)
    return _run(tree, ["reproduce", "synthetic-paper", "--n", "40", "--expert", "grid",
                       "-o", str(run), "--epochs", "1", "--iterations", "3000",
                       "--workers", "1", "--medirl-epochs", "1", "--no-progress"], work)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("workloads", nargs="*", default=[],
                        help=f"which ({', '.join(WORKLOADS)}; default all)")
    parser.add_argument("--base", default="485224e", help="the revision to compare with")
    parser.add_argument("--repeat", type=int, default=3, help="alternated rounds")
    args = parser.parse_args(argv)
    names = args.workloads or list(WORKLOADS)
    unknown = sorted(set(names) - set(WORKLOADS))
    if unknown:
        parser.error(f"unknown workload {unknown[0]!r} (known: {', '.join(WORKLOADS)})")
    with tempfile.TemporaryDirectory(prefix="hapdata-revisions-") as tmp:
        work = Path(tmp)
        (work / "base").mkdir()
        base = _checkout(args.base, work / "base")
        head = ROOT
        for tree, label in ((base, "base"), (head, "head")):
            CACHES[tree] = work / f"numba-{label}"
        print(f"base {args.base} ({base}) against head {head}; load average "
              f"{os.getloadavg()[0]:.1f}")
        for name in names:
            times: dict[str, list[float]] = {"base": [], "head": []}
            for r in range(args.repeat):
                for label, tree in (("base", base), ("head", head)):
                    times[label].append(workload(name, tree, work, r))
            b, h = (statistics.median(times[k]) for k in ("base", "head"))
            unit = "s / 10k it" if name == "plan" else "s"
            print(f"{name:11s} base {b:8.3f} {unit}  head {h:8.3f} {unit}  head/base "
                  f"{h / b:5.3f}  (rounds {args.repeat}; base {times['base']}, head "
                  f"{times['head']})", flush=True)
        print(f"load average at the end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
