"""Keep freed tensor memory in the process (glibc), so big activations do not page-fault.

glibc serves every allocation above its mmap threshold (at most 32 MiB) with a fresh
``mmap`` and returns it to the kernel on free; a training step at batch 10 allocates dozens
of 25-50 MB activations, and touching each fresh page costs a page fault (what that cost a
step is measured in BENCHMARKS.md, "Why the CPU training code looks as it does").
:func:`keep_freed_memory` tells glibc (``mallopt``) to serve large blocks from the heap and
to keep up to 1 GiB of freed memory, so the next step reuses the same pages. The cost: the
process's RSS stays at its peak instead of shrinking between steps (the peak itself does not
change). A process-wide setting; training on the CPU applies it
(:func:`~hapdata.model.cpu.switch.configure_process`), other library callers opt in. No
effect (returns False) off glibc.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

_M_TRIM_THRESHOLD = -1
_M_TOP_PAD = -2
_M_MMAP_MAX = -4
_KEEP_BYTES = 1 << 30
_TOP_PAD_BYTES = 64 << 20

_applied: list[bool] = []


def keep_freed_memory() -> bool:
    """Apply the glibc settings above once per process; True if they are in effect."""
    if _applied:
        return _applied[0]
    ok = False
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
            mallopt = libc.mallopt
        except (OSError, AttributeError):
            mallopt = None
        if mallopt is not None:
            ok = bool(mallopt(_M_MMAP_MAX, 0)) and bool(mallopt(_M_TRIM_THRESHOLD, _KEEP_BYTES)) \
                and bool(mallopt(_M_TOP_PAD, _TOP_PAD_BYTES))
    _applied.append(ok)
    return ok
