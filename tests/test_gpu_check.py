"""benchmarks/gpu_check.py where there is no GPU: it says so and exits 0; its CPU-side parts
(the FLOP counter, the options, the time budget) are checked here, since no GPU runs them
in CI."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
import torch

from hapdata.model.architecture import conv_macs
from hapdata.model.config import ModelConfig
from hapdata.model.network import build_model

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "gpu_check.py"


@pytest.fixture(scope="module")
def gpu_check() -> ModuleType:
    spec = importlib.util.spec_from_file_location("gpu_check", SCRIPT)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_without_a_gpu_it_says_so_and_exits_0(tmp_path: Path) -> None:
    # CUDA_VISIBLE_DEVICES="" hides any GPU, so this runs the no-GPU path everywhere.
    env = dict(os.environ, CUDA_VISIBLE_DEVICES="")
    done = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path / "r.json")],
                          capture_output=True, text=True, env=env, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("gpu_check: no CUDA GPU here (torch ")
    assert "sees none): nothing to check." in done.stdout
    assert not (tmp_path / "r.json").exists()  # nothing measured, nothing written


def conv_flops(c_in: int, c_out: int, k: int, side: int) -> int:
    """2 FLOPs per multiply-add of a stride-1 'same' conv on a side x side grid."""
    return 2 * side * side * c_out * c_in * k * k


def test_flop_counter_on_a_tiny_conv_model(gpu_check: ModuleType) -> None:
    model = torch.nn.Sequential(torch.nn.Conv2d(1, 4, 3, padding=1), torch.nn.ReLU(),
                                torch.nn.Conv2d(4, 2, 5, padding=2))
    x = torch.rand(1, 1, 8, 8)
    first, second = conv_flops(1, 4, 3, 8), conv_flops(4, 2, 5, 8)
    assert gpu_check.count_flops(model, x, train=False) == first + second
    # Training: the forward, both weight gradients (each as costly as its forward) and the
    # input gradient of the second conv only (the input needs none).
    assert gpu_check.count_flops(model, x, train=True) == 2 * first + 3 * second
    assert gpu_check.count_flops(model, torch.rand(3, 1, 8, 8), train=False) \
        == 3 * (first + second)


def test_flop_counter_agrees_with_the_paper_nets_analytic_count(gpu_check: ModuleType) -> None:
    # Counted through the declared modules, not the CPU fast path (which runs some convs
    # outside the dispatcher's convolution op).
    counted = gpu_check.count_flops(build_model(), torch.rand(1, 1, 40, 40), train=False)
    assert counted == 2 * conv_macs(ModelConfig(), 40, 40)


def test_options(gpu_check: ModuleType) -> None:
    args = gpu_check.parse_args([])
    assert args.budget_s == gpu_check.DEFAULT_BUDGET_S < 600
    assert gpu_check.parse_args(["--budget-s", "120"]).budget_s == 120
    for bad in ("0", "601", "-5"):
        with pytest.raises(SystemExit):
            gpu_check.parse_args(["--budget-s", bad])


def test_the_time_budget(gpu_check: ModuleType) -> None:
    now = [100.0]
    budget = gpu_check.Budget(540.0, clock=lambda: now[0])
    assert budget.left() == 540.0
    now[0] += 140.0
    assert budget.left() == 400.0
    assert budget.elapsed() == 140.0
    assert budget.share(0.5, reserve_s=100.0) == 150.0
    now[0] += 1000.0
    assert budget.left() == 0.0
    assert budget.share(1.0, reserve_s=10.0) == 0.0
    episodes_for, epochs_for = gpu_check.episodes_for, gpu_check.epochs_for
    assert episodes_for(100.0, 60.0) == 6000
    assert episodes_for(1000.0, 60.0) == gpu_check.RECIPE_EPISODES  # never more than the recipe
    assert episodes_for(1.0, 10.0) == 200  # enough for a split
    assert episodes_for(0.0, 10.0) == 200
    assert epochs_for(30.0, 200.0) == 6
    assert epochs_for(1.0, 1e6) == gpu_check.PAPER_EPOCHS
    assert epochs_for(500.0, 200.0) == 1
