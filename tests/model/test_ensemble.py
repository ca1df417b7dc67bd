"""Several networks as one model (hapdata.model.ensemble)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hapdata.errors import CheckpointError, ConfigError
from hapdata.model.ensemble import ENSEMBLE_FILE, ensemble_members, write_ensemble
from hapdata.model.predictor import load_model, load_predictor


def test_an_ensemble_predicts_its_members_mean(trained_run: Path, tmp_path: Path) -> None:
    members: list[str | Path] = [trained_run, "pretrained:synthetic-paper"]
    target = write_ensemble(members, tmp_path / "ens")
    assert target == tmp_path / "ens" / ENSEMBLE_FILE
    assert ensemble_members(tmp_path / "ens")[1] == "pretrained:synthetic-paper"
    grid = np.random.default_rng(1).integers(0, 256, (48, 48), dtype=np.uint8)
    ens = load_predictor(tmp_path / "ens").predict(grid).values
    a = load_model(trained_run).predict(grid).values
    b = load_model("pretrained:synthetic-paper").predict(grid).values
    np.testing.assert_allclose(ens, (a + b) / 2, rtol=1e-6, atol=1e-7)
    assert not np.allclose(ens, a)  # both members count
    # A run folder is its own predictor; an ensemble is not one network.
    np.testing.assert_array_equal(load_predictor(trained_run).predict(grid).values, a)
    with pytest.raises(ConfigError, match="an ensemble of several networks"):
        load_model(tmp_path / "ens")


def test_bad_ensembles_are_refused(trained_run: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="two members or more"):
        write_ensemble([trained_run], tmp_path / "one")
    with pytest.raises(CheckpointError, match=r"no such checkpoint"):
        write_ensemble([trained_run, tmp_path / "missing"], tmp_path / "bad")
    assert not (tmp_path / "bad" / ENSEMBLE_FILE).exists()
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / ENSEMBLE_FILE).write_text('{"format": "x"}', encoding="utf-8")
    with pytest.raises(CheckpointError, match=r"ensemble.json: not a hapdata.ensemble file"):
        load_predictor(broken)
