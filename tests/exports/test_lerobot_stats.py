"""hapdata.exports.lerobot_stats: LeRobot's statistics, exact per episode, merged as LeRobot
merges them."""

from __future__ import annotations

import numpy as np
import pytest

from hapdata.exports import lerobot_stats as st


def test_vector_stats_are_numpys() -> None:
    a = np.random.default_rng(0).normal(size=(50, 3))
    s = st.vector_stats(a)
    np.testing.assert_array_equal(s["min"], a.min(axis=0))
    np.testing.assert_array_equal(s["std"], a.std(axis=0))
    np.testing.assert_array_equal(s["q10"], np.quantile(a, 0.10, axis=0))
    assert s["count"].tolist() == [50]
    assert st.vector_stats(np.arange(4))["mean"].shape == (1,)
    assert set(s) == set(st.STAT_KEYS)


def test_image_stats_are_exact_per_channel_in_unit_range() -> None:
    rng = np.random.default_rng(1)
    images = rng.choice(np.array([0, 63, 102, 204], np.uint8), size=(4, 9, 7, 2),
                        p=[0.7, 0.1, 0.1, 0.1])
    s = st.image_stats(images)
    assert s["count"].tolist() == [4]
    for c in range(2):
        v = images[..., c].reshape(-1).astype(np.float64) / 255.0
        for key, q in zip(st.QUANTILE_KEYS, st.QUANTILES, strict=True):
            assert s[key][c, 0, 0] == pytest.approx(np.quantile(v, q), abs=1e-12)
        assert s["mean"][c, 0, 0] == pytest.approx(v.mean())
        assert s["std"][c, 0, 0] == pytest.approx(v.std())
        assert (s["min"][c, 0, 0], s["max"][c, 0, 0]) == (v.min(), v.max())
    assert s["mean"].shape == (2, 1, 1)


def test_merging_gives_the_stats_of_the_concatenation() -> None:
    rng = np.random.default_rng(2)
    parts = [rng.normal(size=(n, 2)) for n in (3, 10, 1)]
    merged = st.aggregate([{"f": st.vector_stats(p)} for p in parts])["f"]
    whole = st.vector_stats(np.concatenate(parts))
    for key in ("min", "max", "mean", "std", "count"):
        np.testing.assert_allclose(merged[key], whole[key], rtol=1e-12)
    # Quantiles merge as LeRobot merges them: the count-weighted mean.
    expect = sum(st.vector_stats(p)["q50"] * len(p) for p in parts) / 14
    np.testing.assert_allclose(merged["q50"], expect)


def test_merging_pairwise_is_merging_all_at_once() -> None:
    rng = np.random.default_rng(3)
    eps = [{"f": st.vector_stats(rng.normal(size=(n, 3)))} for n in (4, 7, 2, 9)]
    running = eps[0]["f"]
    for ep in eps[1:]:
        running = st.aggregate_feature([running, ep["f"]])
    at_once = st.aggregate(eps)["f"]
    for key in st.STAT_KEYS:
        np.testing.assert_allclose(running[key], at_once[key], rtol=1e-12)


def test_json_round_trip() -> None:
    s = {"img": st.image_stats(np.zeros((2, 3, 3, 3), np.uint8)),
         "v": st.vector_stats(np.ones((3, 2)))}
    back = st.stats_of_json(st.stats_json(s))
    for f, stats in s.items():
        for k, v in stats.items():
            np.testing.assert_array_equal(back[f][k], v)
    assert st.episode_columns(s)["stats/img/mean"] == [[[0.0]], [[0.0]], [[0.0]]]
