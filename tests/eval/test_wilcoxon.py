"""The Wilcoxon signed-rank test and Holm's adjustment (hapdata.eval.wilcoxon) against
scipy.stats.wilcoxon and a brute-force reference.

Tolerances: the exact p-values agree with scipy's ``method='exact'`` to 1e-12; the normal
approximation agrees with scipy's ``method='asymptotic', correction=True`` (the same
approximation) to 1e-9. The approximation itself is within 0.017 of the exact p-value at
n = 10 and within 0.0034 at n = 50 (measured over every W+ and asserted below).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from hapdata.eval.wilcoxon import (
    EXACT_MAX_N,
    exact_p_value,
    holm,
    normal_p_value,
    rank_sum_counts,
    ranks,
    signed_rank_test,
)

NO_TIES = np.empty(0, dtype=np.int64)


@st.composite
def distinct_differences(draw: st.DrawFn, max_n: int = EXACT_MAX_N) -> np.ndarray:
    """Nonzero differences with distinct absolute values (the exact test's case)."""
    n = draw(st.integers(1, max_n))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    magnitudes = rng.permutation(np.arange(1, n + 1)) * 0.01 + rng.uniform(0, 0.005, n)
    shift = draw(st.floats(-0.7, 0.7))
    signs = np.where(rng.uniform(size=n) < 0.5 + shift / 2, 1.0, -1.0)
    return np.asarray(signs * magnitudes)


@st.composite
def tied_differences(draw: st.DrawFn) -> np.ndarray:
    """Differences on a coarse grid: ties and zeros are common."""
    n = draw(st.integers(1, 120))
    return np.asarray(draw(st.lists(st.integers(-6, 6), min_size=n, max_size=n)),
                      dtype=np.float64) * 0.05


def test_the_null_distribution_counts_every_sign_pattern() -> None:
    assert rank_sum_counts(0) == (1,)
    assert rank_sum_counts(3) == (1, 1, 1, 2, 1, 1, 1)  # {}, {1}, {2}, {3}|{1,2}, ...
    for n in (1, 5, 12, 50):
        counts = rank_sum_counts(n)
        assert sum(counts) == 2**n
        assert len(counts) == n * (n + 1) // 2 + 1
        assert counts == counts[::-1]  # W+ and W− are alike under the null
    # brute force over the 2**8 sign patterns
    n = 8
    brute = [0] * (n * (n + 1) // 2 + 1)
    for signs in itertools.product((0, 1), repeat=n):
        brute[sum(r for r, s in zip(range(1, n + 1), signs, strict=True) if s)] += 1
    assert tuple(brute) == rank_sum_counts(n)


def test_ranks_share_their_mean_rank() -> None:
    r, sizes = ranks(np.array([0.3, 0.1, 0.3, 0.2, 0.3]))
    assert r.tolist() == [4.0, 1.0, 4.0, 2.0, 4.0]
    assert sorted(sizes.tolist()) == [1, 1, 3]
    values = np.random.default_rng(0).integers(0, 5, 40).astype(np.float64)
    np.testing.assert_array_equal(ranks(values)[0], stats.rankdata(values))


@settings(max_examples=300, deadline=None)
@given(distinct_differences())
def test_exact_p_values_match_scipy(d: np.ndarray) -> None:
    ours = signed_rank_test(d)
    ref = stats.wilcoxon(d, method="exact")
    assert ours.method == "exact"
    assert ours.n == len(d)
    assert ours.zeros == 0
    assert ours.statistic == ref.statistic
    assert ours.p_value == pytest.approx(ref.pvalue, rel=1e-12, abs=1e-15)
    # ... which is what scipy's default ('auto') does without ties or zeros
    assert ours.p_value == pytest.approx(stats.wilcoxon(d).pvalue, rel=1e-12, abs=1e-15)


@settings(max_examples=300, deadline=None)
@given(tied_differences())
def test_normal_approximation_matches_scipy_with_ties_and_zeros(d: np.ndarray) -> None:
    ours = signed_rank_test(d)
    nonzero = d[d != 0]
    assert ours.zeros == len(d) - len(nonzero)
    assert ours.n == len(nonzero)
    if len(nonzero) == 0:
        assert ours.method == "none"
        assert math.isnan(ours.p_value)
        return
    ties = len(np.unique(np.abs(nonzero))) < len(nonzero)
    if len(nonzero) <= EXACT_MAX_N and not ties and ours.zeros == 0:
        assert ours.method == "exact"
        ref = stats.wilcoxon(d, method="exact")
    else:
        assert ours.method == "normal"
        ref = stats.wilcoxon(d, method="asymptotic", correction=True)
    assert ours.statistic == pytest.approx(ref.statistic, rel=1e-12)
    assert ours.p_value == pytest.approx(ref.pvalue, rel=1e-9, abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(distinct_differences(max_n=300).filter(lambda d: len(d) > EXACT_MAX_N))
def test_more_than_50_differences_use_the_normal_approximation(d: np.ndarray) -> None:
    ours = signed_rank_test(d)
    assert ours.method == "normal"
    ref = stats.wilcoxon(d, method="asymptotic", correction=True)
    assert ours.p_value == pytest.approx(ref.pvalue, rel=1e-9, abs=1e-12)
    # scipy's default ('auto') goes asymptotic above 50 too, without the correction
    assert stats.wilcoxon(d).pvalue <= ours.p_value + 1e-12


def test_the_approximation_is_close_to_the_exact_p_value() -> None:
    """The error of the normal approximation (with its continuity correction), over every
    possible W+: what a report's p-value can be off by when ties or zeros force it."""
    for n, bound in ((10, 0.017), (20, 0.0084), (50, 0.0034)):
        worst = max(abs(exact_p_value(w, n) - normal_p_value(float(w), n, NO_TIES))
                    for w in range(n * (n + 1) // 2 + 1))
        assert worst < bound, (n, worst)


def test_zeros_are_dropped_and_non_finite_values_left_out() -> None:
    d = np.array([0.0, 0.0, 0.3, -0.1, 0.25, 0.4, np.nan, np.inf, 0.5])
    ours = signed_rank_test(d)
    assert (ours.n, ours.zeros, ours.method) == (5, 2, "normal")
    ref = stats.wilcoxon(d[np.isfinite(d)], method="asymptotic", correction=True)
    assert ours.p_value == pytest.approx(ref.pvalue, rel=1e-12)
    assert signed_rank_test([0.0, 0.0]).method == "none"
    assert math.isnan(signed_rank_test([]).p_value)


def test_a_clear_shift_is_significant_and_no_shift_is_not() -> None:
    rng = np.random.default_rng(7)
    assert signed_rank_test(rng.normal(-0.2, 0.1, 40)).p_value < 1e-6
    assert signed_rank_test(rng.normal(0.0, 0.1, 40)).p_value > 0.05
    # the sign does not matter to a two-sided test
    d = rng.normal(0.05, 0.1, 30)
    assert signed_rank_test(d).p_value == pytest.approx(signed_rank_test(-d).p_value,
                                                        rel=1e-12)


def holm_reference(p: list[float]) -> list[float]:
    """Holm by its definition: the k-th smallest of m p-values becomes
    max_{j <= k} min(1, (m − j + 1) p_(j))."""
    m = len(p)
    order = sorted(range(m), key=lambda i: p[i])
    out = [0.0] * m
    for k, i in enumerate(order):
        out[i] = max(min(1.0, (m - j) * p[order[j]]) for j in range(k + 1))
    return out


def test_holm_on_a_hand_example_and_nans() -> None:
    assert holm([0.01, 0.04, 0.03, 0.2]).tolist() == pytest.approx([0.04, 0.09, 0.09, 0.2])
    out = holm([0.01, math.nan, 0.02])
    assert out[0] == pytest.approx(0.02)
    assert math.isnan(out[1])
    assert out[2] == pytest.approx(0.02)
    assert holm([]).shape == (0,)


@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=30))
def test_holm_matches_its_definition(p: list[float]) -> None:
    ours = holm(p)
    np.testing.assert_allclose(ours, holm_reference(p), rtol=1e-12, atol=0)
    assert np.all(ours >= np.asarray(p) - 1e-15)
    assert np.all(ours <= 1.0)
