"""export_onnx: a file onnx.checker accepts, and (with onnxruntime) torch's output."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hapdata.model.loading import load_model
from hapdata.model.onnx_export import export_onnx
from hapdata.raster import encode
from tests.train.episodes import synthetic_grids

onnx = pytest.importorskip("onnx")


def test_export_checks_and_matches_torch(trained_run: Path, tmp_path: Path) -> None:
    out = export_onnx(trained_run, tmp_path / "model.onnx", rows=48, cols=48)
    assert out.is_file()
    assert not list(tmp_path.glob(".*.tmp"))
    proto = onnx.load(out)
    onnx.checker.check_model(proto)
    meta = {p.key: p.value for p in proto.metadata_props}
    assert meta["hapdata.encoding"] == "five"
    ort = pytest.importorskip("onnxruntime")
    grids = np.stack([synthetic_grids(np.random.default_rng(s))[0] for s in range(3)])
    session = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    got = session.run(["prediction"], {"input": encode(grids, "five")})[0]
    want = load_model(trained_run).predict_batch(grids)
    np.testing.assert_allclose(got[:, 0], want, rtol=0, atol=1e-4)


def test_export_paper_grid(trained_run: Path, tmp_path: Path) -> None:
    out = export_onnx(trained_run, tmp_path / "paper.onnx")
    dims = onnx.load(out).graph.input[0].type.tensor_type.shape.dim
    assert [d.dim_value or d.dim_param for d in dims] == ["batch", 1, 200, 200]
