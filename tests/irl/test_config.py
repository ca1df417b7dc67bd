"""hapdata.irl.config: the authors' defaults, checked values, exact round trips, resumes."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from hapdata.errors import ConfigError, FileError
from hapdata.irl import IRLConfig, load_config
from hapdata.irl.config import check_resume, save_config
from hapdata.manifest import claim_folder


def _config(**fields: object) -> IRLConfig:
    return IRLConfig(dataset_dir="d", split="s", run_dir="r", **fields)  # type: ignore[arg-type]


def test_defaults_are_the_authors_launch_files() -> None:
    rtirl, rlt = _config(), _config(method="rlt")
    assert (rtirl.epochs, rtirl.batch_size, rtirl.repetitions) == (30, 250, 3)
    assert (rtirl.alpha, rtirl.stab_incr, rtirl.init) == (0.2, 0.1, "random")
    assert rlt.batch_size == 125
    assert _config(method="rlt", batch_size=10).batch_size == 10


@pytest.mark.parametrize(("fields", "match"), [
    ({"method": "maxent"}, "--method"),
    ({"epochs": 0}, "--epochs"),
    ({"repetitions": 1.5}, "--repetitions"),
    ({"alpha": 0.0}, "--alpha"),
    ({"stab_incr": -0.1}, "--stab-incr"),
    ({"iterations": 0}, "--iterations"),
    ({"val_fraction": 1.0}, "--val-fraction"),
    ({"init": "zeros"}, "--init"),
    ({"loss_weight": float("nan")}, "--loss-weight"),
])
def test_bad_values_are_config_errors(fields: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        _config(**fields)


def test_the_config_round_trips(tmp_path: Path) -> None:
    config = dataclasses.replace(_config(method="rlt", alpha=0.3, seed=4),
                                 run_dir=str(tmp_path))
    claim_folder(tmp_path, "irl-run")
    save_config(config, tmp_path)
    assert load_config(tmp_path) == config
    with pytest.raises(FileError, match=r"nothing: no such folder \(expected an IRL run"):
        load_config(tmp_path / "nothing")
    claim_folder(tmp_path / "fcn", "fcn-run")
    with pytest.raises(FileError, match=r"is an FCN training run \(hapdata train\), not an IRL"):
        load_config(tmp_path / "fcn")
    (tmp_path / "config.json").write_text('{"format": "hapdata.train-config"}')
    with pytest.raises(FileError, match="not a hapdata irl run config"):
        load_config(tmp_path)


def test_a_resume_may_add_epochs_but_change_nothing_else() -> None:
    saved = _config(epochs=3)
    assert check_resume(saved, _config(epochs=5)).epochs == 5
    with pytest.raises(ConfigError, match=r"started with alpha=0\.2, not 0\.5"):
        check_resume(saved, _config(epochs=5, alpha=0.5))
