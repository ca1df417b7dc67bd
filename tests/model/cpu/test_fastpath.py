"""The CPU training path computes MSFCN8's function: outputs and gradients match the modules."""

from __future__ import annotations

import dataclasses
from typing import Literal

import pytest
import torch
import torch.nn.functional as nnf

from hapdata.model.architecture import Conv
from hapdata.model.config import ModelConfig
from hapdata.model.cpu import fastpath
from hapdata.model.network import MSFCN8, build_model, set_memory_format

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


@pytest.mark.parametrize(("channels", "head", "pool_origin"),
                         [(1, "relu", 0), (5, "sigmoid", -1)])
def test_ladder_same_outputs_and_gradients_as_the_modules(
        channels: int, head: Literal["relu", "sigmoid"], pool_origin: int) -> None:
    # The ladder's skips through the training path. Its fine branch reads finer-valued
    # features than MSFCN8's blocks, and at float rounding (the split conv sums in another
    # order) a pre-activation that sits on its ReLU's kink can change side: measured, one
    # cell of fine.0 in 3 x 48 x 64 for seed 0, which moves a few gradient elements by
    # their own size. So each gradient is compared as a whole (relative Frobenius error;
    # 2e-3 measured with the flip, 1e-6 without), and the output cell by cell.
    torch.manual_seed(0)
    cfg = ModelConfig(in_channels=channels, head=head, pool_origin=pool_origin, dropout=0.0,
                      architecture="ladder")
    model = set_memory_format(build_model(cfg)).train()
    x = torch.rand(3, channels, 48, 64).contiguous(memory_format=CL)
    y = (torch.rand(3, 1, 48, 64) > 0.9).float()
    out_ref, g_ref = grads(model, x, y, fast=False)
    out, g = grads(model, x, y, fast=True)
    torch.testing.assert_close(out, out_ref, rtol=1e-4, atol=1e-6)
    for a, b in zip(g, g_ref, strict=True):
        assert a.shape == b.shape
        assert float((a - b).norm() / b.norm()) < 1e-2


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
        out = model.layers[-1]
        assert isinstance(out, Conv)
        return model.conv(out).weight.detach().clone()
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


def test_upsample_copies_blocks_and_sums_them_back() -> None:
    x = torch.rand(2, 3, 4, 5).contiguous(memory_format=CL).requires_grad_(True)
    out = fastpath.upsample(x, 4)
    torch.testing.assert_close(out, nnf.interpolate(x, scale_factor=4.0, mode="nearest"))
    g = torch.rand_like(out)
    out.backward(g)  # type: ignore[no-untyped-call]
    assert x.grad is not None
    torch.testing.assert_close(x.grad, nnf.avg_pool2d(g, 4) * 16)


def test_pointwise_is_a_1x1_conv() -> None:
    torch.manual_seed(2)
    conv = torch.nn.Conv2d(6, 2, 1)
    y = torch.rand(2, 6, 8, 8).contiguous(memory_format=CL)
    torch.testing.assert_close(fastpath.pointwise(y, conv), conv(y))
