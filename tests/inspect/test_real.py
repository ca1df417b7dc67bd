"""A real teleoperated bag, ingested and inspected (skipped without ../shared/data)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr

from hapdata.ingest import IngestOptions, ingest_rosbags, load_profile
from hapdata.inspect import entities as ent
from hapdata.inspect import inspect_paths
from hapdata.mcapio import read_episode
from tests.inspect.recording import Recording, verify

BAG = "sc1-2017-08-11_10:36:59.bag"


@pytest.mark.shared_data
def test_real_episode(shared_data: Path, tmp_path: Path) -> None:
    bag = shared_data / "upo_real_trajs" / "bags" / BAG
    if not bag.is_file():
        pytest.skip(f"{bag} is absent")
    ingest_rosbags([bag], IngestOptions(tmp_path / "eps", load_profile("upo")), workers=1,
                   progress="never")
    [episode_file] = sorted((tmp_path / "eps").glob("*.mcap"))
    episode = read_episode(episode_file)
    out = tmp_path / "real.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="real")
    stream.save(out)
    report = inspect_paths([tmp_path / "eps"], stream)
    stream.flush()
    stream.disconnect()
    verify(out)
    assert (report.episodes, report.failures) == (1, ())
    rec = Recording(out)
    assert episode.scene is not None
    assert episode.path is not None
    n = len(episode.frames)
    assert n > 100
    def per_frame(entity: str, component: str) -> list[Any]:
        return [r[component] for r in rec.rows(entity, component) if r.get("frame") is not None]

    assert len(per_frame("/world/robot", "Transform3D:translation")) == n
    people = per_frame("/world/frames/people", "Points3D:positions")
    assert [len(p) for p in people] == [len(f.people) for f in episode.frames]
    # The laser points inside the 10 m window (the grid's), each frame's.
    laser = per_frame("/world/frames/obstacles", "Points3D:positions")
    inside = [f.obstacles_xy_m[(np.abs(f.obstacles_xy_m) <= 5.0).all(axis=1)]
              for f in episode.frames]
    assert [len(p) for p in laser] == [len(x) for x in inside]
    assert sum(len(x) for x in inside) < sum(len(f.obstacles_xy_m) for f in episode.frames)
    np.testing.assert_allclose(np.array(laser[-1])[:, :2], inside[-1], atol=1e-5)
    scene_people = np.array(rec.one("/world/scene/people", "Points3D:positions"))
    np.testing.assert_allclose(scene_people[:, :2], episode.scene.people.xy_m, atol=1e-5)
    goal = np.array(rec.one("/world/scene/goal", "Points3D:positions"))[0]
    np.testing.assert_allclose(goal[:2], episode.scene.goal.xy_m, atol=1e-5)
    [strip] = rec.one("/world/demonstration/path", "LineStrips3D:strips")
    assert len(strip) == len(episode.path)
    # The robot starts at the scene origin, and the demonstration ends near the goal.
    first = per_frame("/world/robot", "Transform3D:translation")[0][0]
    np.testing.assert_allclose(first[:2], [0.0, 0.0], atol=1e-6)
    assert np.hypot(*(np.array(strip[-1][:2]) - goal[:2])) < 1.0
