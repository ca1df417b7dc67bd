"""The authors' published Keras models as hapdata checkpoints (hapdata.model.published)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from hapdata.cli.main import main
from hapdata.errors import CheckpointError
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.config import ModelConfig
from hapdata.model.network import build_model
from hapdata.model.predictor import load_model
from hapdata.model.published import KNOWN_MODELS, load_published
from tests.model.keras_h5 import model_config, write_keras_h5

pytest.importorskip("h5py")


def _outputs(state: dict[str, torch.Tensor], config: ModelConfig, x: torch.Tensor
             ) -> torch.Tensor:
    net = build_model(config)
    net.load_state_dict(state)
    with torch.inference_mode():
        return net.eval().forward_modules(x)


@pytest.mark.parametrize(("backend", "origin"), [("theano", -1), ("tensorflow", 0)])
def test_a_keras_file_computes_what_the_network_computed(tmp_path: Path, backend: str,
                                                         origin: int) -> None:
    torch.manual_seed(3)
    config = ModelConfig(pool_origin=origin)
    net = build_model(config)
    path = write_keras_h5(tmp_path / "m.h5", net, backend=backend)
    ckpt = load_published(path)
    assert ckpt.model_config == config
    assert ckpt.train_config["encoding"] == "five"
    assert ckpt.optimizer_state is None
    x = torch.rand(2, 1, 48, 56)
    with torch.inference_mode():
        want = net.eval().forward_modules(x)
    torch.testing.assert_close(_outputs(ckpt.model_state, config, x), want)


def test_widths_head_and_dropout_are_read_off_the_file(tmp_path: Path) -> None:
    config = ModelConfig(coarse_width=8, fine_width=12, dropout=0.2, head="sigmoid",
                         pool_origin=-1)
    path = write_keras_h5(tmp_path / "m.h5", build_model(config))
    assert load_published(path, encoding="six").model_config == config
    assert load_published(path, encoding="six").train_config == {"encoding": "six",
                                                                   "loss": "bce"}


def test_load_checkpoint_and_load_model_take_the_file(tmp_path: Path) -> None:
    path = write_keras_h5(tmp_path / "m.h5", build_model(ModelConfig(pool_origin=-1)))
    assert load_checkpoint(path).path == path
    with pytest.raises(CheckpointError, match="no optimizer state"):
        load_checkpoint(path, with_optimizer=True)
    pred = load_model(path)
    grid = np.zeros((48, 48), np.uint8)
    grid[10:14, 10:14] = 102
    assert pred.predict(grid).values.shape == (48, 48)
    assert pred.encoding == "five"


@pytest.mark.parametrize("damage", ["text", "truncated", "no_config", "kernels", "concat",
                                    "activation", "missing_weights"])
def test_foreign_files_are_refused_in_one_line(tmp_path: Path, damage: str) -> None:
    import h5py

    path = tmp_path / "bad.h5"
    net = build_model(ModelConfig(pool_origin=-1))
    if damage == "text":
        path.write_text("not a model\n")
    elif damage == "truncated":
        data = write_keras_h5(tmp_path / "ok.h5", net).read_bytes()
        path.write_bytes(data[: len(data) // 3])
    elif damage == "no_config":
        with h5py.File(path, "w") as f:
            f["x"] = np.zeros(3)
    elif damage == "kernels":
        write_keras_h5(path, net, config=model_config(kernels=(3, 3, 7, 7, 9, 9, 9, 3, 3, 1)))
    elif damage == "concat":
        cfg = model_config()
        for layer in cfg["config"]["layers"]:
            if layer["class_name"] == "Concatenate":
                layer["inbound_nodes"][0].reverse()
        write_keras_h5(path, net, config=cfg)
    elif damage == "activation":
        write_keras_h5(path, net, config=model_config(head="linear"))
    else:
        write_keras_h5(path, net)
        with h5py.File(path, "r+") as f:
            del f["model_weights/conv2d_9"]
    with pytest.raises(CheckpointError) as info:
        load_published(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert "\n" not in message


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="no such model file"):
        load_published(tmp_path / "none.h5")


def test_evaluate_only_scores_a_published_model_into_the_folder(
        tiny_dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    torch.manual_seed(0)
    path = write_keras_h5(tmp_path / "m.h5", build_model(ModelConfig(pool_origin=-1)))
    out = tmp_path / "scores"
    assert main(["train", str(tiny_dataset), "--split", "tiny", "-o", str(out),
                 "--evaluate-only", "--init-from", str(path), "--no-progress"]) == 0
    assert "tiny/test (2 episodes" in capsys.readouterr().out
    assert (out / "eval-tiny-test.json").is_file()


def test_fine_tuning_starts_from_a_published_model(tiny_dataset: Path, tmp_path: Path) -> None:
    path = write_keras_h5(tmp_path / "m.h5", build_model(ModelConfig(pool_origin=-1)))
    run = tmp_path / "ft"
    assert main(["train", str(tiny_dataset), "--split", "tiny", "-o", str(run),
                 "--init-from", str(path), "--epochs", "1", "--batch-size", "4",
                 "--test-split-part", "-", "--no-progress"]) == 0
    assert load_checkpoint(run).model_config.pool_origin == -1


# --- the authors' own files (../shared) ----------------------------------------------------

@pytest.mark.shared_data
def test_the_four_files_are_the_known_ones(shared_data: Path) -> None:
    models = shared_data / "published_models"
    found = {load_published(models / k.name).path.name: k for k in KNOWN_MODELS.values()}
    assert set(found) == {"real_set1.h5", "real_set2.h5", "real_set3.h5", "rrt.h5"}
    assert load_published(models / "rrt.h5").train_config["encoding"] == "six"
    assert load_published(models / "real_set1.h5").model_config == \
        dataclasses.replace(ModelConfig(), pool_origin=-1)


@pytest.mark.shared_data
def test_set1_model_reproduces_the_authors_test_mse(shared_data: Path) -> None:
    """The authors report 0.011264 on set1's 50 test bags; their reference JPEGs of 49 of
    them are in ../shared, so the mean is compared to 4 decimal places (0.0112)."""
    from hapdata.ingest.images import decode_pair, find_pairs

    ref = shared_data / "upo_real_trajs" / "reference"
    pairs, lonely = find_pairs(ref / "input", ref / "labels")
    assert len(pairs) == 49
    assert not lonely
    pred = load_model(shared_data / "published_models" / "real_set1.h5")
    errors = []
    for pair in pairs:
        grid, label = decode_pair(pair)
        p = pred.predict(grid).values
        errors.append(float(((p - (label > 127)) ** 2).mean()))
    assert round(float(np.mean(errors)), 4) == 0.0112
    assert abs(float(np.mean(errors)) - 0.011264) < 5e-5
