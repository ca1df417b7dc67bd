"""The authors' published Keras networks (``.h5``) read as hapdata checkpoints.

Pérez-Higueras, Caballero and Merino published their trained MSFCN8 models as Keras 2 HDF5
files (robotics-upo/upo_fcn_learning, ``scripts/TrainedNets/``). :func:`load_published`
turns one into a :class:`~hapdata.model.checkpoint.Checkpoint`, so a published model runs
wherever a run's checkpoint does (``load_model``, ``plan --model``, ``train --init-from``,
``train --evaluate-only``), without Keras or Theano. It needs ``h5py`` (the ``published``
extra) and reads only arrays and JSON attributes from the file, never pickled code.

What the conversion does, and why (each checked against the file, refused when it differs):

- The layer graph (the ``model_config`` attribute) must be MSFCN8's: ten ``Conv2D`` layers
  with 'same' padding and kernel sizes 3, 5, 7, 7, 9, 9, 9, 3, 3, 1; 2x2 max pooling after
  the first, second and fourth; an x8 upsampling; the upsampled coarse branch concatenated
  *before* the input (hapdata's channel order); ReLU on every conv, the last one's
  activation giving the head (``relu`` or ``sigmoid``). The widths and the dropout rate are
  read off the layers.
- Weights sit at ``model_weights/<layer>/<layer>/kernel`` and ``bias`` (``kernel:0`` in
  later Keras 2 releases); Keras 2 stores
  kernels as ``(k, k, in, out)``, transposed here to PyTorch's ``(out, in, k, k)``.
- With the Theano backend (the authors' case), Keras runs a true convolution: each 2-D
  kernel is rotated by 180° to be used as PyTorch's cross-correlation; and its 'same' 2x2
  pooling starts its windows one cell before the grid (``pool_origin = -1``). With the
  TensorFlow backend neither applies.
- The input encoding is not stored in the file. The authors' four files are recognised by
  their SHA-256 (:data:`KNOWN_MODELS`): the real-data models were trained on the
  five-category mapping, ``rrt.h5`` on the six-category one (measured on the 50 synthetic
  test pairs in ``../shared``: MSE 0.0051 with ``six``, 0.0126 — worse than predicting no
  path — with ``five``). Any other file is read as ``five`` unless told otherwise.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from hapdata.errors import CheckpointError, MissingDependencyError
from hapdata.model.architecture import Conv, msfcn8_layers
from hapdata.model.checkpoint import Checkpoint
from hapdata.model.config import ModelConfig
from hapdata.model.encoding import encoding_channels

PUBLISHED_SUFFIXES = (".h5", ".hdf5")
"""File suffixes read as published Keras models."""

MSFCN8_KERNELS = (3, 5, 7, 7, 9, 9, 9, 3, 3, 1)
"""Kernel sizes of MSFCN8's ten convolutions, in graph order."""
_POOLS_AFTER = (0, 1, 3)
"""Indices of the convs (in :data:`MSFCN8_KERNELS`) followed by a pooling."""
_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"


@dataclass(frozen=True)
class KnownModel:
    """One of the authors' published files."""

    name: str
    """Its file name as published."""
    encoding: str
    """The input encoding it was trained on."""
    trained_on: str
    authors_test_mse: float
    """The test MSE the authors report for it."""


KNOWN_MODELS: dict[str, KnownModel] = {
    "15ab5e04bb5a74861219ab48ec5457df208efc132eae91ca81a8dee71d30bce7": KnownModel(
        "real_set1.h5", "five", "the 250 learning bags of the paper's set1", 0.011264),
    "0d6f3fc10ab9c02d1c529f7077753bfbfe29b2e114680d0a8f1ecd23530c9ff7": KnownModel(
        "real_set2.h5", "five", "the 250 learning bags of the paper's set2", 0.011601),
    "3883a3a897f13442aa6a7c80d368eeabe6a3bd89b0731e7beb02cea0dc57fc5c": KnownModel(
        "real_set3.h5", "five", "the 250 learning bags of the paper's set3", 0.012199),
    "92da44ce17cb365a7b17adf96878d3ec011738a43793a40398686f12028da830": KnownModel(
        "rrt.h5", "six", "the paper's synthetic RRT* dataset (10,000 pairs)", 0.0094),
}
"""The authors' four published models by the SHA-256 of their files."""


def known_model(path: str | os.PathLike[str]) -> KnownModel | None:
    """The entry of :data:`KNOWN_MODELS` for the file at ``path``, if it is one of them."""
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return KNOWN_MODELS.get(digest)


def is_published_model(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names a published Keras model file (by its suffix)."""
    return Path(path).suffix.lower() in PUBLISHED_SUFFIXES


def _h5py() -> Any:
    try:
        import h5py
    except ImportError:
        raise MissingDependencyError("h5py", "published",
                                     "reading a published Keras model (.h5)") from None
    return h5py


def _attr_text(value: Any) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def _graph(path: Path, config: dict[str, Any]) -> tuple[list[dict[str, Any]], float]:
    """The conv layers' configs in graph order and the dropout rate, after the checks in
    the module docstring."""
    layers = config.get("config", {}).get("layers") if isinstance(config, dict) else None
    if not isinstance(layers, list):
        raise CheckpointError(path, "not a Keras functional model (no layer list)")
    kinds = [str(layer.get("class_name")) for layer in layers]
    convs = [layer["config"] for layer in layers if layer.get("class_name") == "Conv2D"]
    sizes = tuple(int(c["kernel_size"][0]) for c in convs)
    if sizes != MSFCN8_KERNELS:
        raise CheckpointError(path, f"not an MSFCN8: conv kernel sizes {list(sizes)}, "
                                    f"expected {list(MSFCN8_KERNELS)}")
    for c in convs:
        if c.get("padding") != "same" or list(c.get("strides", [1, 1])) != [1, 1]:
            raise CheckpointError(path, f"layer {c.get('name')!r}: expected 'same' padding "
                                        f"and stride 1")
        if c.get("activation") != "relu" and c is not convs[-1]:
            raise CheckpointError(path, f"layer {c.get('name')!r}: activation "
                                        f"{c.get('activation')!r}, MSFCN8 has relu")
    # Poolings after the right convs, then one x8 upsampling and the concatenation.
    seen = 0
    pools: list[int] = []
    for kind in kinds:
        if kind == "Conv2D":
            seen += 1
        elif kind == "MaxPooling2D":
            pools.append(seen - 1)
    if tuple(pools) != _POOLS_AFTER:
        raise CheckpointError(path, f"not an MSFCN8: poolings after convs {pools}, "
                                    f"expected {list(_POOLS_AFTER)}")
    for layer in layers:
        cfg = layer["config"]
        if layer.get("class_name") == "MaxPooling2D" and \
                (list(cfg.get("pool_size", [])) != [2, 2] or cfg.get("padding") != "same"):
            raise CheckpointError(path, "not an MSFCN8: pooling is not 2x2 'same'")
        if layer.get("class_name") == "UpSampling2D" and list(cfg.get("size", [])) != [8, 8]:
            raise CheckpointError(path, "not an MSFCN8: the upsampling is not x8")
        if layer.get("class_name") == "Concatenate":
            inbound = [n[0] for n in layer["inbound_nodes"][0]]
            first = next(x for x in layers if x["name"] == inbound[0])
            if len(inbound) != 2 or first.get("class_name") != "UpSampling2D":
                raise CheckpointError(path, "not an MSFCN8: the concatenation must put the "
                                            "upsampled coarse branch before the input")
    rates = {float(layer["config"]["rate"]) for layer in layers
             if layer.get("class_name") == "Dropout"}
    if len(rates) > 1:
        raise CheckpointError(path, f"dropout rates differ between layers: {sorted(rates)}")
    return convs, rates.pop() if rates else 0.0


def _kernel(path: Path, weights: Any, name: str) -> tuple[np.ndarray, np.ndarray]:
    # Keras 2.0 names the datasets ``kernel`` and ``bias``; later 2.x ``kernel:0``.
    group = weights.get(name, {}).get(name, {})
    found = []
    for key in ("kernel", "bias"):
        data = next((group[k] for k in (key, f"{key}:0") if k in group), None)
        if data is None:
            raise CheckpointError(path, f"no {key} for layer {name!r} "
                                        f"(model_weights/{name}/{name}/{key})")
        found.append(np.asarray(data, dtype=np.float32))
    return found[0], found[1]


def load_published(path: str | os.PathLike[str], *, encoding: str | None = None) -> Checkpoint:
    """A published Keras MSFCN8 (``.h5``) as a checkpoint (see the module docstring).

    ``encoding`` is the input encoding the model was trained on (the file does not say);
    None: the known file's (:data:`KNOWN_MODELS`), else ``five``. Raises
    :class:`CheckpointError` naming the file for anything that is not such a model,
    :class:`MissingDependencyError` without h5py.
    """
    p = Path(path)
    try:
        with p.open("rb") as fh:
            magic = fh.read(len(_HDF5_MAGIC))
    except FileNotFoundError:
        raise CheckpointError(p, "no such model file") from None
    except OSError as exc:
        raise CheckpointError(p, f"cannot read: {exc.strerror or exc}") from exc
    if magic != _HDF5_MAGIC:
        raise CheckpointError(p, "not an HDF5 file (a Keras .h5 model starts with the "
                                 "HDF5 signature)")
    h5py = _h5py()
    try:
        with h5py.File(p, "r") as f:
            if "model_config" not in f.attrs or "model_weights" not in f:
                raise CheckpointError(p, "not a Keras model file (no model_config / "
                                         "model_weights)")
            backend = _attr_text(f.attrs.get("backend", "tensorflow"))
            config = json.loads(_attr_text(f.attrs["model_config"]))
            convs, rate = _graph(p, config)
            arrays = [_kernel(p, f["model_weights"], str(c["name"])) for c in convs]
    except OSError as exc:  # h5py's error for a damaged file
        raise CheckpointError(p, f"unreadable HDF5 file: {exc}") from exc
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(p, f"malformed Keras model: {exc}") from exc
    if encoding is None:
        known = known_model(p)
        encoding = known.encoding if known is not None else "five"
    encoding_channels(encoding)  # refuses an unknown name
    theano = backend == "theano"
    head = str(convs[-1].get("activation"))
    if head not in ("relu", "sigmoid"):
        raise CheckpointError(p, f"output activation {head!r}: hapdata's heads are relu "
                                 f"and sigmoid")
    in_channels = arrays[0][0].shape[2]
    model_config = ModelConfig(in_channels=int(in_channels),
                               coarse_width=int(arrays[0][0].shape[3]),
                               fine_width=int(arrays[7][0].shape[3]), dropout=rate,
                               head=head,  # type: ignore[arg-type]
                               pool_origin=-1 if theano else 0)
    names = [layer.module for layer in msfcn8_layers(model_config) if isinstance(layer, Conv)]
    state: dict[str, torch.Tensor] = {}
    for name, (kernel, bias) in zip(names, arrays, strict=True):
        w = kernel.transpose(3, 2, 0, 1)  # (k, k, in, out) -> (out, in, k, k)
        if theano:
            w = w[:, :, ::-1, ::-1]  # Theano convolves: flip for a cross-correlation
        state[f"{name}.weight"] = torch.from_numpy(w.copy())  # copy: no negative strides
        state[f"{name}.bias"] = torch.from_numpy(np.ascontiguousarray(bias))
    from hapdata.model.network import build_model

    with torch.device("meta"):
        skeleton = build_model(model_config)
    expected = {k: tuple(v.shape) for k, v in skeleton.state_dict().items()}
    got = {k: tuple(v.shape) for k, v in state.items()}
    if got != expected:
        bad = next(k for k in expected if got.get(k) != expected[k])
        raise CheckpointError(p, f"weights do not fit MSFCN8: {bad} is {got.get(bad)}, "
                                 f"expected {expected[bad]}")
    train_config = {"encoding": encoding, "loss": "mse" if head == "relu" else "bce"}
    return Checkpoint(path=p, epoch=0, model_config=model_config, train_config=train_config,
                      model_state=state, optimizer_state=None, scaler_state=None,
                      progress={}, metrics={})
