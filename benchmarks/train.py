"""Benchmark: training and inference speed of the FCN on CPU, against a measured roofline.

What is measured (200 x 200 grids, fp32 unless named):

* FLOPs, analytically: conv MACs from :func:`hapdata.train.conv_macs` (737.1 M for the
  paper's net), 2 FLOPs per MAC; a training step costs forward + input gradients + weight
  gradients = 3x the forward, less the first conv's input gradient (the grid needs none).
* The roofline: the dense conv throughput of this machine, timed in the same run: a large
  ``torch.nn.functional.conv2d`` forward (batch 10, 3x3, 200 x 200, channels-last) at 32 and
  64 channels; the better of the two is the roofline (and the 64-channel conv in bf16 is the
  bf16 option's roofline).
* Two ceilings, to read the fraction against: the roofline conv's own training cost
  (forward + input gradient + weight gradient), and the net's convolutions alone, each
  timed on its own with oneDNN (forward, the input gradient where training needs one, the
  weight gradient): what a training step would cost if nothing but its convs took time.
* Training samples/s at batch 10 (Adam, MSE, dropout on; median of timed steps after warm-up)
  for: plain PyTorch NCHW, plain PyTorch channels-last (both with hapdata's CPU speed code
  switched off, :func:`hapdata.model.cpu.disabled`), the modules with hapdata's fused
  ReLU+dropout and allocator setting, and hapdata's default (that plus the CPU training path,
  :mod:`hapdata.model.cpu.fastpath`), plus bf16 autocast (AMX) as an option; each variant in
  a fresh process (the allocator setting is process-wide) with its peak RSS. The fraction of
  the roofline is training FLOP/s over roofline FLOP/s.
* Inference ms per grid at batch 1: eager NCHW, eager channels-last, TorchScript
  freeze + optimize_for_inference, bf16 autocast, and ``load_model(...).predict(grid)``
  (hapdata's default: encoding included).
* The data path: building the grid store from episode MCAPs, and one epoch of batches
  fetched and encoded from it (ms per batch), with the RSS growth over that epoch.
* Which kernels ran: the CPU's bf16 units and the instruction set torch dispatches to
  (:func:`hapdata.model.runtime.detect_cpu`), the precision ``--precision auto`` picks here,
  and for one training step in fp32 and in bf16 autocast the dtype of every convolution's
  output (seen at the dispatcher, so what autocast really ran) and oneDNN's implementation of
  each convolution (its verbose log: ``avx512_core_amx`` / ``avx512_core_bf16`` are bf16
  units, ``jit_bf16:avx512_core`` is bf16 emulated with AVX-512).

The machine's 2 cores are shared: the load average is printed before and after; run it when
``uptime`` shows a load well below 1.

    python benchmarks/train.py            # everything (~2 min)
    python benchmarks/train.py --quick    # fewer steps and repeats
    python benchmarks/train.py --threads 1   # one thread (a busy machine)
"""

from __future__ import annotations

import sys

# Run as a script, this folder is sys.path[0], and its inspect.py (the inspect stage's
# benchmark) would shadow the standard library's inspect for numpy and torch.
if sys.path and sys.path[0] == __file__.rsplit("/", 1)[0]:
    sys.path.pop(0)

import argparse
import functools
import json
import os
import resource
import statistics
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as nnf

from hapdata.model import cpu
from hapdata.model.architecture import Conv, Pool, Upsample, conv_macs, msfcn8_layers
from hapdata.model.config import ModelConfig
from hapdata.model.network import build_model, set_memory_format

BATCH = 10
SIDE = 200


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def current_rss_mb() -> float:
    with Path("/proc/self/statm").open() as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def timed(fn: Callable[[], object], repeats: int, warmup: int = 2) -> list[float]:
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def training_flops(cfg: ModelConfig | None = None) -> float:
    cfg = cfg or ModelConfig()
    forward = 2 * conv_macs(cfg, SIDE, SIDE)
    first = 2 * SIDE * SIDE * 9 * cfg.in_channels * cfg.coarse_width
    return float(3 * forward - first)


# --- one variant per process ----------------------------------------------------------------

def roofline(repeats: int) -> dict[str, Any]:
    cpu.keep_freed_memory()  # time the convolution, not page faults on its output
    out: dict[str, Any] = {}
    for ch in (32, 64):
        x = torch.randn(BATCH, ch, SIDE, SIDE).contiguous(memory_format=torch.channels_last)
        w = torch.randn(ch, ch, 3, 3).contiguous(memory_format=torch.channels_last)
        def conv(x: torch.Tensor = x, w: torch.Tensor = w) -> torch.Tensor:
            return nnf.conv2d(x, w, padding=1)

        with torch.inference_mode():
            t = min(timed(conv, repeats))
        out[f"conv{ch}_gflops"] = 2 * BATCH * SIDE * SIDE * 9 * ch * ch / t / 1e9
    # The bf16 option's own roofline: the 64-channel conv in bf16 (AMX where the CPU has it).
    x = torch.randn(BATCH, 64, SIDE, SIDE, dtype=torch.bfloat16).contiguous(
        memory_format=torch.channels_last)
    w = torch.randn(64, 64, 3, 3, dtype=torch.bfloat16).contiguous(
        memory_format=torch.channels_last)
    with torch.inference_mode():
        t = min(timed(functools.partial(nnf.conv2d, x, w, padding=1), repeats))
    bf16_gflops = 2 * BATCH * SIDE * SIDE * 9 * 64 * 64 / t / 1e9
    return {"fp32": out, "bf16_gflops": bf16_gflops}


def train_variant(name: str, steps: int) -> dict[str, Any]:
    if name.startswith("plain"):  # plain PyTorch: the modules, relu then torch's dropout
        with cpu.disabled():
            return train_steps(name, steps)
    cpu.configure_process(torch.device("cpu"))
    return train_steps(name, steps)


def train_steps(name: str, steps: int) -> dict[str, Any]:
    torch.manual_seed(0)
    config = ModelConfig(architecture="ladder" if name == "ladder" else "msfcn8")
    model = build_model(config)
    if name == "modules":  # not the CPU training path
        model.forward = model.forward_modules  # type: ignore[method-assign]
    cl = name != "plain_nchw"
    x = (torch.rand(BATCH, 1, SIDE, SIDE) * 0.75).round(decimals=2)
    y = (torch.rand(BATCH, 1, SIDE, SIDE) > 0.97).float()
    if cl:
        set_memory_format(model)
        x = x.contiguous(memory_format=torch.channels_last)
        y = y.contiguous(memory_format=torch.channels_last)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    model.train()

    def step() -> None:
        opt.zero_grad(set_to_none=True)
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=name == "bf16"):
            out = model(x)
        loss = nnf.mse_loss(out.float(), y)
        loss.backward()  # type: ignore[no-untyped-call]
        opt.step()

    times = timed(step, steps)
    sps = BATCH / statistics.median(times)
    return {"samples_per_s": sps, "best_samples_per_s": BATCH / min(times),
            "gflops": sps * training_flops(config) / 1e9, "peak_rss_mb": peak_rss_mb()}


def net_convs() -> list[tuple[int, int, int, int, bool]]:
    """``(c_in, c_out, kernel, side, needs input gradient)`` of every conv of the paper's net."""
    out = []
    side = SIDE
    for i, layer in enumerate(msfcn8_layers(ModelConfig())):
        if isinstance(layer, Conv):  # the first reads the grid, which needs no gradient
            out.append((layer.in_channels, layer.out_channels, layer.kernel, side, i > 0))
        elif isinstance(layer, Pool):
            side //= 2
        elif isinstance(layer, Upsample):
            side *= layer.factor
    return out


def conv_backward(gy: torch.Tensor, x: torch.Tensor, w: torch.Tensor, mask: list[bool]
                  ) -> object:
    """The gradients of a stride-1 'same' conv that ``mask`` asks for (input, weight, bias)."""
    k = w.shape[-1]
    return torch.ops.aten.convolution_backward(
        gy, x, w, [w.shape[0]], [1, 1], [k // 2, k // 2], [1, 1], False, [0, 0], 1, mask)


def convs_alone(repeats: int) -> dict[str, Any]:
    """The net's convolutions alone, each timed on its own (oneDNN, channels-last): forward,
    input gradient (where training needs one) and weight + bias gradient. Their sum is what
    a training step costs if everything else were free: the ceiling for the fraction."""
    cpu.keep_freed_memory()
    cl = torch.channels_last
    rows: list[dict[str, Any]] = []
    total_s = 0.0
    for c_in, c_out, k, side, needs_input_grad in net_convs():
        x = torch.randn(BATCH, c_in, side, side).contiguous(memory_format=cl)
        w = torch.randn(c_out, c_in, k, k).contiguous(memory_format=cl)
        b = torch.randn(c_out)
        gy = torch.randn(BATCH, c_out, side, side).contiguous(memory_format=cl)
        with torch.inference_mode():
            t_f = min(timed(functools.partial(nnf.conv2d, x, w, b, padding=k // 2), repeats))
        t_i = min(timed(functools.partial(conv_backward, gy, x, w, [True, False, False]),
                        repeats)) if needs_input_grad else 0.0
        t_w = min(timed(functools.partial(conv_backward, gy, x, w, [False, True, True]),
                        repeats))
        macs = BATCH * side * side * k * k * c_in * c_out
        total_s += t_f + t_i + t_w
        rows.append({"conv": f"{c_in}->{c_out} {k}x{k} @{side}", "gflop": 2 * macs / 1e9,
                     "fwd_ms": t_f * 1e3, "input_grad_ms": t_i * 1e3, "weight_grad_ms": t_w * 1e3})
    sps = BATCH / total_s
    return {"rows": rows, "samples_per_s": sps, "gflops": sps * training_flops() / 1e9}


def dense_training(repeats: int) -> dict[str, Any]:
    """The roofline conv's own training cost: forward + input gradient + weight gradient of
    the 64-channel conv; FLOP/s over the three (3x the forward's FLOPs)."""
    cpu.keep_freed_memory()
    cl = torch.channels_last
    ch = 64
    x = torch.randn(BATCH, ch, SIDE, SIDE).contiguous(memory_format=cl)
    w = torch.randn(ch, ch, 3, 3).contiguous(memory_format=cl)
    gy = torch.randn(BATCH, ch, SIDE, SIDE).contiguous(memory_format=cl)
    with torch.inference_mode():
        t_f = min(timed(lambda: nnf.conv2d(x, w, padding=1), repeats))
    t_b = min(timed(functools.partial(conv_backward, gy, x, w, [True, True, False]), repeats))
    flop = 2 * BATCH * SIDE * SIDE * 9 * ch * ch
    return {"forward_gflops": flop / t_f / 1e9, "backward_gflops": 2 * flop / t_b / 1e9,
            "training_gflops": 3 * flop / (t_f + t_b) / 1e9}


def inference_variants(repeats: int) -> dict[str, Any]:
    import warnings

    from hapdata.model.predictor import Predictor

    torch.manual_seed(0)
    model = build_model().eval()
    grid = np.zeros((SIDE, SIDE), np.uint8)
    rng = np.random.default_rng(0)
    pts = rng.integers(0, SIDE, (400, 2))
    grid[pts[:, 0], pts[:, 1]] = 204
    grid[90:100, 140:150] = 63
    x = torch.from_numpy((grid / 255.0).astype(np.float32))[None, None]
    out: dict[str, Any] = {}
    with torch.inference_mode():
        out["eager_nchw_ms"] = statistics.median(timed(lambda: model(x), repeats)) * 1e3
        set_memory_format(model)
        xc = x.contiguous(memory_format=torch.channels_last)
        out["eager_cl_ms"] = statistics.median(timed(lambda: model(xc), repeats)) * 1e3
        with torch.autocast("cpu", dtype=torch.bfloat16):
            out["eager_cl_bf16_ms"] = statistics.median(timed(lambda: model(xc), repeats)) * 1e3
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traced = torch.jit.trace(model, xc)  # type: ignore[no-untyped-call]
        frozen = torch.jit.optimize_for_inference(torch.jit.freeze(traced))
        out["jit_freeze_ms"] = statistics.median(timed(lambda: frozen(xc), repeats)) * 1e3
    predictor = Predictor(build_model(), "five")
    out["predict_ms"] = statistics.median(timed(lambda: predictor.predict(grid), repeats)) * 1e3
    out["peak_rss_mb"] = peak_rss_mb()
    return out


def data_path(n: int) -> dict[str, Any]:
    from hapdata.dataset import index_dataset, load_index
    from hapdata.episode import Episode, EpisodeMetadata
    from hapdata.mcapio import write_episode
    from hapdata.model.encoding import GridEncoder
    from hapdata.train.data.dataset import GridDataset, batch_order
    from hapdata.train.data.store import open_store

    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for i in range(n):
            grid = np.zeros((SIDE, SIDE), np.uint8)
            pts = rng.integers(0, SIDE, (600, 2))
            grid[pts[:, 0], pts[:, 1]] = 204
            label = np.zeros_like(grid)
            label[99:102, 100:180] = 255
            write_episode(Episode(EpisodeMetadata(f"e{i:04d}", f"e{i}.png"), grid, label),
                          root / f"e{i:04d}.mcap")
        index_dataset(root, progress="never")
        table = load_index(root)
        files = dict(zip(table["episode_id"], table["file"], strict=True))
        t0 = time.perf_counter()
        store = open_store(root, files, progress="never")
        build_s = time.perf_counter() - t0
        ds = GridDataset(store, list(files), GridEncoder("five"))
        rss0 = current_rss_mb()
        t0 = time.perf_counter()
        batches = 0
        for idx in batch_order(len(ds), BATCH, 0):
            ds.batch(idx)
            batches += 1
        epoch_s = time.perf_counter() - t0
        rss1 = current_rss_mb()
        store.close()
    return {"episodes": n, "build_ms_per_episode": build_s / n * 1e3,
            "batch_ms": epoch_s / batches * 1e3, "rss_growth_mb": rss1 - rss0,
            "store_mb": n * 2 * SIDE * SIDE / 2**20}


KERNELS_MARK = "== kernels of "


def kernels() -> dict[str, Any]:
    """One training step (batch 2) in fp32 and in bf16 autocast, under oneDNN's verbose log
    (on stdout, after a marker line per precision, for the parent to read) and a dispatcher
    mode that records each convolution's output dtype."""
    from torch.utils._python_dispatch import TorchDispatchMode

    from hapdata.model.runtime import detect_cpu, resolve_runtime

    class ConvDtypes(TorchDispatchMode):  # type: ignore[no-untyped-call]
        def __init__(self) -> None:
            super().__init__()  # type: ignore[no-untyped-call]
            self.seen: dict[str, int] = {}

        def __torch_dispatch__(self, func: Any, types: Any, args: Any = (),
                               kwargs: Any = None) -> Any:
            out = func(*args, **(kwargs or {}))
            name = str(func.overloadpacket.__name__)
            if "conv" in name:
                first = out[0] if isinstance(out, tuple | list) else out
                if isinstance(first, torch.Tensor):
                    key = f"{name}:{str(first.dtype).removeprefix('torch.')}"
                    self.seen[key] = self.seen.get(key, 0) + 1
            return out

    cpu.configure_process(torch.device("cpu"))
    torch.manual_seed(0)
    model = build_model()
    set_memory_format(model)
    x = torch.rand(2, 1, SIDE, SIDE).contiguous(memory_format=torch.channels_last)
    out: dict[str, Any] = {"cpu": detect_cpu().describe(),
                           "auto": resolve_runtime("cpu", "auto", warn=False).precision}
    for precision in ("fp32", "bf16"):
        print(f"{KERNELS_MARK}{precision}", flush=True)
        mode = ConvDtypes()
        verbose = torch.backends.mkldnn.verbose(  # type: ignore[no-untyped-call]
            torch.backends.mkldnn.VERBOSE_ON)
        with verbose, mode:
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bf16"):
                y = model(x)
            y.float().mean().backward()
        out[precision] = {"conv_dtypes": mode.seen}
    return out


def onednn_convolutions(stdout: str) -> dict[str, dict[str, int]]:
    """``{precision: {"<pass> <implementation> src:<dtype>": count}}`` from the oneDNN
    verbose lines that follow each marker of :func:`kernels`."""
    out: dict[str, dict[str, int]] = {}
    current: dict[str, int] | None = None
    for line in stdout.splitlines():
        if line.startswith(KERNELS_MARK):
            current = out.setdefault(line.removeprefix(KERNELS_MARK).strip(), {})
            continue
        fields = line.split(",")
        if current is None or not line.startswith("onednn_verbose") or "exec" not in fields:
            continue
        at = fields.index("exec")
        if len(fields) < at + 6 or fields[at + 2] != "convolution":
            continue
        impl, kind = fields[at + 3], fields[at + 4]
        src = next((d.split(":")[1] for d in fields[at + 5].split() if d.startswith("src:")),
                   "?")
        key = f"{kind} {impl} src:{src}"
        current[key] = current.get(key, 0) + 1
    return out


def worker(task: str, quick: bool, threads: int) -> dict[str, Any]:
    if threads:
        import numba

        torch.set_num_threads(threads)
        numba.set_num_threads(threads)
    steps = 4 if quick else 10
    repeats = 10 if quick else 40
    if task == "roofline":
        return roofline(3 if quick else 6)
    if task == "convs":
        return convs_alone(3 if quick else 6)
    if task == "dense_training":
        return dense_training(3 if quick else 6)
    if task.startswith("train:"):
        return train_variant(task.split(":", 1)[1], steps)
    if task == "inference":
        return inference_variants(repeats)
    if task == "data":
        return data_path(200 if quick else 1000)
    if task == "kernels":
        return kernels()
    raise SystemExit(f"unknown task {task}")


def run_task(task: str, quick: bool, threads: int) -> dict[str, Any]:
    return run_task_output(task, quick, threads)[0]


def run_task_output(task: str, quick: bool, threads: int) -> tuple[dict[str, Any], str]:
    """A task's result (its last line of stdout) and its whole stdout."""
    cmd = [sys.executable, __file__, "--task", task, "--threads", str(threads)]
    cmd += ["--quick"] if quick else []
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    result: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    return result, done.stdout


def print_kernels(quick: bool, threads: int) -> None:
    result, stdout = run_task_output("kernels", quick, threads)
    print(f"\nkernels: {result['cpu']}; --precision auto picks {result['auto']} here")
    onednn = onednn_convolutions(stdout)
    for precision in ("fp32", "bf16"):
        dtypes = ", ".join(f"{k} x{v}" for k, v in sorted(result[precision]["conv_dtypes"].items()))
        print(f"  {precision} step: conv outputs {dtypes}")
        for key, count in sorted(onednn.get(precision, {}).items()):
            print(f"    oneDNN convolution {key} x{count}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--threads", type=int, default=0,
                        help="torch and numba threads (default: torch's, one per core)")
    parser.add_argument("--task", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.task:
        print(json.dumps(worker(args.task, args.quick, args.threads)))
        return
    load0 = os.getloadavg()
    threads = args.threads or torch.get_num_threads()
    print(f"load average before: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}; "
          f"{os.cpu_count()} CPUs, torch {torch.__version__}, {threads} threads")
    flops = training_flops()
    print(f"model: {conv_macs(ModelConfig()) / 1e6:.1f} M conv MACs forward per grid; "
          f"training {flops / 1e9:.2f} GFLOP per sample")
    print_kernels(args.quick, args.threads)
    roofs = run_task("roofline", args.quick, args.threads)
    roof = roofs["fp32"]
    peak = max(roof.values())
    peak_bf16 = roofs["bf16_gflops"]
    print(f"roofline (dense conv2d fwd, batch 10, 3x3, 200x200, channels-last): "
          f"32 ch {roof['conv32_gflops']:.0f} GFLOP/s, 64 ch {roof['conv64_gflops']:.0f} "
          f"GFLOP/s -> {peak:.0f}; bf16 64 ch {peak_bf16:.0f} GFLOP/s (the bf16 option's)")
    dense = run_task("dense_training", args.quick, args.threads)
    print(f"the same conv trained (fwd + input grad + weight grad): "
          f"{dense['training_gflops']:.0f} GFLOP/s ({dense['training_gflops'] / peak:.1%} of the "
          f"roofline; its backward alone {dense['backward_gflops']:.0f} GFLOP/s)")
    convs = run_task("convs", args.quick, args.threads)
    print("\nthe net's convs alone, each timed on its own (ms for a batch of 10)")
    for row in convs["rows"]:
        print(f"  {row['conv']:20s} {row['gflop']:5.2f} GFLOP  fwd {row['fwd_ms']:6.1f}  "
              f"input grad {row['input_grad_ms']:6.1f}  weight grad {row['weight_grad_ms']:6.1f}")
    print(f"  sum: {convs['samples_per_s']:.1f} samples/s = {convs['gflops']:.0f} GFLOP/s = "
          f"{convs['gflops'] / peak:.1%} of the roofline: the ceiling with everything else free")
    print("\ntraining, batch 10 (median samples/s; GFLOP/s; fraction of roofline; peak RSS)")
    trained: dict[str, float] = {}
    for name, label in (("plain_nchw", "plain PyTorch, NCHW"),
                        ("plain_cl", "plain PyTorch, channels-last"),
                        ("modules", "modules + fused dropout + allocator (cl)"),
                        ("default", "hapdata default (+ CPU training path)"),
                        ("bf16", "hapdata default, bf16 autocast (option; emulated "
                                 "without bf16 units)"),
                        ("ladder", "hapdata default, the ladder architecture")):
        r = run_task(f"train:{name}", args.quick, args.threads)
        trained[name] = r["samples_per_s"]
        share = f"{r['gflops'] / peak:6.1%}" if name != "bf16" else \
            f"{r['gflops'] / peak_bf16:6.1%} of the bf16 roofline"
        print(f"  {label:50s} {r['samples_per_s']:6.1f}/s  {r['gflops']:6.1f} GFLOP/s  "
              f"{share}  {r['peak_rss_mb']:.0f} MB")
    ladder_flops = training_flops(ModelConfig(architecture="ladder"))
    print(f"  the ladder's step takes {trained['default'] / trained['ladder']:.2f}x the time of "
          f"MSFCN8's (the hapdata default), for {ladder_flops / flops:.3f}x its FLOPs")
    inf = run_task("inference", args.quick, args.threads)
    print("\ninference, one 200x200 grid (median ms)")
    for key, label in (("eager_nchw_ms", "eager NCHW"), ("eager_cl_ms", "eager channels-last"),
                       ("jit_freeze_ms", "TorchScript freeze + optimize_for_inference"),
                       ("eager_cl_bf16_ms", "eager channels-last, bf16 autocast"),
                       ("predict_ms", "load_model().predict(grid) (default, with encoding)")):
        print(f"  {label:52s} {inf[key]:6.2f} ms")
    data = run_task("data", args.quick, args.threads)
    print(f"\ndata: store built at {data['build_ms_per_episode']:.2f} ms/episode "
          f"({data['episodes']} episodes, {data['store_mb']:.0f} MB); a batch of 10 fetched + "
          f"encoded in {data['batch_ms']:.2f} ms; RSS growth over an epoch "
          f"{data['rss_growth_mb']:.1f} MB")
    load1 = os.getloadavg()
    print(f"\nload average after: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")


if __name__ == "__main__":
    main()
