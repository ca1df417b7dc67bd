"""The validation plans of a run that selects by μ (:mod:`hapdata.train.planners`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt
import torch

from hapdata.model.network import MSFCN8
from hapdata.train.config import SelectionConfig
from hapdata.train.data.dataset import GridDataset
from hapdata.train.planners import PathPlanner, selection_seed

Float32Array = npt.NDArray[np.float32]


def predictions(model: MSFCN8, dataset: GridDataset, indices: Sequence[int]) -> Float32Array:
    """The eval-mode outputs ``(N, H, W)`` of dataset items ``indices`` (a path prediction,
    or a cost map with the cost head), float32 on the CPU."""
    model.eval()
    with torch.inference_mode():
        x, _ = dataset.batch(np.asarray(indices, np.int64))
        x = x.to(next(model.parameters()).device)
        out: Float32Array = (model.predict_tensor(x)[:, 0].float().cpu().contiguous()
                             .numpy().copy())
    return out


def validation_mu(model: MSFCN8, dataset: GridDataset, files: dict[str, str],
                  planner: PathPlanner, settings: SelectionConfig, *, seed: int,
                  batch_size: int) -> dict[str, float]:
    """Plan ``settings.seeds`` times on every validation item's prediction and measure: the
    row fields ``val_mu_m`` (mean over the episodes of the mean μ of each one's solved plans;
    inf when none was solved), ``val_mu_median_m`` (their median) and ``val_solved`` (share
    of the plans solved)."""
    k = settings.seeds
    mus: list[float] = []
    solved = 0
    for start in range(0, len(dataset), batch_size):
        idx = list(range(start, min(start + batch_size, len(dataset))))
        ids = [dataset.episode_ids[i] for i in idx]
        # (the k plans of an episode side by side, one call: the pool plans them together)
        mu, ok = planner.plan_mu([files[e] for e in ids for _ in range(k)],
                                 np.repeat(predictions(model, dataset, idx), k, axis=0),
                                 [selection_seed(seed, e, j) for e in ids for j in range(k)],
                                 settings)
        solved += int(ok.sum())
        for per_episode in mu.reshape(len(ids), k):
            finite = per_episode[np.isfinite(per_episode)]
            if len(finite):
                mus.append(float(finite.mean()))
    arr = np.asarray(mus)
    return {"val_mu_m": float(arr.mean()) if len(arr) else float("inf"),
            "val_mu_median_m": float(np.median(arr)) if len(arr) else float("nan"),
            "val_solved": solved / max(len(dataset) * k, 1)}


def smoothed_mu(history: Sequence[Mapping[str, float]], window: int) -> float:
    """The selection score of the last row of ``history`` (:attr:`SelectionConfig.smooth`):
    the mean ``val_mu_m`` of its last ``window`` rows (all of them while fewer)."""
    return float(np.mean([row["val_mu_m"] for row in history[-window:]]))
