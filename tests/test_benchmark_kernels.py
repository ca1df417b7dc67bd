"""benchmarks/train.py's report of which kernels ran: the oneDNN verbose lines it reads."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "train.py"


@pytest.fixture(scope="module")
def bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_train", SCRIPT)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_onednn_convolutions_are_counted_per_precision(bench: ModuleType) -> None:
    conv = ("onednn_verbose,v1,primitive,exec,cpu,convolution,{impl},{kind},src:{dt}::blocked:"
            "acdb::f0 wei:{dt}:a:blocked:ABcd8b16a2b::f0 dst:{dt}::blocked:acdb::f0,"
            "attr-scratchpad:user,alg:convolution_direct,mb2_ic16oc16_ih200oh200kh3,1.25")
    stdout = "\n".join([
        "onednn_verbose,v1,info,oneDNN v3.7.1",
        f"{bench.KERNELS_MARK}fp32",
        conv.format(impl="brg_conv_fwd:avx512_core", kind="forward_training", dt="f32"),
        conv.format(impl="brg_conv_fwd:avx512_core", kind="forward_training", dt="f32"),
        "onednn_verbose,v1,primitive,create:cache_miss,cpu,convolution,brg_conv_fwd:avx512_core,"
        "forward_training,src:f32::blocked:acdb::f0,,,1.0",  # created, not run: not counted
        "onednn_verbose,v1,primitive,exec,cpu,reorder,jit:uni,undef,src:f32::blocked:a::f0,,,16,0.1",
        f"{bench.KERNELS_MARK}bf16",
        conv.format(impl="brg_conv_fwd:avx512_core_amx", kind="forward_training", dt="bf16"),
        conv.format(impl="jit_bf16:avx512_core", kind="backward_weights", dt="bf16"),
        '{"cpu": "x"}',
    ])
    assert bench.onednn_convolutions(stdout) == {
        "fp32": {"forward_training brg_conv_fwd:avx512_core src:f32": 2},
        "bf16": {"forward_training brg_conv_fwd:avx512_core_amx src:bf16": 1,
                 "backward_weights jit_bf16:avx512_core src:bf16": 1},
    }
