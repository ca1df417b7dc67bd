"""The authors' published Keras models as hapdata checkpoints (hapdata.model.published)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from hapdata.cli.main import main
from hapdata.errors import CheckpointError
from hapdata.model.checkpoint import Checkpoint, load_checkpoint
from hapdata.model.config import ModelConfig
from hapdata.model.loading import load_model, load_weights
from hapdata.model.network import build_model
from hapdata.model.published import KNOWN_MODELS, read_published
from hapdata.model.reference import resolve_model
from tests.model.keras_h5 import model_config, write_keras_h5

pytest.importorskip("h5py")


def load_published(path: Path, encoding: str | None = None) -> Checkpoint:
    """A published file's weights, through its model reference as every command loads it."""
    return load_weights(resolve_model(path, encoding=encoding))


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


def test_the_reference_and_load_model_take_the_file(tmp_path: Path) -> None:
    path = write_keras_h5(tmp_path / "m.h5", build_model(ModelConfig(pool_origin=-1)))
    ref = resolve_model(path)
    assert (ref.kind, ref.source, ref.encoding) == ("path-prediction", "published", "five")
    assert load_weights(ref).path == path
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


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_weights_that_are_not_finite_are_refused(tmp_path: Path, bad: float) -> None:
    import h5py

    path = write_keras_h5(tmp_path / "m.h5", build_model(ModelConfig(pool_origin=-1)))
    with h5py.File(path, "r+") as f:
        kernel = f["model_weights/conv2d_5/conv2d_5/kernel"]
        data = kernel[...]
        data[0, 0, 0, 0] = bad
        kernel[...] = data
    with pytest.raises(CheckpointError, match=r"layer 'conv2d_5' holds weights that are "
                                              r"not finite") as info:
        resolve_model(path)
    assert "\n" not in str(info.value)


def test_layers_that_do_not_chain_are_refused(tmp_path: Path) -> None:
    """A file whose graph says MSFCN8 but whose fine branch reads 33 channels (the coarse
    branch gives 16, the input 1) does not fit the architecture."""
    import h5py

    path = write_keras_h5(tmp_path / "m.h5", build_model(ModelConfig(pool_origin=-1)))
    with h5py.File(path, "r+") as f:
        del f["model_weights/conv2d_8/conv2d_8/kernel"]
        f["model_weights/conv2d_8/conv2d_8/kernel"] = np.zeros((3, 3, 33, 32), np.float32)
    with pytest.raises(CheckpointError, match=r"weights do not fit MSFCN8: layer 'conv2d_8' "
                                              r"is \[3, 3, 33, 32\], expected \[3, 3, 17, 32\]"):
        resolve_model(path)


def test_the_encoding_comes_from_the_weights_not_the_file(tmp_path: Path) -> None:
    """Two files holding the same weights are the same network: the digest of the weights
    identifies it whatever attributes the file carries; a multi-channel network takes the
    multi-channel encoding."""
    import h5py

    torch.manual_seed(5)
    net = build_model(ModelConfig(pool_origin=-1))
    a = write_keras_h5(tmp_path / "a.h5", net)
    b = write_keras_h5(tmp_path / "b.h5", net)
    with h5py.File(b, "r+") as f:
        f.attrs["note"] = "copied"
    assert a.read_bytes() != b.read_bytes()
    assert read_published(a).digest == read_published(b).digest
    multi = build_model(ModelConfig(in_channels=4, pool_origin=-1))
    path = write_keras_h5(tmp_path / "multi.h5", multi)
    assert resolve_model(path).encoding == "multi"
    with pytest.raises(CheckpointError, match="takes 4 input channel"):
        resolve_model(path, encoding="five")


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
def test_a_copy_of_rrt_h5_with_an_attribute_added_keeps_its_encoding(
        shared_data: Path, tmp_path: Path) -> None:
    """The issue's reproduction: a copy of rrt.h5 with one HDF5 attribute added loaded as
    ``five`` when the file's SHA-256 chose the encoding; the weights choose it now."""
    import shutil

    import h5py

    copy = Path(shutil.copy(shared_data / "published_models" / "rrt.h5", tmp_path / "r.h5"))
    with h5py.File(copy, "r+") as f:
        f.attrs["added"] = "by a user"
    assert resolve_model(copy).encoding == "six"
    assert load_model(copy).encoding == "six"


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
