"""The scenario sampler: a robot pose, a goal and static people in a world, and the laser.

One call of :func:`sample_scenario` is one attempt, drawing from the episode's random
generator in a fixed order (so a seed and index always give the same scene):

1. **Robot**: a world cell whose centre is at least ``robot_clearance_m`` from anything not
   known free, uniformly, plus a uniform offset inside the cell; heading uniform in [-π, π).
2. **Window**: the true map around the robot on the paper's grid (:mod:`.window`).
3. **Goal**: uniformly over the window cells that are ``goal_distance_m`` away, at least
   ``goal_margin_m`` inside the window's edge, ``robot_clearance_m`` clear of walls and
   reachable from the robot for a robot of ``robot_radius_m`` (8-connected); so the goal
   density grows with the distance, as the area of the ring does.
4. **People** (0-N from ``people.count_weights``): with ``group_probability`` the first two
   form a group facing each other ``group_spacing_m`` apart; each person or group stands,
   with ``corridor_probability``, near the robot-goal segment (the real data's people stand
   in the way), else anywhere in the window; positions that come too close to the robot,
   the goal, a wall or another person are drawn again (30 tries each).
5. **Laser**: the cloud the robot sees, people included (:mod:`.raycast`).

An attempt that fails (no goal cell, no room for the people) returns None; the caller draws
again. Positions are in the scene frame (the robot's pose: robot at (0, 0) facing +x).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.grid import PAPER_GRID, GridSpec
from hapdata.plan import inflate, reachable
from hapdata.scene import IDENTITY, People, Pose2D, Scene, wrap_angle
from hapdata.spatial import distance_to
from hapdata.synth.config import SynthConfig
from hapdata.synth.maps import OccupancyMap
from hapdata.synth.raycast import cast_laser, opaque_grid
from hapdata.synth.window import window_masks

BoolGrid = npt.NDArray[np.bool_]
FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

PLACEMENT_TRIES = 30
"""Positions drawn for one person (or group) before the attempt gives up."""


@dataclass(frozen=True)
class World:
    """A map made ready for sampling: where a beam stops and how far walls are."""

    map: OccupancyMap
    """The occupancy map (world frame)."""
    clearance_m: FloatArray
    """Distance from each map cell's centre to the nearest cell not known free, metres."""
    opaque: npt.NDArray[np.uint8]
    """Cells that stop a laser beam (:func:`hapdata.synth.raycast.opaque_grid`)."""

    def clearance_at(self, xy_m: npt.ArrayLike) -> FloatArray:
        """Clearance at world points ``(N, 2)`` (0 outside the map)."""
        row, col = self.map.cells(xy_m)
        rows, cols = self.map.shape
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        out = np.zeros(len(row))
        out[inside] = self.clearance_m[row[inside], col[inside]]
        return out


def prepare_world(world: OccupancyMap, unknown_blocks_laser: bool = True) -> World:
    """Clearances and the laser's opaque cells of a map."""
    not_free = ~world.free
    # The image's border counts as not free: everything beyond it is unknown.
    padded = np.pad(not_free, 1, constant_values=True)
    clearance = distance_to(padded, world.resolution_m)[1:-1, 1:-1]
    return World(world, clearance, opaque_grid(world, unknown_blocks_laser))


@dataclass(frozen=True)
class Scenario:
    """One sampled scene with what the expert needs besides the cost."""

    scene: Scene
    """What the robot sees (scene frame): laser points, people, goal; the robot at (0, 0)."""
    robot_in_map: Pose2D
    """The robot's pose in the world map's frame (the scene frame's origin there)."""
    blocked: BoolGrid
    """Window cells not known free in the true map (not inflated)."""
    occupied: BoolGrid
    """Window cells over occupied map cells."""
    people_mask: BoolGrid
    """Window cells within ``person_radius_m`` of a person."""
    group: tuple[int, ...] = ()
    """Indices of the people standing as a group (empty: none)."""
    params: dict[str, Any] = field(default_factory=dict)
    """What was drawn, JSON-able."""


def _robot_pose(world: World, min_clearance: float,
                rng: np.random.Generator) -> Pose2D | None:
    candidates = np.flatnonzero(world.clearance_m.reshape(-1) >= min_clearance)
    if len(candidates) == 0:
        return None
    cell = int(candidates[int(rng.integers(0, len(candidates)))])
    _, cols = world.map.shape
    centre = world.map.cell_centers([cell // cols], [cell % cols])[0]
    res = world.map.resolution_m
    # A uniform offset inside the cell, along the map's axes.
    offset = world.map.origin.apply([[0.0, 0.0]])[0]
    du, dv = rng.uniform(-0.5 * res, 0.5 * res, 2)
    shifted = world.map.origin.apply([[du, dv]])[0] - offset
    yaw = float(rng.uniform(-math.pi, math.pi))
    return Pose2D(float(centre[0] + shifted[0]), float(centre[1] + shifted[1]), yaw)


def _goal(blocked: BoolGrid, config: SynthConfig, grid: GridSpec,
          rng: np.random.Generator) -> tuple[float, float] | None:
    res = grid.resolution_m
    inflated = inflate(blocked, config.robot_radius_m, grid)
    (sr,), (sc,) = grid.cells([[0.0, 0.0]])
    reach = reachable(inflated, (int(sr), int(sc)))
    if not reach.any():
        return None
    clear = distance_to(blocked, res) >= config.robot_clearance_m
    rows, cols = np.indices(grid.shape)
    xy = grid.cell_centers(rows.reshape(-1), cols.reshape(-1))
    dist = np.hypot(xy[:, 0], xy[:, 1])
    lo, hi = config.goal_distance_m
    lim_x = grid.half_width_m - config.goal_margin_m
    lim_y = grid.half_height_m - config.goal_margin_m
    ok = (reach.reshape(-1) & clear.reshape(-1) & (dist >= lo) & (dist <= hi)
          & (np.abs(xy[:, 0]) <= lim_x) & (np.abs(xy[:, 1]) <= lim_y))
    candidates = np.flatnonzero(ok)
    if len(candidates) == 0:
        return None
    cell = int(candidates[int(rng.integers(0, len(candidates)))])
    gx, gy = xy[cell]
    # Uniform inside the cell, then kept inside the distance ring.
    jx, jy = rng.uniform(-0.5 * res, 0.5 * res, 2)
    x, y = float(gx + jx), float(gy + jy)
    if not lo <= math.hypot(x, y) <= hi:
        x, y = float(gx), float(gy)
    return x, y


def _people_count(config: SynthConfig, rng: np.random.Generator) -> int:
    w = np.asarray(config.people.count_weights, dtype=np.float64)
    return int(rng.choice(len(w), p=w / w.sum()))


@dataclass(frozen=True)
class _Placing:
    """What placing people needs to know (scene frame)."""

    goal: tuple[float, float]
    world: World
    robot: Pose2D
    config: SynthConfig
    grid: GridSpec


def _anchor(ctx: _Placing, rng: np.random.Generator) -> tuple[float, float]:
    """Where a person or group stands: near the robot-goal segment, or anywhere."""
    pc, goal, grid = ctx.config.people, ctx.goal, ctx.grid
    if rng.random() < pc.corridor_probability:
        t = float(rng.uniform(*pc.corridor_span))
        off = float(rng.normal(0.0, pc.corridor_sigma_m))
        length = math.hypot(*goal)
        ux, uy = goal[0] / length, goal[1] / length
        return t * goal[0] - off * uy, t * goal[1] + off * ux
    return (float(rng.uniform(-grid.half_width_m, grid.half_width_m)),
            float(rng.uniform(-grid.half_height_m, grid.half_height_m)))


def _fits(ctx: _Placing, xy: tuple[float, float], placed: list[tuple[float, float]]) -> bool:
    pc, grid, goal = ctx.config.people, ctx.grid, ctx.goal
    x, y = xy
    margin = ctx.config.person_radius_m
    if abs(x) > grid.half_width_m - margin or abs(y) > grid.half_height_m - margin:
        return False
    if math.hypot(x, y) < pc.min_robot_distance_m:
        return False
    if math.hypot(x - goal[0], y - goal[1]) < pc.min_goal_distance_m:
        return False
    if any(math.hypot(x - px, y - py) < pc.min_separation_m for px, py in placed):
        return False
    world_xy = ctx.robot.apply([[x, y]])
    return bool(ctx.world.clearance_at(world_xy)[0] >= pc.clearance_m)


def _people(ctx: _Placing, n: int,
            rng: np.random.Generator) -> tuple[FloatArray, FloatArray, bool] | None:
    pc = ctx.config.people
    group = n >= 2 and rng.random() < pc.group_probability
    xy: list[tuple[float, float]] = []
    yaw: list[float] = []
    noise = math.radians(pc.group_facing_noise_deg)
    if group:
        for _ in range(PLACEMENT_TRIES):
            cx, cy = _anchor(ctx, rng)
            spacing = float(rng.uniform(*pc.group_spacing_m))
            phi = float(rng.uniform(-math.pi, math.pi))
            dx, dy = 0.5 * spacing * math.cos(phi), 0.5 * spacing * math.sin(phi)
            a, b = (cx - dx, cy - dy), (cx + dx, cy + dy)
            ya = wrap_angle(phi + float(rng.uniform(-noise, noise)))
            yb = wrap_angle(phi + math.pi + float(rng.uniform(-noise, noise)))
            if _fits(ctx, a, []) and _fits(ctx, b, []):
                xy += [a, b]
                yaw += [ya, yb]
                break
        else:
            return None
    while len(xy) < n:
        for _ in range(PLACEMENT_TRIES):
            p = _anchor(ctx, rng)
            heading = float(rng.uniform(-math.pi, math.pi))
            if _fits(ctx, p, xy):
                xy.append(p)
                yaw.append(heading)
                break
        else:
            return None
    return np.array(xy, dtype=np.float64).reshape(-1, 2), np.array(yaw), group


def people_mask(xy_m: npt.ArrayLike, radius_m: float, grid: GridSpec) -> BoolGrid:
    """Cells whose centre lies within ``radius_m`` of one of the points ``(N, 2)``."""
    pts = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    mask = np.zeros(grid.shape, np.bool_)
    res = grid.resolution_m
    k = math.ceil(radius_m / res) + 1
    for p in pts:
        (r0,), (c0,) = grid.cells(p)
        rr, cc = np.mgrid[r0 - k:r0 + k + 1, c0 - k:c0 + k + 1]
        inside = grid.inside(rr, cc)
        rr, cc = rr[inside], cc[inside]
        centres = grid.cell_centers(rr, cc)
        near = ((centres - p) ** 2).sum(axis=1) <= radius_m * radius_m
        mask[rr[near], cc[near]] = True
    return mask


def laser_points(world: World, robot: Pose2D, people_xy: FloatArray, people_yaw: FloatArray,
                 config: SynthConfig, *, rng: np.random.Generator) -> FloatArray:
    """The laser cloud seen from ``robot`` (world pose), in the scene frame."""
    world_xy = robot.apply(people_xy) if len(people_xy) else np.zeros((0, 2))
    pts_world = cast_laser(world.map, robot, world_xy, people_yaw + robot.yaw_rad,
                           config.laser, rng=rng, opaque=world.opaque)
    pts: FloatArray = robot.inverse().apply(pts_world)
    if config.laser.float32:
        pts = pts.astype(np.float32).astype(np.float64)
    return pts


def sample_scenario(world: World, config: SynthConfig, rng: np.random.Generator,
                    grid: GridSpec = PAPER_GRID) -> Scenario | None:
    """One attempt at a scene in ``world`` (see the module docstring); None if it failed."""
    robot = _robot_pose(world, config.robot_clearance_m, rng)
    if robot is None:
        return None
    blocked, occupied = window_masks(world.map, robot, grid)
    goal = _goal(blocked, config, grid, rng)
    if goal is None:
        return None
    n = _people_count(config, rng)
    placed = _people(_Placing(goal, world, robot, config, grid), n, rng)
    if placed is None:
        return None
    pxy, pyaw, group = placed
    points = laser_points(world, robot, pxy, pyaw, config, rng=rng)
    people = People(np.arange(len(pxy), dtype=np.int64), pxy, pyaw)
    goal_pose = Pose2D(goal[0], goal[1], math.atan2(goal[1], goal[0]))
    scene = Scene(obstacles_xy_m=points, people=people, goal=goal_pose, robot=IDENTITY)
    params = {
        "robot_in_map": [robot.x_m, robot.y_m, robot.yaw_rad],
        "goal_distance_m": math.hypot(*goal),
        "n_people": len(pxy),
        "group": [0, 1] if group else [],
        "n_laser_points": len(points),
    }
    return Scenario(scene=scene, robot_in_map=robot, blocked=blocked, occupied=occupied,
                    people_mask=people_mask(pxy, config.person_radius_m, grid),
                    group=(0, 1) if group else (), params=params)
