"""``hapdata export onnx RUN_DIR -o OUT.onnx``: a trained run as an ONNX model.

The graph maps the *encoded* input ``input`` float32 ``(N, C, H, W)`` (the run's encoding,
:mod:`hapdata.raster.encoding`; N is dynamic, H x W the grid the run trained on) to
``prediction`` float32 ``(N, 1, H, W)``, the head's activation included (a sigmoid head's
logits are turned into probabilities). The model's metadata records the encoding
(``hapdata.encoding``), the model config (``hapdata.model``, JSON), the epoch and the
hapdata version. Exported with torch's TorchScript-based exporter (no onnxscript needed),
opset 17, checked with ``onnx.checker``, written atomically. Needs the ``onnx`` extra.
"""

from __future__ import annotations

import json
import os
import tempfile
import warnings
from pathlib import Path

import torch
from torch import nn

from hapdata import __version__
from hapdata.errors import MissingDependencyError
from hapdata.files import ONNX_MODEL, check_output_file, write_atomic
from hapdata.model.loading import load_model
from hapdata.model.network import MSFCN8, set_memory_format
from hapdata.model.record import checkpoint_paths
from hapdata.model.reference import resolve_model

OPSET = 17


class _Prediction(nn.Module):
    def __init__(self, model: MSFCN8) -> None:
        super().__init__()
        self.model = model

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model.predict_tensor(x)


def export_onnx(run_dir: str | os.PathLike[str], out: str | os.PathLike[str], *,
                checkpoint: str = "best", rows: int = 200, cols: int = 200,
                overwrite: bool = False) -> Path:
    """Write one network (a run, shipped weights, a published ``.h5``) as ONNX to ``out``
    (atomically); return the path. The model is resolved first (an ensemble or social-cost
    weights are refused: they are not one network).

    ``out`` is checked next (:func:`hapdata.files.check_output_file`): never one of the
    model's files; an existing file that is not ``.onnx`` only with ``overwrite``.
    """
    ref = resolve_model(run_dir, checkpoint=checkpoint, kinds=("path-prediction", "cost-map"),
                        what="export onnx")
    inputs = (ref.path,) if ref.source == "published" else checkpoint_paths(ref.path,
                                                                            checkpoint)
    check_output_file(out, inputs=inputs, kind=ONNX_MODEL, overwrite=overwrite)
    try:
        import onnx
    except ImportError as exc:
        raise MissingDependencyError("onnx", "onnx", "export onnx") from exc
    predictor = load_model(ref)
    model = set_memory_format(predictor.model, channels_last=False).eval()
    example = torch.zeros(1, model.config.in_channels, rows, cols)
    target = Path(out)
    # Exported to a scratch folder: the metadata is added before the target is written.
    with tempfile.TemporaryDirectory(prefix="hapdata-onnx-") as scratch, \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the TorchScript exporter's deprecation notice
        exported = Path(scratch) / "model.onnx"
        torch.onnx.export(_Prediction(model), (example,), exported, dynamo=False,
                          input_names=["input"], output_names=["prediction"],
                          dynamic_axes={"input": {0: "batch"}, "prediction": {0: "batch"}},
                          opset_version=OPSET, do_constant_folding=True)
        proto = onnx.load(exported)
    for key, value in (("hapdata.encoding", predictor.encoding),
                       ("hapdata.model", json.dumps(model.config.to_dict())),
                       ("hapdata.epoch", str(predictor.epoch)),
                       ("hapdata.checkpoint", checkpoint),
                       ("hapdata.version", __version__)):
        entry = proto.metadata_props.add()
        entry.key, entry.value = key, value
    proto.producer_name = "hapdata"
    proto.producer_version = __version__
    onnx.checker.check_model(proto)
    return write_atomic(target, proto.SerializeToString(), what="the ONNX model")
