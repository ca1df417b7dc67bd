"""Keras 2 HDF5 files of an MSFCN8, written with h5py the way Keras 2.0 lays them out.

The authors' published models are such files (Theano backend); tests write their own from a
torch model so the conversion is checked without ``../shared``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from hapdata.model.architecture import Conv
from hapdata.model.network import MSFCN8

_KERNELS = (3, 5, 7, 7, 9, 9, 9, 3, 3, 1)


def _conv(name: str, k: int, filters: int, inbound: str, activation: str) -> dict[str, Any]:
    return {"class_name": "Conv2D", "name": name, "inbound_nodes": [[[inbound, 0, 0, {}]]],
            "config": {"name": name, "filters": filters, "kernel_size": [k, k],
                       "strides": [1, 1], "padding": "same", "data_format": "channels_first",
                       "activation": activation}}


def _layer(kind: str, name: str, inbound: list[str], **config: Any) -> dict[str, Any]:
    return {"class_name": kind, "name": name,
            "inbound_nodes": [[[n, 0, 0, {}] for n in inbound]] if inbound else [],
            "config": {"name": name, **config}}


def model_config(coarse: int = 16, fine: int = 32, rate: float = 0.1,
                 head: str = "relu", kernels: tuple[int, ...] = _KERNELS) -> dict[str, Any]:
    """The ``model_config`` attribute of an MSFCN8 as Keras 2.0 writes it."""
    layers = [_layer("InputLayer", "input_1", [])]
    prev = "input_1"
    pools = 0
    for i, k in enumerate(kernels[:7]):
        conv = f"conv2d_{i + 1}"
        layers.append(_conv(conv, k, coarse, prev, "relu"))
        layers.append(_layer("Dropout", f"dropout_{i + 1}", [conv], rate=rate))
        prev = f"dropout_{i + 1}"
        if i in (0, 1, 3):
            pools += 1
            pool = f"max_pooling2d_{pools}"
            layers.append(_layer("MaxPooling2D", pool, [prev], pool_size=[2, 2],
                                 padding="same", strides=[2, 2]))
            prev = pool
    layers.append(_layer("UpSampling2D", "up_sampling2d_1", [prev], size=[8, 8]))
    layers.append(_layer("Concatenate", "concatenate_1", ["up_sampling2d_1", "input_1"],
                         axis=1))
    prev = "concatenate_1"
    for i, k in enumerate(kernels[7:9]):
        conv = f"conv2d_{i + 8}"
        layers.append(_conv(conv, k, fine, prev, "relu"))
        layers.append(_layer("Dropout", f"dropout_{i + 8}", [conv], rate=rate))
        prev = f"dropout_{i + 8}"
    layers.append(_conv("conv2d_10", kernels[9], 1, prev, head))
    return {"class_name": "Model", "config": {"name": "model_1", "layers": layers}}


def write_keras_h5(path: Path, model: MSFCN8, *, backend: str = "theano",
                   config: dict[str, Any] | None = None) -> Path:
    """``model``'s weights as a Keras 2.0 file: kernels ``(k, k, in, out)``, flipped for
    Theano (which convolves)."""
    import h5py

    cfg = model.config
    convs = [model.conv(layer) for layer in model.layers if isinstance(layer, Conv)]
    with h5py.File(path, "w") as f:
        f.attrs["keras_version"] = b"2.0.5"
        f.attrs["backend"] = backend.encode()
        f.attrs["model_config"] = json.dumps(
            config or model_config(cfg.coarse_width, cfg.fine_width, cfg.dropout,
                                   cfg.head)).encode()
        weights = f.create_group("model_weights")
        for i, conv in enumerate(convs):
            name = f"conv2d_{i + 1}"
            w = conv.weight.detach().numpy()
            if backend == "theano":
                w = w[:, :, ::-1, ::-1]
            g = weights.create_group(name).create_group(name)
            g["kernel"] = np.ascontiguousarray(w.transpose(2, 3, 1, 0))
            g["bias"] = conv.bias.detach().numpy()  # type: ignore[union-attr]
    return path
