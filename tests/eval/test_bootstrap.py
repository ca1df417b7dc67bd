"""Bootstrap and Wilson intervals (hapdata.eval.bootstrap) against scipy.stats.bootstrap and
scipy.stats.binomtest, their coverage, and their reproducibility."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from hapdata.errors import ConfigError
from hapdata.eval import bootstrap
from hapdata.eval.bootstrap import (
    BootstrapOptions,
    bootstrap_interval,
    bootstrap_intervals,
    jackknife,
    wilson_interval,
)


def scipy_interval(values: np.ndarray, statistic: str, options: BootstrapOptions
                   ) -> tuple[float, float]:
    res = stats.bootstrap((values,), getattr(np, statistic), n_resamples=options.resamples,
                          confidence_level=options.level, method=options.method,
                          rng=np.random.default_rng(options.seed))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


@st.composite
def samples(draw: st.DrawFn) -> np.ndarray:
    """Skewed or coarse samples (ties common in the coarse ones), 3 to 80 values."""
    n = draw(st.integers(3, 80))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["exponential", "normal", "coarse"]))
    if kind == "exponential":
        return rng.exponential(0.3, n)
    if kind == "normal":
        return rng.normal(0.0, 0.2, n)
    return np.round(rng.normal(0.0, 1.0, n))


@settings(max_examples=60, deadline=None)
@given(samples(), st.sampled_from(["mean", "median"]), st.sampled_from(["BCa", "percentile"]),
       st.integers(0, 1000))
def test_intervals_match_scipy(values: np.ndarray, statistic: str, method: str,
                               seed: int) -> None:
    """The same resamples (same seed) give scipy's interval, to rounding."""
    options = BootstrapOptions(resamples=999, seed=seed, method=method)  # type: ignore[arg-type]
    ours = bootstrap_interval(values, statistic, options)  # type: ignore[arg-type]
    if np.all(values == values[0]):
        assert ours == (values[0], values[0])
        return
    with warnings.catch_warnings():  # scipy warns where its BCa gives NaN (below)
        warnings.simplefilter("ignore")
        ref = scipy_interval(values, statistic, options)
    if math.isnan(ref[0]):
        # scipy gives up where the jackknife has no spread (a median of many equal values):
        # this module takes acceleration 0 there and still gives an interval.
        assert method == "BCa"
        assert ours[0] <= float(np.median(values)) <= ours[1]
        return
    assert ours == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_bca_and_percentile_match_scipy_at_the_report_default() -> None:
    rng = np.random.default_rng(3)
    values = rng.exponential(0.25, 50)  # a μ-like sample: skewed, positive
    for method in ("BCa", "percentile"):
        options = BootstrapOptions(method=method)
        for statistic in ("mean", "median"):
            ours = bootstrap_interval(values, statistic, options)
            assert ours == pytest.approx(scipy_interval(values, statistic, options),
                                         rel=1e-12)
    # BCa moves a skewed mean's interval up against the percentile one
    bca = bootstrap_interval(values, "mean")
    pct = bootstrap_interval(values, "mean", BootstrapOptions(method="percentile"))
    assert bca[0] > pct[0]
    assert bca[1] > pct[1]


def test_coverage_of_the_true_mean_and_median() -> None:
    """Over 300 samples of 40 values (fixed seeds: the counts are the same on every run),
    the 95 % BCa intervals cover the true mean and median about 95 % of the time: measured
    281, 287 (exponential: mean, median) and 285, 284 (normal) of 300. At a 90 % level
    the same samples give 263, 277, 270, 275, every one outside the band asserted."""
    options_for = [BootstrapOptions(resamples=2000, seed=r) for r in range(300)]
    for kind, mean, median in (("exponential", 1.0, math.log(2)), ("normal", 0.0, 0.0)):
        covered = {"mean": 0, "median": 0}
        for r, options in enumerate(options_for):
            g = np.random.default_rng(1000 + r)
            values = g.exponential(1.0, 40) if kind == "exponential" else g.normal(0.0, 1.0, 40)
            ci = bootstrap_intervals(values, ("mean", "median"), options)
            covered["mean"] += ci["mean"][0] <= mean <= ci["mean"][1]
            covered["median"] += ci["median"][0] <= median <= ci["median"][1]
        for statistic, count in covered.items():
            assert 0.925 <= count / 300 <= 0.975, (statistic, count)


def test_seeded_reproducible_and_independent_of_what_came_before() -> None:
    values = np.random.default_rng(5).exponential(0.3, 30)
    first = bootstrap_intervals(values, ("mean", "median"))
    bootstrap_interval(np.arange(17.0), "median")  # another interval in between
    assert bootstrap_intervals(values, ("mean", "median")) == first
    assert bootstrap_interval(values, "mean") == first["mean"]  # one statistic alone: alike
    other = bootstrap_intervals(values, ("mean",), BootstrapOptions(seed=1))
    assert other["mean"] != first["mean"]
    # a different seed moves the ends by resampling noise only
    assert other["mean"] == pytest.approx(first["mean"], abs=0.02)


def test_blocks_of_resamples_draw_the_same_numbers(monkeypatch: pytest.MonkeyPatch) -> None:
    """Memory is bounded by drawing the resamples in blocks; the blocks draw what one call
    draws (numpy's bounded int64 integers use no buffer)."""
    values = np.random.default_rng(8).normal(0.0, 1.0, 23)
    whole = bootstrap_intervals(values, ("mean", "median"))
    monkeypatch.setattr(bootstrap, "CHUNK_VALUES", 23 * 7 + 5)  # 7 resamples a block
    assert bootstrap_intervals(values, ("mean", "median")) == whole


def test_the_jackknife_is_the_statistic_of_each_leave_one_out_sample() -> None:
    rng = np.random.default_rng(2)
    for n in (2, 3, 4, 9, 10):
        values = np.round(rng.normal(0.0, 2.0, n))  # ties included
        got = jackknife(values, "mean")
        expected = [float(np.mean(np.delete(values, i))) for i in range(n)]
        assert got.tolist() == pytest.approx(expected, rel=1e-12, abs=1e-12)
        got = jackknife(values, "median")
        expected = [float(np.median(np.delete(values, i))) for i in range(n)]
        assert got.tolist() == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_degenerate_samples() -> None:
    assert bootstrap_interval([0.3, 0.3, 0.3], "mean") == (0.3, 0.3)
    assert all(math.isnan(v) for v in bootstrap_interval([0.3], "median"))
    assert all(math.isnan(v) for v in bootstrap_interval([], "mean"))
    # NaN values are left out, as in the report's statistics
    assert bootstrap_interval([1.0, math.nan, 2.0, 3.0], "mean") == \
        bootstrap_interval([1.0, 2.0, 3.0], "mean")
    # the jackknife of a median of mostly equal values has no spread: an interval anyway
    low, high = bootstrap_interval([0.0] * 30 + [1.0, 2.0], "median")
    assert low <= 0.0 <= high


@pytest.mark.parametrize("n", [1, 5, 20, 50, 137])
def test_wilson_matches_scipy(n: int) -> None:
    for k in range(n + 1):
        ref = stats.binomtest(k, n).proportion_ci(0.95, method="wilson")
        assert wilson_interval(k, n) == pytest.approx((ref.low, ref.high), rel=1e-12,
                                                      abs=1e-15)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_bad_options_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="resamples"):
        BootstrapOptions(resamples=10)
    with pytest.raises(ConfigError, match="level"):
        BootstrapOptions(level=1.5)
    with pytest.raises(ConfigError, match="method"):
        BootstrapOptions(method="basic")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="seed"):
        BootstrapOptions(seed=-1)
