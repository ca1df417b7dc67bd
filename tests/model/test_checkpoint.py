"""Checkpoints: exact round trip; corrupt, foreign and pickled files refused by name."""

from __future__ import annotations

import json
import os
import pickle
import shutil
from pathlib import Path

import pytest
import safetensors.torch
import torch

from hapdata.errors import CheckpointError, FileError
from hapdata.manifest import claim_folder
from hapdata.model.checkpoint import load_checkpoint, save_checkpoint
from hapdata.model.config import ModelConfig
from hapdata.model.loading import load_model
from hapdata.model.network import build_model


def saved_run(folder: Path) -> Path:
    """A run folder with checkpoint ``best``: a model after one Adam step."""
    torch.manual_seed(0)
    cfg = ModelConfig()
    model = build_model(cfg)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    model(torch.rand(1, 1, 16, 16)).sum().backward()
    opt.step()
    claim_folder(folder, "fcn-run")
    save_checkpoint(folder, "best", model=model, model_config=cfg, epoch=1,
                    train_config={"encoding": "five"}, optimizer=opt,
                    progress={"best_val_loss": 0.5}, metrics={"val_loss": 0.5})
    return folder


def test_round_trip_is_exact(tmp_path: Path) -> None:
    run = saved_run(tmp_path / "run")
    ck = load_checkpoint(run, "best", with_optimizer=True)
    torch.manual_seed(0)
    again = build_model(ck.model_config)
    again.load_state_dict(ck.model_state)
    assert ck.epoch == 1
    assert ck.metrics == {"val_loss": 0.5}
    assert ck.optimizer_state is not None
    assert len(ck.optimizer_state["state"]) == 20
    opt = torch.optim.Adam(again.parameters(), lr=1e-3)
    opt.load_state_dict(ck.optimizer_state)
    assert load_model(run).encoding == "five"


def corrupt(run: Path, data: bytes, name: str = "best.safetensors") -> None:
    (run / name).write_bytes(data)


@pytest.mark.parametrize("damage", ["truncated", "random", "empty", "header"])
def test_corrupt_safetensors(tmp_path: Path, damage: str) -> None:
    run = saved_run(tmp_path / "run")
    path = run / "best.safetensors"
    good = path.read_bytes()
    data = {"truncated": good[: len(good) // 2], "random": os.urandom(4096), "empty": b"",
            "header": good[:8] + b"{not json" + good[17:]}[damage]
    corrupt(run, data)
    with pytest.raises(CheckpointError) as info:
        load_model(run)
    assert str(path) in str(info.value)


def test_flipped_data_byte_is_caught_by_hash(tmp_path: Path) -> None:
    run = saved_run(tmp_path / "run")
    data = bytearray((run / "best.safetensors").read_bytes())
    data[-5] ^= 0xFF
    corrupt(run, bytes(data))
    with pytest.raises(CheckpointError, match="SHA-256"):
        load_model(run)


def test_foreign_safetensors(tmp_path: Path) -> None:
    run = saved_run(tmp_path / "run")
    safetensors.torch.save_file({"encoder.weight": torch.zeros(3, 3)},
                                run / "best.safetensors")
    with pytest.raises(CheckpointError, match=r"best\.safetensors: not a checkpoint of this "
                                              r"model: lacks"):
        load_model(run)
    # right names, wrong shapes: a wider model's weights under this model's config
    wide = build_model(ModelConfig(coarse_width=8))
    other = tmp_path / "other"
    other.mkdir()
    save_checkpoint(other, "best", model=wide, model_config=ModelConfig(coarse_width=8),
                    epoch=1, train_config={})
    shutil.copy(other / "best.safetensors", run / "best.safetensors")
    meta = json.loads((run / "best.json").read_text())
    meta["optimizer"] = None
    (run / "best.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=r"'model\.coarse\.0\.weight' is F32 \[8, 1, 3, 3\]"):
        load_model(run)


@pytest.mark.parametrize("text", ['{"format": "keras", "epoch": 3}', "[1, 2]", '{"trunc',
                                  '{"format": "hapdata.checkpoint", "version": 99}'])
def test_foreign_or_corrupt_json(tmp_path: Path, text: str) -> None:
    run = saved_run(tmp_path / "run")
    (run / "best.json").write_text(text)
    with pytest.raises(CheckpointError, match=r"best\.json: "):
        load_model(run)


def test_missing_checkpoint_is_named(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match=r"best\.json: no such checkpoint file"):
        load_checkpoint(tmp_path)
    claim_folder(tmp_path / "run", "fcn-run")
    with pytest.raises(FileError, match=r"run: is an FCN training run \(hapdata train\) that "
                                        r"has not finished an epoch yet: no best\.json"):
        load_model(tmp_path / "run")


class Payload:
    """Unpickling this would create the sentinel file."""

    def __init__(self, sentinel: Path) -> None:
        self.sentinel = sentinel

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (open, (str(self.sentinel), "w"))


@pytest.mark.parametrize("kind", ["pickle", "torch.save", "json-pickle"])
def test_pickles_are_refused_unexecuted(tmp_path: Path, kind: str) -> None:
    run = saved_run(tmp_path / "run")
    sentinel = tmp_path / "pwned"
    if kind == "pickle":
        corrupt(run, pickle.dumps(Payload(sentinel), protocol=4))
    elif kind == "torch.save":
        torch.save({"model": build_model().state_dict(), "x": Payload(sentinel)},
                   run / "best.safetensors")
    else:
        corrupt(run, pickle.dumps(Payload(sentinel)), "best.json")
    with pytest.raises(CheckpointError, match="refused"):
        load_model(run)
    assert not sentinel.exists()
