"""Benchmark: synth and plan on a real two-node Ray cluster on this machine, against the
local pool with as many workers, in the same run.

The cluster is the test's (``tests/ray_cluster.py``): a head node and a second node joined
with ``ray start --address``, one CPU each, each its own raylet, object store and workers;
both on this machine, so the "network" is loopback and the "shared storage" one disk. What
it shows is the cost of Ray's machinery per batch and per item, the spread over the nodes,
and that the files are the local pool's; not a cluster's speed-up.

    python benchmarks/ray_cluster.py                      # 200 episodes, 2,000-iteration plans
    python benchmarks/ray_cluster.py --episodes 1000
"""

from __future__ import annotations

import sys

if sys.path and sys.path[0] == __file__.rsplit("/", 1)[0]:
    sys.path.pop(0)
sys.path.insert(0, __file__.rsplit("/", 2)[0])  # the checkout, for tests.ray_cluster

import argparse
import collections
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from hapdata.executor import BatchReport
from hapdata.mcapio import read_result
from hapdata.plan.batch import make_options, plan_episodes
from hapdata.synth.generate import generate_dataset
from tests.ray_cluster import local_cluster


def spread(report: BatchReport[Any, Any], names: dict[str, str]) -> str:
    counts = collections.Counter(names.get(o.node or "", "local") for o in report.outcomes)
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))


def same_plans(a: Path, b: Path) -> bool:
    for f in sorted(a.glob("*.mcap")):
        ra, rb = read_result(f), read_result(b / f.name)
        pa = None if ra.path is None else ra.path.xy_m.tobytes()
        pb = None if rb.path is None else rb.path.xy_m.tobytes()
        if (ra.metadata, ra.stats.iterations, pa, ra.tree.segments_xy_m.tobytes()) != \
                (rb.metadata, rb.stats.iterations, pb, rb.tree.segments_xy_m.tobytes()):
            return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--plan-iterations", type=int, default=2000)
    args = parser.parse_args()
    load = os.getloadavg()
    print(f"load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; "
          f"{os.cpu_count()} CPUs")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        with local_cluster(n_nodes=2) as cluster:
            print(f"cluster of 2 nodes up in {time.perf_counter() - t0:.1f} s")
            names = {v: k for k, v in cluster.node_ids().items()}
            timings: dict[str, float] = {}
            reports: dict[str, BatchReport[Any, Any]] = {}
            for where in ("local", "ray"):
                ray_args: dict[str, Any] = ({"executor": "ray", "address": cluster.address}
                                            if where == "ray" else {"workers": 2})
                t = time.perf_counter()
                synth = generate_dataset(root / f"synth-{where}", args.episodes, seed=7,
                                         progress="never", **ray_args)
                timings[f"synth {where}"] = time.perf_counter() - t
                reports[f"synth {where}"] = synth.batch
                options = make_options(root / f"plan-{where}", cost="social",
                                       iterations=args.plan_iterations, seed=1)
                t = time.perf_counter()
                reports[f"plan {where}"] = plan_episodes([root / "synth-local"], options,
                                                         progress="never", **ray_args)
                timings[f"plan {where}"] = time.perf_counter() - t
        a, b = root / "synth-local", root / "synth-ray"
        same = all(f.read_bytes() == (b / f.name).read_bytes() for f in a.iterdir()
                   if f.is_file())
        plans = same_plans(root / "plan-local", root / "plan-ray")
    for key, seconds in timings.items():
        r = reports[key]
        per_item = sum(o.elapsed_s for o in r.outcomes) / max(1, len(r))
        print(f"{key:12s} {len(r)} items in {seconds:6.1f} s (connect and start-up included;"
              f" {per_item * 1e3:.0f} ms per item in its worker); {r.n_failed} failed; "
              f"ran on: {spread(r, names)}")
    print(f"synth files byte-identical: {same}; plans identical (paths, trees, iterations): "
          f"{plans}")
    load = os.getloadavg()
    print(f"load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()
