"""Combine planners by their plans: per episode, the plan the members agree on most.

    python -P experiments/agree.py OUT MEMBER_DIR MEMBER_DIR MEMBER_DIR...

For each episode planned by every member (a result file of the same name in each
``MEMBER_DIR``, as ``hapdata plan`` writes them), the member plans' pairwise μ (the paper's
path distance, ``hapdata.metrics.mu``) is computed and the medoid is kept: the plan whose
summed μ to the other members' plans is least (ties: the first member given). Its result
file is copied to ``OUT`` unchanged (so ``hapdata eval OUT`` measures it as any other
approach), and ``OUT/agree.csv`` lists, per episode, the member chosen and the pairwise μ.
A member whose plan failed is never chosen while another succeeded. The demonstration is
not looked at: the choice uses the plans alone, as a planner at run time could.
"""

from __future__ import annotations

import csv
import itertools
import shutil
import sys
from pathlib import Path

import numpy as np

from hapdata.mcapio import read_result
from hapdata.metrics import mu

USAGE = "usage: python -P experiments/agree.py OUT MEMBER_DIR MEMBER_DIR [MEMBER_DIR...]"


def _path(file: Path) -> np.ndarray | None:
    result = read_result(file, tree=False)
    if not result.stats.success or result.path is None or len(result.path) < 2:
        return None
    return np.asarray(result.path.xy_m, dtype=np.float64)


def choose(paths: list[np.ndarray | None]) -> tuple[int, list[float]]:
    """The index of the medoid plan and the pairwise μ (in ``itertools.combinations``
    order; NaN where a plan is missing)."""
    n = len(paths)
    pair = np.full((n, n), np.nan)
    for i, j in itertools.combinations(range(n), 2):
        a, b = paths[i], paths[j]
        if a is not None and b is not None:
            pair[i, j] = pair[j, i] = mu(a, b)
    score = [np.nansum(pair[i]) if paths[i] is not None else np.inf for i in range(n)]
    return int(np.argmin(score)), [float(pair[i, j])
                                   for i, j in itertools.combinations(range(n), 2)]


def main(argv: list[str]) -> int:
    if len(argv) < 4:
        print(USAGE, file=sys.stderr)
        return 2
    out, members = Path(argv[1]), [Path(a) for a in argv[2:]]
    names = [sorted(p.name for p in m.glob("*.mcap")) for m in members]
    common = sorted(set(names[0]).intersection(*names[1:]))
    if not common:
        print(f"experiments/agree.py: no episode planned by every member of {argv[2:]}",
              file=sys.stderr)
        return 1
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in common:
        index, pairs = choose([_path(m / name) for m in members])
        shutil.copyfile(members[index] / name, out / name)
        rows.append([name, members[index].name, *(f"{p:.4f}" for p in pairs)])
    header = ["episode", "chosen", *(f"mu_{members[i].name}_{members[j].name}"
                                     for i, j in itertools.combinations(range(len(members)), 2))]
    with (out / "agree.csv").open("w", newline="") as f:
        csv.writer(f).writerows([header, *rows])
    chosen = [r[1] for r in rows]
    print(f"{out}: {len(rows)} episodes; chosen " +
          ", ".join(f"{m.name} {chosen.count(m.name)}" for m in members))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
