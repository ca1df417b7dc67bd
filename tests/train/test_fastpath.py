"""The CPU training path computes MSFCN8's function: outputs and gradients match the modules."""

from __future__ import annotations

import dataclasses
from typing import Literal

import pytest
import torch
import torch.nn.functional as nnf

from hapdata.train import ModelConfig, build_model, fastpath
from hapdata.train.model import MSFCN8, set_memory_format

CL = torch.channels_last


def grads(model: MSFCN8, x: torch.Tensor, y: torch.Tensor, fast: bool
          ) -> tuple[torch.Tensor, list[torch.Tensor]]:
    out = fastpath.forward(model, x) if fast else model.forward_modules(x)
    loss = nnf.mse_loss(model.activate(out), y)
    return out.detach(), list(torch.autograd.grad(loss, list(model.parameters())))


@pytest.mark.parametrize(("channels", "head", "pool_origin"),
                         [(1, "relu", 0), (5, "sigmoid", -1), (2, "relu", -1)])
def test_same_outputs_and_gradients_as_the_modules(
        channels: int, head: Literal["relu", "sigmoid"], pool_origin: int) -> None:
    torch.manual_seed(0)
    cfg = ModelConfig(in_channels=channels, head=head, pool_origin=pool_origin, dropout=0.0)
    model = set_memory_format(build_model(cfg)).train()
    x = torch.rand(3, channels, 48, 64).contiguous(memory_format=CL)
    y = (torch.rand(3, 1, 48, 64) > 0.9).float()
    out_ref, g_ref = grads(model, x, y, fast=False)
    out, g = grads(model, x, y, fast=True)
    assert out.shape == out_ref.shape
    torch.testing.assert_close(out, out_ref, rtol=1e-4, atol=1e-6)
    for a, b in zip(g, g_ref, strict=True):
        assert a.shape == b.shape
        torch.testing.assert_close(a, b, rtol=1e-3, atol=1e-6)


def test_forward_uses_it_for_cpu_training_only() -> None:
    x = torch.rand(1, 1, 16, 16)
    assert fastpath.applies(x.contiguous(memory_format=CL))
    assert not fastpath.applies(x.expand(1, 2, 16, 16).contiguous())  # NCHW
    with torch.no_grad():
        assert not fastpath.applies(x)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        assert not fastpath.applies(x)
    assert not fastpath.applies(x.double())


def test_training_with_dropout_is_seeded() -> None:
    def run() -> torch.Tensor:
        torch.manual_seed(3)
        model = set_memory_format(build_model(dataclasses.replace(ModelConfig(), dropout=0.1)))
        opt = torch.optim.Adam(model.parameters(), lr=1e-3)
        x = torch.rand(2, 1, 32, 32).contiguous(memory_format=CL)
        for _ in range(2):
            opt.zero_grad()
            nnf.mse_loss(model(x), torch.zeros(2, 1, 32, 32)).backward()  # type: ignore[no-untyped-call]
            opt.step()
        return model.out.weight.detach().clone()
    assert torch.equal(run(), run())


def test_grid_conv_adds_to_an_nchw_addend() -> None:
    torch.manual_seed(1)
    x = torch.rand(2, 1, 8, 8)
    w = torch.randn(4, 1, 3, 3, requires_grad=True)
    addend = torch.randn(2, 4, 8, 8, requires_grad=True)
    base = addend * 1.0  # NCHW: not channels-last
    out = fastpath.grid_conv(nnf.unfold(x, 3, padding=1), (8, 8), w, None, base)
    torch.testing.assert_close(out, nnf.conv2d(x, w, padding=1) + addend)
    out.sum().backward()  # type: ignore[no-untyped-call]
    assert addend.grad is not None
    torch.testing.assert_close(addend.grad, torch.ones_like(addend))
