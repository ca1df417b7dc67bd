"""``log_episode``: an episode written to an ``.rrd`` and read back, in metres."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from hapdata.episode import Episode
from hapdata.inspect import Logged, Placement, log_episode
from hapdata.inspect import entities as ent
from hapdata.inspect.palette import CLASS_ID, COLOR, class_ids
from hapdata.mcapio import read_episode, write_episode
from tests.episodes import FRAME_NS, GOAL, OBSTACLES, PEOPLE_XY, PEOPLE_YAW, make_episode
from tests.inspect.recording import Recording, verify

Written = tuple[Recording, Path, Logged]


def _log(tmp_path: Path, episode: Episode, *, prefix: str = "", at: Placement | None = None,
         frames: bool = True) -> Written:
    path = tmp_path / "ep.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(path)
    logged = log_episode(episode, stream, prefix=prefix, at=at, frames=frames)
    stream.flush()
    stream.disconnect()
    return Recording(path), path, logged


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> Written:
    tmp = tmp_path_factory.mktemp("ep")
    # Through the MCAP file, as the command does.
    episode = read_episode(write_episode(make_episode(), tmp / "ep-a.mcap"))
    return _log(tmp, episode)


def test_entities_and_verify(written: Written) -> None:
    rec, path, _ = written
    expected = {ent.INPUT_GRID, ent.LABEL_GRID, ent.SCENE_OBSTACLES, ent.SCENE_PEOPLE,
                ent.SCENE_GOAL, ent.SCENE_ROBOT, ent.DEMO_PATH, ent.ROBOT, ent.ROBOT_BODY,
                ent.FRAME_PEOPLE, ent.FRAME_OBSTACLES, ent.PIXEL_INPUT, ent.PIXEL_LABEL,
                ent.EPISODE_INFO, ent.DISTANCE_TO_GOAL, ent.CLOSEST_PERSON, ent.SPEED}
    assert {ent.join("", e) for e in expected} <= rec.entities
    assert rec.has("/", "AnnotationContext:context")
    assert rec.one("/world", "ViewCoordinates:xyz") is not None
    verify(path)


def test_scene_in_metres(written: Written) -> None:
    rec, _, _ = written
    people = np.array(rec.one("/world/scene/people", "Points3D:positions"))
    assert people.shape == (2, 3)
    np.testing.assert_allclose(people[:, :2], PEOPLE_XY[:2], atol=1e-6)
    assert rec.one("/world/scene/people", "Points3D:labels") == ["person 7", "person 42"]
    assert rec.one("/world/scene/people", "Points3D:class_ids") == [CLASS_ID["person"]]
    arrows = np.array(rec.one("/world/scene/people", "Arrows3D:vectors"))
    np.testing.assert_allclose(np.arctan2(arrows[:, 1], arrows[:, 0]), PEOPLE_YAW[:2],
                               atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(arrows, axis=1), 0.45, atol=1e-6)
    obstacles = np.array(rec.one("/world/scene/obstacles", "Points3D:positions"))
    assert obstacles.shape == (len(OBSTACLES), 3)
    np.testing.assert_allclose(obstacles[:, :2], np.array(OBSTACLES), atol=1e-6)
    goal = np.array(rec.one("/world/scene/goal", "Points3D:positions"))
    np.testing.assert_allclose(goal[0, :2], [GOAL.x_m, GOAL.y_m], atol=1e-6)
    strips = rec.one("/world/demonstration/path", "LineStrips3D:strips")
    assert len(strips) == 1
    assert len(strips[0]) == 7
    np.testing.assert_allclose(np.array(strips[0])[[0, -1], :2], [[0.0, 0.0], [3.0, -1.0]],
                               atol=1e-6)


def test_grid_placed_in_metres(written: Written) -> None:
    """The input GridMap: 0.05 m cells, lower-left corner at (-5, -5), buffer row 0 at the
    top (+y); the goal disc's pixels, where the goal is, have the goal's colour."""
    rec, _, _ = written
    grid = "/world/input/grid"
    assert rec.one(grid, "GridMap:cell_size") == [pytest.approx(0.05)]
    np.testing.assert_allclose(rec.one(grid, "GridMap:translation"), [[-5.0, -5.0, 0.0]])
    [fmt] = rec.one(grid, "GridMap:format")
    assert (fmt["width"], fmt["height"]) == (200, 200)
    rgba = np.array(rec.one(grid, "GridMap:data")[0], np.uint8).reshape(200, 200, 4)
    # Image order: row = (5 - y) / 0.05 from the top, col = (5 + x) / 0.05.
    row, col = int((5.0 - GOAL.y_m) / 0.05), int((5.0 + GOAL.x_m) / 0.05)
    assert tuple(rgba[row, col, :3]) == COLOR["goal"]
    row, col = int((5.0 - PEOPLE_XY[0][1]) / 0.05), int((5.0 + PEOPLE_XY[0][0]) / 0.05)
    assert tuple(rgba[row, col, :3]) in (COLOR["person"], COLOR["person_front"])
    # The obstacle point at (-4.5, -4.5) is near the bottom-left corner of the buffer.
    assert tuple(rgba[int((5.0 + 4.5) / 0.05), int((5.0 - 4.5) / 0.05), :3]) == \
        COLOR["obstacle"]
    assert tuple(rgba[10, 10, :3]) == COLOR["free"]
    # The pixel view carries the class ids themselves.
    episode = make_episode()
    seg = rec.one("/grids/input", "SegmentationImage:buffer")[0]
    np.testing.assert_array_equal(np.array(seg, np.uint8).reshape(200, 200),
                                  class_ids(episode.input_grid, episode.style))
    label = np.array(rec.one("/world/input/label", "GridMap:data")[0], np.uint8)
    label = label.reshape(200, 200, 4)
    assert (label[..., 3] > 0).sum() == (episode.label_grid == 255).sum()


def test_time_series(written: Written) -> None:
    rec, _, logged = written
    rows = rec.rows("/world/robot", "Transform3D:translation")
    assert [r["frame"] for r in rows] == [0, 1, 2, 3, 4]
    assert [r["episode"] for r in rows] == [0] * 5
    assert [r["time"] for r in rows] == [k * FRAME_NS for k in range(5)]
    np.testing.assert_allclose([r["Transform3D:translation"][0] for r in rows],
                               [[0.2 * k, 0.05 * k, 0.0] for k in range(5)], atol=1e-6)
    quats = np.array(rec.values("/world/robot", "Transform3D:quaternion")).reshape(-1, 4)
    np.testing.assert_allclose(2 * np.arctan2(quats[:, 2], quats[:, 3]), 0.1 * np.arange(5),
                               atol=1e-6)
    # Two people, one of them missing in each frame: one point per frame, shifted in x.
    people = rec.values("/world/frames/people", "Points3D:positions")
    assert [len(p) for p in people] == [1] * 5
    assert people[0][0][0] == pytest.approx(PEOPLE_XY[1][0])
    assert people[1][0][0] == pytest.approx(PEOPLE_XY[0][0] + 0.1)
    assert [len(a) for a in rec.values("/world/frames/people", "Arrows3D:vectors")] == [1] * 5
    laser = rec.values("/world/frames/obstacles", "Points3D:positions")
    assert [len(p) for p in laser] == [10 + k for k in range(5)]
    dist = rec.values("/timeseries/distance_to_goal_m", "Scalars:scalars")
    expected = [math.hypot(GOAL.x_m - 0.2 * k, GOAL.y_m - 0.05 * k) for k in range(5)]
    np.testing.assert_allclose(np.array(dist).reshape(-1), expected, atol=1e-9)
    closest = np.array(rec.values("/timeseries/closest_person_m", "Scalars:scalars"))
    present = [PEOPLE_XY[1 - k % 2] for k in range(5)]  # person k % 2 is absent in frame k
    np.testing.assert_allclose(closest.reshape(-1), [
        math.hypot(px + 0.1 * k - 0.2 * k, py - 0.05 * k)
        for k, (px, py) in enumerate(present)], atol=1e-9)
    speed = np.array(rec.values("/timeseries/speed_m_s", "Scalars:scalars")).reshape(-1)
    np.testing.assert_allclose(speed[1:], math.hypot(0.2, 0.05) / 0.1, rtol=1e-9)
    assert logged.counts == {"frames": 5, "people": 2, "obstacle_points": len(OBSTACLES),
                             "path_points": 7}
    assert logged.next == Placement(1, 5, 4 * FRAME_NS + ent.EPISODE_GAP_NS)


def test_prefix_placement_and_no_frames(tmp_path: Path) -> None:
    rec, path, logged = _log(tmp_path, make_episode(people=3), prefix="left",
                             at=Placement(4, 100, 7_000_000_000), frames=False)
    assert all(e.startswith("/left") or e == "/__properties" for e in rec.entities)
    assert "/left/world/frames/people" not in rec.entities
    assert "/left/world/robot" not in rec.entities
    assert len(rec.one("/left/world/scene/people", "Points3D:positions")) == 3
    row = rec.rows("/left/world/scene/people", "Points3D:positions")[0]
    assert (row["episode"], row["frame"], row["time"]) == (4, 100, 7_000_000_000)
    assert rec.has("/left", "AnnotationContext:context")
    assert logged.next == Placement(5, 101, 8_000_000_000)
    verify(path)


def test_grid_only_episode(tmp_path: Path) -> None:
    rec, path, logged = _log(tmp_path, make_episode(scene=False))
    assert ent.join("", ent.INPUT_GRID) in rec.entities
    assert not any(e.startswith("/world/scene") or e.startswith("/world/frames")
                   for e in rec.entities)
    assert logged.counts["frames"] == 0
    verify(path)
