"""The compiled inner loop of RRT* (numba, ``cache=True``): no Python per iteration.

:func:`grow` runs RRT* iterations over a chunk of pre-drawn uniforms (4 per iteration), the
tree in flat arrays; the driver (:mod:`hapdata.plan.rrtstar`) draws the uniforms, grows the
arrays between chunks and turns the arrays into results. Its geometry comes from
:mod:`hapdata.spatial`: the exact segment check and cost (:func:`~hapdata.spatial.segment`),
and the bucket grid for nearest / near queries, which grows with the tree. The bucket edge
starts at 4x the rewiring cap and halves (the nodes re-filed) while the tree holds at least
one node per bucket and the edge exceeds half the rewiring radius, so a near query scans
about 5 x 5 buckets of r/4..r/2 holding a bounded number of nodes; a nearest query grows
rings of buckets, then rings of coarse cells, until no closer node can exist.

:func:`grow`'s arguments come in groups (numba-compatible named tuples): what is asked
(:class:`Search`), the tree (:class:`TreeArrays`), its bucket grid (:class:`Buckets`), the
record of improvements (:class:`Record`), per-iteration scratch space (:class:`Scratch`),
and two state vectors carried from chunk to chunk (``ist``, ``fst``; slots below).

Every choice is independent of the bucket layout (ties go to the lowest node index, and the
few near nodes that may be rewired are visited in index order), so the tree is a function
of the random stream alone; the slow reference in ``tests/plan`` relies on that.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numba
import numpy as np
import numpy.typing as npt

from hapdata.spatial import (
    F64,
    I64,
    Arr,
    bucket_insert,
    bucket_near,
    bucket_nearest,
    bucket_rebuild,
    segment,
)

I8 = npt.NDArray[np.int8]

# Why grow() returned.
CHUNK_DONE = 0
"""grow() returned because its chunk of iterations is done."""
TIME_UP = 1
"""grow() returned because the time budget is spent."""
CONVERGED = 2
"""grow() returned because the best cost converged."""

# Slots of the int64 state vector ``ist``.
I_NODES = 0  # nodes in the tree (root = node 0)
I_GOALS = 1  # nodes inside the goal region (a statistic)
I_BEST = 2  # best goal node, -1 when none
I_ITER = 3  # iterations done so far (all chunks)
I_IMPROVED = 4  # entries in the improvement record
I_LAST_PROGRESS = 5  # iteration of the last improvement beyond the convergence tolerance
I_NBX = 6  # buckets along x
I_NBY = 7  # buckets along y
N_ISTATE = 8

# Slots of the float64 state vector ``fst``.
F_T0 = 0  # perf_counter() at the start of the search; < 0: set on the first call
F_BEST = 1  # best cost, inf when none
F_PROGRESS_COST = 2  # best cost at the last progress (convergence)
F_BSIZE = 3  # bucket edge, metres
N_FSTATE = 4

# Edge states of the near set (``Scratch.near_state``).
_UNKNOWN = -1  # not traversed: its lower bound ruled it out so far
_BLOCKED = 0
_FREE = 1

_TIME_CHECK_EVERY = 64
"""Iterations between two clock reads (each one leaves nopython mode for ~1 µs)."""


class Search(NamedTuple):
    """What the search is asked: the grid, the objective, the ends and the settings.

    Floats must be Python floats (numba compiles one signature per argument type)."""

    blocked: Arr
    """uint8 grid of the cells the robot may not enter (row 0 at the top)."""
    cost: F64
    """Cost per metre per cell (a 1 x 1 dummy when ``use_cost`` is False)."""
    use_cost: bool
    """Line integral of ``cost`` (True) or length (False)."""
    lb_per_m: float
    """A lower bound of the cost per metre (the grid's minimum, a hair lower against
    rounding; exactly 1 for length): edges whose bound already loses are not traversed."""
    cdf: F64
    """Cumulative sampling weights of the cells (row-major); empty: uniform only."""
    half_w: float
    half_h: float
    res: float
    start_x: float
    start_y: float
    goal_x: float
    goal_y: float
    goal_r: float
    goal_bias: float
    bias: float
    step: float
    """Steering step, metres."""
    r_rrt: float
    """γ of the rewiring radius ``min(r_cap, γ sqrt(log n / n))``."""
    r_cap: float
    max_time_s: float
    """Time budget; 0: none."""
    conv_iters: int
    """Stop after this many iterations without progress beyond ``conv_tol``; 0: never."""
    conv_tol: float


class TreeArrays(NamedTuple):
    """The tree, one entry per node: position, parent, cost, child lists, goal flag."""

    nx: F64
    ny: F64
    parent: I64
    cc: F64
    """Cost from the root."""
    inc: F64
    """Cost of the edge from the parent."""
    first_child: I64
    next_sib: I64
    prev_sib: I64
    is_goal: I8


class Buckets(NamedTuple):
    """The tree's bucket grid (:mod:`hapdata.spatial`); its size and edge live in the state."""

    bhead: I64
    bnext: I64
    """One entry per node."""
    ccount: I64


class Record(NamedTuple):
    """Each improvement of the best cost: iteration, seconds since the start, cost."""

    imp_iter: I64
    imp_time: F64
    imp_cost: F64


class Scratch(NamedTuple):
    """Per-iteration work space: the near set and its edges, rewiring candidates, a stack."""

    near_idx: I64
    near_state: I8
    near_c: F64
    near_lb: F64
    cand: I64
    stack: I64


@numba.njit(cache=True)
def _now() -> float:
    with numba.objmode(t="float64"):
        t = time.perf_counter()
    return t  # noqa: RET504 (objmode hands values out only through assigned names)


# One function, 263 lines, on purpose: split into its steps (sample, steer, choose a parent,
# link, rewire) as @njit(inline="always") helpers taking arrays, the same iterations ran
# 5-8 % slower (benchmarks/revisions.py plan, and 60,000-iteration plans alternated with
# this version in fresh processes, 2026-12-23); with named tuples as their arguments 25-30 %.
@numba.njit(cache=True)
def grow(u: F64, search: Search, tree: TreeArrays, buckets: Buckets,  # noqa: PLR0917
         record: Record, scratch: Scratch, ist: I64, fst: F64) -> int:
    """Run one RRT* iteration per row of ``u`` (uniforms in [0, 1), shape ``(K, 4)``).

    Node arrays must have room for ``K`` more nodes (one per iteration at most); the
    improvement record likewise. A root is placed at the start on the first call.
    Returns :data:`CHUNK_DONE`, :data:`TIME_UP` or :data:`CONVERGED`.

    Per iteration: sample (``u0`` picks goal / prediction / uniform; ``u1`` picks the
    prediction cell by inverse CDF; ``u2, u3`` place the point), steer from the nearest node
    by at most ``step``, keep the new node if that edge is free, choose the cheapest free
    parent among the nodes within ``r = min(r_cap, r_rrt sqrt(log n / n))``, then rewire
    each near node through the new one when that is strictly cheaper. Edges whose cost
    bound (``lb_per_m`` x length) already loses are not traversed.
    """
    blocked, cost, use_cost, lb_per_m, cdf = (search.blocked, search.cost, search.use_cost,
                                              search.lb_per_m, search.cdf)
    half_w, half_h, res = search.half_w, search.half_h, search.res
    start_x, start_y = search.start_x, search.start_y
    goal_x, goal_y, goal_r = search.goal_x, search.goal_y, search.goal_r
    goal_bias, bias, step = search.goal_bias, search.bias, search.step
    r_rrt, r_cap, max_time_s = search.r_rrt, search.r_cap, search.max_time_s
    conv_iters, conv_tol = search.conv_iters, search.conv_tol
    nx, ny, parent, cc, inc = tree.nx, tree.ny, tree.parent, tree.cc, tree.inc
    first_child, next_sib, prev_sib, is_goal = (tree.first_child, tree.next_sib,
                                                tree.prev_sib, tree.is_goal)
    bhead, bnext, ccount = buckets.bhead, buckets.bnext, buckets.ccount
    imp_iter, imp_time, imp_cost = record.imp_iter, record.imp_time, record.imp_cost
    near_idx, near_state, near_c, near_lb, cand, stack = (
        scratch.near_idx, scratch.near_state, scratch.near_c, scratch.near_lb, scratch.cand,
        scratch.stack)

    x0 = -half_w
    y0 = -half_h
    width = 2.0 * half_w
    height = 2.0 * half_h
    rows, cols = blocked.shape
    has_cdf = cdf.shape[0] > 0
    p_pred = goal_bias + (1.0 - goal_bias) * bias
    gr2 = goal_r * goal_r

    bsize = fst[F_BSIZE]
    nbx = ist[I_NBX]
    nby = ist[I_NBY]
    if fst[F_T0] < 0.0:
        fst[F_T0] = _now()
    t0 = fst[F_T0]
    deadline = t0 + max_time_s if max_time_s > 0.0 else math.inf

    if ist[I_NODES] == 0:
        nx[0] = start_x
        ny[0] = start_y
        parent[0] = -1
        cc[0] = 0.0
        inc[0] = 0.0
        first_child[0] = -1
        next_sib[0] = -1
        prev_sib[0] = -1
        bucket_insert(0, start_x, start_y, bhead, bnext, ccount, x0, y0, bsize, nbx, nby)
        ist[I_NODES] = 1
        ddx = start_x - goal_x
        ddy = start_y - goal_y
        is_goal[0] = ddx * ddx + ddy * ddy <= gr2
        if is_goal[0]:
            ist[I_GOALS] = 1
            ist[I_BEST] = 0
            fst[F_BEST] = 0.0

    for k in range(u.shape[0]):
        it = ist[I_ITER]
        ist[I_ITER] = it + 1
        if it % _TIME_CHECK_EVERY == 0 and _now() >= deadline:
            ist[I_ITER] = it
            return TIME_UP

        # --- sample
        u0 = u[k, 0]
        if u0 < goal_bias:
            sx = goal_x
            sy = goal_y
        elif u0 < p_pred and has_cdf:
            cell = np.searchsorted(cdf, u[k, 1], side="right")
            cell = min(cell, rows * cols - 1)
            row = cell // cols
            col = cell - row * cols
            sx = x0 + (col + u[k, 2]) * res
            sy = half_h - (row + u[k, 3]) * res
        else:
            sx = x0 + u[k, 2] * width
            sy = y0 + u[k, 3] * height

        # --- extend
        n_nodes = ist[I_NODES]
        nn = bucket_nearest(sx, sy, nx, ny, bhead, bnext, ccount, x0, y0, bsize, nbx, nby)
        ddx = sx - nx[nn]
        ddy = sy - ny[nn]
        d = math.sqrt(ddx * ddx + ddy * ddy)
        if d == 0.0:
            continue
        if d > step:
            qx = nx[nn] + ddx * (step / d)
            qy = ny[nn] + ddy * (step / d)
        else:
            qx = sx
            qy = sy
        ok, c_nn = segment(nx[nn], ny[nn], qx, qy, blocked, cost, use_cost, half_w,
                           half_h, res)
        if not ok:
            continue

        # --- choose parent among the near nodes (the nearest one is always a candidate)
        card = float(n_nodes + 1)
        radius = min(r_cap, r_rrt * math.sqrt(math.log(card) / card))
        if bsize > 0.5 * radius and n_nodes >= nbx * nby and \
                4 * nbx * nby <= bhead.shape[0]:
            # Halve the buckets as the tree fills them (about one node per bucket) and the
            # radius shrinks (edge down to r/4..r/2, measured best): a query then scans a
            # few small buckets instead of a fixed area that fills up with nodes, and a
            # sparse young tree is not searched through thousands of empty buckets.
            bsize *= 0.5
            nbx = math.ceil(width / bsize)
            nby = math.ceil(height / bsize)
            bucket_rebuild(n_nodes, nx, ny, bhead, bnext, ccount, x0, y0, bsize, nbx, nby)
            fst[F_BSIZE] = bsize
            ist[I_NBX] = nbx
            ist[I_NBY] = nby
        m = bucket_near(qx, qy, radius, nx, ny, bhead, bnext, x0, y0, bsize, nbx, nby, near_idx)
        # The winner is the cheapest candidate; on a tie the nearest node, then the lowest
        # index: a rule that does not depend on the order of the near set.
        best_p = nn
        best_c = cc[nn] + c_nn
        for a in range(m):
            j = near_idx[a]
            if j == nn:
                near_state[a] = _FREE
                near_c[a] = c_nn
                continue
            ddx = qx - nx[j]
            ddy = qy - ny[j]
            near_lb[a] = math.sqrt(ddx * ddx + ddy * ddy) * lb_per_m
            near_state[a] = _UNKNOWN
            # An edge costs at least its lower bound: skip the traversal when even that
            # loses (float addition is monotone, so the bound never loses wrongly).
            if cc[j] + near_lb[a] > best_c:
                continue
            okj, cj = segment(nx[j], ny[j], qx, qy, blocked, cost, use_cost, half_w,
                              half_h, res)
            near_state[a] = _FREE if okj else _BLOCKED
            near_c[a] = cj
            if okj:
                c = cc[j] + cj
                if c < best_c or (c == best_c and best_p != nn and j < best_p):
                    best_c = c
                    best_p = j

        # --- add the node
        q = n_nodes
        nx[q] = qx
        ny[q] = qy
        parent[q] = best_p
        cc[q] = best_c
        inc[q] = best_c - cc[best_p]
        first_child[q] = -1
        prev_sib[q] = -1
        next_sib[q] = first_child[best_p]
        if first_child[best_p] >= 0:
            prev_sib[first_child[best_p]] = q
        first_child[best_p] = q
        bucket_insert(q, qx, qy, bhead, bnext, ccount, x0, y0, bsize, nbx, nby)
        ist[I_NODES] = n_nodes + 1
        best = ist[I_BEST]
        best_cost = fst[F_BEST]
        ddx = qx - goal_x
        ddy = qy - goal_y
        is_goal[q] = ddx * ddx + ddy * ddy <= gr2
        if is_goal[q]:
            ist[I_GOALS] += 1
            if cc[q] < best_cost:
                best = q
                best_cost = cc[q]

        # --- rewire. Costs only fall during the loop, so a near node whose bound fails
        # now never rewires: keep the others, and visit them in index order (rewiring one
        # can lower another's cost, so the order matters; index order is the reference's).
        mc = 0
        for a in range(m):
            j = near_idx[a]
            if j == best_p or near_state[a] == _BLOCKED:
                continue
            if near_state[a] == _FREE:
                if cc[q] + near_c[a] >= cc[j]:
                    continue
            elif cc[q] + near_lb[a] >= cc[j]:
                continue
            cand[mc] = (j << 31) | a
            mc += 1
        cand[:mc].sort()
        for e in range(mc):
            j = cand[e] >> 31
            a = cand[e] & 0x7FFFFFFF
            if near_state[a] == _UNKNOWN:
                okj, cj = segment(nx[j], ny[j], qx, qy, blocked, cost, use_cost, half_w,
                                  half_h, res)
                near_state[a] = _FREE if okj else _BLOCKED
                near_c[a] = cj
                if not okj:
                    continue
            new_c = cc[q] + near_c[a]
            if new_c < cc[j]:
                # Detach j from its parent's child list, attach it under q.
                pj = parent[j]
                if prev_sib[j] >= 0:
                    next_sib[prev_sib[j]] = next_sib[j]
                else:
                    first_child[pj] = next_sib[j]
                if next_sib[j] >= 0:
                    prev_sib[next_sib[j]] = prev_sib[j]
                parent[j] = q
                inc[j] = near_c[a]
                cc[j] = new_c
                prev_sib[j] = -1
                next_sib[j] = first_child[q]
                if first_child[q] >= 0:
                    prev_sib[first_child[q]] = j
                first_child[q] = j
                # Recompute the costs below j from their parents (no drift from deltas);
                # only goal nodes met here can become the best one (all costs only fall).
                stack[0] = j
                top = 1
                while top > 0:
                    top -= 1
                    v = stack[top]
                    if v != j:
                        cc[v] = cc[parent[v]] + inc[v]
                    if is_goal[v] and (cc[v] < best_cost or (cc[v] == best_cost and v < best)):
                        best = v
                        best_cost = cc[v]
                    ch = first_child[v]
                    while ch >= 0:
                        stack[top] = ch
                        top += 1
                        ch = next_sib[ch]

        # --- best goal node
        if best_cost < fst[F_BEST]:
            ist[I_BEST] = best
            fst[F_BEST] = best_cost
            e = ist[I_IMPROVED]
            imp_iter[e] = it + 1
            imp_time[e] = _now() - t0
            imp_cost[e] = best_cost
            ist[I_IMPROVED] = e + 1
            if best_cost < fst[F_PROGRESS_COST] * (1.0 - conv_tol) or \
                    fst[F_PROGRESS_COST] == math.inf:
                fst[F_PROGRESS_COST] = best_cost
                ist[I_LAST_PROGRESS] = it + 1
        elif best != ist[I_BEST]:
            ist[I_BEST] = best  # an equally cheap goal node with a lower index

        if conv_iters > 0 and ist[I_BEST] >= 0 and \
                it + 1 - ist[I_LAST_PROGRESS] >= conv_iters:
            return CONVERGED
    return CHUNK_DONE
