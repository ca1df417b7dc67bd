"""Bootstrap confidence intervals of a mean or a median, and Wilson intervals of a share.

``bootstrap_interval(values, "mean", BootstrapOptions())`` resamples the values with
replacement ``resamples`` times and returns the **BCa** (bias-corrected and accelerated)
interval of the statistic (Efron 1987), or the plain percentile interval with
``method='percentile'``. Both follow ``scipy.stats.bootstrap`` (one sample, its
``method='BCa'`` / ``'percentile'``), and draw the same resamples from the same seed:
``numpy.random.default_rng(seed).integers(0, n, (resamples, n))``, so the tests compare the
two to floating-point precision (tests/eval/test_bootstrap.py).

Every interval starts from a fresh generator seeded with ``seed``: an interval is the same
whichever other approaches, sets or metrics a report holds, and intervals of equally many
values share their resamples (common random numbers, which keeps the comparisons of
approaches from differing by resampling noise alone). A **paired** interval is the
interval of the per-episode differences: resampling them resamples the episodes, each with
both of its values.

BCa, as scipy computes it: the bias correction z0 = Φ⁻¹(share of resampled statistics below
the sample's, ties counted half), the acceleration a from the jackknife (the statistic of
the n leave-one-out samples), and the interval the percentiles Φ(z0 + (z0 + z)/(1 − a(z0 +
z))) of the resampled statistics, z = Φ⁻¹(α/2) and Φ⁻¹(1 − α/2). Where scipy would give NaN,
this module gives an interval instead: a jackknife without spread (a median of many equal
values) takes a = 0 (the bias-corrected percentile interval), a bias correction at ±∞
falls back to the percentile interval, and values all equal give the point itself. Fewer
than two values give NaN.

The Wilson score interval of a share k / n (:func:`wilson_interval`) needs no resampling; it
stays inside [0, 1] and has a width at 0 % and 100 % (where a bootstrap would collapse to
the point).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import Literal

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError

Statistic = Literal["mean", "median"]
IntervalMethod = Literal["BCa", "percentile"]

_NORMAL = NormalDist()


@dataclass(frozen=True)
class BootstrapOptions:
    """How the report's intervals are computed; saved in ``report.json``."""

    resamples: int = 10_000
    """Bootstrap resamples per interval (scipy's default is 9,999)."""
    seed: int = 0
    """Seed of every interval's generator (``numpy.random.default_rng(seed)``)."""
    level: float = 0.95
    """Confidence level of the intervals."""
    method: IntervalMethod = "BCa"
    """``BCa`` (bias-corrected and accelerated) or ``percentile``."""

    def __post_init__(self) -> None:
        if self.resamples < 100:
            raise ConfigError(f"resamples: {self.resamples} is too few for a "
                              f"{self.level:.0%} interval (at least 100)")
        if not 0 < self.level < 1:
            raise ConfigError(f"level: {self.level} is not between 0 and 1")
        if self.method not in ("BCa", "percentile"):
            raise ConfigError(f"method: {self.method!r} is not BCa or percentile")
        if self.seed < 0:
            raise ConfigError(f"seed: {self.seed} is negative")

    def to_dict(self) -> dict[str, object]:
        return {"resamples": self.resamples, "seed": self.seed, "level": self.level,
                "method": self.method}


def _statistic(values: npt.NDArray[np.float64], statistic: Statistic
               ) -> npt.NDArray[np.float64]:
    """The statistic along the last axis."""
    out = np.mean(values, axis=-1) if statistic == "mean" else np.median(values, axis=-1)
    return np.asarray(out, dtype=np.float64)


DEFAULT_BOOTSTRAP = BootstrapOptions()
"""The report's default: 10,000 resamples, seed 0, 95 %, BCa."""

CHUNK_VALUES = 1 << 21
"""Resampled values held at once (16 MiB of float64): the resamples are drawn and reduced
in blocks of rows, which draw the same numbers as one call (numpy's bounded int64 draws
use no buffer), so memory stays bounded whatever n and ``resamples``."""


def bootstrap_distribution(values: npt.NDArray[np.float64],
                           statistics: Sequence[Statistic], options: BootstrapOptions
                           ) -> dict[Statistic, npt.NDArray[np.float64]]:
    """Each statistic of each of the ``options.resamples`` resamples of ``values`` (the
    same resamples for every statistic)."""
    n = len(values)
    rng = np.random.default_rng(options.seed)
    out = {s: np.empty(options.resamples) for s in statistics}
    rows = max(1, CHUNK_VALUES // n)
    for start in range(0, options.resamples, rows):
        stop = min(options.resamples, start + rows)
        block = values[rng.integers(0, n, (stop - start, n))]
        for s in statistics:
            out[s][start:stop] = _statistic(block, s)
    return out


def jackknife(values: npt.NDArray[np.float64], statistic: Statistic
              ) -> npt.NDArray[np.float64]:
    """The statistic of the ``n`` samples that leave one value out (``n >= 2``), in the
    values' order, without building the n x (n − 1) samples."""
    n = len(values)
    if statistic == "mean":
        return (np.sum(values) - values) / (n - 1)
    order = np.argsort(values, kind="stable")
    s = values[order]
    pos = np.empty(n, dtype=np.int64)
    pos[order] = np.arange(n)  # where each value sits in the sorted order

    def kth(j: int) -> npt.NDArray[np.float64]:
        """The j-th smallest of the values left after removing each one."""
        return np.asarray(s[j + (j >= pos)], dtype=np.float64)

    m = n - 1
    if m % 2:
        return kth(m // 2)
    return (kth(m // 2 - 1) + kth(m // 2)) / 2


def bca_levels(values: npt.NDArray[np.float64], theta_b: npt.NDArray[np.float64],
               statistic: Statistic, level: float) -> tuple[float, float] | None:
    """BCa's adjusted percentile levels (in [0, 1]), or None where the bias correction is
    infinite (every resampled statistic on one side of the sample's)."""
    theta = float(_statistic(values, statistic))
    below = (np.count_nonzero(theta_b < theta) + np.count_nonzero(theta_b <= theta)) / 2
    share = below / len(theta_b)
    if share <= 0 or share >= 1:
        return None
    z0 = _NORMAL.inv_cdf(share)
    jack = jackknife(values, statistic)
    dev = jack.mean() - jack
    spread = float(np.sum(dev**2))
    a = float(np.sum(dev**3)) / (6 * spread**1.5) if spread > 0 else 0.0
    alpha = (1 - level) / 2
    low, high = (_NORMAL.cdf(z0 + (z0 + z) / (1 - a * (z0 + z)))
                 for z in (_NORMAL.inv_cdf(alpha), _NORMAL.inv_cdf(1 - alpha)))
    return low, high


def bootstrap_intervals(values: npt.ArrayLike, statistics: Sequence[Statistic],
                        options: BootstrapOptions = DEFAULT_BOOTSTRAP
                        ) -> dict[Statistic, tuple[float, float]]:
    """``{statistic: (low, high)}``: the ``options.level`` bootstrap intervals of the
    finite ``values`` (from the same resamples; NaN, NaN for fewer than two values)."""
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if len(v) < 2:
        return dict.fromkeys(statistics, (math.nan, math.nan))
    if np.all(v == v[0]):
        return dict.fromkeys(statistics, (float(v[0]), float(v[0])))
    dist = bootstrap_distribution(v, statistics, options)
    alpha = (1 - options.level) / 2
    out: dict[Statistic, tuple[float, float]] = {}
    for s, theta_b in dist.items():
        levels = (bca_levels(v, theta_b, s, options.level) if options.method == "BCa"
                  else None) or (alpha, 1 - alpha)
        low, high = np.percentile(theta_b, [100 * levels[0], 100 * levels[1]])
        out[s] = float(low), float(high)
    return out


def bootstrap_interval(values: npt.ArrayLike, statistic: Statistic,
                       options: BootstrapOptions = DEFAULT_BOOTSTRAP
                       ) -> tuple[float, float]:
    """``(low, high)``: the ``options.level`` bootstrap interval of the ``statistic`` of the
    finite ``values`` (NaN, NaN for fewer than two)."""
    return bootstrap_intervals(values, (statistic,), options)[statistic]


def wilson_interval(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of the share ``k / n`` (NaN, NaN for ``n == 0``)."""
    if n == 0:
        return math.nan, math.nan
    z = _NORMAL.inv_cdf(1 - (1 - level) / 2)
    p = k / n
    denom = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2))
    return max(0.0, centre - half), min(1.0, centre + half)
