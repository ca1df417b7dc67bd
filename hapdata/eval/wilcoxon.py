"""The Wilcoxon signed-rank test of paired differences, two-sided (no scipy at run time).

``signed_rank_test(d)`` asks whether the per-episode differences ``d = approach − baseline``
are symmetric about 0 (no shift between the two approaches). It follows
``scipy.stats.wilcoxon(d)``'s defaults, and is tested against it (tests/eval/test_wilcoxon.py):

- **Zeros** (episodes where both approaches score the same) are dropped before ranking
  (``zero_method='wilcox'``); ``n`` counts the differences left, ``zeros`` those dropped.
- The absolute differences are ranked 1..n, **ties** sharing their mean rank.
- **Exact** p-value from the null distribution of the rank sum (every sign pattern equally
  likely) when ``n <= EXACT_MAX_N`` and there are neither ties nor zeros: the distribution
  assumes the ranks 1..n, which ties and dropped zeros break.
- Otherwise the **normal approximation**: mean n(n + 1)/4, variance
  n(n + 1)(2n + 1)/24 − Σ(t³ − t)/48 over the groups of t tied ranks, and a continuity
  correction of 0.5 towards the mean (scipy's ``correction=True``; scipy's default is
  ``False``, which gives slightly smaller p-values on the same data).
- The statistic is min(W+, W−), the smaller of the rank sums of the positive and the
  negative differences (scipy's two-sided statistic); the p-value is two-sided.

Differences compare by exact equality (ties and zeros are the values that are equal as
floats). No difference left (every episode a tie, or none): ``p_value`` is NaN.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

EXACT_MAX_N = 50
"""Largest number of nonzero differences with an exact p-value (scipy's limit too)."""

TestMethod = Literal["exact", "normal", "none"]


@dataclass(frozen=True)
class SignedRankTest:
    """The outcome of :func:`signed_rank_test`."""

    n: int
    """Nonzero differences ranked (zeros dropped)."""
    zeros: int
    """Zero differences dropped."""
    statistic: float
    """min(W+, W−): the smaller sum of the ranks of the positive or the negative differences."""
    p_value: float
    """Two-sided p-value (NaN when ``n == 0``)."""
    method: TestMethod
    """``exact`` (the null distribution), ``normal`` (the approximation) or ``none`` (n = 0)."""


@functools.lru_cache(maxsize=64)
def rank_sum_counts(n: int) -> tuple[int, ...]:
    """``counts[k]``: how many of the 2**n sign patterns of the ranks 1..n give W+ = k.

    The number of subsets of {1, ..., n} summing to k, by dynamic programming over the ranks
    (Python integers: exact for any n)."""
    counts = [1]
    for rank in range(1, n + 1):
        grown = [*counts, *([0] * rank)]
        for k, c in enumerate(counts):
            grown[k + rank] += c
        counts = grown
    return tuple(counts)


def exact_p_value(w: int, n: int) -> float:
    """Two-sided exact p-value of the rank sum ``w`` of ``n`` untied nonzero differences:
    2·P(W ≤ min(w, w')) with w' = n(n + 1)/2 − w, at most 1 (the null distribution is
    symmetric)."""
    counts = rank_sum_counts(n)
    low = min(w, n * (n + 1) // 2 - w)
    tail = sum(counts[: low + 1])
    return min(1.0, 2 * tail / 2**n)


def normal_p_value(w_plus: float, n: int, tie_sizes: npt.NDArray[np.int64]) -> float:
    """Two-sided p-value of W+ by the normal approximation, with the tie correction of the
    variance and a continuity correction of 0.5 towards the mean."""
    mean = n * (n + 1) / 4
    var = n * (n + 1) * (2 * n + 1) / 24 - float(np.sum(tie_sizes**3 - tie_sizes)) / 48
    # (var > 0 for n >= 1 even when every difference ties: n(n + 1)(3n + 3)/48 at least)
    shift = w_plus - mean
    correction = 0.5 * math.copysign(1.0, shift) if shift != 0 else 0.0
    z = (shift - correction) / math.sqrt(var)
    # 2·P(Z > |z|) = erfc(|z|/√2): erfc keeps its precision in the far tail.
    return min(1.0, math.erfc(abs(z) / math.sqrt(2)))


def ranks(values: npt.NDArray[np.float64]) -> tuple[npt.NDArray[np.float64],
                                                    npt.NDArray[np.int64]]:
    """``(ranks, sizes of the tie groups)``: ranks 1..n of ``values``, ties sharing their
    mean rank (scipy's ``rankdata(method='average')``)."""
    order = np.argsort(values, kind="stable")
    ordered = values[order]
    starts = np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1]])
    sizes = np.diff(np.r_[starts, len(values)])
    mean_rank = starts + (sizes + 1) / 2  # ranks starts+1 .. starts+size, averaged
    out = np.empty(len(values), dtype=np.float64)
    out[order] = np.repeat(mean_rank, sizes)
    return out, sizes.astype(np.int64)


def signed_rank_test(differences: npt.ArrayLike) -> SignedRankTest:
    """The two-sided Wilcoxon signed-rank test of ``differences`` (finite values; NaN
    and infinite values are left out)."""
    d = np.asarray(differences, dtype=np.float64).ravel()
    d = d[np.isfinite(d)]
    nonzero = d[d != 0]
    zeros = len(d) - len(nonzero)
    n = len(nonzero)
    if n == 0:
        return SignedRankTest(0, zeros, math.nan, math.nan, "none")
    r, sizes = ranks(np.abs(nonzero))
    w_plus = float(np.sum(r[nonzero > 0]))
    w_minus = n * (n + 1) / 2 - w_plus
    statistic = min(w_plus, w_minus)
    ties = bool(np.any(sizes > 1))
    if n <= EXACT_MAX_N and not ties and zeros == 0:
        # Without ties the ranks are the integers 1..n, so W+ is a whole number.
        return SignedRankTest(n, zeros, statistic, exact_p_value(round(w_plus), n), "exact")
    return SignedRankTest(n, zeros, statistic, normal_p_value(w_plus, n, sizes[sizes > 1]),
                          "normal")


def holm(p_values: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Holm's step-down adjustment of a family of p-values (NaNs stay NaN and are not
    counted in the family): the k-th smallest of m becomes max over j ≤ k of
    min(1, (m − j + 1)·p_(j)). Rejecting where the adjusted value is below α keeps the
    chance of any false rejection in the family below α."""
    p = np.asarray(p_values, dtype=np.float64).ravel()
    out = np.full(len(p), math.nan)
    valid = np.flatnonzero(np.isfinite(p))
    m = len(valid)
    if m == 0:
        return out
    order = valid[np.argsort(p[valid], kind="stable")]
    scaled = np.minimum(1.0, (m - np.arange(m)) * p[order])
    out[order] = np.maximum.accumulate(scaled)
    return out
