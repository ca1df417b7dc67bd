"""A checkpoint's JSON record, read without torch: what the model reference looks at.

A checkpoint ``NAME`` of a run folder is ``NAME.json`` (this record) and ``NAME.safetensors``
(the tensors, :mod:`hapdata.model.checkpoint`). The record says which network the tensors
are for (``model``: a :class:`~hapdata.model.config.ModelConfig`), how it was trained
(``train``), and the SHA-256 of the tensor file; reading it costs no torch import, so that
asking what a model is (:mod:`hapdata.model.reference`) stays light.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from hapdata.errors import CheckpointError

CHECKPOINT_FORMAT = "hapdata.checkpoint"
CHECKPOINT_VERSION = 1


def checkpoint_paths(run_dir: str | os.PathLike[str], name: str) -> tuple[Path, Path]:
    """``(NAME.json, NAME.safetensors)`` in ``run_dir``."""
    root = Path(run_dir)
    return root / f"{name}.json", root / f"{name}.safetensors"


def read_record(path: Path) -> dict[str, Any]:
    """The record at ``path`` (``NAME.json``), checked to be a hapdata checkpoint record of a
    version this code reads; :class:`CheckpointError` naming the file otherwise."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CheckpointError(path, "no such checkpoint file") from None
    except OSError as exc:
        raise CheckpointError(path, f"cannot read: {exc.strerror or exc}") from exc
    if raw[:1] == b"\x80" or raw[:4] == b"PK\x03\x04":
        raise CheckpointError(path, "is a pickle or torch.save archive, not a checkpoint "
                                    "JSON; refused (hapdata never unpickles)")
    try:
        meta = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(path, f"not a checkpoint JSON (corrupt or truncated: {exc})"
                              ) from exc
    if not isinstance(meta, dict) or meta.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(path, f"not a hapdata checkpoint (no \"format\": "
                                    f"\"{CHECKPOINT_FORMAT}\"); written by something else?")
    version = meta.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version > CHECKPOINT_VERSION:
        raise CheckpointError(path, f"checkpoint version {version!r}; this hapdata reads "
                                    f"versions up to {CHECKPOINT_VERSION}")
    for key, kind in (("epoch", int), ("model", dict), ("weights", str),
                      ("weights_sha256", str)):
        if not isinstance(meta.get(key), kind):
            raise CheckpointError(path, f"field {key!r} is missing or not a {kind.__name__}")
    return meta
