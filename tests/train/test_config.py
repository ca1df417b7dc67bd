"""TrainConfig / ModelConfig: JSON round trips and refusals that name the field."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hapdata.errors import ConfigError, FileError
from hapdata.manifest import Manifest, claim_folder, write_manifest
from hapdata.model.config import ModelConfig
from hapdata.train import TrainConfig, load_config, save_config


def config(tmp_path: Path, **kw: object) -> TrainConfig:
    return TrainConfig.build(dataset_dir="d", split="s", run_dir=str(tmp_path), **kw)  # type: ignore[arg-type]


def test_paper_defaults(tmp_path: Path) -> None:
    c = config(tmp_path)
    assert (c.optim.epochs, c.optim.batch_size, c.optim.lr, c.optim.loss, c.model.dropout) == (
        80, 10, 1e-3, "mse", 0.1)


def test_round_trip(tmp_path: Path) -> None:
    c = config(tmp_path, epochs=3, loss="bce", encoding="multi",
               model=ModelConfig(in_channels=4, head="sigmoid", pool_origin=-1))
    assert TrainConfig.from_dict(json.loads(json.dumps(c.to_dict()))) == c
    claim_folder(tmp_path, "fcn-run")
    save_config(c, tmp_path)
    assert load_config(tmp_path) == c
    record = json.loads((tmp_path / "config.json").read_text())
    assert record["version"] == 3
    assert record["config"]["optim"]["epochs"] == 3
    assert "dataset_dir" in record["config"]["data"]  # (relative to the run folder)


def test_fields_are_grouped_by_concern(tmp_path: Path) -> None:
    c = config(tmp_path, epochs=3, device="cpu", nproc=2, rerun="r.rrd", cache_dir="c",
               augment="rot90")
    assert (c.optim.epochs, c.runtime.device, c.parallel.nproc) == (3, "cpu", 2)
    assert (c.logging.rerun, c.data.cache_dir, c.data.augment) == ("r.rrd", "c", "rot90")
    moved = c.with_fields(epochs=5, split="other", encoding="six")
    assert (moved.optim.epochs, moved.data.split, moved.encoding) == (5, "other", "six")
    assert moved.runtime == c.runtime
    with pytest.raises(ConfigError, match=r"TrainConfig.epoch: no such training setting"):
        config(tmp_path, epoch=3)


def test_a_flat_record_of_version_2_reads_as_it_was_written(tmp_path: Path) -> None:
    """Runs and shipped checkpoints made before the grouping hold every field at the top."""
    flat = {"dataset_dir": "d", "split": "s", "run_dir": ".", "epochs": 4, "lr": 0.01,
            "device": "cpu", "nproc": 1, "encoding": "six", "selection": {"by": "loss"},
            "model": {"dropout": 0.2}}
    c = TrainConfig.from_dict(flat)
    assert (c.optim.epochs, c.optim.lr, c.runtime.device, c.encoding) == (4, 0.01, "cpu", "six")
    assert c.model.dropout == 0.2


def test_refusals(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"^OptimConfig.epochs: expected an integer ≥ 1, got 0$"):
        config(tmp_path, epochs=0)
    with pytest.raises(ConfigError, match="sigmoid"):
        config(tmp_path, loss="dice")
    with pytest.raises(ConfigError, match="unknown key 'nope' in TrainConfig"):
        TrainConfig.from_dict({**config(tmp_path).to_dict(), "nope": 1})
    record = config(tmp_path).to_dict()
    record["optim"]["epochs"] = "80"
    with pytest.raises(ConfigError, match=r"TrainConfig.optim.epochs: expected an integer ≥ 1, "
                                          r"got '80'"):
        TrainConfig.from_dict(record)
    with pytest.raises(ConfigError, match=r"^ModelConfig.dropout: expected a number in \[0, 1\), "
                                          r"got 1.0$"):
        ModelConfig(dropout=1.0)
    with pytest.raises(ConfigError, match=r"^TrainConfig.model.pool_origin: expected one of 0, "
                                          r"-1, got 1$"):
        TrainConfig.from_dict({**config(tmp_path).to_dict(), "model": {"pool_origin": 1}})


def test_a_bad_saved_config_names_the_file_and_the_key(tmp_path: Path) -> None:
    claim_folder(tmp_path, "fcn-run")
    save_config(config(tmp_path), tmp_path)
    path = tmp_path / "config.json"
    data = json.loads(path.read_text())
    data["config"]["optim"]["lr"] = -1
    path.write_text(json.dumps(data))
    with pytest.raises(FileError, match=r"config\.json: config.optim.lr: expected a number > "
                                        r"0, got -1$"):
        load_config(tmp_path)


def test_a_bad_option_is_named_by_the_option(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    from hapdata.cli.main import main

    assert main(["train", str(tmp_path / "ds"), "--split", "s", "-o", str(tmp_path / "run"),
                 "--epochs", "0"]) == 2  # a usage error
    assert capsys.readouterr().err == ("hapdata train: error: --epochs: expected an integer "
                                       "≥ 1, got 0\n")
    assert main(["train", str(tmp_path / "ds"), "--split", "s", "-o", str(tmp_path / "run"),
                 "--dropout", "1.5"]) == 2
    assert "error: --dropout: expected a number in [0, 1), got 1.5" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_foreign_config_file(tmp_path: Path) -> None:
    (tmp_path / "config.json").write_text('{"name": "something else"}')
    with pytest.raises(FileError, match=r"not a training run \(hapdata train\): it has no "
                                        r"hapdata\.json"):
        load_config(tmp_path)
    write_manifest(tmp_path, Manifest("fcn-run"))  # (claiming refuses a folder of files)
    with pytest.raises(FileError, match=r"config\.json: not a hapdata run config"):
        load_config(tmp_path)
    claim_folder(tmp_path / "irl", "irl-run")
    with pytest.raises(FileError, match=r"irl: is an IRL run \(hapdata irl fit\), not a "
                                        r"training run"):
        load_config(tmp_path / "irl")
