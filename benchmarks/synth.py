"""Benchmark: ``hapdata synth`` for 1,000 episodes with each expert, extrapolated to 10,500.

Runs, each in a fresh Python process (so that every number includes its own start-up: the
worker pool, numba's cached kernels loading in every worker):

- ``grid-W`` / ``rrtstar-W``: ``generate_dataset`` of N episodes (default 1,000) with W
  workers (default 2) into a fresh folder, with the paper recipe's settings
  (``datasets/synthetic_paper.toml``: the authors' four maps, goals 2.9-5.7 m, 1-4 people;
  procedural worlds instead when the maps are absent) and the expert overridden;
- ``stages``: where one process's time goes per episode (scene sampling with the laser,
  social cost grid, expert, rasters, MCAP write), over 100 episodes of each expert.

Prints a table with the time, episodes/s, the extrapolated time for the paper's 10,500
episodes (goal: <= 10 minutes on 2 cores) and the peak RSS of the main process and of the
largest worker (``VmHWM`` of the workers, polled). Measure on a quiet machine (``uptime``):
with 2 cores shared, the load average should be well below 1.

    python -P benchmarks/synth.py [--episodes N] [--workers W] [--experts grid,rrtstar]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

RECIPE = Path(__file__).resolve().parents[1] / "datasets" / "synthetic_paper.toml"
PAPER_EPISODES = 10_500


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _descendants(pid: int) -> list[int]:
    out: list[int] = []
    stack = [pid]
    while stack:
        p = stack.pop()
        try:
            tasks = list(Path(f"/proc/{p}/task").iterdir())
        except OSError:
            continue
        for t in tasks:
            try:
                children = (t / "children").read_text().split()
            except OSError:
                continue
            kids = [int(c) for c in children]
            out += kids
            stack += kids
    return out


def _hwm_mib(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


class WorkerRss:
    """Polls the peak RSS (VmHWM) of this process's descendants (the pool's workers)."""

    def __init__(self, period_s: float = 0.5) -> None:
        self.peak_mib = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(period_s,), daemon=True)

    def _run(self, period_s: float) -> None:
        while not self._stop.wait(period_s):
            for pid in _descendants(os.getpid()):
                self.peak_mib = max(self.peak_mib, _hwm_mib(pid))

    def __enter__(self) -> WorkerRss:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


def paper_config(expert: str) -> tuple[Any, Path | None, str]:
    """The recipe's settings with ``expert``, its map folder (None: procedural instead)."""
    from hapdata.synth import load_synth_recipe

    recipe = load_synth_recipe(RECIPE)
    config = replace(recipe.config, expert=expert)
    if all((recipe.map_dir / m).is_file() for m in config.maps):
        return config, recipe.map_dir, "the authors' 4 maps"
    return replace(config, maps=(), procedural=("rooms", "corridors", "open")), None, \
        "procedural worlds (maps absent)"


def phase_generate(expert: str, n: int, workers: int) -> dict[str, Any]:
    from hapdata.synth import generate_dataset

    config, map_dir, where = paper_config(expert)
    with tempfile.TemporaryDirectory() as out, WorkerRss() as rss:
        t = time.perf_counter()
        report = generate_dataset(out, n, seed=2018, config=config, workers=workers,
                                  progress="never", map_base=map_dir)
        seconds = time.perf_counter() - t
        size = sum(p.stat().st_size for p in Path(out).glob("*.mcap"))
    if report.failures:
        raise SystemExit(f"synth failed: {report.failures[0].error}")
    attempts = sum(e.attempts for e in report.episodes) / max(1, len(report.episodes))
    return {"seconds": seconds, "episodes": len(report.episodes), "out_mib": size / 2**20,
            "worker_peak_rss_mib": rss.peak_mib, "attempts": attempts, "scenes": where}


def phase_stages(n: int) -> dict[str, Any]:
    """Per-episode time of each stage, one process, both experts, same scenes."""
    import numpy as np

    from hapdata.episode import Episode, EpisodeMetadata
    from hapdata.grid import PAPER_GRID
    from hapdata.mcapio import write_episode
    from hapdata.raster import rasterize_path, rasterize_scene
    from hapdata.social import social_cost_grid
    from hapdata.synth import episode_rng, expert_path, resolve_maps, sample_scenario
    from hapdata.synth.generate import _world

    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as folder:
        for expert in ("grid", "rrtstar"):
            config, map_dir, _ = paper_config(expert)
            config = resolve_maps(config, map_dir)
            totals = dict.fromkeys(("sample", "social", "expert", "raster", "write"), 0.0)
            done = 0
            for index in range(n + 1):  # the first one warms up (kernels, maps)
                rng = episode_rng(1, index)
                sources = config.sources()
                world = _world(sources[int(rng.integers(0, len(sources)))], config, rng)
                t0 = time.perf_counter()
                scenario = None
                while scenario is None:
                    scenario = sample_scenario(world, config, rng)
                t1 = time.perf_counter()
                cost = social_cost_grid(scenario.scene, PAPER_GRID, config.weights,
                                        config.shape)
                t2 = time.perf_counter()
                path = expert_path(scenario, cost, config, seed=index)
                t3 = time.perf_counter()
                if path is None:
                    continue
                inp = rasterize_scene(scenario.scene)
                label = rasterize_path(path.xy_m)
                t4 = time.perf_counter()
                meta = EpisodeMetadata(episode_id=f"e{index}", source="bench",
                                       source_kind="synth")
                write_episode(Episode(meta, inp, label, scene=scenario.scene),
                              Path(folder) / f"e{index}.mcap")
                t5 = time.perf_counter()
                if index == 0:
                    continue
                done += 1
                for key, dt in zip(totals, np.diff([t0, t1, t2, t3, t4, t5]), strict=True):
                    totals[key] += float(dt)
            out[expert] = {k: 1000 * v / max(1, done) for k, v in totals.items()}
    return out


def run_phase(name: str, args: argparse.Namespace) -> dict[str, Any]:
    """Run one phase in a child process; its JSON result plus its peak RSS."""
    # -P: this folder not on sys.path (a benchmark module named like a stdlib one would
    # shadow it in the child).
    cmd = [sys.executable, "-P", __file__, "--phase", name, "--episodes", str(args.episodes),
           "--workers", str(args.workers)]
    t = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    result: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    result["process_seconds"] = time.perf_counter() - t
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--experts", default="grid,rrtstar")
    parser.add_argument("--stages", type=int, default=100, help="episodes for the breakdown")
    parser.add_argument("--phase", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.phase is not None:
        if args.phase == "stages":
            result: dict[str, Any] = phase_stages(args.stages)
        else:
            result = phase_generate(args.phase, args.episodes, args.workers)
        result["peak_rss_mib"] = _peak_rss_mib()
        print(json.dumps(result))
        return
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} on {os.cpu_count()} "
          f"CPUs; {args.episodes} episodes, {args.workers} workers")
    for expert in args.experts.split(","):
        r = run_phase(expert, args)
        rate = r["episodes"] / r["seconds"]
        paper_min = PAPER_EPISODES / rate / 60
        print(f"{expert:8s} {r['episodes']:5d} episodes {r['seconds']:7.1f} s "
              f"({r['process_seconds']:.1f} s with start-up) {rate:6.1f} episodes/s -> "
              f"10,500 in {paper_min:5.1f} min (goal <= 10); peak RSS main "
              f"{r['peak_rss_mib']:.0f} MiB, worker {r['worker_peak_rss_mib']:.0f} MiB; "
              f"{r['out_mib'] / r['episodes'] * 1024:.0f} KiB/episode; "
              f"{r['attempts']:.2f} scene draws/episode; {r['scenes']}")
    if args.stages:
        st = run_phase("stages", args)
        for expert in ("grid", "rrtstar"):
            parts = st[expert]
            total = sum(parts.values())
            print(f"one process, {expert}: {total:.1f} ms/episode = " + ", ".join(
                f"{k} {v:.1f}" for k, v in parts.items()))
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
