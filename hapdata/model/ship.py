"""``python -m hapdata.model.ship RUN_DIR OUT_DIR CARD.md``: package a run as shipped weights.

How ``hapdata/model/weights/<name>/`` is made (``scripts/build_pretrained.sh``): the run's
best checkpoint without its optimizer state (a third of the size), the portable training
settings (no paths of the machine it was made on), its scores, the manifest of an FCN run,
and the card as ``MODEL_CARD.md`` (:mod:`hapdata.model.pretrained`).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from hapdata.errors import ConfigError

PORTABLE_TRAIN_KEYS = ("epochs", "batch_size", "lr", "loss", "encoding", "seed", "augment",
                       "dropout", "head", "patience", "precision", "split")
"""The training settings a shipped checkpoint keeps (no paths of the machine it was made on)."""


def package_weights(run_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str],
                    card: str) -> Path:
    """Write ``run_dir``'s best checkpoint as shipped weights into ``out_dir`` (a new folder,
    declared an FCN run): the model's tensors only, the portable training settings, its
    scores, and ``card`` as ``MODEL_CARD.md``. Returns ``out_dir``.

    The folder then loads wherever a run does (``pretrained:<name>`` once it sits under
    ``hapdata/model/weights/<name>/``)."""
    import torch

    from hapdata.files import write_text
    from hapdata.manifest import claim_folder
    from hapdata.model.checkpoint import load_checkpoint, save_checkpoint
    from hapdata.model.network import build_model
    from hapdata.model.pretrained import MODEL_CARD
    from hapdata.model.reference import resolve_model

    ref = resolve_model(run_dir, kinds=("path-prediction",), what="the run to ship")
    if ref.source != "run":
        raise ConfigError(f"{run_dir}: ship a run folder, not {ref.describe()}")
    ckpt = load_checkpoint(ref.path, "best")
    out = Path(out_dir)
    claim_folder(out, "fcn-run", command="hapdata.model.ship")
    with torch.device("cpu"):
        model = build_model(ckpt.model_config)
    model.load_state_dict(ckpt.model_state)
    save_checkpoint(out, "best", model=model, model_config=ckpt.model_config,
                    epoch=ckpt.epoch,
                    train_config={k: v for k, v in ckpt.train_config.items()
                                  if k in PORTABLE_TRAIN_KEYS},
                    metrics=ckpt.metrics)
    write_text(out / MODEL_CARD, card if card.endswith("\n") else card + "\n",
               what="the model card")
    return out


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
