"""Device and precision resolution; on a machine with CUDA, a real AMP run of the same code."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from hapdata.errors import ConfigError
from hapdata.train import TrainConfig, load_checkpoint, train
from hapdata.train.config import Precision
from hapdata.train.runtime import resolve_runtime

needs_cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")


def test_cpu_defaults_to_fp32_without_autocast() -> None:
    rt = resolve_runtime("cpu")
    assert rt.device.type == "cpu"
    assert rt.amp_dtype is None
    assert not rt.grad_scaler
    assert rt.channels_last


def test_bf16_on_cpu_is_autocast_without_a_scaler() -> None:
    rt = resolve_runtime("cpu", "bf16")
    assert rt.amp_dtype == torch.bfloat16
    assert not rt.grad_scaler
    with rt.autocast():
        assert torch.is_autocast_enabled("cpu")


@pytest.mark.parametrize(("device", "precision", "message"), [
    ("cpu", "fp16", "fp16 needs a CUDA device"),
    ("tpu", "auto", "--device: expected auto, cpu or cuda"),
    ("cpu", "fp8", "--precision: expected"),
])
def test_impossible_settings_are_config_errors(device: str, precision: str, message: str
                                               ) -> None:
    with pytest.raises(ConfigError, match=message):
        resolve_runtime(device, precision)


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
def test_cuda_without_a_gpu_says_so() -> None:
    with pytest.raises(ConfigError, match="no CUDA device"):
        resolve_runtime("cuda")
    assert resolve_runtime("auto").device.type == "cpu"


@needs_cuda
@pytest.mark.parametrize("precision", ["auto", "fp16"])
def test_cuda_amp_training_run(tiny_dataset: Path, tmp_path: Path, precision: Precision
                               ) -> None:
    # The GPU check of `hapdata train --device cuda`: AMP (bf16, or fp16 with the gradient
    # scaler), channels-last, checkpoints loadable on CPU.
    cfg = TrainConfig(dataset_dir=str(tiny_dataset), split="tiny", run_dir=str(tmp_path / "r"),
                      epochs=2, batch_size=4, seed=1, device="cuda", precision=precision)
    out = train(cfg, progress="never")
    losses = [r["train_loss"] for r in out.history]
    assert all(torch.isfinite(torch.tensor(losses)))
    assert losses[-1] < losses[0]
    assert load_checkpoint(out.run_dir, "last").epoch == 2
