"""load_model(RUN_DIR).predict: the planner's entry point."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from hapdata.errors import ConfigError
from hapdata.grid import PAPER_GRID
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.loading import load_model
from hapdata.raster import encode
from hapdata.results import PredictionGrid
from tests.train.episodes import synthetic_grids


def test_predict_matches_the_network(trained_run: Path) -> None:
    predictor = load_model(trained_run)
    assert not predictor.model.training
    assert predictor.epoch >= 1
    grid, _ = synthetic_grids(np.random.default_rng(5))
    pred = predictor.predict(grid)
    assert isinstance(pred, PredictionGrid)
    assert pred.values.dtype == np.float32
    assert pred.values.shape == (48, 48)
    ck = load_checkpoint(trained_run)
    from hapdata.model.network import build_model

    ref = build_model(ck.model_config).eval()
    ref.load_state_dict(ck.model_state)
    with torch.inference_mode():
        want = ref(torch.from_numpy(encode(grid, "five"))[None])[0, 0].numpy()
    np.testing.assert_allclose(pred.values, want, rtol=1e-5, atol=1e-6)
    batch = predictor.predict_batch(np.stack([grid, grid]))
    np.testing.assert_allclose(batch[1], pred.values, rtol=1e-5, atol=1e-6)


def test_paper_grid_and_bad_inputs(trained_run: Path) -> None:
    predictor = load_model(trained_run, checkpoint="last")
    pred = predictor.predict(np.zeros(PAPER_GRID.shape, np.uint8))
    assert pred.grid == PAPER_GRID
    with pytest.raises(ConfigError, match="multiples of 8"):
        predictor.predict(np.zeros((50, 50), np.uint8))
    with pytest.raises(ConfigError, match="uint8"):
        predictor.predict(np.zeros((48, 48), np.float32))
