"""The authors' published Keras networks (``.h5``) read as hapdata checkpoints.

Pérez-Higueras, Caballero and Merino published their trained MSFCN8 models as Keras 2 HDF5
files (robotics-upo/upo_fcn_learning, ``scripts/TrainedNets/``). :func:`read_published`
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
- The input encoding is not stored in the file; it comes from the network. Its input
  channels decide the family: several channels, the one encoding of that many channels
  (``multi``); one channel, a grey-level encoding, ``five`` or ``six``. Those two give
  networks of identical structure (the authors' four files have the same layers and shapes),
  so between them the weights decide: the authors' four networks are recognised by the
  SHA-256 of their weight arrays (:data:`KNOWN_MODELS`, :func:`weights_digest`; not of the
  file, so a copy with an attribute added or rewritten by another HDF5 library is still
  known): the real-data models were trained on the five-category mapping, ``rrt.h5`` on the
  six-category one (measured on the 50 synthetic test pairs in ``../shared``: MSE 0.0051 with
  ``six``, 0.0126 — worse than predicting no path — with ``five``). Any other one-channel
  network is read as ``five`` (the mapping of the authors' published real-data models)
  unless the caller names the encoding.
- Every weight must be finite (a NaN or an infinity is refused, naming the layer), and each
  conv's input channels must be what the graph feeds it.

Reading is torch-free (h5py and numpy): :func:`read_published` gives the network's
configuration, its encoding and its weights as arrays, which is what the model reference
(:mod:`hapdata.model.reference`) needs to say what the file is;
:func:`hapdata.model.loading.load_weights` turns them into tensors.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.errors import CheckpointError, MissingDependencyError
from hapdata.model.architecture import Conv, msfcn8_layers
from hapdata.model.config import ModelConfig
from hapdata.raster.encoding import ENCODINGS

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
    "72f0c92682cfbacdda50e00bb5bbbc38f86975daa4ca315182ad1f80738961b3": KnownModel(
        "real_set1.h5", "five", "the 250 learning bags of the paper's set1", 0.011264),
    "fc36e192e7b9a61e630d6a72594dd92013072aec51e41fd366273813b8fd601b": KnownModel(
        "real_set2.h5", "five", "the 250 learning bags of the paper's set2", 0.011601),
    "000de3a6affeefebfa48a908a8e49324035617523b19323954951ff60eafd9b9": KnownModel(
        "real_set3.h5", "five", "the 250 learning bags of the paper's set3", 0.012199),
    "a10114d45616e1d7944e71988697c311fb7ceb198ab1acc305ab8da18ecf4052": KnownModel(
        "rrt.h5", "six", "the paper's synthetic RRT* dataset (10,000 pairs)", 0.0094),
}
"""The authors' four published networks by the SHA-256 of their weights
(:func:`weights_digest`)."""

GREY_ENCODINGS = ("five", "six")
"""The one-channel encodings, which the structure of a network cannot tell apart."""


def weights_digest(arrays: list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]]
                   ) -> str:
    """The SHA-256 of a network's weights as the file stores them: every conv's kernel then
    bias, in graph order, as little-endian float32 with their shapes. The same weights give
    the same digest whatever else the file holds (attributes, HDF5 layout, layer names)."""
    h = hashlib.sha256()
    for kernel, bias in arrays:
        for a in (kernel, bias):
            h.update(repr(tuple(a.shape)).encode("ascii"))
            h.update(np.ascontiguousarray(a, dtype="<f4").tobytes())
    return h.hexdigest()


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


@dataclass(frozen=True)
class PublishedNetwork:
    """A published Keras MSFCN8 read back (torch-free), ready to become tensors."""

    path: Path
    model_config: ModelConfig
    encoding: str
    """The input encoding it takes (module docstring: how it is decided)."""
    known: KnownModel | None
    """Which of the authors' files it is, if it is one (by its weights)."""
    weights: dict[str, npt.NDArray[np.float32]]
    """PyTorch-layout weights by state-dict name (``coarse.0.weight``...), float32."""
    digest: str
    """:func:`weights_digest` of its weights."""

    @property
    def loss(self) -> str:
        """The training loss its head implies (MSE for ReLU, BCE for the sigmoid)."""
        return "mse" if self.model_config.head == "relu" else "bce"


def _network_encoding(path: Path, in_channels: int, known: KnownModel | None,
                      asked: str | None) -> str:
    """The encoding of a network with ``in_channels`` inputs (module docstring)."""
    fits = [e.name for e in ENCODINGS.values() if e.channels == in_channels]
    if asked is not None:
        if asked not in ENCODINGS:
            raise CheckpointError(path, f"unknown encoding {asked!r} (known: "
                                        f"{', '.join(ENCODINGS)})")
        if asked not in fits:
            raise CheckpointError(path, f"the network takes {in_channels} input channel(s); "
                                        f"encoding {asked!r} has {ENCODINGS[asked].channels}")
        return asked
    if in_channels == 1:
        return known.encoding if known is not None else "five"
    if len(fits) != 1:
        raise CheckpointError(path, f"the network takes {in_channels} input channels, which "
                                    f"no single encoding of hapdata's has "
                                    f"({', '.join(fits) or 'none'}); name it")
    return fits[0]


def read_published(path: str | os.PathLike[str], *, encoding: str | None = None
                   ) -> PublishedNetwork:
    """A published Keras MSFCN8 (``.h5``), checked and converted (see the module docstring).

    ``encoding`` names the input encoding (the file does not say); None: decided from the
    network (module docstring). Raises :class:`CheckpointError` naming the file for anything
    that is not such a model (not HDF5, not Keras, not MSFCN8, weights of the wrong shape or
    not finite), :class:`MissingDependencyError` without h5py.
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
    for c, (kernel, bias) in zip(convs, arrays, strict=True):
        if not (np.isfinite(kernel).all() and np.isfinite(bias).all()):
            raise CheckpointError(p, f"layer {c.get('name')!r} holds weights that are not "
                                     f"finite (NaN or infinity)")
    theano = backend == "theano"
    head = str(convs[-1].get("activation"))
    if head not in ("relu", "sigmoid"):
        raise CheckpointError(p, f"output activation {head!r}: hapdata's heads are relu "
                                 f"and sigmoid")
    if any(k.ndim != 4 or b.ndim != 1 or k.shape[3] != b.shape[0] for k, b in arrays):
        raise CheckpointError(p, "not an MSFCN8: a conv's kernel and bias do not fit")
    in_channels = int(arrays[0][0].shape[2])
    model_config = ModelConfig(in_channels=in_channels,
                               coarse_width=int(arrays[0][0].shape[3]),
                               fine_width=int(arrays[7][0].shape[3]), dropout=rate,
                               head=head,  # type: ignore[arg-type]
                               pool_origin=-1 if theano else 0)
    layers = [layer for layer in msfcn8_layers(model_config) if isinstance(layer, Conv)]
    weights: dict[str, npt.NDArray[np.float32]] = {}
    for layer, c, (kernel, bias) in zip(layers, convs, arrays, strict=True):
        want = (layer.kernel, layer.kernel, layer.in_channels, layer.out_channels)
        if tuple(kernel.shape) != want:
            raise CheckpointError(p, f"weights do not fit MSFCN8: layer {c.get('name')!r} "
                                     f"is {list(kernel.shape)}, expected {list(want)}")
        w = kernel.transpose(3, 2, 0, 1)  # (k, k, in, out) -> (out, in, k, k)
        if theano:
            w = w[:, :, ::-1, ::-1]  # Theano convolves: flip for a cross-correlation
        weights[f"{layer.module}.weight"] = np.array(w, order="C")  # a copy: no negative strides
        weights[f"{layer.module}.bias"] = np.ascontiguousarray(bias)
    digest = weights_digest(arrays)
    known = KNOWN_MODELS.get(digest)
    return PublishedNetwork(p, model_config, _network_encoding(p, in_channels, known, encoding),
                            known, weights, digest)
