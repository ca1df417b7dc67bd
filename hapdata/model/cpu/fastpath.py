"""The CPU training path of MSFCN8: the same layer schedule, computed with less memory traffic.

:func:`forward` walks the model's layers (:mod:`hapdata.model.architecture`) as
:meth:`MSFCN8.forward_modules <hapdata.model.network.MSFCN8.forward_modules>` does, with the
same parameters, activations and poolings (tested equal to float rounding), but computes
the layers where oneDNN or PyTorch spend far more than their arithmetic needs on a small
CPU (profiles in BENCHMARKS.md, "Why the CPU training code looks as it does") its own way:

* a conv that reads the input grid (few channels: oneDNN's weight gradient is slow there)
  is a batched matrix product of the grid unfolded once per kernel size (:class:`GridConv`);
* an :class:`~hapdata.model.architecture.AppendInput` is never materialised: the conv after
  it is split into its part on the current channels (a oneDNN conv) plus its part on the
  grid, added in the same product (no concatenation, and no input gradient through the
  wider conv);
* a 1x1 conv is a matrix product over channels-last cells;
* upsampling writes each cell into its block and sums the blocks back in the backward
  (:class:`Upsample`).

:func:`~hapdata.model.cpu.switch.fast_path_applies` says when it runs: float32 CPU
training. Inference, ONNX export, CUDA and bf16 keep the standard modules.
"""

from __future__ import annotations

from typing import Any, Protocol

import torch
import torch.nn.functional as nnf
from torch import nn

from hapdata.model.architecture import AppendInput, AppendKept, Conv, Keep, Layer, Pool, Upsample

CL = torch.channels_last


class Network(Protocol):
    """What the training path needs of the model (:class:`~hapdata.model.network.MSFCN8`)."""

    @property
    def layers(self) -> tuple[Layer, ...]:
        """The layer schedule, in order."""
        ...

    def conv(self, layer: Conv) -> nn.Conv2d:
        """The module holding ``layer``'s parameters."""
        ...

    def conv_activation(self, layer: Conv, y: torch.Tensor) -> torch.Tensor:
        """``layer``'s activation on its fresh output ``y`` (may reuse its memory)."""
        ...

    def pool(self, y: torch.Tensor) -> torch.Tensor:
        """The model's pooling."""
        ...


def _cells(t: torch.Tensor) -> torch.Tensor:
    """A channels-last ``(N, C, H, W)`` tensor as its ``(N, H*W, C)`` matrix view."""
    n, c, h, w = t.shape
    return t.permute(0, 2, 3, 1).reshape(n, h * w, c)


class GridConv(torch.autograd.Function):
    """A 'same' conv of the unfolded input grid: ``unfolded^T @ weight^T (+ bias)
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


class BlockUpsample(torch.autograd.Function):
    """Nearest-neighbour upsampling by ``factor``, channels-last in and out."""

    @staticmethod
    def forward(ctx: Any, x: torch.Tensor, f: int) -> torch.Tensor:
        ctx.factor = f
        n, c, h, w = x.shape
        out = torch.empty((n, c, h * f, w * f), dtype=x.dtype, memory_format=CL)
        blocks = out.permute(0, 2, 3, 1).view(n, h, f, w, f, c)
        blocks.copy_(x.permute(0, 2, 3, 1)[:, :, None, :, None, :].expand(n, h, f, w, f, c))
        return out

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> tuple[torch.Tensor, None]:
        n, c, hf, wf = grad.shape
        f = ctx.factor
        g = grad.contiguous(memory_format=CL).permute(0, 2, 3, 1)
        summed = g.reshape(n, hf // f, f, wf // f, f, c).sum((2, 4))
        return summed.permute(0, 3, 1, 2), None


def grid_conv(cols: torch.Tensor, shape: tuple[int, int], weight: torch.Tensor,
              bias: torch.Tensor | None, addend: torch.Tensor | None = None) -> torch.Tensor:
    """:class:`GridConv` (typed)."""
    out: torch.Tensor = GridConv.apply(cols, shape, weight, bias, addend)  # type: ignore[no-untyped-call]
    return out


def upsample(x: torch.Tensor, factor: int) -> torch.Tensor:
    """:class:`BlockUpsample` (typed)."""
    out: torch.Tensor = BlockUpsample.apply(x, factor)  # type: ignore[no-untyped-call]
    return out


def pointwise(y: torch.Tensor, conv: nn.Conv2d) -> torch.Tensor:
    """A 1x1 conv of channels-last ``y`` as one matrix product over its cells."""
    n, _, h, w = y.shape
    co = conv.out_channels
    z = torch.matmul(_cells(y), conv.weight.reshape(co, -1).t())
    if conv.bias is not None:
        z = z + conv.bias
    return z.reshape(n, h, w, co).permute(0, 3, 1, 2)


def forward(net: Network, x: torch.Tensor) -> torch.Tensor:
    """The network's forward for a channels-last float32 CPU batch (see the module doc)."""
    shape = (x.shape[2], x.shape[3])
    unfolded: dict[int, torch.Tensor] = {}  # the grid per kernel size, shared by its convs

    def grid(kernel: int) -> torch.Tensor:
        if kernel not in unfolded:
            unfolded[kernel] = nnf.unfold(x, kernel, padding=kernel // 2)
        return unfolded[kernel]

    y = x
    append_input = False
    kept: dict[str, torch.Tensor] = {}
    for layer in net.layers:
        if isinstance(layer, Pool):
            y = net.pool(y)
        elif isinstance(layer, Upsample):
            y = upsample(y, layer.factor)
        elif isinstance(layer, Keep):
            kept[layer.name] = y
        elif isinstance(layer, AppendKept):  # the ladder's skips: few cells, a plain concat
            y = torch.cat([y, kept[layer.name]], dim=1).contiguous(memory_format=CL)
        elif isinstance(layer, AppendInput):
            append_input = True  # taken by the next conv: no concatenation
        else:
            conv = net.conv(layer)
            k = layer.kernel
            if y is x:  # the conv reads the grid alone
                y = grid_conv(grid(k), shape, conv.weight, conv.bias)
            elif append_input:  # the conv on the current channels, plus its grid part
                c = y.shape[1]
                own = conv.weight[:, :c].contiguous(memory_format=CL)
                y = nnf.conv2d(y, own, conv.bias, padding=k // 2)
                y = grid_conv(grid(k), shape, conv.weight[:, c:], None, y)
                append_input = False
            elif k == 1:
                y = pointwise(y, conv)
            else:
                y = conv(y)
            y = net.conv_activation(layer, y)
    return y
