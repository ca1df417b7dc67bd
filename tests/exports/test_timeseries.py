"""hapdata.exports.timeseries: an episode's frames as state, action, people and rasters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as hst

from hapdata.exports.timeseries import (
    derived_velocity,
    episode_series,
    frame_raster,
    frame_rate_hz,
    people_slots,
    robot_centred_scene,
)
from hapdata.scene import Frame, People, Pose2D, wrap_angle
from tests.episodes import GOAL, PEOPLE_IDS, PEOPLE_XY, make_episode

coords = hst.floats(-20, 20, allow_nan=False)
angles = hst.floats(-math.pi, math.pi, allow_nan=False)


@given(hst.lists(hst.tuples(coords, coords, angles), min_size=1, max_size=12),
       hst.sampled_from([1.0, 10.0, 15.0]))
def test_the_derived_velocity_integrates_back_to_the_poses(poses: list[tuple[float, ...]],
                                                          fps: float) -> None:
    states = np.array(poses, np.float64)
    v = derived_velocity(states, fps)
    assert v.shape == states.shape
    np.testing.assert_array_equal(v[-1], 0.0)
    for t in range(len(states) - 1):
        x, y, yaw = states[t]
        c, s = math.cos(yaw), math.sin(yaw)
        nx = x + (c * v[t, 0] - s * v[t, 1]) / fps
        ny = y + (s * v[t, 0] + c * v[t, 1]) / fps
        assert nx == pytest.approx(states[t + 1, 0], abs=1e-9)
        assert ny == pytest.approx(states[t + 1, 1], abs=1e-9)
        assert wrap_angle(yaw + v[t, 2] / fps - states[t + 1, 2]) == pytest.approx(0, abs=1e-9)


def test_driving_forward_and_turning_is_positive_linear_x_and_angular_z() -> None:
    states = np.array([[1.0, 1.0, math.pi / 2], [1.0, 1.5, math.pi / 2 + 0.1]])
    v = derived_velocity(states, 10.0)
    np.testing.assert_allclose(v[0], [5.0, 0.0, 1.0], atol=1e-12)


def test_a_turn_across_pi_is_the_short_way() -> None:
    states = np.array([[0.0, 0.0, math.pi - 0.05], [0.0, 0.0, -math.pi + 0.05]])
    assert derived_velocity(states, 10.0)[0, 2] == pytest.approx(1.0)


def test_people_keep_their_slot_and_absent_ones_read_zero() -> None:
    ep = make_episode(people=3, frames=4)
    slots = people_slots(ep.frames, 4).reshape(4, 4, 4)
    # Frame k lacks person k % 3; slots follow first appearance: frame 0 has 42, 1001 (7 is
    # absent there), frame 1 brings back 7.
    order = [PEOPLE_IDS[1], PEOPLE_IDS[2], PEOPLE_IDS[0]]
    for k in range(4):
        for slot, pid in enumerate(order):
            i = PEOPLE_IDS.index(pid)
            if i == k % 3:
                np.testing.assert_array_equal(slots[k, slot], 0.0)
            else:
                x, y = PEOPLE_XY[i]
                assert slots[k, slot, 0] == pytest.approx(x + 0.1 * k)
                assert slots[k, slot, 1] == pytest.approx(y)
                assert slots[k, slot, 3] == 1.0
        np.testing.assert_array_equal(slots[k, 3], 0.0)  # the fourth slot is never used
    with pytest.raises(ValueError, match="3 people, more than the 2 slots"):
        people_slots(ep.frames, 2)


def test_a_frame_at_the_scene_frames_origin_rasters_as_the_input_grid() -> None:
    # Ingest's first frame is the scene (robot at the origin): its raster is the input grid.
    ep = make_episode(people=2, frames=3)
    sc = ep.scene
    assert sc is not None
    first = Frame(sc.stamp_ns, sc.robot, sc.people, sc.obstacles_xy_m)
    np.testing.assert_array_equal(frame_raster(first, GOAL, ep.grid, ep.style), ep.input_grid)
    # The whole scene 1 m further along +x, and the robot with it: the same raster.
    shift = np.array([[1.0, 0.0]])
    moved = Frame(0, Pose2D(1.0, 0.0, 0.0), People(sc.people.ids, sc.people.xy_m + shift,
                                                   sc.people.yaw_rad),
                  sc.obstacles_xy_m + shift)
    goal = Pose2D(GOAL.x_m + 1.0, GOAL.y_m, GOAL.yaw_rad)
    np.testing.assert_array_equal(frame_raster(moved, goal, ep.grid, ep.style), ep.input_grid)


def test_the_robot_centred_scene_is_in_the_robots_frame() -> None:
    # Robot at (1, 2) facing +y: a person 1 m ahead of it (at (1, 3)) facing +y is at
    # (1, 0) facing +x in the robot's frame; the goal at (0, 2) is 1 m to its left.
    frame = Frame(5, Pose2D(1.0, 2.0, math.pi / 2),
                  People(np.array([3]), np.array([[1.0, 3.0]]), np.array([math.pi / 2])),
                  np.array([[2.0, 2.0]]))
    scene = robot_centred_scene(frame, Pose2D(0.0, 2.0, math.pi))
    np.testing.assert_allclose(scene.people.xy_m, [[1.0, 0.0]], atol=1e-12)
    assert scene.people.yaw_rad[0] == pytest.approx(0.0)
    np.testing.assert_allclose(scene.obstacles_xy_m, [[0.0, -1.0]], atol=1e-12)
    assert (scene.goal.x_m, scene.goal.y_m) == pytest.approx((0.0, 1.0))
    assert scene.goal.yaw_rad == pytest.approx(math.pi / 2)
    assert scene.stamp_ns == 5


def test_the_series_of_an_episode() -> None:
    ep = make_episode(people=2, frames=5)
    series = episode_series(ep, fps=10.0, slots=3)
    assert len(series) == 5
    np.testing.assert_allclose(series.state[:, 0], [0.0, 0.2, 0.4, 0.6, 0.8])
    assert series.people.shape == (5, 12)
    assert series.goal == GOAL
    with pytest.raises(ValueError, match="no frames"):
        episode_series(make_episode(scene=False), fps=10.0, slots=1)


def test_frame_rate() -> None:
    assert frame_rate_hz(162, 16.0) == pytest.approx(10.0625)
    assert math.isnan(frame_rate_hz(1, 0.0))
