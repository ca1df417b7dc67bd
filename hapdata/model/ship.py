"""``python -m hapdata.model.ship RUN_DIR OUT_DIR CARD.md``: package a run as shipped weights.

How ``hapdata/model/weights/<name>/`` is made (``scripts/build_pretrained.sh``); a module of
its own so that ``python -m`` does not import :mod:`hapdata.model.pretrained` twice.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hapdata.model.pretrained import package_weights


def main(argv: list[str] | None = None) -> int:
    """Package ``RUN_DIR``'s best checkpoint with the card into ``OUT_DIR``."""
    parser = argparse.ArgumentParser(prog="python -m hapdata.model.ship",
                                     description=package_weights.__doc__)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("out_dir", type=Path)
    parser.add_argument("card", type=Path, help="the model card (Markdown)")
    args = parser.parse_args(argv)
    print(package_weights(args.run_dir, args.out_dir,
                          args.card.read_text(encoding="utf-8")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
