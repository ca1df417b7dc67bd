"""The validation plans of a run that selects by μ (:mod:`hapdata.train.planners`)."""

from __future__ import annotations

from collections.abc import Sequence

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
    """Plan once on every validation item's prediction and measure: the row fields
    ``val_mu_m`` (mean μ of the solved plans; inf when none was), ``val_mu_median_m`` and
    ``val_solved`` (share solved)."""
    mus: list[float] = []
    solved = 0
    for start in range(0, len(dataset), batch_size):
        idx = list(range(start, min(start + batch_size, len(dataset))))
        ids = [dataset.episode_ids[i] for i in idx]
        mu, ok = planner.plan_mu([files[e] for e in ids], predictions(model, dataset, idx),
                                 [selection_seed(seed, e) for e in ids], settings)
        solved += int(ok.sum())
        mus.extend(float(m) for m in mu if np.isfinite(m))
    arr = np.asarray(mus)
    return {"val_mu_m": float(arr.mean()) if len(arr) else float("inf"),
            "val_mu_median_m": float(np.median(arr)) if len(arr) else float("nan"),
            "val_solved": solved / max(len(dataset), 1)}
