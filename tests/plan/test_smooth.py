"""hapdata.plan.smooth: shortcuts and rounded corners never cost more than allowed."""

from __future__ import annotations

import numpy as np

from hapdata.grid import PAPER_GRID
from hapdata.plan import path_cost, round_corners, segment_costs, shortcut


def test_shortcut_and_rounding_never_cost_more_than_allowed() -> None:
    rng = np.random.default_rng(0)
    blocked = np.zeros(PAPER_GRID.shape, np.uint8)
    blocked[60:140, 95:105] = 1
    cost = 0.05 + rng.random(PAPER_GRID.shape)
    xy = np.array([[0.0, -2.5], [1.0, -2.5], [1.5, 0.0], [2.5, 1.0], [3.0, 3.0], [4.0, 4.0]])
    before = path_cost(xy, cost, PAPER_GRID, blocked=blocked)
    short = shortcut(xy, cost, PAPER_GRID, blocked=blocked)
    assert np.array_equal(short[0], xy[0])
    assert np.array_equal(short[-1], xy[-1])
    assert path_cost(short, cost, PAPER_GRID, blocked=blocked) <= before * (1 + 1e-12)
    rounded = round_corners(xy, cost, PAPER_GRID, radius_m=0.5, blocked=blocked,
                            max_cost=before * 1.02)
    assert len(rounded) > len(xy)
    assert np.isfinite(segment_costs(rounded, cost, PAPER_GRID, blocked=blocked)).all()
    assert path_cost(rounded, cost, PAPER_GRID, blocked=blocked) <= before * 1.02
    # Over budget: unchanged.
    same = round_corners(xy, cost, PAPER_GRID, radius_m=0.5, blocked=blocked,
                         max_cost=0.0)
    np.testing.assert_array_equal(same, xy)
