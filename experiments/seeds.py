"""The seed-to-seed spread of a validation score: ``hapdata eval``'s metrics of one network
planned with several planner seeds (one approach folder per seed).

    python -P experiments/seeds.py REPORT_DIR

Reads ``REPORT_DIR/metrics.csv`` (every approach in it is taken as one seed of the same
network), writes ``REPORT_DIR/seeds.csv`` (per episode: μ under each seed, their mean and
standard deviation) and prints each seed's mean μ, the spread of those means, the mean
per-episode standard deviation across seeds, and what it makes the standard error of a
one-seed mean over the episodes from the planner's randomness alone.
"""

from __future__ import annotations

import csv
import math
import statistics
import sys
from collections import defaultdict
from pathlib import Path

USAGE = "usage: python -P experiments/seeds.py REPORT_DIR"


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(USAGE, file=sys.stderr)
        return 2
    report = Path(argv[1])
    mu: dict[str, dict[str, float]] = defaultdict(dict)
    with (report / "metrics.csv").open(newline="") as f:
        for row in csv.DictReader(f):
            if row["mu_m"]:
                mu[row["episode_id"]][row["approach"]] = float(row["mu_m"])
    seeds = sorted({a for per in mu.values() for a in per})
    episodes = sorted(e for e, per in mu.items() if len(per) == len(seeds))
    if len(seeds) < 2 or not episodes:
        print(f"{report}: need two or more approaches (seeds) with μ on the same episodes",
              file=sys.stderr)
        return 1
    rows, sds = [], []
    for e in episodes:
        values = [mu[e][s] for s in seeds]
        sd = statistics.stdev(values)
        sds.append(sd)
        rows.append([e, *(f"{v:.4f}" for v in values), f"{statistics.fmean(values):.4f}",
                     f"{sd:.4f}"])
    with (report / "seeds.csv").open("w", newline="") as f:
        csv.writer(f).writerows([["episode", *seeds, "mean", "sd"], *rows])
    means = {s: statistics.fmean(mu[e][s] for e in episodes) for s in seeds}
    var = statistics.fmean(sd * sd for sd in sds)
    print(f"{report}: {len(episodes)} episodes, seeds " +
          ", ".join(f"{s} {m:.3f}" for s, m in means.items()) +
          f"; spread of the seed means {max(means.values()) - min(means.values()):.3f} m "
          f"(sd {statistics.stdev(means.values()):.3f}); per-episode sd across seeds "
          f"{statistics.fmean(sds):.3f} m (median {statistics.median(sds):.3f}); planner-only "
          f"standard error of a one-seed mean {math.sqrt(var / len(episodes)):.3f} m, of a "
          f"{len(seeds)}-seed mean {math.sqrt(var / len(episodes) / len(seeds)):.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
