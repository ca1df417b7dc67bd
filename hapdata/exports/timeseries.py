"""An episode's frames as the time series a robot-learning dataset wants.

Per frame, everything in the scene frame (the robot's pose at the first frame) unless said:

- the robot's state ``(x_m, y_m, yaw_rad)``;
- the action: the robot's velocity from this frame to the next, in its own (body) frame,
  ``(linear.x m/s, linear.y m/s, angular.z rad/s)`` as a ``geometry_msgs/Twist`` holds it.
  hapdata's episodes keep no commanded velocity (ingest reads the poses, not the bags'
  ``vels`` topic), so it is **derived from the poses**: the forward difference at the
  series' rate, exactly the velocity that, held for one frame period, takes the robot from
  this frame's pose to the next one's. The last frame's action is zero (the demonstration
  ends there);
- the people, in fixed slots: one slot per person id of the episode, in order of first
  appearance, ``(x_m, y_m, yaw_rad, present)``, zeros with ``present = 0`` for a frame the
  person is not in (and for the slots an episode with fewer people leaves empty);
- the robot-centred raster of the frame: the frame's obstacle points, people and the goal
  in the robot's frame at that frame, drawn as the network's input grid is (the first
  frame's raster is the episode's input grid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hapdata.episode import Episode
from hapdata.grid import GridSpec, RasterStyle
from hapdata.raster import rasterize_scene
from hapdata.scene import IDENTITY, Frame, Pose2D, Scene

FloatArray = npt.NDArray[np.float64]
UInt8Grid = npt.NDArray[np.uint8]

STATE_NAMES = ("x", "y", "yaw")
"""The robot's state, scene frame (metres, radians)."""
ACTION_NAMES = ("linear.x", "linear.y", "angular.z")
"""The action, the robot's body frame (m/s, rad/s), as in a ``geometry_msgs/Twist``."""
PERSON_FIELDS = ("x", "y", "yaw", "present")
"""One person slot, scene frame (metres, radians; present 1 or 0)."""


def robot_states(frames: tuple[Frame, ...]) -> FloatArray:
    """``(T, 3)``: each frame's robot ``(x, y, yaw)``."""
    return np.array([[f.robot.x_m, f.robot.y_m, f.robot.yaw_rad] for f in frames],
                    np.float64).reshape(-1, 3)


def derived_velocity(states: FloatArray, fps: float) -> FloatArray:
    """``(T, 3)``: the body-frame velocity from each state to the next at ``fps`` frames a
    second (see the module docstring); the last row is zero.

    ``x[t+1] = x[t] + R(yaw[t]) @ v[t, :2] / fps`` and ``yaw[t+1] = yaw[t] + v[t, 2] / fps``
    (the yaw difference wrapped into [-pi, pi]) hold for every t.
    """
    out = np.zeros_like(states, dtype=np.float64)
    if len(states) < 2:
        return out
    d = np.diff(states, axis=0)
    yaw = states[:-1, 2]
    c, s = np.cos(yaw), np.sin(yaw)
    out[:-1, 0] = (c * d[:, 0] + s * d[:, 1]) * fps
    out[:-1, 1] = (-s * d[:, 0] + c * d[:, 1]) * fps
    out[:-1, 2] = np.array([math.remainder(a, 2 * math.pi) for a in d[:, 2]]) * fps
    return out


def people_ids(frames: tuple[Frame, ...]) -> list[int]:
    """The person ids of an episode's frames, in order of first appearance."""
    seen: dict[int, None] = {}
    for f in frames:
        for pid in f.people.ids.tolist():
            seen.setdefault(int(pid), None)
    return list(seen)


def people_slots(frames: tuple[Frame, ...], slots: int) -> FloatArray:
    """``(T, slots * 4)``: the people of each frame in their slots (module docstring).

    Raises ``ValueError`` when the episode has more people than ``slots``.
    """
    ids = people_ids(frames)
    if len(ids) > slots:
        raise ValueError(f"{len(ids)} people, more than the {slots} slots")
    slot_of = {pid: i for i, pid in enumerate(ids)}
    width = len(PERSON_FIELDS)
    out = np.zeros((len(frames), slots * width), np.float64)
    for t, f in enumerate(frames):
        for pid, (x, y), yaw in zip(f.people.ids.tolist(), f.people.xy_m, f.people.yaw_rad,
                                    strict=True):
            k = slot_of[int(pid)] * width
            out[t, k:k + width] = (x, y, yaw, 1.0)
    return out


def robot_centred_scene(frame: Frame, goal: Pose2D) -> Scene:
    """The frame's obstacles, people and ``goal`` (scene frame) in the frame's robot frame."""
    to_robot = frame.robot.inverse()  # the scene frame's pose in the robot's frame
    return Scene(to_robot.apply(frame.obstacles_xy_m), frame.people.transformed(to_robot),
                 to_robot.compose(goal), IDENTITY, frame.stamp_ns)


def frame_raster(frame: Frame, goal: Pose2D, grid: GridSpec, style: RasterStyle) -> UInt8Grid:
    """The robot-centred grey-level raster of one frame (``grid.shape``, uint8)."""
    return rasterize_scene(robot_centred_scene(frame, goal), grid, style)


@dataclass(frozen=True)
class EpisodeSeries:
    """One episode's time series (module docstring); every array has ``T`` rows."""

    stamps_ns: npt.NDArray[np.int64]
    """The frames' own stamps (the source's header stamps), nanoseconds."""
    state: FloatArray
    """``(T, 3)`` robot ``(x, y, yaw)``, scene frame."""
    action: FloatArray
    """``(T, 3)`` body-frame velocity to the next frame, derived from the poses."""
    people: FloatArray
    """``(T, slots * 4)`` people slots, scene frame."""
    goal: Pose2D
    """The goal, scene frame."""

    def __len__(self) -> int:
        return len(self.stamps_ns)


def episode_series(episode: Episode, *, fps: float, slots: int) -> EpisodeSeries:
    """The series of an episode with frames and a scene (``ValueError`` otherwise)."""
    if not episode.frames or episode.scene is None:
        raise ValueError("no frames: a grid-only or synthetic episode has no time series")
    frames = episode.frames
    state = robot_states(frames)
    return EpisodeSeries(
        stamps_ns=np.array([f.stamp_ns for f in frames], np.int64),
        state=state, action=derived_velocity(state, fps),
        people=people_slots(frames, slots), goal=episode.scene.goal)


def frame_rate_hz(n_frames: int, duration_s: float) -> float:
    """The mean rate of ``n_frames`` spread over ``duration_s`` (NaN when undefined)."""
    if n_frames < 2 or not duration_s > 0:
        return math.nan
    return (n_frames - 1) / duration_s
