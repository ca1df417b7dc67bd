"""Weights that ship inside the package, loadable by name: ``pretrained:<name>``.

A shipped model is an FCN run folder's manifest and best checkpoint (``hapdata.json``,
``best.json``, ``best.safetensors``) and a ``MODEL_CARD.md`` (the data, the command that made
them, their scores, the licence) under ``hapdata/model/weights/<name>/``
(:mod:`hapdata.model.ship` packages one). Wherever a model is read
(:func:`hapdata.model.reference.resolve_model`: ``plan --model``, ``train --init-from``,
``ensemble``, ``info``...) ``pretrained:<name>`` stands for that folder, so fine-tuning from
the project's own pretraining costs a user nothing. Torch-free.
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


def resolve_pretrained(spec: str | os.PathLike[str]) -> Path:
    """The folder of the shipped weights ``pretrained:<name>`` names (:class:`ConfigError`
    listing the names for an unknown one)."""
    if not is_pretrained(spec):
        raise ConfigError(f"{spec}: not a pretrained:NAME")
    name = str(spec)[len(PRETRAINED_PREFIX):]
    if name not in pretrained_names():
        known = ", ".join(PRETRAINED_PREFIX + n for n in pretrained_names()) or "none"
        raise ConfigError(f"{spec}: no such pretrained model (shipped: {known})")
    return _weights_root() / name


def model_card(name: str) -> str:
    """The text of a shipped model's card."""
    return (resolve_pretrained(PRETRAINED_PREFIX + name) / MODEL_CARD).read_text(
        encoding="utf-8")
