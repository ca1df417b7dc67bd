"""Procedural occupancy maps: rooms and doors, corridors, open space with clutter.

Each generator draws a square world (default 24 m x 24 m at 0.05 m, so that a 10 m laser
from anywhere inside sees walls at realistic ranges) from a numpy ``Generator``; the same
generator state gives the same map. Walls are axis-aligned in the map (the robot's random
heading turns them in the scene frame) and 0.10-0.15 m thick; doors are 0.9-1.5 m wide;
furniture and columns 0.3-1.5 m. The sizes follow the authors' four real maps (corridors of
1.6-3 m, rooms of 3-6 m, doors of about 1 m).

Everything inside the world is known: a cell is occupied or free, never unknown.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError
from hapdata.spatial import distance_to
from hapdata.synth.maps import OccupancyMap

BoolGrid = npt.NDArray[np.bool_]

PROCEDURAL_KINDS = ("rooms", "corridors", "open")
"""The generators, by name (``procedural-<kind>`` is the map's and the episode's scenario)."""

WORLD_SIZE_M = 24.0
"""Edge of a procedural world, metres."""


def _cells(metres: float, resolution_m: float) -> int:
    return max(1, round(metres / resolution_m))


def _walls(n: int, thickness: int) -> BoolGrid:
    """An ``n x n`` grid with its outer boundary walls."""
    occ = np.zeros((n, n), np.bool_)
    occ[:thickness, :] = True
    occ[-thickness:, :] = True
    occ[:, :thickness] = True
    occ[:, -thickness:] = True
    return occ


def _splits(rng: np.random.Generator, lo: int, hi: int, min_len: int, max_len: int) -> list[int]:
    """Positions that cut [lo, hi) into pieces of min_len..max_len cells (the last may be
    longer, up to 2 min_len + max_len, rather than a sliver)."""
    cuts = []
    pos = lo
    while hi - pos > max_len + min_len:
        pos += int(rng.integers(min_len, max_len + 1))
        cuts.append(pos)
    return cuts


def _box(occ: BoolGrid, r0: int, c0: int, h: int, w: int) -> None:
    n_r, n_c = occ.shape
    occ[max(r0, 0):min(r0 + h, n_r), max(c0, 0):min(c0 + w, n_c)] = True


def _clutter(rng: np.random.Generator, occ: BoolGrid, keep_free: BoolGrid, *, count: int,
             res: float, margin: int) -> None:
    """``count`` boxes and round columns at random, never on ``keep_free`` cells."""
    n = occ.shape[0]
    for _ in range(count):
        if rng.random() < 0.35:  # a round column
            rad = _cells(float(rng.uniform(0.15, 0.4)), res)
            r = int(rng.integers(margin + rad, n - margin - rad))
            c = int(rng.integers(margin + rad, n - margin - rad))
            rr, cc = np.ogrid[-rad:rad + 1, -rad:rad + 1]
            disc = rr * rr + cc * cc <= rad * rad
            window = (slice(r - rad, r + rad + 1), slice(c - rad, c + rad + 1))
            if not (keep_free[window] & disc).any():
                occ[window] |= disc
        else:  # a box (table, cupboard)
            h = _cells(float(rng.uniform(0.3, 1.5)), res)
            w = _cells(float(rng.uniform(0.3, 1.5)), res)
            r = int(rng.integers(margin, n - margin - h))
            c = int(rng.integers(margin, n - margin - w))
            if not keep_free[r:r + h, c:c + w].any():
                _box(occ, r, c, h, w)


def _rooms(rng: np.random.Generator, n: int, res: float) -> BoolGrid:
    """A grid of rooms (3-6 m) with walls between them and doors keeping them connected."""
    t = _cells(float(rng.uniform(0.10, 0.15)), res)
    occ = _walls(n, t)
    lo_len, hi_len = _cells(3.0, res), _cells(6.0, res)
    rows = [0, *_splits(rng, 0, n, lo_len, hi_len), n]
    cols = [0, *_splits(rng, 0, n, lo_len, hi_len), n]
    for r in rows[1:-1]:
        occ[r:r + t, :] = True
    for c in cols[1:-1]:
        occ[:, c:c + t] = True
    keep = np.zeros_like(occ)
    door_lo, door_hi = 0.9, 1.5

    def door_h(r: int, c0: int, c1: int) -> None:  # a door in the horizontal wall at row r
        w = _cells(float(rng.uniform(door_lo, door_hi)), res)
        span = c1 - c0 - 2 * t - w
        if span <= 0:
            w, span = max(1, c1 - c0 - 2 * t), 1
        c = c0 + t + int(rng.integers(0, span))
        occ[r:r + t, c:c + w] = False
        keep[max(r - w, 0):r + t + w, c:c + w] = True

    def door_v(c: int, r0: int, r1: int) -> None:  # a door in the vertical wall at column c
        w = _cells(float(rng.uniform(door_lo, door_hi)), res)
        span = r1 - r0 - 2 * t - w
        if span <= 0:
            w, span = max(1, r1 - r0 - 2 * t), 1
        r = r0 + t + int(rng.integers(0, span))
        occ[r:r + w, c:c + t] = False
        keep[r:r + w, max(c - w, 0):c + t + w] = True

    # A random spanning tree over the rooms (every room reachable), plus extra doors.
    n_r, n_c = len(rows) - 1, len(cols) - 1
    seen = {(0, 0)}
    frontier = [(0, 0)]
    edges: list[tuple[tuple[int, int], tuple[int, int]]] = []
    while frontier:
        i = int(rng.integers(0, len(frontier)))
        a = frontier[i]
        options = [(a[0] + dr, a[1] + dc) for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
                   if 0 <= a[0] + dr < n_r and 0 <= a[1] + dc < n_c
                   and (a[0] + dr, a[1] + dc) not in seen]
        if not options:
            frontier.pop(i)
            continue
        b = options[int(rng.integers(0, len(options)))]
        seen.add(b)
        frontier.append(b)
        edges.append((a, b))
    for a_r in range(n_r):
        for a_c in range(n_c):
            edges.extend(((a_r, a_c), b) for b in ((a_r + 1, a_c), (a_r, a_c + 1))
                         if b[0] < n_r and b[1] < n_c and rng.random() < 0.3)
    for a, b in edges:
        (ar, ac), (br, bc) = sorted((a, b))
        if ar != br:  # vertically adjacent rooms: a door in the wall at rows[br]
            door_h(rows[br], cols[ac], cols[ac + 1])
        else:
            door_v(cols[bc], rows[ar], rows[ar + 1])
    count = int(rng.integers(n_r * n_c, 3 * n_r * n_c + 1))
    _clutter(rng, occ, keep, count=count, res=res, margin=t)
    return occ


def _corridors(rng: np.random.Generator, n: int, res: float) -> BoolGrid:
    """Corridors (1.6-3 m wide) carved out of solid, with rooms off them through doors."""
    t = _cells(float(rng.uniform(0.10, 0.15)), res)
    carved = np.zeros((n, n), np.bool_)
    margin = _cells(1.0, res)
    # A main corridor across the world, then 2-4 crossing corridors.
    horizontal = bool(rng.random() < 0.5)
    w = _cells(float(rng.uniform(1.6, 3.0)), res)
    p = int(rng.integers(margin, n - margin - w))
    lanes = [(horizontal, p, w, margin, n - margin)]
    for _ in range(int(rng.integers(2, 5))):
        w2 = _cells(float(rng.uniform(1.4, 2.5)), res)
        q = int(rng.integers(margin, n - margin - w2))
        a = int(rng.integers(margin, n // 2))
        b = int(rng.integers(n // 2, n - margin))
        # crossing the main corridor, so that everything stays connected
        a, b = min(a, p), max(b, p + w)
        lanes.append((not horizontal, q, w2, a, b))
    for horiz, pos, width, a, b in lanes:
        if horiz:
            carved[pos:pos + width, a:b] = True
        else:
            carved[a:b, pos:pos + width] = True
    corridor = carved.copy()
    # Rooms beside the corridors, each joined by a door.
    keep = np.zeros_like(carved)
    for _ in range(int(rng.integers(3, 9))):
        h = _cells(float(rng.uniform(2.5, 5.0)), res)
        wr = _cells(float(rng.uniform(2.5, 5.0)), res)
        r0 = int(rng.integers(margin, n - margin - h))
        c0 = int(rng.integers(margin, n - margin - wr))
        room = np.zeros_like(carved)
        room[r0:r0 + h, c0:c0 + wr] = True
        grown = np.zeros_like(room)
        grown[max(r0 - t, 0):r0 + h + t, max(c0 - t, 0):c0 + wr + t] = True
        if (grown & carved).any():  # rooms keep a wall between them and everything else
            continue
        # A door towards the nearest corridor cell along one of the four sides.
        door = _cells(float(rng.uniform(0.9, 1.3)), res)
        best: tuple[int, int, int, int] | None = None
        for side in range(4):
            if side < 2:
                row = r0 - t if side == 0 else r0 + h
                step = -1 if side == 0 else 1
                c = c0 + (wr - door) // 2
                for k in range(1, _cells(6.0, res)):
                    rr = row + step * k
                    if not 0 <= rr < n:
                        break
                    if corridor[rr, c:c + door].all():
                        if best is None or k < best[0]:
                            best = (k, side, row, c)
                        break
            else:
                col = c0 - t if side == 2 else c0 + wr
                step = -1 if side == 2 else 1
                r = r0 + (h - door) // 2
                for k in range(1, _cells(6.0, res)):
                    cc = col + step * k
                    if not 0 <= cc < n:
                        break
                    if corridor[r:r + door, cc].all():
                        if best is None or k < best[0]:
                            best = (k, side, r, col)
                        break
        if best is None:
            continue
        k, side, a0, b0 = best
        carved |= room
        if side == 0:
            carved[a0 - k + 1:a0 + t, b0:b0 + door] = True
            keep[a0 - k + 1:r0 + _cells(1.0, res), b0:b0 + door] = True
        elif side == 1:
            carved[a0:a0 + k, b0:b0 + door] = True
            keep[r0 + h - _cells(1.0, res):a0 + k, b0:b0 + door] = True
        elif side == 2:
            carved[a0:a0 + door, b0 - k + 1:b0 + t] = True
            keep[a0:a0 + door, b0 - k + 1:c0 + _cells(1.0, res)] = True
        else:
            carved[a0:a0 + door, b0:b0 + k] = True
            keep[a0:a0 + door, c0 + wr - _cells(1.0, res):b0 + k] = True
    occ = ~carved
    # Some clutter inside rooms and corridors, off the doors and never sealing a corridor.
    keep |= ~carved
    count = int(rng.integers(0, 8))
    _clutter(rng, occ, keep | _core(corridor, res), count=count, res=res, margin=margin)
    return occ


def _core(corridor: BoolGrid, res: float) -> BoolGrid:
    """The middle of each corridor (cells ≥ 0.7 m from its sides), kept free of clutter."""
    clear = distance_to(~corridor, res)
    out: BoolGrid = clear >= 0.7
    return out


def _open(rng: np.random.Generator, n: int, res: float) -> BoolGrid:
    """A hall of 12-20 m (its walls within a 10 m laser's reach from most of it) with 10-30
    pieces of clutter (boxes and columns)."""
    t = _cells(float(rng.uniform(0.10, 0.15)), res)
    occ = np.ones((n, n), np.bool_)
    hall_h = min(n, _cells(float(rng.uniform(12.0, 20.0)), res))
    hall_w = min(n, _cells(float(rng.uniform(12.0, 20.0)), res))
    r0 = int(rng.integers(0, n - hall_h + 1))
    c0 = int(rng.integers(0, n - hall_w + 1))
    occ[r0 + t:r0 + hall_h - t, c0 + t:c0 + hall_w - t] = False
    keep = occ.copy()  # clutter only inside the hall
    count = int(rng.integers(10, 31))
    _clutter(rng, occ, keep, count=count, res=res, margin=t)
    return occ


_GENERATORS = {"rooms": _rooms, "corridors": _corridors, "open": _open}


def procedural_map(kind: str, rng: np.random.Generator, *, resolution_m: float = 0.05,
                   size_m: float = WORLD_SIZE_M) -> OccupancyMap:
    """A generated world of the given kind (:data:`PROCEDURAL_KINDS`)."""
    if kind not in _GENERATORS:
        raise ConfigError(f"procedural map kind must be one of {', '.join(PROCEDURAL_KINDS)}, "
                          f"got {kind!r}")
    n = _cells(size_m, resolution_m)
    occ = _GENERATORS[kind](rng, n, resolution_m)
    return OccupancyMap(name=f"procedural-{kind}", occupied=occ, free=~occ,
                        resolution_m=resolution_m,
                        params={"kind": kind, "size_m": n * resolution_m})
