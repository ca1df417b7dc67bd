"""Bag to episode, end to end: every array checked against the scene the bag was made from."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin

from hapdata.grid import AUTHORS_STYLE, PAPER_GRID
from hapdata.ingest import IngestOptions, ingest_bag, ingest_rosbags, load_msg_dirs, load_profile
from hapdata.ingest.sources import classify
from hapdata.mcapio import read_episode
from hapdata.raster import rasterize_path, rasterize_scene
from hapdata.scene import Pose2D, wrap_angles
from tests.ingest.bags import (
    T0_NS,
    UPO_PEOPLE_TYPE,
    Demo,
    Ros2Bag,
    UpoBag,
    scan_points_sensor,
    write_msg_dir,
    write_ros2_bag,
    write_ros2_profile,
    write_upo_bag,
)

NAME = "sc4-2020-01-01_10:00:00.bag"


def _options(out: Path, profile: str | Path = "upo", **kw: object) -> IngestOptions:
    return IngestOptions(out_dir=out, profile=load_profile(profile), **kw)  # type: ignore[arg-type]


def _ingest_one(bag: Path, out: Path, profile: str | Path = "upo", **kw: object):  # type: ignore[no-untyped-def]
    out.mkdir(parents=True, exist_ok=True)
    src = classify(bag)
    assert src is not None
    return ingest_bag(src, _options(out, profile, **kw))


def _check_grids(ep) -> None:  # type: ignore[no-untyped-def]
    assert ep.scene is not None
    assert ep.path is not None
    np.testing.assert_array_equal(ep.input_grid, rasterize_scene(ep.scene, PAPER_GRID,
                                                                 AUTHORS_STYLE))
    np.testing.assert_array_equal(ep.label_grid, rasterize_path(ep.path.xy_m, PAPER_GRID,
                                                                AUTHORS_STYLE))
    assert ep.label_grid[100, 100] == AUTHORS_STYLE.path  # the path starts at the robot
    (r,), (c,) = PAPER_GRID.cells(ep.scene.goal.xy_m)
    assert ep.input_grid[r, c] == AUTHORS_STYLE.goal
    for xy in ep.scene.people.xy_m:
        (r,), (c,) = PAPER_GRID.cells(xy)
        assert ep.input_grid[r, c] in (AUTHORS_STYLE.person, AUTHORS_STYLE.person_front)


def test_upo_bag_to_episode(tmp_path: Path) -> None:
    demo = Demo()
    bag = write_upo_bag(tmp_path / NAME, UpoBag(demo))
    outcome = _ingest_one(bag, tmp_path / "out")
    assert outcome.status == "written"
    assert outcome.warnings == ()
    out = tmp_path / "out" / "sc4-2020-01-01_10:00:00.mcap"
    assert outcome.output == str(out)
    ep = read_episode(out)

    m = ep.metadata
    assert m.episode_id == "sc4-2020-01-01_10:00:00"
    assert m.source == NAME
    assert m.source_kind == "rosbag1"
    assert m.source_sha256 == hashlib.sha256(bag.read_bytes()).hexdigest()
    assert m.source_frame == "odom"
    assert m.scenario == "sc4"
    assert m.licence.startswith("BSD-3-Clause")
    assert m.hapdata_version
    assert m.scenario_params["profile"] == "upo"

    o = ep.source_origin
    assert (o.x_m, o.y_m, o.yaw_rad) == pytest.approx(
        (demo.origin.x_m, demo.origin.y_m, demo.origin.yaw_rad), abs=1e-12)

    assert ep.path is not None
    want_path = np.array([[demo.robot_scene(i).x_m, demo.robot_scene(i).y_m]
                          for i in range(demo.n_frames)])
    np.testing.assert_allclose(ep.path.xy_m, want_path, atol=1e-9)
    np.testing.assert_array_equal(ep.path.stamps_ns, T0_NS + 100_000_000 * np.arange(12))
    assert tuple(ep.path.xy_m[0]) == (0.0, 0.0)

    assert len(ep.frames) == demo.n_frames
    for i, f in enumerate(ep.frames):
        want = demo.robot_scene(i)
        assert (f.robot.x_m, f.robot.y_m, f.robot.yaw_rad) == pytest.approx(
            (want.x_m, want.y_m, want.yaw_rad), abs=1e-9)
        xy, yaw = demo.people_scene(i)  # sync = index: message i of each topic
        assert f.people.ids.tolist() == [3, 7]
        np.testing.assert_allclose(f.people.xy_m, xy, atol=1e-9)
        np.testing.assert_allclose(f.people.yaw_rad, wrap_angles(yaw), atol=1e-9)
        # the cloud is float32 in odom: compare at float32 precision
        np.testing.assert_allclose(f.obstacles_xy_m, demo.obstacles_scene(i), atol=2e-6)

    s = ep.scene
    assert s is not None
    assert s.stamp_ns == T0_NS
    assert s.robot == Pose2D(0.0, 0.0, 0.0)
    np.testing.assert_array_equal(s.obstacles_xy_m, ep.frames[0].obstacles_xy_m)
    np.testing.assert_array_equal(s.people.xy_m, ep.frames[0].people.xy_m)
    g = demo.goal_scene
    assert (s.goal.x_m, s.goal.y_m, s.goal.yaw_rad) == pytest.approx(
        (g.x_m, g.y_m, g.yaw_rad), abs=1e-9)
    _check_grids(ep)


@pytest.mark.parametrize("storage", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
@pytest.mark.parametrize("robot", ["odometry", "tf"])
def test_ros2_bag_with_user_profile(tmp_path: Path, storage: StoragePlugin, robot: str) -> None:
    demo = Demo()
    bag = write_ros2_bag(tmp_path / "lab_run1", Ros2Bag(demo, storage=storage, robot=robot))
    prof = write_ros2_profile(tmp_path / "p.toml", robot)
    outcome = _ingest_one(bag, tmp_path / "out", prof, licence="CC-BY-4.0")
    ep = read_episode(outcome.output)
    assert ep.metadata.source == "lab_run1"
    assert ep.metadata.source_kind == "rosbag2"
    assert ep.metadata.licence == "CC-BY-4.0"
    assert ep.metadata.scenario == ""
    for i, f in enumerate(ep.frames):
        robot_i = demo.robot_scene(i)
        assert f.people.ids.tolist() == [0, 1]
        xy, yaw = demo.people_scene(i)
        np.testing.assert_allclose(f.people.xy_m, xy, atol=1e-9)
        np.testing.assert_allclose(f.people.yaw_rad, wrap_angles(yaw), atol=1e-9)
        # the laser is on the robot: scene = robot_i * mount * point
        sensor = robot_i.compose(Pose2D(0.2, 0.0, 0.0))
        np.testing.assert_allclose(f.obstacles_xy_m, sensor.apply(scan_points_sensor(i)),
                                   atol=1e-6)
    last = demo.robot_scene(demo.n_frames - 1)
    s = ep.scene
    assert s is not None
    assert (s.goal.x_m, s.goal.y_m, s.goal.yaw_rad) == pytest.approx(
        (last.x_m, last.y_m, last.yaw_rad), abs=1e-9)
    _check_grids(ep)


def test_ros2_custom_people_type_from_msg_dir(tmp_path: Path) -> None:
    bag = write_ros2_bag(tmp_path / "run", Ros2Bag(people_type=UPO_PEOPLE_TYPE,
                                                  embed_people_definition=False))
    extra = load_msg_dirs([write_msg_dir(tmp_path / "msgs")])
    ep = read_episode(_ingest_one(bag, tmp_path / "out", write_ros2_profile(tmp_path / "p.toml"),
                                  extra_types=extra).output, frames=False)
    assert ep.scene is not None
    assert ep.scene.people.ids.tolist() == [3, 7]


def test_rerun_skips_same_hash_and_overwrite_redoes(tmp_path: Path) -> None:
    bag = write_upo_bag(tmp_path / NAME)
    out = tmp_path / "out"
    assert _ingest_one(bag, out).status == "written"
    mtime = (out / "sc4-2020-01-01_10:00:00.mcap").stat().st_mtime_ns
    assert _ingest_one(bag, out).status == "skipped"
    assert (out / "sc4-2020-01-01_10:00:00.mcap").stat().st_mtime_ns == mtime
    assert _ingest_one(bag, out, overwrite=True).status == "written"
    bag.unlink()
    write_upo_bag(bag, UpoBag(Demo(n_frames=5)))  # the source changed: redo
    assert _ingest_one(bag, out).status == "written"
    episode = out / "sc4-2020-01-01_10:00:00.mcap"
    assert len(read_episode(episode).frames) == 5
    episode.write_bytes(episode.read_bytes()[:100])  # a damaged output: redo
    assert _ingest_one(bag, out).status == "written"
    assert len(read_episode(episode).frames) == 5


def test_empty_cloud_gives_episode_without_obstacles(tmp_path: Path) -> None:
    bag = write_upo_bag(tmp_path / NAME, UpoBag(empty_cloud_at=(0, 1)))
    outcome = _ingest_one(bag, tmp_path / "out")
    assert outcome.status == "written"
    assert outcome.warnings == ("no obstacle points in the first frame: episode without "
                                "obstacles",)
    ep = read_episode(outcome.output)
    assert ep.scene is not None
    assert len(ep.scene.obstacles_xy_m) == 0
    assert len(ep.frames[2].obstacles_xy_m) > 0
    assert not (ep.input_grid == AUTHORS_STYLE.obstacle).any()


def test_goal_outside_window_becomes_last_path_point_inside(tmp_path: Path) -> None:
    demo = Demo(n_frames=30, step_m=0.25)  # the path leaves the window at x = 5 m
    bag = write_upo_bag(tmp_path / NAME, UpoBag(demo, goal_scene=Pose2D(8.0, 0.0, 0.0)))
    outcome = _ingest_one(bag, tmp_path / "out")
    (warning,) = outcome.warnings
    assert "goal (8.00, 0.00) m is outside the window" in warning
    ep = read_episode(outcome.output)
    assert ep.scene is not None
    assert ep.path is not None
    inside = PAPER_GRID.contains(ep.path.xy_m)
    last = int(np.flatnonzero(inside)[-1])
    assert last == 19  # x = 4.75 m
    want = demo.robot_scene(last)
    assert (ep.scene.goal.x_m, ep.scene.goal.y_m) == pytest.approx((want.x_m, want.y_m))
    assert ep.metadata.scenario_params["source_goal"]["x_m"] == pytest.approx(8.0)
    assert len(ep.path) == 30  # the whole demonstration is kept
    _check_grids(ep)


def test_batch_goes_on_past_bad_bags(tmp_path: Path) -> None:
    good = write_upo_bag(tmp_path / "bags" / "sc1-a.bag")
    trunc = write_upo_bag(tmp_path / "bags" / "sc2-b.bag")
    trunc.write_bytes(trunc.read_bytes()[:3000])
    write_upo_bag(tmp_path / "bags" / "sc3-c.bag", UpoBag(drop_topics=("goal",)))
    report = ingest_rosbags([tmp_path / "bags"], _options(tmp_path / "out"), workers=2,
                            progress="never")
    assert [o.episode_id for o in report.written] == ["sc1-a"]
    assert [Path(f.item).name for f in report.failures] == ["sc2-b.bag", "sc3-c.bag"]
    for f in report.failures:
        assert f.error.startswith(f"{f.item}: ")
        assert "\n" not in f.error
    assert "missing topic 'goal'" in report.failures[1].error
    lines = report.summary_lines()
    assert lines[0].startswith("1 episodes written, 0 skipped (already ingested), 2 failed")
    assert read_episode(tmp_path / "out" / "sc1-a.mcap", frames=False).episode_id == "sc1-a"
    assert good.exists()
    config = json.loads((tmp_path / "out" / "ingest.json").read_text())
    assert config["profile"]["name"] == "upo"
    assert config["grid"] == {"rows": 200, "cols": 200, "resolution_m": 0.05}


def test_same_name_twice_fails_the_second(tmp_path: Path) -> None:
    a = write_upo_bag(tmp_path / "a" / "sc1-x.bag")
    b = write_upo_bag(tmp_path / "b" / "sc1-x.bag")
    missing = tmp_path / "nope.bag"
    report = ingest_rosbags([a, missing, b, tmp_path / "a"], _options(tmp_path / "out"),
                            workers=1, progress="never")
    assert len(report.written) == 1  # a, named twice, is ingested once
    assert [f.item for f in report.failures] == [str(missing), str(b)]
    assert report.failures[0].error == f"{missing}: no such file or folder"
    assert "also the episode of" in report.failures[1].error


def test_nan_pose_fails_with_one_line(tmp_path: Path) -> None:
    bag = write_upo_bag(tmp_path / NAME, UpoBag(nan_robot_at=3))
    report = ingest_rosbags([bag], _options(tmp_path / "out"), workers=1, progress="never")
    (failure,) = report.failures
    assert failure.error.startswith(f"{bag}: topic 'robot' (robot) message 3")
    assert not (tmp_path / "out" / "sc4-2020-01-01_10:00:00.mcap").exists()
    assert math.isfinite(report.wall_s)


def test_ray_executor_writes_the_same_episodes(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'hapdata[ray]')")
    bags = tmp_path / "bags"
    write_upo_bag(bags / "sc1-a.bag")
    write_upo_bag(bags / "sc2-b.bag", UpoBag(Demo(n_frames=4)))
    (bags / "sc3-c.bag").write_bytes(b"not a bag")
    local = ingest_rosbags([bags], _options(tmp_path / "local"), workers=1, progress="never")
    ray = ingest_rosbags([bags], _options(tmp_path / "ray"), workers=2, executor="ray",
                         progress="never")
    assert [o.episode_id for o in ray.written] == ["sc1-a", "sc2-b"]
    assert [Path(f.item).name for f in ray.failures] == ["sc3-c.bag"]
    for name in ("sc1-a.mcap", "sc2-b.mcap"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    assert local.failures == ray.failures
