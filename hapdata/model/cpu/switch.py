"""The one switch of the CPU speed code: every decision whether it runs is made here.

Three pieces make CPU training fast (:mod:`hapdata.model.cpu`): the training path for
float32 batches, the fused ReLU + dropout kernels, and the allocator setting. Each asks this
module whether it applies:

* :func:`fast_path_applies` — a float32, channels-last CPU batch with autograd on, outside
  autocast, ONNX export and tracing: the training step. Inference, export, CUDA and bf16 go
  through the modules as declared.
* :func:`fused_dropout_applies` — a dense float32 or bf16 CPU conv output that needs a
  gradient (fp32 and bf16-autocast training on CPU); elsewhere torch's own ops run.
* :func:`configure_process` — a run on the CPU keeps freed memory in the process.

All three answer False inside :func:`disabled` (plain PyTorch everywhere; what the
benchmark's plain variants time). Off is scoped to the context (a ``ContextVar``), not a
process-wide setting.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from contextvars import ContextVar

import torch

from hapdata.model.cpu.allocator import keep_freed_memory

FUSED_DROPOUT_DTYPES = (torch.float32, torch.bfloat16)
"""Dtypes the fused ReLU + dropout kernels are compiled for."""

_enabled: ContextVar[bool] = ContextVar("hapdata_cpu_speed_code", default=True)


def enabled() -> bool:
    """Whether the CPU speed code may run here (True unless inside :func:`disabled`)."""
    return _enabled.get()


@contextlib.contextmanager
def disabled() -> Iterator[None]:
    """Plain PyTorch inside the block: no training path, torch's dropout, no allocator
    setting."""
    token = _enabled.set(False)
    try:
        yield
    finally:
        _enabled.reset(token)


def fast_path_applies(x: torch.Tensor) -> bool:
    """Whether the model's forward on input ``x`` takes the CPU training path."""
    return (enabled() and x.device.type == "cpu" and x.dtype == torch.float32
            and torch.is_grad_enabled() and not torch.is_autocast_enabled("cpu")
            and x.is_contiguous(memory_format=torch.channels_last)
            and not torch.onnx.is_in_onnx_export()
            and not torch.jit.is_tracing())  # type: ignore[attr-defined,no-untyped-call]


def fused_dropout_applies(x: torch.Tensor) -> bool:
    """Whether ReLU + dropout on the conv output ``x`` (in training) runs fused."""
    dense = x.storage_offset() == 0 and (
        x.is_contiguous() or x.is_contiguous(memory_format=torch.channels_last))
    return (enabled() and x.device.type == "cpu" and x.dtype in FUSED_DROPOUT_DTYPES
            and dense and x.requires_grad)


def configure_process(device: torch.device) -> bool:
    """Process-wide settings for training on ``device``: on the CPU, the allocator keeps
    freed memory (:func:`~hapdata.model.cpu.allocator.keep_freed_memory`). True if applied."""
    if not enabled() or device.type != "cpu":
        return False
    return keep_freed_memory()
