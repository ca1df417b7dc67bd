"""Where and how a run computes: the device, mixed precision, memory format, threads.

``auto`` picks CUDA when torch sees a GPU. On a GPU, precision ``auto`` is bf16 autocast
where the GPU supports it, else fp16 autocast with a gradient scaler. On a CPU it is the
fastest precision the CPU runs natively: bf16 autocast on a CPU with bf16 units (Intel
AMX-BF16, AVX512-BF16), else fp32. ``bf16`` asked for on a CPU without them still runs (the
numerics are bf16's either way) but warns, once per run on stderr, why and how much slower
it is: torch then converts to and from bf16 around fp32 arithmetic, which trained 1.5-1.8x
slower than fp32 on this repository's Intel Ice Lake (AVX-512 without bf16 units;
BENCHMARKS.md) and more than 7x slower on an AMD EPYC without AVX-512 (issue 19). Weights
and the optimiser stay fp32 in every case; the loss is computed in fp32. docs/training.md,
"Precision".
"""

from __future__ import annotations

import contextlib
import functools
import logging
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import torch

from hapdata.errors import ConfigError

log = logging.getLogger(__name__)

CPUINFO = Path("/proc/cpuinfo")

#: How much slower bf16 autocast trains than fp32 on a CPU without bf16 units, as the
#: warning says it (measured: benchmarks/train.py on an Intel Ice Lake, issue 19 on an AMD
#: EPYC).
EMULATED_BF16_SLOWDOWN = ("1.5-1.8x slower than fp32 (measured on an Intel Ice Lake with AVX-512), "
                          "more than 7x on AVX2-only CPUs such as AMD EPYC Zen 2/3")


@dataclass(frozen=True)
class CpuFeatures:
    """What a CPU offers for bf16 arithmetic, and the kernels torch picks for it."""

    model: str
    """The CPU's model name ('' when unknown)."""
    capability: str
    """The vector instruction set torch's own kernels dispatch to
    (``torch.backends.cpu.get_cpu_capability()``: ``AVX512``, ``AVX2``, ``DEFAULT``...)."""
    amx_bf16: bool
    """Intel AMX tiles with bf16 matrix multiplies (Sapphire Rapids and later)."""
    avx512_bf16: bool
    """AVX512-BF16 dot products (Intel Cooper Lake, Sapphire Rapids; AMD Zen 4 and later)."""

    @property
    def native_bf16(self) -> bool:
        """Whether bf16 runs on bf16 units (else torch emulates it around fp32 arithmetic)."""
        return self.amx_bf16 or self.avx512_bf16

    def describe(self) -> str:
        """``"Intel Xeon ... (AVX512 kernels; bf16 units: none)"``."""
        units = [n for n, has in (("AMX-BF16", self.amx_bf16),
                                  ("AVX512-BF16", self.avx512_bf16)) if has]
        name = self.model or "this CPU"
        return f"{name} ({self.capability} kernels; bf16 units: {', '.join(units) or 'none'})"


def cpu_features_from(flags: Iterable[str], capability: str, model: str = "") -> CpuFeatures:
    """The features a set of CPU flags (``/proc/cpuinfo``'s names: ``amx_bf16``,
    ``amx_tile``, ``avx512_bf16``) describes; pure, so that any CPU can be fed to it."""
    have = {f.lower() for f in flags}
    return CpuFeatures(model=model, capability=capability,
                       amx_bf16={"amx_bf16", "amx_tile"} <= have,
                       avx512_bf16="avx512_bf16" in have)


def read_cpuinfo(path: Path = CPUINFO) -> tuple[frozenset[str], str]:
    """The first processor's flags and model name in a ``/proc/cpuinfo`` (empty where there
    is none: not Linux, or not readable)."""
    flags: frozenset[str] = frozenset()
    model = ""
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return flags, model
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key == "flags" and not flags:
            flags = frozenset(value.split())
        elif key == "model name" and not model:
            model = " ".join(value.split())
    return flags, model


@functools.cache
def detect_cpu() -> CpuFeatures:
    """This machine's CPU: ``/proc/cpuinfo``'s flags, and what torch itself finds (cpuid,
    which also knows whether the OS lets a process use AMX tiles), whichever says yes."""
    flags, model = read_cpuinfo()
    found = set(flags)
    probes = {"amx_tile": "_is_amx_tile_supported", "avx512_bf16": "_is_avx512_bf16_supported"}
    for flag, probe in probes.items():
        check = getattr(torch.cpu, probe, None)
        if check is not None and check():
            found.add(flag)
    if "amx_tile" in found and "amx_tile" not in flags:
        found.add("amx_bf16")  # torch's probe covers the tiles; every AMX CPU has AMX-BF16
    return cpu_features_from(found, torch.backends.cpu.get_cpu_capability(), model)


@dataclass(frozen=True)
class PrecisionChoice:
    """The CPU precision for a request, and the warning to give (None: none)."""

    precision: str
    warning: str | None = None


def choose_cpu_precision(requested: str, cpu: CpuFeatures) -> PrecisionChoice:
    """``auto``: bf16 on a CPU with bf16 units, else fp32; ``bf16`` on one without them: bf16
    with a warning; ``fp32``: fp32. Pure (the CPU is an argument)."""
    if requested == "auto":
        return PrecisionChoice("bf16" if cpu.native_bf16 else "fp32")
    if requested == "bf16" and not cpu.native_bf16:
        return PrecisionChoice("bf16", bf16_warning(cpu))
    return PrecisionChoice(requested)


def bf16_warning(cpu: CpuFeatures) -> str:
    """One line: why bf16 is slow on this CPU, how slow, and what to use instead."""
    return (f"--precision bf16: {cpu.model or 'this CPU'} has no bf16 units (neither AMX-BF16 "
            f"nor AVX512-BF16; torch runs {cpu.capability} kernels), so bf16 is emulated around "
            f"fp32 arithmetic: expect training {EMULATED_BF16_SLOWDOWN}; --precision fp32 (or "
            f"auto) is faster here")


@dataclass(frozen=True)
class Runtime:
    """The resolved device and precision of a run."""

    device: torch.device
    """Where the model and batches live."""
    amp_dtype: torch.dtype | None
    """Autocast dtype (bf16/fp16), None for plain fp32."""
    grad_scaler: bool
    """Whether fp16 gradients are scaled (a ``torch.amp.GradScaler``)."""
    channels_last: bool
    """NHWC memory format for the model and inputs."""

    @property
    def precision(self) -> str:
        """``fp32``, ``bf16`` or ``fp16``."""
        return {None: "fp32", torch.bfloat16: "bf16", torch.float16: "fp16"}[self.amp_dtype]

    @contextlib.contextmanager
    def autocast(self) -> Iterator[None]:
        """Autocast for the forward pass (a no-op in fp32)."""
        if self.amp_dtype is None:
            yield
            return
        with torch.autocast(self.device.type, dtype=self.amp_dtype):
            yield

    def describe(self) -> str:
        name = self.device.type
        if self.device.type == "cuda":
            name = f"cuda ({torch.cuda.get_device_name(self.device)})"
        return f"{name}, {self.precision}" + (", channels-last" if self.channels_last else "")


def set_threads(threads: int) -> None:
    """Use ``threads`` CPU threads for torch and for the fused dropout (numba); process-wide."""
    import numba

    torch.set_num_threads(threads)
    numba.set_num_threads(min(threads, int(getattr(numba.config, "NUMBA_NUM_THREADS", 1))))


def resolve_runtime(device: str = "auto", precision: str = "auto",
                    channels_last: bool = True, *, warn: bool = True,
                    cpu: CpuFeatures | None = None) -> Runtime:
    """The runtime for ``--device`` and ``--precision`` (``ConfigError`` if impossible).

    On a CPU, :func:`choose_cpu_precision` decides for ``cpu`` (default: this machine's,
    :func:`detect_cpu`), and its warning is logged unless ``warn`` is false.
    """
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise ConfigError("--device cuda: torch sees no CUDA device (a CPU-only build?)")
    if device not in ("cpu", "cuda"):
        raise ConfigError(f"--device: expected auto, cpu or cuda, got {device!r}")
    dev = torch.device(device)
    if device == "cpu" and precision in ("auto", "bf16"):
        choice = choose_cpu_precision(precision, cpu or detect_cpu())
        precision = choice.precision
        if choice.warning and warn:
            log.warning("%s", choice.warning)
    elif precision == "auto":
        precision = "bf16" if torch.cuda.is_bf16_supported() else "fp16"
    if precision == "fp16" and device == "cpu":
        raise ConfigError("--precision fp16 needs a CUDA device (use bf16 on CPU)")
    dtypes = {"fp32": None, "bf16": torch.bfloat16, "fp16": torch.float16}
    if precision not in dtypes:
        raise ConfigError(f"--precision: expected auto, fp32, bf16 or fp16, got {precision!r}")
    amp = dtypes[precision]
    return Runtime(dev, amp, amp is torch.float16, channels_last)
