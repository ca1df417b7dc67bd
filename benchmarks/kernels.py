"""Benchmark: hapdata's geometry kernels against scipy doing the same jobs.

Why hapdata has its own compiled primitives (:mod:`hapdata.spatial`) rather than scipy's:
each case times hapdata and its scipy anchor in the same process, alternating, best of
``--repeat``, checks that both give the same numbers, and prints the ratio scipy / hapdata
(> 1: hapdata is faster).

- ``edt-*``: the exact Euclidean distance transform of a boolean grid
  (:func:`hapdata.spatial.distance_to` vs ``scipy.ndimage.distance_transform_edt``), on a
  procedural world (what synth's sampler clears against), the largest of the authors' maps
  when ``../shared/data/maps`` is there, and a 2,000 x 2,000 grid with 1 % sites;
- ``lattice``: the nearest of ~600 laser points at each of the 40,000 cell centres of the
  paper's grid (the social cost grid's search, :func:`hapdata.spatial.lattice_nearest`)
  vs ``scipy.spatial.cKDTree`` built on the points and queried at the centres;
- ``points``: the same points queried at 200 points of a path (eval's feature counts,
  :func:`hapdata.social.obstacle_distances`: a bucket grid built and queried) vs a
  ``cKDTree`` built and queried; ``points-at-cells``: the same at the 40,000 cell centres
  (what ``lattice`` saves).

scipy is the ``bench`` extra's anchor only; hapdata does not import it.

    python benchmarks/spatial.py [--repeat N]
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata import spatial
from hapdata.grid import PAPER_GRID
from hapdata.scene import People, Pose2D, Scene
from hapdata.social import obstacle_distances
from hapdata.synth.maps import load_map
from hapdata.synth.procedural import procedural_map

FloatArray = npt.NDArray[np.float64]
MAPS = Path(__file__).resolve().parents[2] / "shared" / "data" / "maps"


def best_s(fn: Callable[[], object], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def scipy_edt(ndimage: Any, mask: npt.NDArray[np.bool_], resolution_m: float) -> FloatArray:
    """scipy's transform, scaled as :func:`hapdata.spatial.distance_to` scales its own."""
    out: FloatArray = ndimage.distance_transform_edt(~mask) * resolution_m
    return out


def laser_points(rng: np.random.Generator, n: int = 600) -> FloatArray:
    """Points along 3-6 walls around the robot, float32-rounded as a laser driver's."""
    n_walls = int(rng.integers(3, 7))
    ends = rng.uniform(-6.0, 6.0, (n_walls, 2, 2))
    t = rng.uniform(0.0, 1.0, (n_walls, n // n_walls, 1))
    walls = (ends[:, None, 0] + t * (ends[:, None, 1] - ends[:, None, 0])).reshape(-1, 2)
    out: FloatArray = walls.astype(np.float32).astype(np.float64)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0] if __doc__ else "")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
    try:
        from scipy import ndimage
        from scipy.spatial import cKDTree
    except ImportError:
        print("scipy is not installed (pip install 'hapdata[bench]'): nothing to compare")
        return 0
    rng = np.random.default_rng(2018)
    grids: dict[str, npt.NDArray[np.bool_]] = {
        "edt-procedural": ~procedural_map("rooms", np.random.default_rng(1)).free}
    maps = sorted(MAPS.glob("*.yaml"))
    if maps:
        largest = max((load_map(p) for p in maps), key=lambda m: m.free.size)
        grids[f"edt-{largest.name}"] = ~largest.free
    grids["edt-random-2000"] = rng.random((2000, 2000)) < 0.01

    cases: dict[str, tuple[Callable[[], object], Callable[[], object], str]] = {}
    for name, mask in grids.items():
        cases[name] = (functools.partial(spatial.distance_to, mask, 0.05),
                       functools.partial(scipy_edt, ndimage, mask, 0.05),
                       f"{mask.shape[0]} x {mask.shape[1]}")

    pts = laser_points(rng)
    rows, cols = np.indices(PAPER_GRID.shape)
    centres = PAPER_GRID.cell_centers(rows.reshape(-1), cols.reshape(-1))
    col_x = np.ascontiguousarray(PAPER_GRID.cell_centers(np.zeros(PAPER_GRID.cols),
                                                         np.arange(PAPER_GRID.cols))[:, 0])
    row_y = np.ascontiguousarray(PAPER_GRID.cell_centers(np.arange(PAPER_GRID.rows),
                                                         np.zeros(PAPER_GRID.rows))[:, 1])

    def lattice() -> FloatArray:
        order = np.argsort(pts[:, 0], kind="stable")
        out = np.empty(PAPER_GRID.shape)
        spatial.lattice_nearest(np.ascontiguousarray(pts[order, 0]),
                                np.ascontiguousarray(pts[order, 1]), col_x, row_y, out)
        return out.reshape(-1)

    cases["lattice"] = (lattice, lambda: cKDTree(pts).query(centres)[0],
                        f"{len(pts)} points, {len(centres)} cells")
    scene = Scene(pts, People(np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros(0)),
                  Pose2D(3.0, 1.0))
    path = np.stack([np.linspace(0.0, 3.0, 200), np.sin(np.linspace(0.0, 3.0, 200))], axis=1)
    cases["points"] = (lambda: obstacle_distances(path, scene),
                       lambda: cKDTree(pts).query(path)[0], f"{len(pts)} points, 200 queries")
    # The bucket grid at every cell centre: what the lattice search saves over point queries.
    cases["points-at-cells"] = (lambda: obstacle_distances(centres, scene),
                                lambda: cKDTree(pts).query(centres)[0],
                                f"{len(pts)} points, {len(centres)} queries")

    print(f"load average {os.getloadavg()[0]:.2f}; best of {2 * args.repeat}")
    print(f"{'case':22s} {'size':>26s} {'hapdata ms':>11s} {'scipy ms':>9s} {'ratio':>6s}"
          f"  same")
    for name, (ours, theirs, size) in cases.items():
        a, b = np.asarray(ours()), np.asarray(theirs())  # also the warm-up (numba's cache)
        t_ours = t_theirs = math.inf
        for _ in range(2):  # alternate, so both sides see the same machine load
            t_ours = min(t_ours, best_s(ours, args.repeat))
            t_theirs = min(t_theirs, best_s(theirs, args.repeat))
        same = "identical" if np.array_equal(a, b) else f"max diff {np.abs(a - b).max():.1e}"
        print(f"{name:22s} {size:>26s} {t_ours * 1e3:11.3f} {t_theirs * 1e3:9.3f} "
              f"{t_theirs / t_ours:5.2f}x  {same}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
