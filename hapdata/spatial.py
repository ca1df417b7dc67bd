"""Compiled geometry primitives (numba, ``cache=True``), each written once for every stage.

- **Grid traversal** (:func:`walk`, after Amanatides & Woo): the cells a segment crosses, in
  order, stopping at the first blocked cell, with the line integral of a cost field. The
  planners' collision check and edge cost (:func:`segment`, :func:`segment_costs`) and
  synth's laser (a beam is a segment to its maximum range) are this one walk.
- **Lower envelope of parabolas** (:func:`lower_envelope`, after Felzenszwalb &
  Huttenlocher, "Distance Transforms of Sampled Functions", 2012): the exact Euclidean
  distance transform of a boolean grid (:func:`distance_to`: integer sites, two passes) and
  the nearest of a set of points at every point of a lattice (:func:`lattice_nearest`:
  real-valued sites, one pass per lattice row).
- **Bucket grid** (:func:`bucket_nearest`, :func:`bucket_near`): points filed in square
  buckets (a linked list per bucket) with coarse cells that count them, for nearest and
  fixed-radius queries. RRT*'s tree grows it point by point (:func:`bucket_insert`) and
  re-files it at a finer size (:func:`bucket_rebuild`); the social cost files the obstacle
  points once.
- **Binary heap** (:func:`heap_push`, :func:`heap_pop`): the frontier of the grid planner's
  Dijkstra and of the exact visitations' (``hapdata.irl.visitations``).

Ground floor: numpy and numba only, so the core (:mod:`hapdata.social`) and the stages can
all use it. Every primitive is tested against a slow reference (``tests/kernel_reference.py``).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
Arr = npt.NDArray[Any]

# Most primitives take many positional parameters (PLR0917): numba has no keyword-only ones.

# --- grid traversal ------------------------------------------------------------------------

WALK_FREE = 0
"""The walk reached the end point's cell through free cells only."""
WALK_BLOCKED = 1
"""The walk entered a blocked cell."""
WALK_OUTSIDE = 2
"""The walk left the grid."""


@numba.njit(cache=True, inline="always")
def _axis(i: int, g: float, d: float, cell: float) -> tuple[int, float, float]:
    """One axis of a walk from coordinate ``g`` (in cell ``i``) moving by ``d`` per unit of
    ``t``: the step (-1, 0, 1), the ``t`` of the first grid line crossed, the ``t`` between
    two lines."""
    if d > 0.0:
        return 1, (i + 1 - g) * cell / d, cell / d
    if d < 0.0:
        return -1, (i - g) * cell / d, -cell / d
    return 0, math.inf, math.inf


@numba.njit(cache=True, inline="always")
def walk(gx0: float, gy0: float, gx1: float, gy1: float, dx: float, dy: float,  # noqa: PLR0917
         cell: float, t_end: float, blocked: Arr, cost: F64,
         use_cost: bool) -> tuple[int, float, float]:
    """Walk the cells of the segment (gx0, gy0) → (gx1, gy1), given in cell coordinates
    (``gx``: column, ``gy``: row; cell ``[r, c]`` covers ``[c, c + 1) x [r, r + 1)``).

    The segment is parametrised by ``t`` from 0 to ``t_end``: it moves by ``(dx, dy)`` per
    unit of ``t``, in a unit in which a cell's edge is ``cell`` long. A segment of the plan
    stage: ``(dx, dy) = (gx1 - gx0, gy1 - gy0)``, ``cell = t_end = 1`` (``t``: the fraction
    walked); a laser beam: its unit direction, ``cell`` = the resolution in metres,
    ``t_end`` = its range (``t``: metres). The walk ends in the end point's cell (an axis
    that has reached the end cell's index no longer moves, so rounding cannot overshoot),
    and passes a grid vertex diagonally: cells that touch the segment only at a vertex are
    not crossed.

    Returns ``(status, t, acc)``: :data:`WALK_FREE`, or :data:`WALK_BLOCKED` /
    :data:`WALK_OUTSIDE` with ``t`` where the segment entered that cell (0 for the start
    cell); ``acc`` = Σ ``cost[r, c]`` x (``t`` spent in the cell) over the free cells walked
    when ``use_cost`` (else 0).
    """
    rows, cols = blocked.shape
    c = math.floor(gx0)
    r = math.floor(gy0)
    c1 = math.floor(gx1)
    r1 = math.floor(gy1)
    sc, tmx, tdx = _axis(c, gx0, dx, cell)
    sr, tmy, tdy = _axis(r, gy0, dy, cell)
    t = 0.0
    acc = 0.0
    while True:
        if r < 0 or r >= rows or c < 0 or c >= cols:
            return WALK_OUTSIDE, t, acc
        if blocked[r, c]:
            return WALK_BLOCKED, t, acc
        last = c == c1 and r == r1
        # Step along the axis whose grid line comes first, both at once through a vertex;
        # once an axis has reached the end cell's index only the other may move.
        step_x = c != c1 and (r == r1 or tmx <= tmy)
        step_y = r != r1 and (c == c1 or tmy <= tmx)
        if last:
            t_next = t_end
        elif step_x:
            t_next = min(tmx, t_end)
        else:
            t_next = min(tmy, t_end)
        if use_cost:
            acc += cost[r, c] * (t_next - t)
        if last:
            return WALK_FREE, t, acc
        t = t_next
        if step_x:
            c += sc
            tmx += tdx
        if step_y:
            r += sr
            tmy += tdy


@numba.njit(cache=True, inline="always")
def segment(ax: float, ay: float, bx: float, by: float, blocked: Arr,  # noqa: PLR0917
            cost: F64, use_cost: bool, half_w: float, half_h: float,
            res: float) -> tuple[bool, float]:
    """``(free, cost)`` of the segment a→b (metres, the grid's frame: x right, y up, the
    grid centred on the origin, row 0 at the top): free when every cell it crosses is
    unblocked and inside the grid; cost = length (metres) or ∫ cost ds over the crossed
    cells; ``inf`` when not free. Exact, so a path checked with it is collision-free at
    any sampling resolution."""
    gx0 = (half_w + ax) / res
    gy0 = (half_h - ay) / res
    gx1 = (half_w + bx) / res
    gy1 = (half_h - by) / res
    dx = bx - ax
    dy = by - ay
    length = math.sqrt(dx * dx + dy * dy)
    status, _, acc = walk(gx0, gy0, gx1, gy1, gx1 - gx0, gy1 - gy0, 1.0, 1.0, blocked, cost,
                          use_cost)
    if status != WALK_FREE:
        return False, math.inf
    if use_cost:
        return True, acc * length
    return True, length


@numba.njit(cache=True)
def segment_costs(xy: F64, blocked: Arr, cost: F64, use_cost: bool,  # noqa: PLR0917
                  half_w: float, half_h: float, res: float) -> F64:
    """:func:`segment`'s cost of each segment of the polyline ``xy`` ``(K, 2)`` (``inf``
    for a segment that is not free): ``K - 1`` values."""
    n = xy.shape[0]
    out = np.empty(max(n - 1, 0))
    for i in range(n - 1):
        _, c = segment(xy[i, 0], xy[i, 1], xy[i + 1, 0], xy[i + 1, 1], blocked, cost,
                       use_cost, half_w, half_h, res)
        out[i] = c
    return out


# --- lower envelope of parabolas: distance transforms --------------------------------------


_NO_SITE = 1e20
"""Squared distance standing for "no site": far above any real grid's squared extent."""


@numba.njit(cache=True, inline="always")
def lower_envelope(pos: F64, height: F64, n: int, v: I64, z: F64) -> int:
    """The lower envelope of the parabolas ``(x - pos[i])² + height[i]``, ``i < n``, with
    ``pos`` ascending (equal positions allowed; a height ≥ ``_NO_SITE`` means no parabola
    there): its pieces are the parabolas ``v[0..k]``, piece ``j`` over ``[z[j], z[j + 1]]``
    (``z[0] = -inf``, ``z[k + 1] = inf``). Returns ``k`` (-1 when there is no parabola).
    ``v`` needs room for ``n``, ``z`` for ``n + 1``.

    Query it at ascending ``x`` with ``while z[j + 1] < x: j += 1``: ``v[j]`` is then the
    lowest parabola at ``x``."""
    k = -1
    for i in range(n):
        if height[i] >= _NO_SITE:
            continue
        if k < 0:
            k = 0
            v[0] = i
            z[0] = -math.inf
            z[1] = math.inf
            continue
        while True:
            j = v[k]
            if pos[i] == pos[j]:
                if height[i] >= height[j]:
                    break  # the same apex position, higher: never below j
                if k == 0:
                    v[0] = i  # the same apex position, lower: replaces j
                    break
                k -= 1
                continue
            s = ((height[i] + pos[i] * pos[i]) - (height[j] + pos[j] * pos[j])) / \
                (2.0 * (pos[i] - pos[j]))
            if s <= z[k]:
                if k == 0:
                    v[0] = i
                    z[1] = math.inf
                    break
                k -= 1
                continue
            k += 1
            v[k] = i
            z[k] = s
            z[k + 1] = math.inf
            break
    return k


@numba.njit(cache=True)
def _edt_1d(f: F64, n: int, d: F64, ramp: F64, v: I64, z: F64) -> None:  # noqa: PLR0917
    """Squared distance transform of the sampled function ``f[:n]`` into ``d[:n]``: the
    lower envelope of the parabolas at ``ramp[q] = q`` of the finite samples (``f[q] <
    _NO_SITE``); ``_NO_SITE`` everywhere if none."""
    k = lower_envelope(ramp, f, n, v, z)
    if k < 0:
        for q in range(n):
            d[q] = _NO_SITE
        return
    j = 0
    for q in range(n):
        while z[j + 1] < q:
            j += 1
        p = ramp[v[j]]
        d[q] = (q - p) * (q - p) + f[v[j]]


@numba.njit(cache=True)
def _edt_2d(mask: npt.NDArray[np.bool_], out: F64) -> None:
    rows, cols = mask.shape
    n = max(rows, cols)
    f = np.empty(n)
    d = np.empty(n)
    ramp = np.arange(n).astype(np.float64)
    v = np.zeros(n, np.int64)
    z = np.empty(n + 1)
    for c in range(cols):
        for r in range(rows):
            f[r] = 0.0 if mask[r, c] else _NO_SITE
        _edt_1d(f, rows, d, ramp, v, z)
        for r in range(rows):
            out[r, c] = d[r]
    for r in range(rows):
        for c in range(cols):
            f[c] = out[r, c]
        _edt_1d(f, cols, d, ramp, v, z)
        for c in range(cols):
            out[r, c] = d[c]


def squared_distance_cells(mask: npt.ArrayLike) -> F64:
    """Squared distance in cells from every cell's centre to the nearest ``True`` cell's
    (exact integers; ``>= 1e20`` where there is none)."""
    m = np.ascontiguousarray(np.asarray(mask, dtype=np.bool_))
    if m.ndim != 2:
        raise ValueError(f"distance transform: expected a 2-D mask, got shape {m.shape}")
    out = np.empty(m.shape, np.float64)
    if m.size:
        _edt_2d(m, out)
    return out


def distance_to(mask: npt.ArrayLike, resolution_m: float = 1.0) -> F64:
    """Exact Euclidean distance transform: for every cell, the distance (metres, centre to
    centre) to the nearest ``True`` cell; 0 on ``True`` cells, ``inf`` where there is none."""
    sq = squared_distance_cells(mask)
    out: F64 = np.where(sq >= _NO_SITE, np.inf, np.sqrt(sq) * resolution_m)
    return out


@numba.njit(cache=True)
def lattice_nearest(xs: F64, ys: F64, col_x: F64, row_y: F64, out: F64) -> None:
    """Distance from every lattice point ``(col_x[c], row_y[r])`` to the nearest of the
    points ``(xs, ys)`` into ``out[r, c]``.

    Row by row: at height ``y`` the squared distance to point ``i`` along the row is the
    parabola ``(x - xs[i])² + (ys[i] - y)²``, so the nearest point is the lower envelope's
    (``xs`` ascending, ``col_x`` ascending, at least one point). The winner's distance is
    then computed directly, ``sqrt(dx² + dy²)``, as a point query computes it.
    """
    n = xs.shape[0]
    v = np.empty(n, np.int64)
    z = np.empty(n + 1)
    h = np.empty(n)
    for r in range(row_y.shape[0]):
        y = row_y[r]
        for i in range(n):
            dy = ys[i] - y
            h[i] = dy * dy
        lower_envelope(xs, h, n, v, z)
        j = 0
        for c in range(col_x.shape[0]):
            x = col_x[c]
            while z[j + 1] < x:
                j += 1
            dx = xs[v[j]] - x
            dy = ys[v[j]] - y
            out[r, c] = math.sqrt(dx * dx + dy * dy)


# --- bucket grid: nearest and near queries -------------------------------------------------

COARSE = 8
"""Fine buckets per side of a coarse cell; coarse cells count their points, so a nearest
query far from the points skips empty space 64 buckets at a time."""


@numba.njit(cache=True, inline="always")
def bucket_of(x: float, y: float, x0: float, y0: float, bsize: float, nbx: int,  # noqa: PLR0917
              nby: int) -> tuple[int, int]:
    """The bucket ``(i, j)`` of (x, y) in a grid of ``nbx x nby`` buckets of edge ``bsize``
    from (x0, y0); points outside go to the nearest border bucket."""
    bi = int((x - x0) / bsize)
    bj = int((y - y0) / bsize)
    bi = min(max(bi, 0), nbx - 1)
    bj = min(max(bj, 0), nby - 1)
    return bi, bj


def coarse_cells(nbx: int, nby: int) -> int:
    """Coarse cells of a grid of ``nbx x nby`` buckets (the size of the count array)."""
    return ((nbx + COARSE - 1) // COARSE) * ((nby + COARSE - 1) // COARSE)


@numba.njit(cache=True, inline="always")
def _scan(b: int, px: float, py: float, nx: F64, ny: F64, bhead: I64,  # noqa: PLR0917
          bnext: I64, best: int, bestd: float) -> tuple[int, float]:
    """The closest of bucket ``b``'s points and (best, bestd); lowest index on ties."""
    n = bhead[b]
    while n >= 0:
        ddx = nx[n] - px
        ddy = ny[n] - py
        d2 = ddx * ddx + ddy * ddy
        if d2 < bestd or (d2 == bestd and n < best):
            bestd = d2
            best = n
        n = bnext[n]
    return best, bestd


@numba.njit(cache=True, inline="always")
def _gap(px: float, py: float, i0: int, i1: int, j0: int, j1: int, n_i: int,  # noqa: PLR0917
         n_j: int, x0: float, y0: float, size: float) -> float:
    """Distance from (px, py) to the nearest inner side of the block of cells [i0, i1] x
    [j0, j1] of edge ``size``; sides at the grid's border hide nothing (inf)."""
    gap = math.inf
    if i0 > 0:
        gap = min(gap, px - (x0 + i0 * size))
    if i1 < n_i - 1:
        gap = min(gap, x0 + (i1 + 1) * size - px)
    if j0 > 0:
        gap = min(gap, py - (y0 + j0 * size))
    if j1 < n_j - 1:
        gap = min(gap, y0 + (j1 + 1) * size - py)
    return gap


@numba.njit(cache=True)
def bucket_nearest(px: float, py: float, nx: F64, ny: F64, bhead: I64,  # noqa: PLR0917
                   bnext: I64, ccount: I64, x0: float, y0: float, bsize: float, nbx: int,
                   nby: int) -> int:
    """Index of the point closest to (px, py) (lowest index on exact ties); -1 if none.

    The points ``(nx, ny)`` are filed in buckets: ``bhead[b]`` is the first point of bucket
    ``b = j * nbx + i`` (-1: empty), ``bnext[n]`` the next in its bucket, and ``ccount``
    counts the points per coarse cell. Rings of buckets at Chebyshev distance k = 0, 1, ...
    around the query's bucket: after ring k every unvisited point lies outside the block of
    scanned buckets, so at least as far as the block's nearest inner side: once the best is
    strictly closer, it is final. Past :data:`COARSE` rings the same search continues over
    coarse cells, skipping empty ones (the rescan of the first rings' area is cheap: it
    was sparse).
    """
    bi, bj = bucket_of(px, py, x0, y0, bsize, nbx, nby)
    best = -1
    bestd = math.inf
    for k in range(COARSE + 1):
        for j in range(max(bj - k, 0), min(bj + k, nby - 1) + 1):
            edge_row = j == bj - k or j == bj + k
            i = bi - k
            while i <= bi + k:
                if 0 <= i < nbx:
                    best, bestd = _scan(j * nbx + i, px, py, nx, ny, bhead, bnext, best, bestd)
                # Inner rows of the ring: only its two end columns.
                i += 1 if edge_row else 2 * k
        gap = _gap(px, py, bi - k, bi + k, bj - k, bj + k, nbx, nby, x0, y0, bsize)
        if gap == math.inf or (best >= 0 and bestd < gap * gap):
            return best
    csize = COARSE * bsize
    ncx = (nbx + COARSE - 1) // COARSE
    ncy = (nby + COARSE - 1) // COARSE
    ci = bi // COARSE
    cj = bj // COARSE
    for k in range(max(ncx, ncy)):
        for j in range(max(cj - k, 0), min(cj + k, ncy - 1) + 1):
            edge_row = j == cj - k or j == cj + k
            i = ci - k
            while i <= ci + k:
                if 0 <= i < ncx and ccount[j * ncx + i] > 0:
                    for fj in range(j * COARSE, min((j + 1) * COARSE, nby)):
                        # Skip the buckets wholly farther than the best so far (strictly:
                        # a point at exactly that distance may still win on its index).
                        ylo = y0 + fj * bsize
                        dy = max(ylo - py, py - (ylo + bsize), 0.0)
                        if dy * dy > bestd:
                            continue
                        for fi in range(i * COARSE, min((i + 1) * COARSE, nbx)):
                            xlo = x0 + fi * bsize
                            dx = max(xlo - px, px - (xlo + bsize), 0.0)
                            if dx * dx + dy * dy > bestd:
                                continue
                            best, bestd = _scan(fj * nbx + fi, px, py, nx, ny, bhead, bnext,
                                                best, bestd)
                i += 1 if edge_row else 2 * k
        gap = _gap(px, py, ci - k, ci + k, cj - k, cj + k, ncx, ncy, x0, y0, csize)
        if gap == math.inf or (best >= 0 and bestd < gap * gap):
            break
    return best


@numba.njit(cache=True, inline="always")
def bucket_insert(q: int, x: float, y: float, bhead: I64, bnext: I64,  # noqa: PLR0917
                  ccount: I64, x0: float, y0: float, bsize: float, nbx: int,
                  nby: int) -> None:
    """File point ``q`` at (x, y) into its bucket and count it in its coarse cell."""
    bi, bj = bucket_of(x, y, x0, y0, bsize, nbx, nby)
    b = bj * nbx + bi
    bnext[q] = bhead[b]
    bhead[b] = q
    ccount[(bj // COARSE) * ((nbx + COARSE - 1) // COARSE) + bi // COARSE] += 1


@numba.njit(cache=True)
def bucket_near(px: float, py: float, radius: float, nx: F64, ny: F64,  # noqa: PLR0917
                bhead: I64, bnext: I64, x0: float, y0: float, bsize: float,
                nbx: int, nby: int, out: I64) -> int:
    """Points within ``radius`` of (px, py) into ``out`` (in bucket order); their count.

    Scans the buckets that meet the square around the disc."""
    i0, j0 = bucket_of(px - radius, py - radius, x0, y0, bsize, nbx, nby)
    i1, j1 = bucket_of(px + radius, py + radius, x0, y0, bsize, nbx, nby)
    r2 = radius * radius
    m = 0
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            n = bhead[j * nbx + i]
            while n >= 0:
                ddx = nx[n] - px
                ddy = ny[n] - py
                if ddx * ddx + ddy * ddy <= r2:
                    out[m] = n
                    m += 1
                n = bnext[n]
    return m


@numba.njit(cache=True)
def bucket_rebuild(n: int, nx: F64, ny: F64, bhead: I64, bnext: I64,  # noqa: PLR0917
                   ccount: I64, x0: float, y0: float, bsize: float, nbx: int,
                   nby: int) -> None:
    """File points ``0..n-1`` into a grid of ``nbx x nby`` buckets of edge ``bsize``
    (``bhead`` needs room for ``nbx * nby``, ``ccount`` for :func:`coarse_cells`)."""
    bhead[:nbx * nby] = -1
    ccount[:] = 0
    for q in range(n):
        bucket_insert(q, nx[q], ny[q], bhead, bnext, ccount, x0, y0, bsize, nbx, nby)


# --- binary heap: a frontier of (key, value) pairs ------------------------------------------
# (Dijkstra's in the grid planner, hapdata.plan.gridplan, and in the exact visitations of
# deep maximum-entropy IRL, hapdata.irl.visitations.)


@numba.njit(cache=True)
def heap_push(keys: F64, vals: I64, size: int, key: float, val: int) -> int:
    """Push ``(key, val)`` onto the min-heap held in ``keys[:size]`` / ``vals[:size]`` (ties
    ordered by the smaller value, so a search is deterministic); returns the new size."""
    i = size
    keys[i] = key
    vals[i] = val
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] < keys[i] or (keys[parent] == keys[i] and vals[parent] <= vals[i]):
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        vals[parent], vals[i] = vals[i], vals[parent]
        i = parent
    return size + 1


@numba.njit(cache=True)
def heap_pop(keys: F64, vals: I64, size: int) -> tuple[float, int, int]:
    """Pop the smallest ``(key, val)`` of the heap of ``size`` entries: ``(key, val,
    new size)``."""
    key = keys[0]
    val = vals[0]
    size -= 1
    keys[0] = keys[size]
    vals[0] = vals[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        best = left
        right = left + 1
        if right < size and (keys[right] < keys[left]
                             or (keys[right] == keys[left] and vals[right] < vals[left])):
            best = right
        if keys[i] < keys[best] or (keys[i] == keys[best] and vals[i] <= vals[best]):
            break
        keys[best], keys[i] = keys[i], keys[best]
        vals[best], vals[i] = vals[i], vals[best]
        i = best
    return key, val, size
