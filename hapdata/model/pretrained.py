"""Weights that ship inside the package, loadable by name: ``pretrained:<name>``.

A shipped model is a run directory's checkpoint files (``best.json``, ``best.safetensors``,
``config.json``) and a ``MODEL_CARD.md`` (the data, the command that made them, their scores,
the licence) under ``hapdata/model/weights/<name>/``. Wherever a model is read —
``load_model``, ``plan --model``, ``train --init-from``, ``train --evaluate-only
--init-from`` — ``pretrained:<name>`` stands for that folder, so fine-tuning from the
project's own pretraining costs a user nothing.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from hapdata.errors import ConfigError

PRETRAINED_PREFIX = "pretrained:"
"""How a model argument names shipped weights."""
MODEL_CARD = "MODEL_CARD.md"


def _weights_root() -> Path:
    return Path(str(resources.files("hapdata.model") / "weights"))


def pretrained_names() -> tuple[str, ...]:
    """The names of the shipped models (folders holding a ``best.json``), sorted."""
    root = _weights_root()
    if not root.is_dir():
        return ()
    return tuple(sorted(p.name for p in root.iterdir() if (p / "best.json").is_file()))


def is_pretrained(spec: str | os.PathLike[str]) -> bool:
    """Whether ``spec`` names shipped weights (``pretrained:<name>``)."""
    return str(spec).startswith(PRETRAINED_PREFIX)


def resolve_model_path(spec: str | os.PathLike[str]) -> Path:
    """The folder or file a model argument stands for: shipped weights' folder for
    ``pretrained:<name>`` (:class:`ConfigError` listing the names for an unknown one),
    else the path itself."""
    if not is_pretrained(spec):
        return Path(spec)
    name = str(spec)[len(PRETRAINED_PREFIX):]
    if name not in pretrained_names():
        known = ", ".join(PRETRAINED_PREFIX + n for n in pretrained_names()) or "none"
        raise ConfigError(f"{spec}: no such pretrained model (shipped: {known})")
    return _weights_root() / name


def model_card(name: str) -> str:
    """The text of a shipped model's card."""
    return (resolve_model_path(PRETRAINED_PREFIX + name) / MODEL_CARD).read_text(
        encoding="utf-8")


PORTABLE_TRAIN_KEYS = ("epochs", "batch_size", "lr", "loss", "encoding", "seed", "augment",
                       "dropout", "head", "patience", "precision", "split")
"""The training settings a shipped checkpoint keeps (no paths of the machine it was made on)."""


def package_weights(run_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str],
                    card: str) -> Path:
    """Write ``run_dir``'s best checkpoint as shipped weights into ``out_dir``: the model's
    tensors only (no optimizer state: a third of the size), the portable training settings,
    its scores, and ``card`` as ``MODEL_CARD.md``. Returns ``out_dir``.

    The folder then loads wherever a run does (``pretrained:<name>`` once it sits under
    ``hapdata/model/weights/<name>/``)."""
    import torch

    from hapdata.files import make_folder, write_text
    from hapdata.model.checkpoint import load_checkpoint, save_checkpoint
    from hapdata.model.network import build_model

    ckpt = load_checkpoint(run_dir, "best")
    out = make_folder(Path(out_dir))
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

