"""Tiny synthetic episode folders for the train tests (written with hapdata.mcapio).

Each episode is a small grid (default 48 x 48, the FCN needs multiples of 8) with a goal
disc, a few obstacle points and a label that is a 3-pixel-wide straight line from the robot
(the centre) to the goal: something a network learns a little of in two epochs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hapdata.dataset import index_dataset, write_split
from hapdata.dataset.split import Split
from hapdata.grid import AUTHORS_STYLE, GridSpec
from hapdata.mcapio import write_episode
from tests.episodes import make_episode

SIDE = 48


def synthetic_grids(rng: np.random.Generator, side: int = SIDE
                    ) -> tuple[np.ndarray, np.ndarray]:
    """``(input, label)`` uint8: obstacles, a person, a goal disc; the straight path."""
    s = AUTHORS_STYLE
    grid = np.zeros((side, side), np.uint8)
    label = np.zeros((side, side), np.uint8)
    rr, cc = np.mgrid[0:side, 0:side]
    pts = rng.integers(0, side, size=(side // 2, 2))
    grid[pts[:, 0], pts[:, 1]] = s.obstacle
    pr, pc = rng.integers(4, side - 4, size=2)
    grid[(rr - pr) ** 2 + (cc - pc) ** 2 <= 4] = s.person
    grid[pr, pc] = s.person_front
    angle = rng.uniform(0, 2 * np.pi)
    radius = rng.uniform(0.3, 0.45) * side
    gr = int(side / 2 - radius * np.sin(angle))
    gc = int(side / 2 + radius * np.cos(angle))
    centre = side // 2
    for t in np.linspace(0.0, 1.0, 4 * side):
        r = round(centre + t * (gr - centre))
        c = round(centre + t * (gc - centre))
        label[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2] = s.path
    grid[(rr - gr) ** 2 + (cc - gc) ** 2 <= 4] = s.goal
    return grid, label


def make_dataset(folder: Path, n: int, *, seed: int = 0, side: int = SIDE,
                 parts: dict[str, int] | None = None, split: str = "tiny") -> Path:
    """``n`` episodes ``ep000..`` in ``folder``, indexed, with split ``split`` whose parts
    take consecutive ids in the given counts (default: everything but 2 val, 2 test)."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    ids = [f"ep{i:03d}" for i in range(n)]
    for eid in ids:
        episode = make_episode(eid, scene=False, grids=synthetic_grids(rng, side),
                               grid=GridSpec(side, side, 0.05), source=f"{eid}.png")
        write_episode(episode, folder / f"{eid}.mcap")
    result = index_dataset(folder, progress="never")
    assert not result.failures, result.failures
    counts = parts if parts is not None else {"train": n - 4, "val": 2, "test": 2}
    assigned: dict[str, tuple[str, ...]] = {}
    start = 0
    for part, k in counts.items():
        assigned[part] = tuple(ids[start:start + k])
        start += k
    write_split(folder, Split(split, assigned))
    return folder
