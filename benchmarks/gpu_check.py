"""The GPU check: on a machine with a CUDA GPU, hapdata's training and inference speed
against the GPU's own measured dense-conv roofline, end to end on the paper's synthetic
recipe, in under 10 minutes.

    python benchmarks/gpu_check.py                  # everything, within --budget-s 540
    python benchmarks/gpu_check.py --out gpu.json   # the report as JSON too
    python benchmarks/gpu_check.py --budget-s 240   # a shorter run (fewer episodes, epochs)

Where torch sees no CUDA GPU (or torch is not installed and no NVIDIA driver is there) it
says so and exits 0: nothing to check. Otherwise:

1. hapdata importable from this checkout: if another hapdata is installed, the checkout goes
   first on ``PYTHONPATH``; if none is, ``pip install -e`` of the checkout (with its
   dependencies); then the script runs itself again in the same interpreter.
2. The roofline, measured: a large dense conv2d (batch 64, 64 -> 64 channels, 3x3, 200 x 200,
   channels-last) and a 8192^3 matmul, in the autocast dtype the run uses (bf16 where the
   GPU has it, else fp16); the better TFLOP/s is the roofline.
3. FLOPs per sample, counted (torch's FlopCounterMode on the model's declared modules, at
   the dispatcher): a forward, and a training step (forward + the gradients autograd
   really computes).
4. Training steps alone (Adam, MSE, dropout on, AMP + channels-last, fp16 with a gradient
   scaler) at the paper's batch 10 and at batch 64: samples/s and the share of the
   roofline.
5. The paper's recipe (datasets/synthetic_paper.toml) generated with ``hapdata synth``: a
   probe of 64 episodes times the machine, then as many of the 10,500 as the budget allows
   (all of them on a 16-core machine), indexed.
6. ``hapdata train --device cuda --precision auto`` (AMP, channels-last: the defaults on a
   GPU) for as many epochs as the budget allows, estimated from step 4: samples/s end to end
   (data, validation and checkpoints included) and the test MSE.
7. Inference per 200 x 200 grid: ``load_model(run, device="cuda").predict(grid)`` (fp32,
   encoding and copies included) and the bare model at batch 1 and batch 64 under AMP.

A time budget (``--budget-s``, default 540 s, at most 600) bounds the whole: each step gets
a share of what is left and is skipped, said so, when too little is left; the subprocesses
run under timeouts. BENCHMARKS.md has the CPU numbers to compare with; docs/training.md
says how to read these.
"""

from __future__ import annotations

import sys

# Run as a script, this folder is sys.path[0], and its inspect.py (the inspect stage's
# benchmark) would shadow the standard library's inspect for numpy and torch.
if sys.path and sys.path[0] == __file__.rsplit("/", 1)[0]:
    sys.path.pop(0)

import argparse
import importlib.util
import json
import math
import os
import shutil
import statistics
import subprocess
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

CHECKOUT = Path(__file__).resolve().parents[1]
RECIPE = CHECKOUT / "datasets" / "synthetic_paper.toml"
RECIPE_EPISODES = 10_500
PAPER_EPOCHS = 80
PAPER_BATCH = 10
SIDE = 200
MAX_BUDGET_S = 600.0
DEFAULT_BUDGET_S = 540.0  # 9 minutes: the check must finish in under 10
PROBE_EPISODES = 64
NO_GPU = "gpu_check: no CUDA GPU"
RERUN_MARK = "HAPDATA_GPU_CHECK_RERUN"  # set for the script's second run, after the set-up


# ---------------------------------------------------------------------------------------------
# The time budget (pure; tested on CPU)


@dataclass
class Budget:
    """Seconds left of the check's whole allowance; ``clock`` is injectable for tests."""

    total_s: float
    clock: Callable[[], float] = time.monotonic
    start: float = field(default=-1.0)

    def __post_init__(self) -> None:
        if self.start < 0:
            self.start = self.clock()

    def elapsed(self) -> float:
        return self.clock() - self.start

    def left(self) -> float:
        return max(0.0, self.total_s - self.elapsed())

    def share(self, fraction: float, reserve_s: float = 0.0) -> float:
        """``fraction`` of what is left after keeping ``reserve_s`` for the later steps."""
        return max(0.0, (self.left() - reserve_s) * fraction)


def episodes_for(rate_per_s: float, seconds: float, *, minimum: int = 200,
                 maximum: int = RECIPE_EPISODES) -> int:
    """How many of the recipe's episodes ``seconds`` of synth at ``rate_per_s`` make,
    between ``minimum`` (enough for a train/val/test split) and the recipe's size."""
    if not math.isfinite(rate_per_s) or rate_per_s <= 0:
        return minimum
    return int(min(maximum, max(minimum, rate_per_s * seconds)))


def epochs_for(epoch_s: float, seconds: float, *, maximum: int = PAPER_EPOCHS) -> int:
    """Epochs that fit in ``seconds`` at ``epoch_s`` each: at least 1, at most the paper's."""
    if not math.isfinite(epoch_s) or epoch_s <= 0:
        return 1
    return int(min(maximum, max(1, seconds // epoch_s)))


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--budget-s", type=float, default=DEFAULT_BUDGET_S,
                        help=f"seconds for the whole check (default {DEFAULT_BUDGET_S:g}, "
                             f"at most {MAX_BUDGET_S:g})")
    parser.add_argument("--work-dir", type=Path, default=None,
                        help="folder for the episodes and the run (default: a temporary one, "
                             "removed at the end)")
    parser.add_argument("--out", type=Path, default=None, help="also write the report as JSON")
    parser.add_argument("--no-install", action="store_true",
                        help="never pip install the checkout (fail if hapdata is missing)")
    parser.add_argument("--cpu-dry-run", action="store_true",
                        help="run every step on the CPU at toy sizes (fp32): a check of this "
                             "script where there is no GPU; its numbers mean nothing")
    args = parser.parse_args(argv)
    if not 0 < args.budget_s <= MAX_BUDGET_S:
        parser.error(f"--budget-s: expected seconds in (0, {MAX_BUDGET_S:g}], "
                     f"got {args.budget_s:g}")
    return args


# ---------------------------------------------------------------------------------------------
# FLOPs (tested on CPU against hand counts)


def count_flops(model: Any, x: Any, *, train: bool) -> int:
    """FLOPs (2 per multiply-add) of one forward of ``model`` on ``x`` or, with ``train``, of
    a forward and a backward of a scalar loss: what the dispatcher really runs (torch's
    FlopCounterMode counts convolutions and matrix products; element-wise work, bias adds
    and pooling are not counted, as usual for a roofline). A model with hapdata's
    ``forward_modules`` is counted through it: its declared layers, the same FLOPs as any
    fast path."""
    from torch.utils.flop_counter import FlopCounterMode

    forward = getattr(model, "forward_modules", model)
    with FlopCounterMode(display=False) as counter:
        out = forward(x)
        if train:
            out.float().sum().backward()
    return int(counter.get_total_flops())


# ---------------------------------------------------------------------------------------------
# The GPU steps


def say(text: str) -> None:
    print(text, flush=True)


def gpu_present() -> tuple[bool, str]:
    """(whether a CUDA GPU is usable, what was found), without installing anything."""
    if importlib.util.find_spec("torch") is None:
        driver = shutil.which("nvidia-smi") or (Path("/dev/nvidiactl").exists() or None)
        if driver:
            return True, "an NVIDIA driver, torch not installed yet"
        return False, "torch is not installed and there is no NVIDIA driver"
    import torch

    if not torch.cuda.is_available():
        build = "a CPU-only build" if torch.version.cuda is None else f"CUDA {torch.version.cuda}"
        return False, f"torch {torch.__version__} ({build}) sees none"
    return True, torch.cuda.get_device_name(0)


def ensure_hapdata(allow_install: bool) -> bool:
    """True when this process imports hapdata from this checkout. Else False, once the
    checkout is made importable for the script's second run (the caller's): on
    ``PYTHONPATH`` when another hapdata is installed (that install is left alone), or
    installed (``pip install -e``, which brings its dependencies) when none is."""
    spec = importlib.util.find_spec("hapdata")
    if spec is not None and spec.origin is not None:
        if Path(spec.origin).resolve().is_relative_to(CHECKOUT):
            return True
        say(f"gpu_check: hapdata is imported from {spec.origin}; using this checkout's")
        os.environ["PYTHONPATH"] = os.pathsep.join(
            p for p in (str(CHECKOUT), os.environ.get("PYTHONPATH")) if p)
        return False
    if not allow_install:
        raise SystemExit("gpu_check: hapdata from this checkout is not importable "
                         "(--no-install given)")
    say(f"gpu_check: pip install -e {CHECKOUT}")
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "-e", str(CHECKOUT)],
                   check=True)
    return False


def cuda_time(fn: Callable[[], object], repeats: int, warmup: int = 3) -> float:
    """Median seconds of ``fn`` on the GPU (synchronised around each call)."""
    import torch

    def sync() -> None:
        if torch.cuda.is_available():
            torch.cuda.synchronize()

    for _ in range(warmup):
        fn()
    sync()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        sync()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def roofline(dtype: Any, dev: Any, toy: bool) -> dict[str, Any]:
    import torch
    import torch.nn.functional as nnf

    cl = torch.channels_last
    batch, ch, side, n = (2, 16, 64, 256) if toy else (64, 64, SIDE, 8192)
    x = torch.randn(batch, ch, side, side, device=dev, dtype=dtype).contiguous(memory_format=cl)
    w = torch.randn(ch, ch, 3, 3, device=dev, dtype=dtype).contiguous(memory_format=cl)
    with torch.inference_mode():
        t_conv = cuda_time(lambda: nnf.conv2d(x, w, padding=1), 10)
    conv = 2 * batch * side * side * 9 * ch * ch / t_conv / 1e12
    a = torch.randn(n, n, device=dev, dtype=dtype)
    b = torch.randn(n, n, device=dev, dtype=dtype)
    with torch.inference_mode():
        t_mm = cuda_time(lambda: a @ b, 10)
    mm = 2 * n**3 / t_mm / 1e12
    return {"conv_tflops": conv, "matmul_tflops": mm, "roofline_tflops": max(conv, mm),
            "conv_shape": f"batch {batch}, {ch}->{ch} ch, 3x3, {side}x{side}", "matmul_n": n}


def train_steps(runtime: Any, batch: int, seconds: float) -> dict[str, float]:
    """Training steps of the paper's net on random batches for about ``seconds``."""
    import torch
    import torch.nn.functional as nnf

    from hapdata.model.network import build_model, set_memory_format

    torch.manual_seed(0)
    model = build_model().to(runtime.device)
    set_memory_format(model, runtime.channels_last)
    cl = torch.channels_last if runtime.channels_last else torch.contiguous_format
    x = (torch.rand(batch, 1, SIDE, SIDE, device=runtime.device) * 0.75).contiguous(
        memory_format=cl)
    y = (torch.rand(batch, 1, SIDE, SIDE, device=runtime.device) > 0.97).float().contiguous(
        memory_format=cl)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    scaler = torch.amp.GradScaler("cuda", enabled=runtime.grad_scaler)
    model.train()

    def step() -> None:
        opt.zero_grad(set_to_none=True)
        with runtime.autocast():
            out = model(x)
        loss = nnf.mse_loss(out.float(), y)
        scaler.scale(loss).backward()  # type: ignore[no-untyped-call]
        scaler.step(opt)
        scaler.update()

    t_one = cuda_time(step, 3, warmup=5)
    repeats = int(max(5, min(200, seconds / max(t_one, 1e-4))))
    t = cuda_time(step, repeats, warmup=0)
    return {"batch": batch, "samples_per_s": batch / t, "step_ms": t * 1e3}


def inference(run_dir: Path | None, runtime: Any) -> dict[str, float]:
    import numpy as np
    import torch

    from hapdata.model.loading import load_model
    from hapdata.model.network import build_model, set_memory_format

    out: dict[str, float] = {}
    grid = np.zeros((SIDE, SIDE), np.uint8)
    rng = np.random.default_rng(0)
    pts = rng.integers(0, SIDE, (400, 2))
    grid[pts[:, 0], pts[:, 1]] = 204
    grid[90:100, 140:150] = 63
    if run_dir is not None:
        predictor = load_model(run_dir, device=runtime.device.type)
        out["predict_ms"] = cuda_time(lambda: predictor.predict(grid), 50) * 1e3
    model = build_model().to(runtime.device).eval()
    set_memory_format(model, runtime.channels_last)
    for batch in (1, 4 if runtime.device.type == "cpu" else 64):
        x = torch.rand(batch, 1, SIDE, SIDE, device=runtime.device).contiguous(
            memory_format=torch.channels_last)
        def forward(x: torch.Tensor = x) -> object:
            with torch.inference_mode(), runtime.autocast():
                return model(x)

        t = cuda_time(forward, 50)
        out[f"model_b{batch}_ms_per_grid"] = t / batch * 1e3
    return out


def hapdata_cli(args: list[str], timeout_s: float) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "hapdata", *args]
    say("  $ " + " ".join(["hapdata", *args]))
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=max(1.0, timeout_s),
                          check=False)
    if done.returncode != 0:
        tail = "\n".join(done.stderr.strip().splitlines()[-10:])
        raise SystemExit(f"gpu_check: hapdata {args[0]} failed (exit {done.returncode}):\n{tail}")
    return done


def synth_recipe(work: Path, budget: Budget, reserve_s: float, toy: bool
                 ) -> tuple[Path, int, float]:
    """The recipe's episodes that the budget allows: (folder, episodes, episodes/s)."""
    probe = work / "probe"
    n_probe = 8 if toy else PROBE_EPISODES
    t0 = time.perf_counter()
    hapdata_cli(["synth", "--recipe", str(RECIPE), "-n", str(n_probe), "-o", str(probe),
                 "--no-progress"], budget.share(0.5, reserve_s))
    rate = n_probe / (time.perf_counter() - t0)  # start-up included: conservative
    shutil.rmtree(probe)
    n = 40 if toy else episodes_for(rate, budget.share(0.8, reserve_s))
    data = work / "synthetic_paper"
    t0 = time.perf_counter()
    hapdata_cli(["synth", "--recipe", str(RECIPE), "-n", str(n), "-o", str(data),
                 "--no-progress"], budget.share(1.0, reserve_s))
    rate = n / (time.perf_counter() - t0)
    hapdata_cli(["index", str(data)], budget.share(1.0, reserve_s))
    return data, n, rate


def read_metrics(run: Path) -> list[dict[str, str]]:
    import csv

    path = run / "metrics.csv"
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def check(args: argparse.Namespace, budget: Budget) -> dict[str, Any]:
    import torch

    from hapdata.model.network import build_model
    from hapdata.model.runtime import resolve_runtime

    toy = args.cpu_dry_run
    gpu = "none (--cpu-dry-run)" if toy else torch.cuda.get_device_name(0)
    report: dict[str, Any] = {"gpu": gpu, "torch": torch.__version__,
                              "cuda": torch.version.cuda, "budget_s": budget.total_s}
    runtime = resolve_runtime("cpu", "fp32") if toy else resolve_runtime("cuda", "auto")
    report["runtime"] = runtime.describe()
    say(f"gpu_check: {report['gpu']}, torch {torch.__version__} (CUDA {torch.version.cuda}); "
        f"runtime {runtime.describe()}; budget {budget.total_s:.0f} s")
    torch.backends.cudnn.benchmark = True  # as hapdata train does on a GPU

    roof = roofline(runtime.amp_dtype or torch.float32, runtime.device, toy)
    report["roofline"] = roof
    say(f"roofline ({runtime.precision}): dense conv2d ({roof['conv_shape']}, channels-last) "
        f"{roof['conv_tflops']:.2f} TFLOP/s, matmul {roof['matmul_n']}^3 "
        f"{roof['matmul_tflops']:.2f} TFLOP/s")

    model = build_model()
    x = torch.rand(1, 1, SIDE, SIDE)
    flops = {"forward": count_flops(model, x, train=False),
             "train": count_flops(model, x, train=True)}
    report["flops_per_sample"] = flops
    say(f"FLOPs per 200x200 sample: forward {flops['forward'] / 1e9:.2f} G, training step "
        f"{flops['train'] / 1e9:.2f} G")

    peak = roof["roofline_tflops"] * 1e12
    report["train_steps"] = []
    for batch in (2,) if toy else (PAPER_BATCH, 64):
        if budget.left() < (30 if toy else 120):
            say(f"training steps at batch {batch}: skipped ({budget.left():.0f} s left)")
            continue
        r = train_steps(runtime, batch, seconds=2 if toy else 10)
        r["share_of_roofline"] = r["samples_per_s"] * flops["train"] / peak
        report["train_steps"].append(r)
        say(f"training steps, batch {batch}: {r['samples_per_s']:.0f} samples/s "
            f"({r['step_ms']:.1f} ms/step) = {r['samples_per_s'] * flops['train'] / 1e12:.2f} "
            f"TFLOP/s = {r['share_of_roofline']:.2%} of the roofline")

    work = args.work_dir or Path(tempfile.mkdtemp(prefix="hapdata-gpu-"))
    run_dir: Path | None = None
    try:
        reserve = 45.0  # the inference step and the report
        synthesised = None
        if budget.left() > reserve + 90:
            try:  # synth gets at most half of what is left before the reserve
                synthesised = synth_recipe(work, budget,
                                           reserve + 0.5 * budget.share(1, reserve), toy)
            except subprocess.TimeoutExpired:
                say("synth: stopped at its share of the budget; train skipped")
        else:
            say(f"synth and train: skipped ({budget.left():.0f} s left)")
        if synthesised is not None:
            data, n, rate = synthesised
            report["synth"] = {"episodes": n, "episodes_per_s": rate}
            say(f"synth: {n} of the recipe's {RECIPE_EPISODES} episodes at {rate:.0f}/s")
            steps = report["train_steps"]
            sps = steps[0]["samples_per_s"] if steps else 100.0
            n_train = int(n * 9900 / RECIPE_EPISODES)
            train_s = budget.share(1.0, reserve)
            # the estimate counts steps only: leave room for validation, checkpoints, the test
            epochs = epochs_for(n_train / sps * 1.5 + 5, train_s * 0.7)
            run_dir = work / "run"
            t0 = time.perf_counter()
            try:
                hapdata_cli(["train", str(data), "--split", "paper", "-o", str(run_dir),
                             "--device", runtime.device.type, "--epochs", str(epochs),
                             "--no-progress", *(["--val-part", "-"] if toy else [])], train_s)
            except subprocess.TimeoutExpired:
                say("train: stopped at the budget (the epochs done are reported)")
            wall = time.perf_counter() - t0
            rows = read_metrics(run_dir)
            seconds = sum(float(r["seconds"]) for r in rows)
            report["train"] = {"epochs": len(rows), "epochs_asked": epochs,
                               "train_samples": n_train, "wall_s": wall,
                               "samples_per_s": n_train * len(rows) / seconds if seconds else 0,
                               "last_val_mse": float(rows[-1]["val_mse"]) if rows else None}
            evals = sorted(run_dir.glob("eval-*-test.json"))
            if evals:
                report["train"]["test_mse"] = json.loads(evals[0].read_text())["scores"]["mse"]
            say(f"train: {len(rows)}/{epochs} epochs of {n_train} samples, "
                f"{report['train']['samples_per_s']:.0f} samples/s end to end (data, validation "
                f"and checkpoints included), test MSE {report['train'].get('test_mse')}")
            if not (run_dir / "best.safetensors").exists():
                run_dir = None  # nothing to load: the bare model is still timed
        report["inference"] = inference(run_dir, runtime)
        inf = report["inference"]
        say("inference per 200x200 grid: " + ", ".join(f"{k} {v:.3f}" for k, v in inf.items()))
    finally:
        if args.work_dir is None:
            shutil.rmtree(work, ignore_errors=True)
    report["wall_s"] = budget.elapsed()  # this run's: a first run's set-up is not in it
    return report


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    budget = Budget(args.budget_s)
    present, what = gpu_present()
    if not present and not args.cpu_dry_run:
        say(f"{NO_GPU} here ({what}): nothing to check.")
        return 0
    again = os.environ.get(RERUN_MARK) == "1"  # this is the second run
    if not ensure_hapdata(not args.no_install and not again):
        if again:
            raise SystemExit("gpu_check: this checkout's hapdata is still not the one imported")
        argv_out = list(sys.argv[1:] if argv is None else argv)
        left = ["--budget-s", f"{budget.left():.0f}"]
        return subprocess.run([sys.executable, __file__, *argv_out, *left],
                              env={**os.environ, RERUN_MARK: "1"}, check=False).returncode
    report = check(args, budget)
    say(f"gpu_check: done in {report['wall_s']:.0f} s")
    if args.out is not None:
        args.out.write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
