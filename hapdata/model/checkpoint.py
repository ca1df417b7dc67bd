"""Checkpoints: tensors in safetensors, everything else in JSON; nothing is ever unpickled.

A checkpoint ``NAME`` of a run directory is two files:

* ``NAME.safetensors`` — the model's weights (``model.<parameter>``) and, for resuming, the
  optimiser's per-parameter state (``optimizer.<i>.exp_avg``, ``.exp_avg_sq``, ``.step``);
  its metadata names the format.
* ``NAME.json`` — ``{"format": "hapdata.checkpoint", "version": 1, "epoch": E, "model":
  {ModelConfig}, "train": {TrainConfig}, "optimizer": {"param_groups": [...]}, "scaler":
  {...} | null, "progress": {...}, "metrics": {...}, "weights": "NAME.safetensors",
  "weights_sha256": "..."}``. ``epoch`` counts the epochs completed.

Loading checks, in order, and refuses with a :class:`~hapdata.errors.CheckpointError`
naming the file: the JSON parses and is a hapdata checkpoint of a version this code reads;
the tensor file is not a pickle or a ``torch.save`` zip (sniffed from its first bytes, never
loaded); its safetensors header parses and lists exactly the tensors, shapes and dtypes the
model (and optimiser) need; its bytes hash to the JSON's ``weights_sha256``. Only then are
the tensors decoded, by ``safetensors`` (which has no code path that runs stored code).
``torch.load`` is never called.

Writes are atomic per file (temporary file, then rename; tensors first, JSON last). A
process killed between the two renames leaves a pair whose JSON does not match its tensors;
such a checkpoint is refused (the SHA-256 check), and :func:`load_resume_point` recovers:
the trainer saves ``best`` before ``last``, so when one pair is broken the other is whole,
and a run resumes from ``last`` or else from ``best`` (exactly: an epoch's randomness
depends only on the seed and the epoch's number, so the epochs after ``best`` are redone as
they were).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import safetensors
import safetensors.torch
import torch
from torch import nn

from hapdata import __version__
from hapdata.errors import CheckpointError, ConfigError
from hapdata.files import write_atomic, write_json
from hapdata.model.config import ModelConfig
from hapdata.model.record import (
    CHECKPOINT_FORMAT,
    CHECKPOINT_VERSION,
    checkpoint_paths,
    read_record,
)

MODEL_PREFIX = "model."
OPTIMIZER_PREFIX = "optimizer."
OPTIMIZER_KEYS = ("exp_avg", "exp_avg_sq", "step")
"""Adam's per-parameter state tensors."""
MAX_HEADER_BYTES = 16 << 20

TensorSpec = tuple[tuple[int, ...], str]
"""A tensor's shape and safetensors dtype name (``F32``...)."""

_DTYPES = {torch.float32: "F32", torch.float16: "F16", torch.bfloat16: "BF16",
           torch.float64: "F64", torch.int64: "I64", torch.int32: "I32", torch.uint8: "U8"}


@dataclass(frozen=True)
class Checkpoint:
    """A checkpoint read back by :func:`load_checkpoint`."""

    path: Path
    """The checkpoint's JSON file."""
    epoch: int
    """Epochs completed when it was written."""
    model_config: ModelConfig
    """The network it holds weights for."""
    train_config: dict[str, Any]
    """The run's ``TrainConfig`` as a dict (``TrainConfig.from_dict`` reads it)."""
    model_state: dict[str, torch.Tensor]
    """Weights, ready for ``model.load_state_dict``."""
    optimizer_state: dict[str, Any] | None
    """Ready for ``optimizer.load_state_dict``; None when not asked for."""
    scaler_state: dict[str, Any] | None
    """A ``GradScaler``'s state (fp16 runs), else None."""
    progress: dict[str, Any]
    """The loop's own state: best validation loss and epoch, epochs without improvement."""
    metrics: dict[str, float]
    """The epoch's scores (``train_*``, ``val_*``)."""


def _spec(t: torch.Tensor) -> TensorSpec:
    return tuple(t.shape), _DTYPES.get(t.dtype, str(t.dtype))


def model_specs(model: nn.Module) -> dict[str, TensorSpec]:
    """The tensors a checkpoint of ``model`` holds for it."""
    return {MODEL_PREFIX + k: _spec(v) for k, v in model.state_dict().items()}


def optimizer_specs(model: nn.Module) -> dict[str, TensorSpec]:
    """The Adam state tensors of ``model``'s parameters, in ``parameters()`` order."""
    out: dict[str, TensorSpec] = {}
    for i, p in enumerate(model.parameters()):
        out[f"{OPTIMIZER_PREFIX}{i}.exp_avg"] = (tuple(p.shape), "F32")
        out[f"{OPTIMIZER_PREFIX}{i}.exp_avg_sq"] = (tuple(p.shape), "F32")
        out[f"{OPTIMIZER_PREFIX}{i}.step"] = ((), "F32")
    return out


# --- writing -----------------------------------------------------------------------------

def _atomic_bytes(path: Path, data: bytes) -> None:
    write_atomic(path, data, error=CheckpointError)


def save_checkpoint(run_dir: str | os.PathLike[str], name: str, *, model: nn.Module,
                    model_config: ModelConfig, epoch: int, train_config: dict[str, Any],
                    optimizer: torch.optim.Optimizer | None = None,
                    scaler_state: dict[str, Any] | None = None,
                    progress: Mapping[str, Any] | None = None,
                    metrics: Mapping[str, float] | None = None) -> Path:
    """Write ``NAME.safetensors`` and ``NAME.json`` into ``run_dir``; return the JSON path."""
    json_path, st_path = checkpoint_paths(run_dir, name)
    tensors = {MODEL_PREFIX + k: v.detach().to("cpu").contiguous()
               for k, v in model.state_dict().items()}
    groups: list[dict[str, Any]] = []
    if optimizer is not None:
        state = optimizer.state_dict()
        for i, per_param in state["state"].items():
            for key in OPTIMIZER_KEYS:
                value = per_param[key]
                t = value if isinstance(value, torch.Tensor) else torch.tensor(float(value))
                tensors[f"{OPTIMIZER_PREFIX}{i}.{key}"] = \
                    t.detach().to("cpu", torch.float32).contiguous()
        groups = state["param_groups"]
    data = safetensors.torch.save(tensors, metadata={"format": CHECKPOINT_FORMAT,
                                                     "version": str(CHECKPOINT_VERSION)})
    meta = {
        "format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, "epoch": int(epoch),
        "model": model_config.to_dict(), "train": train_config,
        "optimizer": None if optimizer is None else {"param_groups": groups},
        "scaler": scaler_state, "progress": dict(progress or {}),
        "metrics": dict(metrics or {}), "weights": st_path.name,
        "weights_sha256": hashlib.sha256(data).hexdigest(), "hapdata_version": __version__,
    }
    _atomic_bytes(st_path, data)
    write_json(json_path, meta, error=CheckpointError)
    return json_path


# --- reading -----------------------------------------------------------------------------

def _sniff(path: Path, data: bytes) -> None:
    """Refuse pickles and zip archives (``torch.save``) by their first bytes."""
    if data[:1] == b"\x80" and data[1:2] in (b"\x02", b"\x03", b"\x04", b"\x05"):
        raise CheckpointError(path, "is a Python pickle (torch.save?), not safetensors; "
                                    "refused without unpickling it")
    if data[:4] == b"PK\x03\x04":
        raise CheckpointError(path, "is a zip archive (the torch.save format, which holds a "
                                    "pickle), not safetensors; refused without unpickling it")


def _header(path: Path, data: bytes) -> dict[str, Any]:
    if len(data) < 8:
        raise CheckpointError(path, f"truncated: {len(data)} bytes, not a safetensors file")
    (n,) = struct.unpack("<Q", data[:8])
    if n > MAX_HEADER_BYTES or n > len(data) - 8:
        raise CheckpointError(path, f"not a safetensors file, or truncated (header length "
                                    f"{n}, file {len(data)} bytes)")
    try:
        header = json.loads(data[8:8 + n].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(path, f"not a safetensors file (unreadable header: {exc})"
                              ) from exc
    if not isinstance(header, dict):
        raise CheckpointError(path, "not a safetensors file (header is not an object)")
    return header


def _check_specs(path: Path, header: Mapping[str, Any],
                 expected: Mapping[str, TensorSpec]) -> None:
    have: dict[str, TensorSpec] = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        if not isinstance(info, dict) or not isinstance(info.get("shape"), list):
            raise CheckpointError(path, f"not a safetensors file (bad entry {name!r})")
        have[name] = (tuple(int(s) for s in info["shape"]), str(info.get("dtype")))
    missing = sorted(set(expected) - set(have))
    extra = sorted(set(have) - set(expected))
    if missing or extra:
        parts = []
        if missing:
            parts.append(f"lacks {len(missing)} tensor(s) the model needs, e.g. {missing[0]!r}")
        if extra:
            parts.append(f"has {len(extra)} tensor(s) the model does not, e.g. {extra[0]!r}")
        raise CheckpointError(path, f"not a checkpoint of this model: {'; '.join(parts)}")
    for name, spec in expected.items():
        if have[name] != spec:
            raise CheckpointError(path, f"not a checkpoint of this model: {name!r} is "
                                        f"{have[name][1]} {list(have[name][0])}, the model "
                                        f"needs {spec[1]} {list(spec[0])}")


def read_tensors(path: Path, expected: Mapping[str, TensorSpec],
                 sha256: str | None = None) -> dict[str, torch.Tensor]:
    """The tensors of a safetensors file, after the checks in the module docstring."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise CheckpointError(path, "no such checkpoint file") from None
    except OSError as exc:
        raise CheckpointError(path, f"cannot read: {exc.strerror or exc}") from exc
    _sniff(path, data)
    _check_specs(path, _header(path, data), expected)
    if sha256 is not None and hashlib.sha256(data).hexdigest() != sha256:
        raise CheckpointError(path, "corrupt: its bytes do not match the SHA-256 its JSON "
                                    "records (a partial copy, a file from another run, or a "
                                    "run killed while saving it: resume the run)")
    try:
        tensors: dict[str, torch.Tensor] = safetensors.torch.load(data)
    except safetensors.SafetensorError as exc:
        raise CheckpointError(path, f"not a readable safetensors file: {exc}") from exc
    return tensors


def _optimizer_state(path: Path, meta: Mapping[str, Any], tensors: Mapping[str, torch.Tensor],
                     n_params: int) -> dict[str, Any]:
    opt = meta.get("optimizer")
    groups = opt.get("param_groups") if isinstance(opt, dict) else None
    if not isinstance(groups, list) or not all(isinstance(g, dict) for g in groups):
        raise CheckpointError(path, "holds no optimizer state to resume from")
    param_groups = []
    for g in groups:
        group = dict(g)
        if isinstance(group.get("betas"), list):
            group["betas"] = tuple(group["betas"])
        param_groups.append(group)
    state = {i: {key: tensors[f"{OPTIMIZER_PREFIX}{i}.{key}"] for key in OPTIMIZER_KEYS}
             for i in range(n_params)}
    return {"state": state, "param_groups": param_groups}


def load_resume_point(run_dir: str | os.PathLike[str]) -> tuple[Checkpoint, str | None]:
    """The checkpoint a run resumes from, with optimiser state: ``last``, or, when the
    ``last`` pair is not whole (a process killed while saving it), ``best``; and a note
    saying so (None when ``last`` was used). When neither is whole, ``last``'s error."""
    try:
        return load_checkpoint(run_dir, "last", with_optimizer=True), None
    except CheckpointError as last_error:
        try:
            best = load_checkpoint(run_dir, "best", with_optimizer=True)
        except CheckpointError:
            raise last_error from None
        return best, (f"{last_error}; resuming from the best checkpoint instead "
                      f"(epoch {best.epoch}), the epochs after it are trained again")


def load_checkpoint(run_dir: str | os.PathLike[str], name: str = "best", *,
                    with_optimizer: bool = False) -> Checkpoint:
    """Read and check checkpoint ``name`` of ``run_dir`` (see the module docstring).

    ``with_optimizer`` also reads the optimiser state (to resume); without it a checkpoint
    may hold optimiser tensors or not. ``run_dir`` is a folder (a run, shipped weights);
    any model a user names (``pretrained:NAME``, a published ``.h5``) is loaded through its
    reference instead (:func:`hapdata.model.loading.load_weights`).
    """
    json_path, _ = checkpoint_paths(run_dir, name)
    meta = read_record(json_path)
    weights = str(meta["weights"])
    if Path(weights).name != weights or not weights.endswith(".safetensors"):
        raise CheckpointError(json_path, f"weights {weights!r} must be a .safetensors file "
                                         f"next to the JSON")
    st_path = json_path.with_name(weights)
    try:
        model_config = ModelConfig.from_dict(meta["model"])
    except ConfigError as exc:
        raise CheckpointError(json_path, str(exc)) from exc
    from hapdata.model.network import build_model

    with torch.device("meta"):
        skeleton = build_model(model_config)
    expected = model_specs(skeleton)
    has_optimizer = isinstance(meta.get("optimizer"), dict)
    if has_optimizer:
        expected.update(optimizer_specs(skeleton))
    elif with_optimizer:
        raise CheckpointError(json_path, "holds no optimizer state to resume from")
    tensors = read_tensors(st_path, expected, str(meta["weights_sha256"]))
    model_state = {k[len(MODEL_PREFIX):]: v for k, v in tensors.items()
                   if k.startswith(MODEL_PREFIX)}
    optimizer_state = None
    if with_optimizer:
        n_params = len(list(skeleton.parameters()))
        optimizer_state = _optimizer_state(json_path, meta, tensors, n_params)
    scaler = meta.get("scaler")
    train = meta.get("train")
    progress = meta.get("progress")
    metrics = meta.get("metrics")
    return Checkpoint(
        path=json_path, epoch=int(meta["epoch"]), model_config=model_config,
        train_config=train if isinstance(train, dict) else {},
        model_state=model_state, optimizer_state=optimizer_state,
        scaler_state=scaler if isinstance(scaler, dict) else None,
        progress=progress if isinstance(progress, dict) else {},
        metrics={k: (math.nan if v is None else float(v))
                 for k, v in (metrics.items() if isinstance(metrics, dict) else ())
                 if v is None or isinstance(v, int | float)},
    )
