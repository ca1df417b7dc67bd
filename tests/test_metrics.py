"""hapdata.metrics: resampling, the paper's μ (by hand too), lengths near people and the
distance from a path to points (exact)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hapdata.metrics import (
    length_within,
    mean_closest_distance,
    mu,
    path_length,
    polyline_point_distance,
    resample_polyline,
)


def test_resample_keeps_ends_and_spacing() -> None:
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.5]])
    out = resample_polyline(xy, 0.1)
    np.testing.assert_allclose(out[0], xy[0])
    np.testing.assert_allclose(out[-1], xy[-1])
    gaps = np.linalg.norm(np.diff(out, axis=0), axis=1)
    np.testing.assert_allclose(gaps, 0.1, atol=1e-12)
    assert len(out) == 16


def test_resample_degenerate_and_bad_input() -> None:
    assert resample_polyline([[1.0, 2.0], [1.0, 2.0]], 0.05).shape == (1, 2)
    with pytest.raises(ValueError):
        resample_polyline(np.zeros((0, 2)), 0.05)
    with pytest.raises(ValueError):
        resample_polyline([[0.0, 0.0], [1.0, 0.0]], 0.0)


def test_mu_of_parallel_segments_is_their_offset() -> None:
    a = np.array([[0.0, 0.0], [2.0, 0.0]])
    b = a + np.array([0.0, 0.3])
    assert mu(a, b) == pytest.approx(0.3)
    assert mu(a, a) == 0.0


def test_mean_closest_distance_is_asymmetric() -> None:
    short = np.array([[0.0, 0.0]])
    long = np.array([[0.0, 0.0], [1.0, 0.0]])
    assert mean_closest_distance(short, long) == 0.0
    assert mean_closest_distance(long, short) == pytest.approx(0.5)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=2, max_size=6),
       st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=2, max_size=6))
def test_mu_symmetric_and_nonnegative(a: list[tuple[float, float]],
                                      b: list[tuple[float, float]]) -> None:
    assert mu(a, b) == pytest.approx(mu(b, a))
    assert mu(a, b) >= 0.0


A = np.array([[0.0, 0.0], [2.0, 0.0]])
B = np.array([[0.0, 1.0], [2.0, 1.0], [2.0, 3.0]])


def test_mu_of_a_path_with_itself_is_zero() -> None:
    assert mu(A, A) == 0.0
    assert mu(B, B) == 0.0


def test_mu_by_hand_on_two_small_polylines() -> None:
    # At a 1 m spacing A is (0,0) (1,0) (2,0), every point 1 m from B: D(A, B) = 1.
    # B is (0,1) (1,1) (2,1) (2,2) (2,3), at 1, 1, 1, 2, 3 m from A: D(B, A) = 8 / 5.
    assert mu(A, B, spacing_m=1.0) == pytest.approx((1.0 + 8.0 / 5.0) / 2.0)
    assert mu(B, A, spacing_m=1.0) == pytest.approx(1.3)


def test_mu_does_not_depend_on_point_density() -> None:
    dense = np.array([[0.0, 1.0], [0.5, 1.0], [1.0, 1.0], [1.7, 1.0], [2.0, 1.0], [2.0, 3.0]])
    assert mu(A, dense, spacing_m=1.0) == pytest.approx(mu(A, B, spacing_m=1.0))
    assert mu(A, dense) == pytest.approx(mu(A, B), abs=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=1, max_size=5),
       st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=1, max_size=5))
def test_mu_is_symmetric(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> None:
    assert mu(a, b) == pytest.approx(mu(b, a), abs=1e-12)


def test_length_within_a_disc_is_the_chord() -> None:
    path = [[-2.0, 0.3], [2.0, 0.3]]
    assert length_within(path, [[0.0, 0.0]], 0.45) == pytest.approx(2 * math.sqrt(0.45**2 - 0.09))
    assert length_within(path, [[0.0, 0.0]], 0.2) == 0.0
    assert length_within(path, np.zeros((0, 2)), 1.0) == 0.0


def test_length_within_counts_overlapping_discs_once() -> None:
    path = [[-2.0, 0.0], [0.2, 0.0], [2.0, 0.0]]  # a vertex inside both discs
    assert length_within(path, [[0.0, 0.0], [0.5, 0.0]], 0.5) == pytest.approx(1.5)


def test_length_within_a_path_inside_is_its_length() -> None:
    path = [[0.1, 0.0], [0.0, 0.2], [-0.1, -0.1], [-0.1, -0.1]]  # a repeated point too
    assert length_within(path, [[0.0, 0.0]], 1.0) == pytest.approx(path_length(path))


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=2, max_size=6),
       st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=1, max_size=3),
       st.floats(0.05, 2.0))
def test_length_within_matches_dense_sampling(path: list[tuple[float, float]],
                                              centres: list[tuple[float, float]],
                                              radius: float) -> None:
    exact = length_within(path, centres, radius)
    dense = resample_polyline(path, 0.001)
    mid = 0.5 * (dense[1:] + dense[:-1])
    seg = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    d = np.linalg.norm(mid[:, None, :] - np.asarray(centres)[None], axis=2).min(axis=1)
    assert 0.0 <= exact <= path_length(path) + 1e-9
    assert exact == pytest.approx(float(seg[d <= radius].sum()), abs=0.01)


def test_polyline_distance_uses_segments() -> None:
    path = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert polyline_point_distance(path, np.array([[5.0, 2.0], [20.0, 0.0]])) == \
        pytest.approx(2.0)
    assert math.isnan(polyline_point_distance(path, np.zeros((0, 2))))
