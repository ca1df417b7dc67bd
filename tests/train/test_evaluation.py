"""evaluate(): the test MSE of a run on a split part, saved as JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hapdata.errors import ConfigError
from hapdata.mcapio import read_episode
from hapdata.model.loading import load_model
from hapdata.raster import encode_label
from hapdata.train import evaluate


def test_mse_by_hand(trained_run: Path, tiny_dataset: Path) -> None:
    result = evaluate(trained_run, "test", progress="never")
    assert result.episodes == 2
    assert result.path is not None
    saved = json.loads(result.path.read_text())
    assert saved["scores"]["mse"] == pytest.approx(result.scores["mse"])
    predictor = load_model(trained_run)
    errs = []
    for eid in ("ep018", "ep019"):
        ep = read_episode(tiny_dataset / f"{eid}.mcap", frames=False)
        pred = predictor.predict(ep.input_grid).values
        errs.append(np.mean((pred - encode_label(ep.label_grid)[0]) ** 2))
    assert result.scores["mse"] == pytest.approx(float(np.mean(errs)), rel=1e-5)
    # the training run's own test evaluation agrees
    own = json.loads((trained_run / "eval-tiny-test.json").read_text())
    assert own["scores"]["mse"] == pytest.approx(result.scores["mse"], rel=1e-6)


def test_other_part_and_refusal(trained_run: Path) -> None:
    assert evaluate(trained_run, "val", write=False, progress="never").path is None
    with pytest.raises(ConfigError, match="no part 'holdout'"):
        evaluate(trained_run, "holdout", progress="never")


def test_another_precision_gets_its_own_file(trained_run: Path) -> None:
    fp32 = evaluate(trained_run, "test", progress="never")
    assert fp32.precision == "fp32"
    bf16 = evaluate(trained_run, "test", precision="bf16", progress="never")
    assert bf16.path == trained_run / "eval-tiny-test-bf16.json"
    assert json.loads(bf16.path.read_text())["precision"] == "bf16"
    assert bf16.scores["mse"] == pytest.approx(fp32.scores["mse"], rel=0.05)
    assert json.loads((trained_run / "eval-tiny-test.json").read_text())["precision"] == "fp32"
