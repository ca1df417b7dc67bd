"""Write k folds of a split's learning part as episode-id lists, for ``hapdata split --list``.

    python -P experiments/folds.py DATASET_DIR SPLIT K OUT_DIR

The learning part of ``SPLIT`` (all of it: the validation share training would carve is
not set aside) is ranked by the SHA-256 of each episode id, as training's carve ranks it
(``hapdata.dataset.parts``), and episode ``r`` of that ranking goes to fold ``r mod K``: no
seed, the same folds on every machine. For each fold ``i``, ``OUT_DIR/fold{i}-test.txt``
holds its ids and ``OUT_DIR/fold{i}-train.txt`` the other folds' ids, one per line. A
training run on ``--list train=fold{i}-train.txt --list test=fold{i}-test.txt`` then carves
its own validation share (for the epoch choice) from the K-1 learning folds, and fold ``i``
stays unseen until its plans are scored: the k-fold estimate is nested, not chosen on the
bags it scores.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

from hapdata.dataset import load_split
from hapdata.dataset.parts import resolve_parts
from hapdata.errors import HapdataError

USAGE = "usage: python -P experiments/folds.py DATASET_DIR SPLIT K OUT_DIR"


def folds(ids: list[str], k: int) -> list[list[str]]:
    """``k`` folds of ``ids``: round robin over their SHA-256 ranking, each sorted."""
    ranked = sorted(set(ids), key=lambda e: (hashlib.sha256(e.encode()).hexdigest(), e))
    return [sorted(ranked[i::k]) for i in range(k)]


def main(argv: list[str]) -> int:
    if len(argv) != 4 or not argv[2].isdigit() or int(argv[2]) < 2:
        print(USAGE, file=sys.stderr)
        return 2
    dataset, split, k, out = Path(argv[0]), argv[1], int(argv[2]), Path(argv[3])
    try:
        parts = resolve_parts(load_split(dataset, split), test_part="-", val_part="-")
    except HapdataError as exc:
        print(f"experiments/folds.py: error: {exc}", file=sys.stderr)
        return 1
    learning = [*parts.train, *parts.val]
    if len(learning) < k:
        print(f"experiments/folds.py: error: split {split!r} of {dataset} has "
              f"{len(learning)} learning episodes, fewer than {k} folds", file=sys.stderr)
        return 1
    out.mkdir(parents=True, exist_ok=True)
    groups = folds(learning, k)
    for i, held in enumerate(groups):
        rest = sorted(e for j, g in enumerate(groups) if j != i for e in g)
        (out / f"fold{i}-test.txt").write_text("\n".join(held) + "\n")
        (out / f"fold{i}-train.txt").write_text("\n".join(rest) + "\n")
    print(f"{out}: {k} folds of {len(learning)} episodes "
          f"({', '.join(str(len(g)) for g in groups)})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
