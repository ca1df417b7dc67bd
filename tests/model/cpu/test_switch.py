"""The one switch: where the CPU speed code applies, and that ``disabled()`` turns it all off."""

from __future__ import annotations

import torch
import torch.nn.functional as nnf

from hapdata.model.config import ModelConfig
from hapdata.model.cpu import fastpath, switch
from hapdata.model.network import build_model, set_memory_format

CL = torch.channels_last


def test_fast_path_for_cpu_fp32_training_only() -> None:
    x = torch.rand(1, 1, 16, 16)
    assert switch.fast_path_applies(x.contiguous(memory_format=CL))
    assert not switch.fast_path_applies(x.expand(1, 2, 16, 16).contiguous())  # NCHW
    with torch.no_grad():
        assert not switch.fast_path_applies(x)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        assert not switch.fast_path_applies(x)
    assert not switch.fast_path_applies(x.double())


def test_fused_dropout_for_dense_cpu_outputs_with_a_gradient() -> None:
    w = torch.rand(4, 1, 3, 3, requires_grad=True)
    y = nnf.conv2d(torch.rand(2, 1, 8, 8), w, padding=1)
    assert switch.fused_dropout_applies(y)
    assert switch.fused_dropout_applies(y.to(torch.bfloat16))
    assert not switch.fused_dropout_applies(y.detach())  # no autograd
    assert not switch.fused_dropout_applies(y.double())
    assert not switch.fused_dropout_applies(y[:, 1:])  # not dense from its start


def test_disabled_turns_everything_off_in_its_block_only() -> None:
    x = torch.rand(1, 1, 16, 16).contiguous(memory_format=CL)
    y = nnf.conv2d(x, torch.rand(4, 1, 3, 3, requires_grad=True), padding=1)
    with switch.disabled():
        assert not switch.enabled()
        assert not switch.fast_path_applies(x)
        assert not switch.fused_dropout_applies(y)
        assert not switch.configure_process(torch.device("cpu"))
    assert switch.enabled()
    assert switch.fast_path_applies(x)
    assert not switch.configure_process(torch.device("cuda"))


def test_forward_dispatches_on_the_switch() -> None:
    torch.manual_seed(0)
    model = set_memory_format(build_model(ModelConfig(head="sigmoid", dropout=0.0))).train()
    x = torch.rand(2, 1, 32, 32).contiguous(memory_format=CL)
    fast, modules = fastpath.forward(model, x), model.forward_modules(x)
    assert not torch.equal(fast, modules)  # the same function, rounded differently
    assert torch.equal(model(x), fast)
    with switch.disabled():
        assert torch.equal(model(x), modules)
