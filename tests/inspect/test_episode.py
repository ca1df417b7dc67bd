"""``log_episode``: an episode written to an ``.rrd`` and read back, in metres."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from hapdata.episode import Episode
from hapdata.inspect import Logged, Placement, log_episode
from hapdata.inspect import entities as ent
from hapdata.inspect.episode import (
    ROBOT_HEADING_M,
    ROBOT_RADIUS_M,
    episode_title,
    smoothed_speed,
)
from hapdata.inspect.geometry import Z_ROBOT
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
    expected = {ent.INPUT_GRID, ent.SCENE_OBSTACLES, ent.SCENE_PEOPLE, ent.SCENE_GOAL,
                ent.SCENE_ROBOT, ent.DEMO_PATH, ent.ROBOT, ent.ROBOT_BODY, ent.FRAME_PEOPLE,
                ent.FRAME_OBSTACLES, ent.PIXEL_INPUT, ent.PIXEL_LABEL, ent.EPISODE_INFO,
                ent.TITLE, ent.DISTANCE_TO_GOAL, ent.CLOSEST_PERSON, ent.SPEED,
                ent.SERIES_CHART}
    assert {ent.join("", e) for e in expected} <= rec.entities
    # With a demonstrated path, the path is drawn; nothing lies over the grid as a grid.
    assert ent.join("", ent.LABEL_GRID) not in rec.entities
    grid_maps = {e for e in rec.entities if rec.has(e, "GridMap:data")}
    assert grid_maps == {"/world/input/grid", "/world/title"}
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
    assert rec.one("/world/scene/people", "Points3D:show_labels") == [False]  # kept, not drawn
    # Each person as the raster draws them: the 0.3 m disc's outline, then the front
    # triangle (base at +-90 deg of the heading at 0.3 m, apex 0.45 m ahead).
    strips = [np.array(s)[:, :2] for s in rec.one("/world/scene/people",
                                                   "LineStrips3D:strips")]
    assert len(strips) == 4
    assert rec.one("/world/scene/people", "LineStrips3D:class_ids") == [
        CLASS_ID["person"]] * 2 + [CLASS_ID["person_front"]] * 2
    for k in range(2):
        centre, yaw = np.array(PEOPLE_XY[k]), PEOPLE_YAW[k]
        np.testing.assert_allclose(np.linalg.norm(strips[k] - centre, axis=1), 0.3, atol=1e-6)
        triangle = strips[2 + k]
        assert len(triangle) == 4
        np.testing.assert_allclose(triangle[0], triangle[-1])
        apex = triangle[1] - centre
        np.testing.assert_allclose(np.hypot(*apex), 0.45, atol=1e-6)
        assert math.isclose(math.atan2(apex[1], apex[0]), yaw, abs_tol=1e-6)
        base = triangle[2] - triangle[0]
        np.testing.assert_allclose(np.hypot(*base), 0.6, atol=1e-6)
        assert abs(float(np.dot(base, apex))) < 1e-9
    obstacles = np.array(rec.one("/world/scene/obstacles", "Points3D:positions"))
    assert obstacles.shape == (len(OBSTACLES), 3)
    np.testing.assert_allclose(obstacles[:, :2], np.array(OBSTACLES), atol=1e-6)
    goal = np.array(rec.one("/world/scene/goal", "Points3D:positions"))
    np.testing.assert_allclose(goal[0, :2], [GOAL.x_m, GOAL.y_m], atol=1e-6)
    [disc] = rec.one("/world/scene/goal", "LineStrips3D:strips")
    np.testing.assert_allclose(np.linalg.norm(np.array(disc)[:, :2] - goal[0, :2], axis=1),
                               0.2, atol=1e-6)
    # The episode's name, numbered from 0 like the `episode` timeline, over the window.
    assert episode_title(make_episode(), Placement()) == "episode 0: ep-a"
    assert episode_title(make_episode(), Placement(episode=3)) == "episode 3: ep-a"
    title = rec.one("/world/title", "GridMap:translation")[0]
    assert title[1] > 5.0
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


def test_robot_drawn_above_the_plans(written: Written) -> None:
    """The robot: its 0.2 m footprint and heading in its own frame, above every path (the
    planned paths go up to 0.12 m), in the robot's colour; the start pose the same shape at
    the first pose, in the scene frame."""
    rec, _, _ = written
    footprint, heading = (np.array(s) for s in rec.one("/world/robot/body",
                                                       "LineStrips3D:strips"))
    np.testing.assert_allclose(np.linalg.norm(footprint[:, :2], axis=1), ROBOT_RADIUS_M,
                               atol=1e-6)
    np.testing.assert_allclose(heading[:, :2], [[0.0, 0.0], [ROBOT_HEADING_M, 0.0]])
    assert float(footprint[:, 2].min()) == pytest.approx(Z_ROBOT)
    assert Z_ROBOT > 0.12
    assert rec.one("/world/robot/body", "LineStrips3D:class_ids") == [CLASS_ID["robot"]]
    [start, start_heading] = (np.array(s) for s in rec.one("/world/scene/robot",
                                                           "LineStrips3D:strips"))
    np.testing.assert_allclose(np.linalg.norm(start[:, :2], axis=1), ROBOT_RADIUS_M,
                               atol=1e-6)  # (the first pose of make_episode is the origin)
    assert start_heading[1, 0] == pytest.approx(ROBOT_HEADING_M)


def test_laser_points_beyond_the_window_left_out(tmp_path: Path) -> None:
    """Laser points outside the 10 m window (no grid under them) are not drawn, first frame
    and per frame alike; those inside are all there."""
    base = make_episode()
    far = np.array([[7.0, 0.0], [0.0, -5.5], [12.0, 9.0]])
    frames = tuple(replace(f, obstacles_xy_m=np.concatenate([f.obstacles_xy_m, far]))
                   for f in base.frames)
    assert base.scene is not None
    scene = replace(base.scene, obstacles_xy_m=np.concatenate([base.scene.obstacles_xy_m,
                                                               far]))
    rec, _, _ = _log(tmp_path, replace(base, frames=frames, scene=scene))
    first = np.array(rec.one("/world/scene/obstacles", "Points3D:positions"))
    assert len(first) == len(base.scene.obstacles_xy_m)
    assert float(np.abs(first[:, :2]).max()) <= 5.0
    laser = [p for r, p in zip(rec.rows("/world/frames/obstacles", "Points3D:positions"),
                               rec.values("/world/frames/obstacles", "Points3D:positions"),
                               strict=True) if r.get("frame") is not None]
    assert [len(p) for p in laser] == [len(f.obstacles_xy_m) for f in base.frames]


def test_time_series(written: Written) -> None:
    rec, _, logged = written
    all_rows = rec.rows("/world/robot", "Transform3D:translation")
    rows = [r for r in all_rows if r.get("frame") is not None]
    # On the `episode` timeline alone, one more row: the first pose, which wins the tie
    # with the frames there (logged after them).
    [first] = [r for r in all_rows if r.get("frame") is None]
    assert first["episode"] == 0
    assert first.get("time") is None
    np.testing.assert_allclose(first["Transform3D:translation"][0], [0.0, 0.0, 0.0])
    assert [r["frame"] for r in rows] == [0, 1, 2, 3, 4]
    assert [r["episode"] for r in rows] == [0] * 5
    assert [r["time"] for r in rows] == [k * FRAME_NS for k in range(5)]
    np.testing.assert_allclose([r["Transform3D:translation"][0] for r in rows],
                               [[0.2 * k, 0.05 * k, 0.0] for k in range(5)], atol=1e-6)
    quats = np.array([r["Transform3D:quaternion"] for r in rows]).reshape(-1, 4)
    np.testing.assert_allclose(2 * np.arctan2(quats[:, 2], quats[:, 3]), 0.1 * np.arange(5),
                               atol=1e-6)
    # Two people, one of them missing in each frame: one point per frame, shifted in x.
    people = [r["Points3D:positions"] for r in rec.rows("/world/frames/people",
                                                         "Points3D:positions")
              if r.get("frame") is not None]
    assert [len(p) for p in people] == [1] * 5
    assert people[0][0][0] == pytest.approx(PEOPLE_XY[1][0])
    assert people[1][0][0] == pytest.approx(PEOPLE_XY[0][0] + 0.1)
    arrows = [r["Arrows3D:vectors"] for r in rec.rows("/world/frames/people",
                                                       "Arrows3D:vectors")
              if r.get("frame") is not None]
    assert [len(a) for a in arrows] == [1] * 5
    laser = [r["Points3D:positions"] for r in rec.rows("/world/frames/obstacles",
                                                        "Points3D:positions")
             if r.get("frame") is not None]
    assert [len(p) for p in laser] == [10 + k for k in range(5)]
    # Each series ends with a NaN in the gap after the episode: the next one's curve does
    # not join it.
    rows = rec.rows(ent.join("", ent.DISTANCE_TO_GOAL), "Scalars:scalars")
    assert [r["time"] for r in rows] == [k * FRAME_NS for k in range(5)] + [
        4 * FRAME_NS + ent.EPISODE_GAP_NS // 2]
    dist = np.array([r["Scalars:scalars"][0] for r in rows])
    expected = [math.hypot(GOAL.x_m - 0.2 * k, GOAL.y_m - 0.05 * k) for k in range(5)]
    np.testing.assert_allclose(dist[:5], expected, atol=1e-9)
    assert math.isnan(dist[5])
    closest = np.array(rec.values(ent.join("", ent.CLOSEST_PERSON), "Scalars:scalars"))
    present = [PEOPLE_XY[1 - k % 2] for k in range(5)]  # person k % 2 is absent in frame k
    np.testing.assert_allclose(closest.reshape(-1)[:5], [
        math.hypot(px + 0.1 * k - 0.2 * k, py - 0.05 * k)
        for k, (px, py) in enumerate(present)], atol=1e-9)
    speed = np.array(rec.values("/timeseries/speed_m_s", "Scalars:scalars")).reshape(-1)
    np.testing.assert_allclose(speed[:5], math.hypot(0.2, 0.05) / 0.1, rtol=1e-9)
    assert math.isnan(speed[5])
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
    """A grid pair has no path: its label's path cells are drawn as points (never as a
    grid map over the input grid), one per cell, at the cells' centres."""
    rec, path, logged = _log(tmp_path, make_episode(scene=False))
    assert ent.join("", ent.INPUT_GRID) in rec.entities
    assert not any(e.startswith("/world/scene") or e.startswith("/world/frames")
                   for e in rec.entities)
    assert logged.counts["frames"] == 0
    episode = make_episode(scene=False)
    cells = np.array(rec.one(ent.join("", ent.LABEL_GRID), "Points3D:positions"))[:, :2]
    assert len(cells) == int((episode.label_grid == 255).sum()) > 0
    rows, cols = np.nonzero(episode.label_grid == 255)
    np.testing.assert_allclose(cells, np.column_stack([-5 + (cols + 0.5) * 0.05,
                                                       5 - (rows + 0.5) * 0.05]), atol=1e-9)
    verify(path)


def test_speed_over_distinct_stamps() -> None:
    """Frames sharing a stamp (40 % of them in the authors' bags) are one sample: the speed
    is distance over time between distinct stamps, never 0/0 or a spike."""
    # 1 m/s along x, sampled every 0.1 s, but every second stamp repeated with the position
    # not yet updated (as the bags do).
    t = np.repeat(np.arange(10) * 100_000_000, 2)
    x = np.repeat(np.arange(10) * 0.1, 2)
    speed = smoothed_speed(t, np.column_stack([x, np.zeros_like(x)]))
    np.testing.assert_allclose(speed, 1.0, rtol=1e-9)
    assert math.isnan(smoothed_speed([0], [[0.0, 0.0]])[0])  # one sample: no speed
    assert len(smoothed_speed(np.zeros(0, np.int64), np.zeros((0, 2)))) == 0
