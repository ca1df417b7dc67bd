"""hapdata.synth.expert: labels start at the robot, end at the goal, are free of
the inflated true map and people, and are no costlier than a free straight line."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hapdata.grid import PAPER_GRID
from hapdata.plan import blocked_cells, path_cost
from hapdata.social import social_cost_grid
from hapdata.synth.config import EXPERTS, SynthConfig
from hapdata.synth.expert import expert_path, planning_problem
from hapdata.synth.procedural import procedural_map
from hapdata.synth.sampler import Scenario, World, prepare_world, sample_scenario
from tests.synth.worlds import polyline_blocked


def scenes(world: World, config: SynthConfig, n: int, seed: int) -> list[Scenario]:
    rng = np.random.default_rng(seed)
    out: list[Scenario] = []
    while len(out) < n:
        s = sample_scenario(world, config, rng)
        if s is not None:
            out.append(s)
    return out


@pytest.mark.parametrize("expert", EXPERTS)
def test_expert_paths_are_feasible_and_no_worse_than_a_straight_line(expert: str) -> None:
    config = SynthConfig(expert=expert)
    strictly_better = 0
    for kind, seed in (("rooms", 1), ("corridors", 2), ("open", 3)):
        world = prepare_world(procedural_map(kind, np.random.default_rng(seed)))
        for s in scenes(world, config, 6, seed):
            cost = social_cost_grid(s.scene, PAPER_GRID, config.weights, config.shape)
            path = expert_path(s, cost, config, seed=5)
            if path is None:
                continue
            goal = np.array([s.scene.goal.x_m, s.scene.goal.y_m])
            xy = path.xy_m
            assert np.array_equal(xy[0], [0.0, 0.0])
            assert np.array_equal(xy[-1], goal)
            problem = planning_problem(s, cost)
            blocked = blocked_cells(problem, config.robot_radius_m, True)
            assert not polyline_blocked(xy, blocked, PAPER_GRID)
            # In the world: the path keeps clear of everything not known free (the window
            # is a resampling, so allow for three cells of it).
            dense = np.vstack([a + np.linspace(0, 1, 50)[:, None] * (b - a)
                               for a, b in itertools.pairwise(xy)])
            clearance = world.clearance_at(s.robot_in_map.apply(dense))
            assert clearance.min() >= config.robot_radius_m - 3 * PAPER_GRID.resolution_m
            c64 = np.asarray(cost, dtype=np.float64)
            assert path.cost == pytest.approx(path_cost(xy, c64, PAPER_GRID, blocked=blocked))
            straight = path_cost(np.stack([xy[0], goal]), c64, PAPER_GRID, blocked=blocked)
            if math.isfinite(straight):
                assert path.cost <= straight * (1 + 1e-9)
                strictly_better += path.cost < 0.99 * straight
    assert strictly_better >= 2  # people in the way: the expert goes round them
