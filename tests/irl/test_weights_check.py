"""The check that can fail, small: RTIRL recovers known weights from their own RRT* expert.

30 synthetic learning demonstrations (3 carved out for validation) made by RRT* on w*
(``hapdata.irl.weights_check``), 10 epochs of 5 updates, one 10,000-iteration plan per
demonstration; ~40 s of CPU in one process. The benchmark (benchmarks/irl.py) runs the
full size (250 demonstrations, the authors' 3 plans per demonstration) with RTIRL and RLT.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.irl.weights_check import RecoveryOptions, recovery_check

MIN_COSINE = 0.95
MU_TOLERANCE = 0.10


@pytest.mark.slow
def test_rtirl_recovers_known_weights(tmp_path: Path) -> None:
    options = RecoveryOptions(learning=30, test=12, method="rtirl", test_repetitions=2,
                              irl={"epochs": 10, "batch_size": 6, "repetitions": 1,
                                   "iterations": 10000})
    result = recovery_check(tmp_path, options, workers=1, progress="never")
    # the random start is far from w*; learning brings it within the bar...
    assert result.initial_cosine < 0.8
    assert result.cosine >= MIN_COSINE, (result.learned_weights, result.true_weights)
    # ...and RRT* on the learned weights imitates held-out demonstrations as well as on w*
    assert result.mu_ratio <= 1.0 + MU_TOLERANCE, (result.mu_learned_m, result.mu_true_m)
    assert result.passed(MIN_COSINE, MU_TOLERANCE)
