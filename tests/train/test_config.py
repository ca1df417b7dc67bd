"""TrainConfig / ModelConfig: JSON round trips and refusals that name the field."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hapdata.errors import ConfigError, FileError
from hapdata.train import ModelConfig, TrainConfig, load_config, save_config


def config(tmp_path: Path, **kw: object) -> TrainConfig:
    return TrainConfig(dataset_dir="d", split="s", run_dir=str(tmp_path), **kw)  # type: ignore[arg-type]


def test_paper_defaults(tmp_path: Path) -> None:
    c = config(tmp_path)
    assert (c.epochs, c.batch_size, c.lr, c.loss, c.model.dropout) == (80, 10, 1e-3, "mse", 0.1)


def test_round_trip(tmp_path: Path) -> None:
    c = config(tmp_path, epochs=3, loss="bce", encoding="multi",
               model=ModelConfig(in_channels=4, head="sigmoid", pool_origin=-1))
    assert TrainConfig.from_dict(json.loads(json.dumps(c.to_dict()))) == c
    save_config(c, tmp_path)
    assert load_config(tmp_path) == c


def test_refusals(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"^TrainConfig.epochs: expected an integer ≥ 1, got 0$"):
        config(tmp_path, epochs=0)
    with pytest.raises(ConfigError, match="sigmoid"):
        config(tmp_path, loss="dice")
    with pytest.raises(ConfigError, match="unknown key 'nope' in TrainConfig"):
        TrainConfig.from_dict({**config(tmp_path).to_dict(), "nope": 1})
    with pytest.raises(ConfigError, match=r"TrainConfig.epochs: expected an integer ≥ 1, "
                                          r"got '80'"):
        TrainConfig.from_dict({**config(tmp_path).to_dict(), "epochs": "80"})
    with pytest.raises(ConfigError, match=r"^ModelConfig.dropout: expected a number in \[0, 1\), "
                                          r"got 1.0$"):
        ModelConfig(dropout=1.0)
    with pytest.raises(ConfigError, match=r"^TrainConfig.model.pool_origin: expected one of 0, "
                                          r"-1, got 1$"):
        TrainConfig.from_dict({**config(tmp_path).to_dict(), "model": {"pool_origin": 1}})


def test_a_bad_saved_config_names_the_file_and_the_key(tmp_path: Path) -> None:
    save_config(config(tmp_path), tmp_path)
    path = tmp_path / "config.json"
    data = json.loads(path.read_text())
    data["config"]["lr"] = -1
    path.write_text(json.dumps(data))
    with pytest.raises(FileError, match=r"config\.json: config.lr: expected a number > 0, "
                                        r"got -1$"):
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
    with pytest.raises(FileError, match=r"config\.json: not a hapdata run config"):
        load_config(tmp_path)
