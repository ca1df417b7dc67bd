"""ReLU followed by dropout, fused into one pass each way for CPU training.

PyTorch's CPU dropout draws its mask with ``bernoulli_`` from the Mersenne Twister and then
multiplies twice: on a 2-core CPU that costs more than the convolutions between the dropouts
(measured in BENCHMARKS.md, "Why the CPU training code looks as it does").
:class:`ReluDropout` instead

* makes 16 random bits per element inside the pass from a counter-based generator
  (splitmix64's finaliser of the element's index and a per-call seed; no mask array is
  written or read),
* applies ReLU, mask and scale in that one compiled pass, in place on the conv output
  (numba, vectorised, one thread), and
* keeps only that output for the backward pass: an element passes its gradient iff its output
  is positive, which is iff it was kept and its input was positive, so the backward is
  ReLU's own (``threshold_backward``) and a scale, and the fusion costs no memory beyond
  the activation.

float32 and bfloat16 (CPU autocast) tensors are handled; bf16 values are scaled in float32
and rounded to nearest-even, exactly as ``tensor.mul_`` rounds. The drop probability is
``round(p * 65536) / 65536`` (0.1 becomes 0.1000061) and the kept values are scaled by the
inverse keep probability, as in ``torch.nn.functional.dropout``. Each call's seed is one
draw from torch's default generator, so ``torch.manual_seed`` makes the masks
reproducible. Where the kernels do not apply (CUDA, other dtypes, no autograd: the decision
is :func:`~hapdata.model.cpu.switch.fused_dropout_applies`) and in eval mode the plain
PyTorch ops run instead.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
import numpy.typing as npt
import torch
import torch.nn.functional as nnf
from numba import types
from numba.extending import intrinsic

from hapdata.model.cpu.switch import fused_dropout_applies

_BITS = 65536
_SEED_HIGH = 2**62

Storage = npt.NDArray[np.float32] | npt.NDArray[np.uint16]


def drop_threshold(p: float) -> int:
    """Number of the 65,536 16-bit patterns that drop an element."""
    return round(p * _BITS)


def keep_scale(p: float) -> float:
    """Scale of the kept elements: the inverse of the effective keep probability."""
    return _BITS / (_BITS - drop_threshold(p))


# --- kernels ------------------------------------------------------------------------------

def _bitcast(to: Any) -> Any:
    """A numba intrinsic reinterpreting a 32-bit value's bits as ``to``."""
    frm = types.float32 if to is types.uint32 else types.uint32

    def typer(typingctx: Any, x: Any) -> Any:  # noqa: ARG001 (numba's signature)
        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:  # noqa: ARG001
            return builder.bitcast(args[0], context.get_value_type(to))
        return to(frm), codegen

    return intrinsic(typer)


_as_f32: Any = _bitcast(types.float32)
_as_u32: Any = _bitcast(types.uint32)


@numba.njit(inline="always", cache=True)
def _bf16_times(v: np.uint16, scale: np.float32) -> np.uint16:
    # bf16 -> f32 (exact), multiply, round to nearest even, back to bf16.
    u: np.uint32 = _as_u32(_as_f32(np.uint32(v) << np.uint32(16)) * scale)
    u = u + np.uint32(0x7FFF) + ((u >> np.uint32(16)) & np.uint32(1))
    return np.uint16(u >> np.uint32(16))


@numba.njit(inline="always", cache=True)
def _bf16_positive(v: np.uint16) -> bool:
    return ((v & np.uint16(0x8000)) == 0) & (v != 0)  # type: ignore[no-any-return]


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


@numba.njit(inline="always", cache=True)
def _mix64(z: np.uint64) -> np.uint64:
    # splitmix64's finaliser: a counter-based generator, so each element's bits come from
    # its index and the call's seed, with no random array to write and read back.
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@numba.njit(inline="always", cache=True)
def _keep_bits(j: int, seed: np.uint64) -> np.uint64:
    """64 random bits for elements ``4j .. 4j+3`` (16 each)."""
    return _mix64(np.uint64(j) * _GOLDEN + seed)


@numba.njit(inline="always", cache=True)
def _lane(h: np.uint64, lane: int) -> np.uint64:
    return (h >> np.uint64(16 * lane)) & np.uint64(0xFFFF)


@numba.njit(inline="always", cache=True)
def _f32_kept(v: np.float32, bits: np.uint64, below: np.uint64, scale: np.float32) -> np.float32:
    return v * scale if (v > 0) & (bits >= below) else np.float32(0)


@numba.njit(inline="always", cache=True)
def _bf16_kept(v: np.uint16, bits: np.uint64, below: np.uint64, scale: np.float32) -> np.uint16:
    return _bf16_times(v, scale) if _bf16_positive(v) & (bits >= below) else np.uint16(0)


@numba.njit(fastmath=True, cache=True)
def _forward_f32(x: npt.NDArray[np.float32], seed: np.uint64, below: np.uint64,
                 scale: np.float32) -> None:
    # In place: x = x * scale where x > 0 and the element's 16 bits >= below, else 0.
    quads = x.size // 4
    for j in range(quads):  # whole quads: no bounds test, so it vectorises
        h = _keep_bits(j, seed)
        for lane in range(4):
            x[4 * j + lane] = _f32_kept(x[4 * j + lane], _lane(h, lane), below, scale)
    h = _keep_bits(quads, seed)
    for i in range(4 * quads, x.size):
        x[i] = _f32_kept(x[i], _lane(h, i - 4 * quads), below, scale)


@numba.njit(fastmath=True, cache=True)
def _forward_bf16(x: npt.NDArray[np.uint16], seed: np.uint64, below: np.uint64,
                  scale: np.float32) -> None:
    quads = x.size // 4  # as _forward_f32, on bf16 bit patterns
    for j in range(quads):
        h = _keep_bits(j, seed)
        for lane in range(4):
            x[4 * j + lane] = _bf16_kept(x[4 * j + lane], _lane(h, lane), below, scale)
    h = _keep_bits(quads, seed)
    for i in range(4 * quads, x.size):
        x[i] = _bf16_kept(x[i], _lane(h, i - 4 * quads), below, scale)


# One thread: numba's worker threads and torch's OpenMP pool (still spinning after the
# convolution before) fight over the cores; a parallel kernel was slower than this serial
# one inside a training step (BENCHMARKS.md).
_KERNELS: dict[torch.dtype, Any] = {torch.float32: _forward_f32, torch.bfloat16: _forward_bf16}


# --- the autograd function ----------------------------------------------------------------

def _seed() -> np.uint64:
    """One draw from torch's default generator: ``torch.manual_seed`` fixes the masks."""
    return np.uint64(int(torch.randint(_SEED_HIGH, (1,)).item()))


def _storage(x: torch.Tensor) -> Storage:
    """The elements of a dense tensor in memory order, as a 1-D numpy view (no copy)."""
    flat = x.detach().as_strided((x.numel(),), (1,))
    if flat.dtype == torch.bfloat16:
        out16: npt.NDArray[np.uint16] = flat.view(torch.int16).numpy().view(np.uint16)
        return out16
    out: npt.NDArray[np.float32] = flat.numpy()
    return out


class ReluDropout(torch.autograd.Function):
    """``dropout(relu(x), p)`` in place on ``x`` (a dense float32 or bf16 CPU tensor)."""

    @staticmethod
    def forward(ctx: Any, x: torch.Tensor, p: float) -> torch.Tensor:
        scale = keep_scale(p)
        _KERNELS[x.dtype](_storage(x), _seed(), np.uint64(drop_threshold(p)),
                          np.float32(scale))
        torch.autograd.graph.increment_version(x)  # written through numpy
        ctx.mark_dirty(x)
        ctx.save_for_backward(x)
        ctx.scale = scale
        return x

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> tuple[torch.Tensor, None]:
        (y,) = ctx.saved_tensors
        # ReLU's own backward (an element passes iff its output is positive), then the
        # scale: two vectorised passes on torch's threads, in y's layout and dtype (bf16
        # rounds as mul_ does).
        out = torch.ops.aten.threshold_backward(grad.to(y.dtype), y, 0)
        return out.mul_(ctx.scale), None


def relu_dropout(x: torch.Tensor, p: float, training: bool) -> torch.Tensor:
    """``dropout(relu(x))``; may reuse ``x``'s memory (pass only a conv's fresh output)."""
    if not training or p == 0.0:
        return nnf.relu(x, inplace=True)
    if fused_dropout_applies(x):
        out: torch.Tensor = ReluDropout.apply(x, p)  # type: ignore[no-untyped-call]
        return out
    return nnf.dropout(nnf.relu(x, inplace=True), p, training=True)
