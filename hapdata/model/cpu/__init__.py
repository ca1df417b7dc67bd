"""hapdata.model.cpu: the code that makes training fast on a CPU, behind one switch.

* :mod:`~hapdata.model.cpu.fastpath` — MSFCN8's layer schedule computed with less memory
  traffic (grid convs as matrix products, no concatenation, 1x1 conv as a matmul, block
  upsampling), for float32 training steps;
* :mod:`~hapdata.model.cpu.dropout` — ReLU + dropout fused into one compiled pass, the mask
  bits made inside it;
* :mod:`~hapdata.model.cpu.allocator` — glibc keeps freed memory, so big activations do
  not page-fault.

Where each applies is decided in one place, :mod:`~hapdata.model.cpu.switch`, and
``with disabled():`` turns all of it off. Outputs and gradients equal the standard modules'
to float rounding; the model (:mod:`hapdata.model.network`) uses this package, never the
other way round.
"""

from hapdata.model.cpu.allocator import keep_freed_memory
from hapdata.model.cpu.dropout import relu_dropout
from hapdata.model.cpu.fastpath import forward as fast_forward
from hapdata.model.cpu.switch import (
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
