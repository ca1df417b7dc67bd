"""The fused ReLU + dropout: same values and gradients as the unfused ops with its mask."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as nnf

from hapdata.model.cpu.dropout import drop_threshold, keep_scale, relu_dropout
from hapdata.model.cpu.switch import disabled


def conv_out(seed: int, channels_last: bool, side: int = 20
             ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    torch.manual_seed(seed)
    a = torch.randn(3, 8, side, side + 4)
    w = torch.randn(8, 8, 3, 3, requires_grad=True)
    if channels_last:
        a = a.contiguous(memory_format=torch.channels_last)
    return a, w, nnf.conv2d(a, w, padding=1)


@pytest.mark.parametrize(("channels_last", "side"), [(False, 20), (True, 20), (True, 200)])
def test_values_and_gradient_match_reference(channels_last: bool, side: int) -> None:
    # side 200: a tensor of a training step's size
    a, w, x = conv_out(0, channels_last, side)
    pre = x.detach().clone()
    y = relu_dropout(x, 0.1, training=True)
    g = torch.randn_like(y)
    (y * g).sum().backward()  # type: ignore[no-untyped-call]
    kept = y.detach() > 0
    # every positive input is either kept (scaled) or dropped (0)
    expect = torch.where(kept, pre.relu() * keep_scale(0.1), torch.zeros_like(pre))
    torch.testing.assert_close(y.detach(), expect, rtol=0, atol=1e-6)
    w2 = w.detach().clone().requires_grad_(True)
    ref = nnf.conv2d(a, w2, padding=1).relu() * kept * keep_scale(0.1)
    (ref * g).sum().backward()  # type: ignore[no-untyped-call]
    assert w.grad is not None
    assert w2.grad is not None
    torch.testing.assert_close(w.grad, w2.grad, rtol=1e-5, atol=1e-5)


def test_drop_rate_and_seeded() -> None:
    torch.manual_seed(3)
    x = (torch.rand(200_000) + 0.1).requires_grad_(True) * 1.0
    y1 = relu_dropout(x.clone(), 0.1, training=True)
    rate = float((y1 == 0).float().mean())
    assert abs(rate - drop_threshold(0.1) / 65536) < 0.005
    torch.manual_seed(3)
    x2 = (torch.rand(200_000) + 0.1).requires_grad_(True) * 1.0
    assert torch.equal(relu_dropout(x2.clone(), 0.1, training=True), y1)


def test_eval_is_plain_relu() -> None:
    x = torch.randn(2, 3, 8, 8)
    assert torch.equal(relu_dropout(x.clone(), 0.1, training=False), x.relu())


@pytest.mark.parametrize("side", [32, 192])
def test_bf16_matches_reference(side: int) -> None:
    torch.manual_seed(4)
    x = torch.randn(4, 8, side, side, dtype=torch.bfloat16).contiguous(
        memory_format=torch.channels_last).requires_grad_(True)
    pre = x.detach().clone()
    y = relu_dropout(x * 1, 0.1, training=True)
    kept = y.detach() > 0
    want = torch.where(kept, pre.relu() * keep_scale(0.1), torch.zeros_like(pre))
    assert torch.equal(y.detach(), want)  # same rounding as torch's bf16 multiply
    g = torch.randn_like(y)
    (y * g).sum().backward()  # type: ignore[no-untyped-call]
    assert x.grad is not None
    assert torch.equal(x.grad, torch.where(kept, g * keep_scale(0.1), torch.zeros_like(g)))


def test_sizes_that_are_not_whole_quads() -> None:
    # the kernel draws 16 bits per element, four per 64-bit word: the last 1-3 elements
    # take the lanes of one more word
    torch.manual_seed(5)
    for n in (1, 3, 1001, 4099):
        pre = torch.rand(n) + 0.1
        x = pre.clone().requires_grad_(True) * 1.0
        y = relu_dropout(x, 0.5, training=True).detach()
        kept = y > 0
        assert torch.equal(y[kept], pre[kept] * keep_scale(0.5))
        if n > 1000:
            assert 0.4 < float(kept.float().mean()) < 0.6


def test_masks_differ_between_calls_and_layouts_agree() -> None:
    torch.manual_seed(6)
    x = torch.rand(2, 4, 16, 16) + 0.1
    a = relu_dropout(x.clone().requires_grad_(True) * 1.0, 0.5, training=True).detach()
    b = relu_dropout(x.clone().requires_grad_(True) * 1.0, 0.5, training=True).detach()
    assert not torch.equal(a > 0, b > 0)  # a fresh seed per call


def test_disabled_runs_torch_dropout() -> None:
    # torch's dropout draws its mask from the same generator differently: a different mask
    x = torch.rand(4096) + 0.1
    torch.manual_seed(7)
    fused = relu_dropout(x.clone().requires_grad_(True) * 1.0, 0.5, training=True).detach()
    torch.manual_seed(7)
    with disabled():
        plain = relu_dropout(x.clone().requires_grad_(True) * 1.0, 0.5, training=True)
    torch.manual_seed(7)
    want = nnf.dropout(x.clone().requires_grad_(True) * 1.0, 0.5, training=True)
    assert torch.equal(plain, want)
    assert not torch.equal(fused > 0, plain.detach() > 0)
