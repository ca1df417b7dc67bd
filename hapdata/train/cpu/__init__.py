"""hapdata.train.cpu: the code that makes training fast on a CPU, behind one switch.

* :mod:`~hapdata.train.cpu.fastpath` — MSFCN8's layer schedule computed with less memory
  traffic (grid convs as matrix products, no concatenation, 1x1 conv as a matmul, block
  upsampling), for float32 training steps;
* :mod:`~hapdata.train.cpu.dropout` — ReLU + dropout fused into one compiled pass, the mask
  bits made inside it;
* :mod:`~hapdata.train.cpu.allocator` — glibc keeps freed memory, so big activations do
  not page-fault.

Where each applies is decided in one place, :mod:`~hapdata.train.cpu.switch`, and
``with disabled():`` turns all of it off. Outputs and gradients equal the standard modules'
to float rounding; the model (:mod:`hapdata.train.model`) uses this package, never the
other way round.
"""

from hapdata.train.cpu.allocator import keep_freed_memory
from hapdata.train.cpu.dropout import relu_dropout
from hapdata.train.cpu.fastpath import forward as fast_forward
from hapdata.train.cpu.switch import (
    configure_process,
    disabled,
    enabled,
    fast_path_applies,
    fused_dropout_applies,
)

__all__ = [
    "configure_process",
    "disabled",
    "enabled",
    "fast_forward",
    "fast_path_applies",
    "fused_dropout_applies",
    "keep_freed_memory",
    "relu_dropout",
]
