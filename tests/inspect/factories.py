"""Results and run directories with known geometry, for the inspect tests (the episodes
come from the shared factory, :mod:`tests.episodes`).

Built from the core types and written with ``hapdata.mcapio`` (and, for a trained run,
``hapdata.train``), so every test reads back what a real stage would have written.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from hapdata.grid import PAPER_GRID
from hapdata.mcapio import write_episode, write_result
from hapdata.results import PlanResult, PlanStats, PredictionGrid, ResultMetadata, Tree
from hapdata.scene import Path2D
from tests.episodes import GOAL, make_episode


def make_result(episode_id: str = "ep-a", *, episode_file: str = "", segments: int = 25,
                path_points: int = 9, prediction: bool = True, cost: str = "prediction",
                bias: float = 0.7, success: bool = True) -> PlanResult:
    """A result with ``segments`` tree edges (edge i from (0.1 i, 0) to (0.1 i, 0.5)), a
    straight planned path to the goal, a prediction grid (value = column / cols) and the
    cost curve inf, 6, 5, 4.5 at 0, 0.01, 0.05, 0.2 s of a 0.3 s run."""
    seg = np.zeros((segments, 2, 2))
    seg[:, :, 0] = (0.1 * np.arange(segments))[:, None]
    seg[:, 1, 1] = 0.5
    stats = PlanStats(success=success, iterations=1234, planning_time_s=0.3,
                      time_to_first_solution_s=0.01 if success else math.nan,
                      final_cost=4.5 if success else math.inf,
                      path_length_m=3.3 if success else math.nan,
                      cost_curve_time_s=np.array([0.0, 0.01, 0.05, 0.2]),
                      cost_curve_cost=np.array([math.inf, 6.0, 5.0, 4.5]))
    pred = None
    if prediction:
        values = np.tile(np.arange(PAPER_GRID.cols, dtype=np.float32) / PAPER_GRID.cols,
                         (PAPER_GRID.rows, 1)).astype(np.float32)
        pred = PredictionGrid(values)
    path = (Path2D(np.linspace([0.0, 0.0], [GOAL.x_m, GOAL.y_m], path_points))
            if success else None)
    meta = ResultMetadata(episode_id=episode_id, episode_file=episode_file,
                          planner="rrtstar", cost=cost, bias=bias, seed=3)
    return PlanResult(meta, stats, path, Tree(seg), pred)


def write_pair(folder: Path, episode_id: str = "ep-a") -> tuple[Path, Path]:
    """An episode in ``folder/episodes/`` and its result in ``folder/results/``."""
    for sub in ("episodes", "results"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    ep = write_episode(make_episode(episode_id), folder / "episodes" / f"{episode_id}.mcap")
    res = write_result(make_result(episode_id, episode_file=str(ep)),
                       folder / "results" / f"{episode_id}.mcap")
    return ep, res


METRICS_COLUMNS = ("epoch", "train_loss", "train_mse", "val_loss", "val_mse", "lr", "seconds")


def write_run_dir(folder: Path, epochs: int = 4, *, dataset_dir: str = "/nonexistent") -> Path:
    """A run directory with its manifest, ``metrics.csv`` and a version-1 ``config.json``
    only (no checkpoint)."""
    from hapdata.manifest import claim_folder

    claim_folder(folder, "fcn-run")
    with (folder / "metrics.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(METRICS_COLUMNS)
        for e in range(1, epochs + 1):
            writer.writerow([e, 1.0 / e, 0.5 / e, 1.1 / e, "nan" if e == 1 else 0.6 / e,
                             0.001, 1.5])
    config = {"dataset_dir": dataset_dir, "split": "tiny", "run_dir": str(folder),
              "encoding": "five", "loss": "mse"}
    (folder / "config.json").write_text(json.dumps({"format": "hapdata.train-config",
                                                    "version": 1, "config": config}))
    return folder
