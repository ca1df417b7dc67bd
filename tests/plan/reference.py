"""A slow, clear RRT* kept beside the compiled one and tested against it.

It follows the same algorithm and the same random-stream contract as
:mod:`hapdata.plan.rrtstar_kernel` (iteration ``i`` uses row ``i`` of ``random_stream(seed)``), but
with brute-force nearest / near queries over all nodes, an independent segment check
(:func:`tests.kernel_reference.segment_reference`, which cuts the segment at every grid line
instead of walking cells) and whole-subtree cost recomputation with plain Python lists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from hapdata.plan import (
    PlanningProblem,
    RRTStarConfig,
    blocked_grid,
    cost_grid,
    random_stream,
    rewire_gamma,
    sampling_cdf,
)
from tests.kernel_reference import segment_reference

FloatArray = npt.NDArray[np.float64]


@dataclass
class ReferenceTree:
    xy: list[tuple[float, float]] = field(default_factory=list)
    parent: list[int] = field(default_factory=list)
    cost: list[float] = field(default_factory=list)
    edge: list[float] = field(default_factory=list)
    goals: list[int] = field(default_factory=list)
    best: int = -1
    best_cost: float = math.inf
    curve: list[float] = field(default_factory=list)
    """Best cost after each improvement."""

    def segments(self) -> FloatArray:
        xy = np.array(self.xy)
        return np.stack([xy[self.parent[1:]], xy[1:]], axis=1)

    def path(self) -> FloatArray | None:
        if self.best < 0:
            return None
        chain = [self.best]
        while self.parent[chain[-1]] >= 0:
            chain.append(self.parent[chain[-1]])
        return np.array([self.xy[i] for i in reversed(chain)])


def reference_rrtstar(problem: PlanningProblem, config: RRTStarConfig, seed: int,
                      iterations: int) -> ReferenceTree:
    grid = problem.grid
    blocked = blocked_grid(problem, config)
    cgrid = cost_grid(problem, config)
    cdf = sampling_cdf(problem, config)
    u = random_stream(seed).random((iterations, 4))
    half_w, half_h, res = grid.half_width_m, grid.half_height_m, grid.resolution_m
    gx, gy = float(problem.goal_xy_m[0]), float(problem.goal_xy_m[1])
    r_rrt = rewire_gamma(config, grid)

    def edge(a: tuple[float, float], b: tuple[float, float]) -> tuple[bool, float]:
        return segment_reference(a, b, blocked, cgrid, grid)

    def in_goal(p: tuple[float, float]) -> bool:
        dx, dy = p[0] - gx, p[1] - gy
        return dx * dx + dy * dy <= config.goal_radius_m ** 2

    t = ReferenceTree()
    start = (float(problem.start_xy_m[0]), float(problem.start_xy_m[1]))
    t.xy.append(start)
    t.parent.append(-1)
    t.cost.append(0.0)
    t.edge.append(0.0)
    if in_goal(start):
        t.goals.append(0)
        t.best, t.best_cost = 0, 0.0

    p_pred = config.goal_bias + (1.0 - config.goal_bias) * config.bias
    for row in u:
        if row[0] < config.goal_bias:
            s = (gx, gy)
        elif row[0] < p_pred and len(cdf):
            cell = min(int(np.searchsorted(cdf, row[1], side="right")), grid.rows * grid.cols - 1)
            r, c = divmod(cell, grid.cols)
            s = (-half_w + (c + row[2]) * res, half_h - (r + row[3]) * res)
        else:
            s = (-half_w + row[2] * 2 * half_w, -half_h + row[3] * 2 * half_h)

        xy = np.array(t.xy)
        d2 = (xy[:, 0] - s[0]) * (xy[:, 0] - s[0]) + (xy[:, 1] - s[1]) * (xy[:, 1] - s[1])
        nn = int(np.argmin(d2))  # first minimum: the lowest index on ties
        dx, dy = s[0] - t.xy[nn][0], s[1] - t.xy[nn][1]
        d = math.sqrt(dx * dx + dy * dy)
        if d == 0.0:
            continue
        if d > config.steer_step_m:
            q = (t.xy[nn][0] + dx * (config.steer_step_m / d),
                 t.xy[nn][1] + dy * (config.steer_step_m / d))
        else:
            q = s
        ok, c_nn = edge(t.xy[nn], q)
        if not ok:
            continue

        card = len(t.xy) + 1.0
        radius = min(config.rewire_cap, r_rrt * math.sqrt(math.log(card) / card))
        qd2 = (xy[:, 0] - q[0]) * (xy[:, 0] - q[0]) + (xy[:, 1] - q[1]) * (xy[:, 1] - q[1])
        near = [int(j) for j in np.nonzero(qd2 <= radius * radius)[0]]
        edges = {j: (True, c_nn) if j == nn else edge(t.xy[j], q) for j in near}

        best_p, best_c = nn, t.cost[nn] + c_nn
        for j in near:
            okj, cj = edges[j]
            if okj and t.cost[j] + cj < best_c:
                best_p, best_c = j, t.cost[j] + cj
        qi = len(t.xy)
        t.xy.append(q)
        t.parent.append(best_p)
        t.cost.append(best_c)
        t.edge.append(best_c - t.cost[best_p])
        changed = False
        if in_goal(q):
            t.goals.append(qi)
            changed = True

        for j in near:
            okj, cj = edges[j]
            if j == best_p or not okj:
                continue
            if t.cost[qi] + cj < t.cost[j]:
                t.parent[j] = qi
                t.edge[j] = cj
                t.cost[j] = t.cost[qi] + cj
                # Recompute every descendant of j, parents before children.
                children: dict[int, list[int]] = {}
                for w, pw in enumerate(t.parent):
                    children.setdefault(pw, []).append(w)
                todo = [j]
                while todo:
                    v = todo.pop()
                    for w in children.get(v, []):
                        t.cost[w] = t.cost[v] + t.edge[w]
                        todo.append(w)
                changed = True

        if changed and t.goals:
            cost, best = min((t.cost[g], g) for g in t.goals)
            if cost < t.best_cost:
                t.curve.append(cost)
            t.best, t.best_cost = best, cost
    return t
