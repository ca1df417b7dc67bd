"""Feature statistics as LeRobot keeps them (``meta/stats.json``, ``stats/*`` episode columns).

Per feature: ``min``, ``max``, ``mean``, ``std`` (population), ``count`` (frames) and the
quantiles ``q01 q10 q50 q90 q99``: arrays of the feature's width for vectors, ``(1,)`` for
scalars, and ``(C, 1, 1)`` per channel, in [0, 1] (grey level / 255), for images, which is
what ``lerobot.datasets.compute_stats`` produces. hapdata computes an episode's statistics
exactly (LeRobot samples frames and estimates quantiles from histograms), and merges
episodes with LeRobot's own rule (``aggregate_feature_stats``: counts-weighted means and
variances, min of mins, max of maxes, counts-weighted quantiles), so ``stats.json`` is
what LeRobot's ``aggregate_stats`` makes of the episodes' statistics.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
QUANTILE_KEYS = tuple(f"q{round(q * 100):02d}" for q in QUANTILES)
STAT_KEYS = ("min", "max", "mean", "std", "count", *QUANTILE_KEYS)

FeatureStats = dict[str, npt.NDArray[np.float64]]
"""One feature's statistics (``count`` as int64)."""


def vector_stats(values: npt.ArrayLike) -> FeatureStats:
    """Statistics of ``T`` frames of a feature: ``(T,)`` (a scalar) or ``(T, D)``."""
    a = np.asarray(values, np.float64)
    a = a.reshape(len(a), -1)
    if len(a) == 0:
        raise ValueError("statistics of no frames")
    out: FeatureStats = {"min": a.min(axis=0), "max": a.max(axis=0), "mean": a.mean(axis=0),
                         "std": a.std(axis=0), "count": np.array([len(a)], np.int64)}
    for key, q in zip(QUANTILE_KEYS, QUANTILES, strict=True):
        out[key] = np.quantile(a, q, axis=0)
    return out


def _quantile_of_counts(counts: npt.NDArray[np.int64], q: float) -> float:
    """``np.quantile`` (linear) of the values ``v`` repeated ``counts[v]`` times."""
    cum = np.cumsum(counts)
    h = (int(cum[-1]) - 1) * q
    lo, hi = int(np.floor(h)), int(np.ceil(h))
    a_lo = float(np.searchsorted(cum, lo, side="right"))
    a_hi = float(np.searchsorted(cum, hi, side="right"))
    return a_lo + (h - lo) * (a_hi - a_lo)


def image_stats(images: npt.NDArray[np.uint8]) -> FeatureStats:
    """Per-channel statistics of ``(T, H, W, C)`` uint8 frames, as ``(C, 1, 1)`` in [0, 1].

    Exact, through each channel's histogram of the 256 levels.
    """
    if images.ndim != 4 or images.dtype != np.uint8 or len(images) == 0:
        raise ValueError(f"expected (T, H, W, C) uint8 frames, got {images.shape} "
                         f"{images.dtype}")
    channels = images.shape[3]
    levels = np.arange(256, dtype=np.float64)
    rows: dict[str, list[float]] = {k: [] for k in STAT_KEYS if k != "count"}
    for c in range(channels):
        counts = np.bincount(images[..., c].reshape(-1), minlength=256).astype(np.int64)
        n = counts.sum()
        mean = float((counts * levels).sum() / n)
        var = float((counts * (levels - mean) ** 2).sum() / n)
        present = np.flatnonzero(counts)
        rows["min"].append(float(present[0]))
        rows["max"].append(float(present[-1]))
        rows["mean"].append(mean)
        rows["std"].append(var ** 0.5)
        for key, q in zip(QUANTILE_KEYS, QUANTILES, strict=True):
            rows[key].append(_quantile_of_counts(counts, q))
    out: FeatureStats = {k: np.array(v).reshape(channels, 1, 1) / 255.0
                         for k, v in rows.items()}
    out["count"] = np.array([len(images)], np.int64)
    return out


def aggregate_feature(stats: Sequence[FeatureStats]) -> FeatureStats:
    """Merge one feature's statistics over episodes (LeRobot's rule, module docstring)."""
    if not stats:
        raise ValueError("no statistics to merge")
    means = np.stack([s["mean"] for s in stats])
    variances = np.stack([s["std"] ** 2 for s in stats])
    counts = np.stack([s["count"] for s in stats]).astype(np.float64)
    total = counts.sum(axis=0)
    while counts.ndim < means.ndim:
        counts = np.expand_dims(counts, axis=-1)
    mean = (means * counts).sum(axis=0) / total
    variance = ((variances + (means - mean) ** 2) * counts).sum(axis=0) / total
    out: FeatureStats = {
        "min": np.min(np.stack([s["min"] for s in stats]), axis=0),
        "max": np.max(np.stack([s["max"] for s in stats]), axis=0),
        "mean": mean, "std": np.sqrt(variance),
        "count": total.astype(np.int64),
    }
    for key in QUANTILE_KEYS:
        out[key] = (np.stack([s[key] for s in stats]) * counts).sum(axis=0) / total
    return out


def aggregate(episodes: Sequence[Mapping[str, FeatureStats]]) -> dict[str, FeatureStats]:
    """Merge every feature's statistics over episodes."""
    keys = sorted({k for ep in episodes for k in ep})
    return {k: aggregate_feature([ep[k] for ep in episodes if k in ep]) for k in keys}


def stats_json(stats: Mapping[str, FeatureStats]) -> dict[str, dict[str, Any]]:
    """The statistics as plain JSON data (nested lists), as ``stats.json`` holds them."""
    return {feature: {k: v.tolist() for k, v in s.items()} for feature, s in stats.items()}


def stats_of_json(data: Mapping[str, Mapping[str, Any]]) -> dict[str, FeatureStats]:
    """:func:`stats_json` read back."""
    return {feature: {k: np.array(v, np.int64 if k == "count" else np.float64)
                      for k, v in s.items()} for feature, s in data.items()}


def episode_columns(stats: Mapping[str, FeatureStats]) -> dict[str, Any]:
    """The ``stats/<feature>/<stat>`` columns of an episode's row in ``meta/episodes``."""
    return {f"stats/{feature}/{k}": v.tolist() for feature, s in stats.items()
            for k, v in s.items()}
