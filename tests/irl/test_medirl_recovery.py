"""The check that can fail, small: a cost map learned through RRT* from RRT* demonstrations on
a known social cost plans as close to held-out demonstrations as the true cost, and ranks the
free cells like it. The benchmark (benchmarks/medirl.py check) runs a larger size.

It fails today (marked xfail, not strict, so that it reports XPASS the day it holds): at this
size the learned map's μ happens to pass (0.243 m vs the true cost's 0.321) but it ranks the
cells unlike the true cost (Spearman −0.06); at the benchmark's sizes (240 / 20) it plans at
1.7-2.6x the true cost's μ with a rank correlation of 0.3-0.46. The numbers and what was tried
are in docs/medirl.md and BENCHMARKS.md."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hapdata.irl.medirl_recovery import (
    MedirlCheckOptions,
    MedirlCheckResult,
    medirl_check,
    ranks,
    spearman,
)

MU_TOLERANCE = 0.15
MIN_SPEARMAN = 0.5


def test_ranks_share_ties() -> None:
    np.testing.assert_array_equal(ranks([3.0, 1.0, 3.0, 2.0]), [3.5, 1.0, 3.5, 2.0])


def test_spearman_is_a_rank_correlation() -> None:
    x = np.linspace(0.0, 1.0, 50)
    assert spearman(x, np.exp(5 * x)) == pytest.approx(1.0)  # any increasing map
    assert spearman(x, -x) == pytest.approx(-1.0)
    assert math.isnan(spearman(x, np.ones_like(x)))


@pytest.fixture(scope="module")
def small_check(tmp_path_factory: pytest.TempPathFactory) -> MedirlCheckResult:
    options = MedirlCheckOptions(learning=24, test=8, expert_iterations=5000,
                                 test_iterations=5000, test_repetitions=1,
                                 train={"epochs": 12, "batch_size": 4},
                                 medirl={"iterations": 3000, "val_iterations": 3000})
    return medirl_check(tmp_path_factory.mktemp("medirl-check"), options, workers=1,
                        progress="never")


@pytest.mark.slow
@pytest.mark.xfail(reason="not met: the learned map ranks cells unlike the true cost "
                          "(Spearman -0.06 here) and, at the benchmark's 240/20, plans at "
                          "1.7x the true cost's mu or more (0.423 vs 0.245 m, Spearman 0.31), "
                          "docs/medirl.md", strict=False,
                   raises=AssertionError)  # a crash still fails
def test_learned_cost_map_plans_like_the_true_cost(small_check: MedirlCheckResult) -> None:
    result = small_check
    # the untrained start plans on a flat map (length); learning must beat it...
    assert result.mu_learned_m < result.mu_uniform_m, result
    # ...and come within the bar of the expert's own cost, ranking cells like it
    assert result.mu_ratio <= 1.0 + MU_TOLERANCE, result
    assert result.spearman >= MIN_SPEARMAN, result
