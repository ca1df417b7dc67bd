"""Device and precision resolution; on a machine with CUDA, a real AMP run of the same code."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from hapdata.errors import ConfigError
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.runtime import (
    CpuFeatures,
    bf16_warning,
    choose_cpu_precision,
    cpu_features_from,
    detect_cpu,
    read_cpuinfo,
    resolve_runtime,
)
from hapdata.train import TrainConfig, train
from hapdata.train.config import Precision

needs_cuda = pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")


def test_cpu_defaults_to_its_native_precision() -> None:
    rt = resolve_runtime("cpu")
    assert rt.precision == ("bf16" if detect_cpu().native_bf16 else "fp32")
    rt = resolve_runtime("cpu", "fp32")
    assert rt.device.type == "cpu"
    assert rt.amp_dtype is None
    assert not rt.grad_scaler
    assert rt.channels_last


# /proc/cpuinfo flags of real CPUs (abridged to what matters here, plus neighbours).
ICE_LAKE = ("fpu sse4_2 avx2 fma avx512f avx512dq avx512bw avx512vl avx512_vnni avx512_vbmi2 "
            "avx512_bitalg")  # AVX-512, VNNI, no bf16 units: this repository's machine
EPYC_ZEN2 = "fpu sse4_2 avx2 fma sha_ni"
COOPER_LAKE = "avx2 avx512f avx512bw avx512vl avx512_vnni avx512_bf16"
ZEN4 = "avx2 avx512f avx512bw avx512vl avx512_bf16 avx512_vnni"
SAPPHIRE_RAPIDS = "avx2 avx512f avx512bw avx512_bf16 avx512_fp16 amx_bf16 amx_tile amx_int8"


@pytest.mark.parametrize(("flags", "amx", "avx512_bf16"), [
    (ICE_LAKE, False, False), (EPYC_ZEN2, False, False), (COOPER_LAKE, False, True),
    (ZEN4, False, True), (SAPPHIRE_RAPIDS, True, True),
    ("amx_bf16", False, False),  # AMX-BF16 without the tiles is not usable
])
def test_bf16_units_from_cpu_flags(flags: str, amx: bool, avx512_bf16: bool) -> None:
    cpu = cpu_features_from(flags.split(), "AVX512")
    assert (cpu.amx_bf16, cpu.avx512_bf16) == (amx, avx512_bf16)
    assert cpu.native_bf16 == (amx or avx512_bf16)


@pytest.mark.parametrize(("flags", "requested", "chosen", "warns"), [
    (ICE_LAKE, "auto", "fp32", False),
    (ICE_LAKE, "bf16", "bf16", True),
    (ICE_LAKE, "fp32", "fp32", False),
    (EPYC_ZEN2, "bf16", "bf16", True),
    (COOPER_LAKE, "auto", "bf16", False),
    (SAPPHIRE_RAPIDS, "auto", "bf16", False),
    (SAPPHIRE_RAPIDS, "bf16", "bf16", False),
    (SAPPHIRE_RAPIDS, "fp32", "fp32", False),
])
def test_auto_picks_the_native_precision_and_emulated_bf16_warns(
        flags: str, requested: str, chosen: str, warns: bool) -> None:
    choice = choose_cpu_precision(requested, cpu_features_from(flags.split(), "AVX512"))
    assert choice.precision == chosen
    assert (choice.warning is not None) == warns


def test_the_warning_says_why_how_slow_and_what_instead() -> None:
    cpu = cpu_features_from(ICE_LAKE.split(), "AVX512", "Intel(R) Xeon(R) Processor @ 2.60GHz")
    text = bf16_warning(cpu)
    assert "\n" not in text
    assert text.startswith("--precision bf16: Intel(R) Xeon(R) Processor @ 2.60GHz has no bf16 "
                           "units (neither AMX-BF16 nor AVX512-BF16; torch runs AVX512 kernels)")
    assert "slower than fp32" in text
    assert "--precision fp32 (or auto)" in text


def test_resolve_runtime_logs_the_warning_once(caplog: pytest.LogCaptureFixture) -> None:
    slow = cpu_features_from(EPYC_ZEN2.split(), "AVX2", "AMD EPYC 7B12")
    fast = cpu_features_from(SAPPHIRE_RAPIDS.split(), "AVX512", "Intel Xeon Platinum 8480")
    with caplog.at_level("WARNING", logger="hapdata.model.runtime"):
        assert resolve_runtime("cpu", "bf16", cpu=slow).amp_dtype == torch.bfloat16
        assert resolve_runtime("cpu", "bf16", cpu=slow, warn=False).precision == "bf16"
        assert resolve_runtime("cpu", "bf16", cpu=fast).precision == "bf16"
        assert resolve_runtime("cpu", "auto", cpu=fast).precision == "bf16"
        assert resolve_runtime("cpu", "auto", cpu=slow).precision == "fp32"
    assert [r.getMessage() for r in caplog.records] == [bf16_warning(slow)]
    assert "AMD EPYC 7B12 has no bf16 units" in caplog.records[0].getMessage()


def test_this_machines_cpu_is_read(tmp_path: Path) -> None:
    flags, model = read_cpuinfo()
    cpu = detect_cpu()
    assert cpu.capability == torch.backends.cpu.get_cpu_capability()
    if flags:  # Linux: the flags name what torch probes
        assert cpu.avx512_bf16 == ("avx512_bf16" in flags)
        assert cpu.model == model
    fake = tmp_path / "cpuinfo"
    fake.write_text("processor\t: 0\nmodel name\t: Some  CPU\nflags\t\t: avx2 amx_tile amx_bf16\n"
                    "\nprocessor\t: 1\nflags\t\t: other\n")
    assert read_cpuinfo(fake) == (frozenset({"avx2", "amx_tile", "amx_bf16"}), "Some CPU")
    assert read_cpuinfo(tmp_path / "absent") == (frozenset(), "")


def test_cpu_description_names_the_units() -> None:
    cpu = CpuFeatures("X", "AVX512", amx_bf16=True, avx512_bf16=True)
    assert cpu.describe() == "X (AVX512 kernels; bf16 units: AMX-BF16, AVX512-BF16)"


def test_bf16_on_cpu_is_autocast_without_a_scaler() -> None:
    rt = resolve_runtime("cpu", "bf16", warn=False)
    assert rt.amp_dtype == torch.bfloat16
    assert not rt.grad_scaler
    with rt.autocast():
        assert torch.is_autocast_enabled("cpu")


@pytest.mark.parametrize(("device", "precision", "message"), [
    ("cpu", "fp16", "fp16 needs a CUDA device"),
    ("tpu", "auto", "--device: expected auto, cpu or cuda"),
    ("cpu", "fp8", "--precision: expected"),
])
def test_impossible_settings_are_config_errors(device: str, precision: str, message: str
                                               ) -> None:
    with pytest.raises(ConfigError, match=message):
        resolve_runtime(device, precision)


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
def test_cuda_without_a_gpu_says_so() -> None:
    with pytest.raises(ConfigError, match="no CUDA device"):
        resolve_runtime("cuda")
    assert resolve_runtime("auto").device.type == "cpu"


@needs_cuda
@pytest.mark.parametrize("precision", ["auto", "fp16"])
def test_cuda_amp_training_run(tiny_dataset: Path, tmp_path: Path, precision: Precision
                               ) -> None:
    # The GPU check of `hapdata train --device cuda`: AMP (bf16, or fp16 with the gradient
    # scaler), channels-last, checkpoints loadable on CPU.
    cfg = TrainConfig.build(dataset_dir=str(tiny_dataset), split="tiny",
                            run_dir=str(tmp_path / "r"), epochs=2, batch_size=4, seed=1,
                            device="cuda", precision=precision)
    out = train(cfg, progress="never")
    losses = [r["train_loss"] for r in out.history]
    assert all(torch.isfinite(torch.tensor(losses)))
    assert losses[-1] < losses[0]
    assert load_checkpoint(out.run_dir, "last").epoch == 2


@pytest.mark.skipif(detect_cpu().native_bf16, reason="this CPU has bf16 units: no warning")
def test_train_bf16_on_this_cpu_warns_on_stderr_in_one_line(
        tiny_dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from hapdata.cli.main import main

    assert main(["train", str(tiny_dataset), "--split", "tiny", "-o", str(tmp_path / "r"),
                 "--epochs", "1", "--batch-size", "4", "--precision", "bf16",
                 "--no-progress"]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "bf16" in line]
    assert len(err) == 1
    assert bf16_warning(detect_cpu()) in err[0]
