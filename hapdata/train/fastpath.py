"""The CPU training path of MSFCN8: the same function, computed with less memory traffic.

Profiling a training step at batch 10 on this project's 2-core machine showed three places
where oneDNN or PyTorch spend far more than their arithmetic needs:

* convolutions of the 1-channel input grid (the first coarse conv and the input part of the
  first fine conv): oneDNN's weight gradient for one input channel ran at 8-14 GFLOP/s,
  and 17 input channels (16 coarse + the grid) halved its input-gradient speed;
* the 1x1 output conv (32 -> 1 channels): 47 ms for its backward alone;
* the x8 nearest upsampling's backward and the concatenation before the fine branch.

:func:`forward` computes the network exactly as :meth:`MSFCN8.forward` (tested to float
rounding), but

* unfolds the input grid once (``9 * C`` values per cell) and does both of its 3x3 convs
  as batched matrix products (:class:`GridConv`); the first fine conv is split into its
  coarse part (a 16-channel oneDNN conv) plus the grid part added in the same product, so
  there is no concatenation;
* does the 1x1 output conv as a matrix product over channels-last cells;
* upsamples by writing each coarse cell into its 8x8 block and sums the blocks back in the
  backward (:class:`Upsample`).

It applies on CPU, float32 (no autocast), channels-last, with autograd on: the training
step. Inference, ONNX export, CUDA and bf16 keep the standard modules.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import torch
import torch.nn.functional as nnf
from torch import nn

from hapdata.train.config import MODEL_DOWNSAMPLE

if TYPE_CHECKING:
    from hapdata.train.model import MSFCN8

CL = torch.channels_last


def applies(x: torch.Tensor) -> bool:
    """True where :func:`forward` should run for input ``x``."""
    return (x.device.type == "cpu" and x.dtype == torch.float32 and torch.is_grad_enabled()
            and not torch.is_autocast_enabled("cpu") and x.is_contiguous(memory_format=CL)
            and not torch.onnx.is_in_onnx_export()
            and not torch.jit.is_tracing())  # type: ignore[attr-defined,no-untyped-call]


def _cells(t: torch.Tensor) -> torch.Tensor:
    """A channels-last ``(N, C, H, W)`` tensor as its ``(N, H*W, C)`` matrix view."""
    n, c, h, w = t.shape
    return t.permute(0, 2, 3, 1).reshape(n, h * w, c)


class GridConv(torch.autograd.Function):
    """A 3x3 'same' conv of the unfolded input grid: ``unfolded^T @ weight^T (+ bias)
    (+ addend)``, channels-last out. The unfolded grid needs no gradient."""

    @staticmethod
    def forward(ctx: Any, cols: torch.Tensor, shape: tuple[int, int],  # noqa: PLR0917
                weight: torch.Tensor, bias: torch.Tensor | None, addend: torch.Tensor | None
                ) -> torch.Tensor:
        n, k, _ = cols.shape
        co = weight.shape[0]
        w_t = weight.reshape(co, k).t()
        if addend is not None:
            if addend.is_contiguous(memory_format=CL):
                # Accumulate into the addend (a fresh conv output) in place: no 51 MB copy.
                out = addend
                ctx.mark_dirty(out)
            else:  # _cells would be a copy, not a view
                out = addend.contiguous(memory_format=CL)
            _cells(out).baddbmm_(cols.transpose(1, 2), w_t.expand(n, k, co))
        else:
            out = torch.empty((n, co, *shape), dtype=cols.dtype, memory_format=CL)
            torch.matmul(cols.transpose(1, 2), w_t, out=_cells(out))
        if bias is not None:
            _cells(out).add_(bias)
        ctx.save_for_backward(cols)
        ctx.weight_shape = weight.shape
        ctx.flags = (bias is not None, addend is not None)
        return out

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> tuple[Any, ...]:
        (cols,) = ctx.saved_tensors
        has_bias, has_addend = ctx.flags
        g = _cells(grad.contiguous(memory_format=CL))
        grad_weight = torch.bmm(cols, g).sum(0).t().reshape(ctx.weight_shape)
        grad_bias = g.sum((0, 1)) if has_bias else None
        return None, None, grad_weight, grad_bias, (grad if has_addend else None)


class Upsample(torch.autograd.Function):
    """Nearest-neighbour upsampling by ``MODEL_DOWNSAMPLE``, channels-last in and out."""

    @staticmethod
    def forward(ctx: Any, x: torch.Tensor) -> torch.Tensor:  # noqa: ARG004 (autograd's signature)
        n, c, h, w = x.shape
        f = MODEL_DOWNSAMPLE
        out = torch.empty((n, c, h * f, w * f), dtype=x.dtype, memory_format=CL)
        blocks = out.permute(0, 2, 3, 1).view(n, h, f, w, f, c)
        blocks.copy_(x.permute(0, 2, 3, 1)[:, :, None, :, None, :].expand(n, h, f, w, f, c))
        return out

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> torch.Tensor:  # noqa: ARG004
        n, c, hf, wf = grad.shape
        f = MODEL_DOWNSAMPLE
        g = grad.contiguous(memory_format=CL).permute(0, 2, 3, 1)
        summed = g.reshape(n, hf // f, f, wf // f, f, c).sum((2, 4))
        return summed.permute(0, 3, 1, 2)


def grid_conv(cols: torch.Tensor, shape: tuple[int, int], weight: torch.Tensor,
              bias: torch.Tensor | None, addend: torch.Tensor | None = None) -> torch.Tensor:
    """:class:`GridConv` (typed)."""
    out: torch.Tensor = GridConv.apply(cols, shape, weight, bias, addend)  # type: ignore[no-untyped-call]
    return out


def upsample(x: torch.Tensor) -> torch.Tensor:
    """:class:`Upsample` (typed)."""
    out: torch.Tensor = Upsample.apply(x)  # type: ignore[no-untyped-call]
    return out


def forward(model: MSFCN8, x: torch.Tensor) -> torch.Tensor:
    """:meth:`MSFCN8.forward` for a channels-last float32 CPU batch (see the module doc)."""
    from hapdata.train.model import POOL_AFTER

    shape = (x.shape[2], x.shape[3])
    cols = nnf.unfold(x, 3, padding=1)  # (N, 9C, H*W), shared by both grid convs
    # 3x3, as the first fine conv (COARSE_KERNELS, FINE_KERNELS)
    first: nn.Conv2d = model.coarse[0]  # type: ignore[assignment]
    y = model._act(grid_conv(cols, shape, first.weight, first.bias))
    for i, conv in enumerate(model.coarse):
        if i > 0:
            y = model._act(conv(y))
        if i in POOL_AFTER:
            y = model._pool(y)
    y = upsample(y)
    fine: nn.Conv2d = model.fine[0]  # type: ignore[assignment]
    coarse_channels = y.shape[1]
    coarse_part = fine.weight[:, :coarse_channels].contiguous(memory_format=CL)
    y = nnf.conv2d(y, coarse_part, fine.bias, padding=1)
    y = model._act(grid_conv(cols, shape, fine.weight[:, coarse_channels:], None, y))
    for conv in model.fine[1:]:
        y = model._act(conv(y))
    out = model.out
    n, _, h, w = y.shape
    z = torch.matmul(_cells(y), out.weight.reshape(out.out_channels, -1).t())
    if out.bias is not None:
        z = z + out.bias
    z = z.reshape(n, h, w, out.out_channels).permute(0, 3, 1, 2)
    return nnf.relu(z) if model.config.head == "relu" else z
