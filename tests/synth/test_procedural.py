"""hapdata.synth.procedural: deterministic worlds, connected free space, the three kinds."""

from __future__ import annotations

import numpy as np
import pytest

from hapdata.errors import ConfigError
from hapdata.plan import reachable
from hapdata.synth.procedural import PROCEDURAL_KINDS, procedural_map


@pytest.mark.parametrize("kind", PROCEDURAL_KINDS)
def test_deterministic_and_connected(kind: str) -> None:
    for seed in range(3):
        a = procedural_map(kind, np.random.default_rng(seed))
        b = procedural_map(kind, np.random.default_rng(seed))
        np.testing.assert_array_equal(a.occupied, b.occupied)
        assert a.name == f"procedural-{kind}"
        assert a.shape == (480, 480)
        assert not (a.free & a.occupied).any()
        assert (a.free | a.occupied).all()
        # Nearly all free space is one connected region (clutter may box in a few cells).
        free_cells = np.argwhere(a.free)
        r, c = (int(v) for v in free_cells[len(free_cells) // 2])
        region = reachable(a.occupied, (r, c))
        if region.sum() < 0.5 * a.free.sum():  # started in a pocket: try another cell
            r, c = (int(v) for v in np.argwhere(a.free & ~region)[0])
            region = reachable(a.occupied, (r, c))
        assert region.sum() > 0.9 * a.free.sum()
        assert 0.01 < a.occupied.mean() < 0.95


def test_kinds_differ_and_bad_kind() -> None:
    rng = np.random.default_rng(0)
    fractions = {k: procedural_map(k, rng).occupied.mean() for k in PROCEDURAL_KINDS}
    assert fractions["corridors"] > fractions["rooms"]  # carved out of solid
    with pytest.raises(ConfigError, match="kind"):
        procedural_map("maze", rng)
