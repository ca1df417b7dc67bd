"""Print the episode files of one part of a split, one per line, as training sees them.

    python -P experiments/parts.py DATASET_DIR SPLIT {train,val,test}

``val`` is the validation part a ``hapdata train`` / ``hapdata irl fit`` run of that split
validates on: the split's own, or the share carved out of its learning part
(``hapdata.dataset.parts.carve_validation``: the 20 of set1's and set2's 197 learning bags
that docs/results.md calls "the 20 validation bags"); ``train`` is what is left to learn
from. The experiment scripts pass these lists to ``hapdata plan`` (which takes episode
files, not a split). The parts come from hapdata's own functions, so the lists are the ones
training used, not a copy of its rule.
"""

from __future__ import annotations

import sys
from pathlib import Path

from hapdata.dataset import load_index, load_split
from hapdata.dataset.parts import resolve_parts
from hapdata.errors import HapdataError

USAGE = "usage: python -P experiments/parts.py DATASET_DIR SPLIT {train,val,test}"


def part_files(dataset: Path, split: str, part: str) -> list[Path]:
    """The episode files of ``part`` of ``split`` of ``dataset``, sorted by episode id."""
    parts = resolve_parts(load_split(dataset, split))
    ids = {"train": parts.train, "val": parts.val, "test": parts.test}[part]
    table = load_index(dataset)
    files = dict(zip(table["episode_id"].astype(str), table["file"].astype(str), strict=True))
    missing = [e for e in ids if e not in files]
    if missing:
        raise SystemExit(f"{dataset}: the index has no episode {missing[0]!r} of split "
                         f"{split!r}; re-run 'hapdata index {dataset}'")
    return [dataset / files[e] for e in sorted(ids)]


def main(argv: list[str]) -> int:
    if len(argv) != 3 or argv[2] not in ("train", "val", "test"):
        print(USAGE, file=sys.stderr)
        return 2
    try:
        files = part_files(Path(argv[0]), argv[1], argv[2])
    except HapdataError as exc:
        print(f"experiments/parts.py: error: {exc}", file=sys.stderr)
        return 1
    if not files:
        print(f"experiments/parts.py: error: split {argv[1]!r} of {argv[0]} has no "
              f"{argv[2]} episodes", file=sys.stderr)
        return 1
    print("\n".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
