"""hapdata.spatial: every compiled primitive against its slow reference
(``tests/kernel_reference.py``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hapdata import spatial
from hapdata.grid import PAPER_GRID
from tests.kernel_reference import (
    distance_reference,
    entry_reference,
    nearest_reference,
    segment_cells,
    segment_reference,
)

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]

G = PAPER_GRID
RNG = np.random.default_rng(7)
COST = RNG.uniform(0.5, 3.0, G.shape)
BLOCKED = RNG.random(G.shape) < 0.02
BLOCKED_U8 = BLOCKED.astype(np.uint8)

coord = st.floats(-4.999, 4.999, allow_nan=False)


# --- grid traversal ------------------------------------------------------------------------


def _segment(a: tuple[float, float], b: tuple[float, float],
             use_cost: bool) -> tuple[bool, float]:
    ok, c = spatial.segment(a[0], a[1], b[0], b[1], BLOCKED_U8, COST, use_cost,
                            G.half_width_m, G.half_height_m, G.resolution_m)
    return bool(ok), float(c)


def _vertex_gap(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Distance, in cells, from the segment to the nearest grid vertex."""
    g = np.array([[(G.half_width_m + p[0]) / G.resolution_m,
                   (G.half_height_m - p[1]) / G.resolution_m] for p in (a, b)])
    lo, hi = np.floor(g.min(axis=0)), np.ceil(g.max(axis=0))
    vx, vy = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    v = np.stack([vx.ravel(), vy.ravel()], axis=1)
    d = g[1] - g[0]
    t = np.clip(((v - g[0]) @ d) / max(float(d @ d), 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(g[0] + t[:, None] * d - v, axis=1).min())


def _line_gap(p: tuple[float, float]) -> float:
    """Distance, in cells, from a point to the nearest grid line."""
    g = np.array([(G.half_width_m + p[0]) / G.resolution_m,
                  (G.half_height_m - p[1]) / G.resolution_m])
    return float(np.abs(g - np.round(g)).min())


@settings(max_examples=300, deadline=None)
@given(coord, coord, st.floats(-0.6, 0.6), st.floats(-0.6, 0.6))
def test_segment_matches_reference(ax: float, ay: float, dx: float, dy: float) -> None:
    a = (ax, ay)
    b = (min(max(ax + dx, -4.999), 4.999), min(max(ay + dy, -4.999), 4.999))
    # Through a grid vertex, or along a grid line, which of the cells touching the segment
    # only there count is down to rounding in either implementation: hypothesis likes such
    # round numbers, skip them.
    assume(_vertex_gap(a, b) > 1e-6)
    assume(_line_gap(a) > 1e-6 and _line_gap(b) > 1e-6)
    free, ref_cost = segment_reference(a, b, BLOCKED, COST, G)
    ok, c = _segment(a, b, True)
    assert ok == free
    if ok:
        assert c == pytest.approx(ref_cost, rel=1e-9, abs=1e-12)
        ok_len, length = _segment(a, b, False)
        assert ok_len
        assert length == pytest.approx(math.dist(a, b), rel=1e-12, abs=1e-15)


def test_segment_matches_reference_on_generic_segments() -> None:
    rng = np.random.default_rng(3)
    starts = rng.uniform(-4.9, 4.9, (3000, 2))
    ends = np.clip(starts + rng.uniform(-0.5, 0.5, (3000, 2)), -4.99, 4.99)
    for a, b in zip(starts, ends, strict=True):
        ta, tb = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
        free, ref_cost = segment_reference(ta, tb, BLOCKED, COST, G)
        ok, c = _segment(ta, tb, True)
        assert ok == free
        if ok:
            assert c == pytest.approx(ref_cost, rel=1e-9)


def test_segment_rejects_leaving_the_grid() -> None:
    ok, c = spatial.segment(4.9, 0.0, 5.2, 0.0, np.zeros(G.shape, np.uint8), COST, False,
                            G.half_width_m, G.half_height_m, G.resolution_m)
    assert not ok
    assert c == math.inf


def test_segment_costs_are_the_segments() -> None:
    rng = np.random.default_rng(5)
    xy = np.cumsum(rng.uniform(-0.4, 0.4, (40, 2)), axis=0).clip(-4.9, 4.9)
    out = spatial.segment_costs(xy, BLOCKED_U8, COST, True, G.half_width_m, G.half_height_m,
                                G.resolution_m)
    assert out.shape == (39,)
    for i in range(39):
        ok, c = _segment((xy[i, 0], xy[i, 1]), (xy[i + 1, 0], xy[i + 1, 1]), True)
        assert out[i] == (c if ok else math.inf)


def test_walk_as_a_ray_enters_the_first_blocked_cell_where_the_reference_does() -> None:
    # A beam: t in metres (unit direction, a cell's edge = the resolution), ending at its
    # range; y up in metres is the row coordinate downwards, hence -sin.
    rng = np.random.default_rng(11)
    res, hw, hh = G.resolution_m, G.half_width_m, G.half_height_m
    hits = 0
    for _ in range(2000):
        a = rng.uniform(-4.5, 4.5, 2)
        ang = rng.uniform(-math.pi, math.pi)
        reach = rng.uniform(0.1, 8.0)
        ux, uy = math.cos(ang), math.sin(ang)
        b = a + reach * np.array([ux, uy])
        status, t, _ = spatial.walk((hw + a[0]) / res, (hh - a[1]) / res, (hw + b[0]) / res,
                                    (hh - b[1]) / res, ux, -uy, res, reach, BLOCKED_U8, COST,
                                    False)
        ref = entry_reference((a[0], a[1]), (b[0], b[1]), BLOCKED, G)
        if status == spatial.WALK_FREE:
            assert ref == math.inf
        else:
            hits += 1
            assert t == pytest.approx(ref, rel=1e-9, abs=1e-12)
    assert hits > 500


def test_segment_cells_reference_is_a_walk_of_neighbours() -> None:
    rows, cols, lengths = segment_cells((-1.01, 0.33), (2.47, -1.9), G)
    assert lengths.sum() == pytest.approx(math.dist((-1.01, 0.33), (2.47, -1.9)))
    # Consecutive cells are 4-neighbours: the walk never skips a cell.
    steps = np.abs(np.diff(rows)) + np.abs(np.diff(cols))
    assert (steps == 1).all()


# --- lower envelope: distance transforms ---------------------------------------------------


@pytest.mark.parametrize("density", [0.0, 0.002, 0.02, 0.3, 1.0])
def test_distance_transform_matches_brute_force(density: float) -> None:
    rng = np.random.default_rng(int(density * 1000))
    for shape in ((1, 1), (1, 17), (23, 1), (31, 47)):
        mask = rng.random(shape) < density
        d = spatial.distance_to(mask, 0.05)
        brute = distance_reference(mask)
        if not mask.any():
            assert np.isinf(d).all()
            continue
        np.testing.assert_allclose(d, brute * 0.05, rtol=1e-12)
        assert (d[mask] == 0).all()
        # Squared distances in cells are exact integers.
        sq = spatial.squared_distance_cells(mask)
        np.testing.assert_array_equal(sq, np.round(brute ** 2))


@pytest.mark.parametrize("n_points", [1, 2, 7, 300])
def test_lattice_nearest_matches_brute_force(n_points: int) -> None:
    rng = np.random.default_rng(n_points)
    pts = rng.uniform(-3.0, 3.0, (n_points, 2))
    if n_points == 300:  # many points sharing x (and y) coordinates
        pts = np.round(pts, 1)
    pts = pts[np.argsort(pts[:, 0], kind="stable")]
    col_x = np.linspace(-3.5, 3.5, 23)
    row_y = np.linspace(3.5, -3.5, 37)
    out = np.empty((37, 23))
    spatial.lattice_nearest(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]),
                            col_x, row_y, out)
    for r, y in enumerate(row_y):
        for c, x in enumerate(col_x):
            _, d = nearest_reference(np.array([x, y]), pts)
            assert out[r, c] == pytest.approx(d, rel=0, abs=1e-12)


# --- bucket grid ---------------------------------------------------------------------------


@dataclass
class Index:
    nx: F64
    ny: F64
    bhead: I64
    bnext: I64
    ccount: I64
    bsize: float
    nb: int

    @classmethod
    def of(cls, xy: F64, bsize: float) -> Index:
        nb = math.ceil(10.0 / bsize)
        idx = cls(np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]),
                  np.full(nb * nb, -1, np.int64), np.full(len(xy), -1, np.int64),
                  np.zeros(spatial.coarse_cells(nb, nb), np.int64), bsize, nb)
        spatial.bucket_rebuild(len(xy), idx.nx, idx.ny, idx.bhead, idx.bnext, idx.ccount,
                               -5.0, -5.0, bsize, nb, nb)
        return idx

    def nearest(self, p: F64) -> int:
        return int(spatial.bucket_nearest(p[0], p[1], self.nx, self.ny, self.bhead,
                                          self.bnext, self.ccount, -5.0, -5.0, self.bsize,
                                          self.nb, self.nb))

    def near(self, p: F64, r: float) -> list[int]:
        out = np.zeros(len(self.nx), np.int64)
        m = spatial.bucket_near(p[0], p[1], r, self.nx, self.ny, self.bhead, self.bnext,
                                -5.0, -5.0, self.bsize, self.nb, self.nb, out)
        return sorted(int(v) for v in out[:m])


def _clouds() -> dict[str, F64]:
    rng = np.random.default_rng(1)
    uniform = rng.uniform(-5, 5, (3000, 2))
    # A narrow band (the tree of a corridor): queries far from it cross into coarse cells.
    band = np.stack([rng.uniform(-5, 5, 3000), rng.uniform(-0.3, 0.3, 3000)], axis=1)
    # Repeated points: exact ties must go to the lowest index.
    dup = np.repeat(rng.uniform(-4, 4, (200, 2)), 3, axis=0)
    return {"uniform": uniform, "band": band, "duplicates": dup,
            "one": np.array([[4.9, -4.9]])}


CLOUDS = _clouds()


@pytest.mark.parametrize("name", sorted(CLOUDS))
@pytest.mark.parametrize("bsize", [1.0, 0.25, 0.0625, 0.015625])
def test_bucket_nearest_and_near_match_brute_force(name: str, bsize: float) -> None:
    xy = CLOUDS[name]
    idx = Index.of(xy, bsize)
    rng = np.random.default_rng(2)
    # Queries outside the grid too: they start from the nearest border bucket.
    queries = np.concatenate([rng.uniform(-5, 5, (300, 2)), rng.uniform(-9, 9, (30, 2)),
                              xy[:20]])
    for p in queries:
        assert idx.nearest(p) == nearest_reference(p, xy)[0]
        d2 = ((xy - p) ** 2).sum(axis=1)
        for r in (0.05, 0.3):
            assert idx.near(p, r) == [int(v) for v in np.nonzero(d2 <= r * r)[0]]


def test_bucket_nearest_of_an_empty_grid_is_none() -> None:
    idx = Index.of(np.zeros((0, 2)), 1.0)
    assert idx.nearest(np.zeros(2)) == -1
