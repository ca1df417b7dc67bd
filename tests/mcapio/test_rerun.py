"""An episode opens in Rerun: `rerun mcap convert` decodes its grids, points and poses, draws
its people, goal and paths (the viewers' point copies), and a result lands on its episode's
timeline."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hapdata.mcapio import read_result, write_episode
from hapdata.mcapio import topics as t
from tests.mcapio.factories import random_episode


def _rerun() -> str:
    found = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    if found is None:
        pytest.skip("the rerun executable is not installed")
    return found


def _convert(rerun: str, mcap_file: Path) -> dict[str, str]:
    """Entity -> the archetype columns Rerun's converter made of it (the recording is
    ``mcap_file`` with the suffix ``.rrd``)."""
    rrd = mcap_file.with_suffix(".rrd")
    subprocess.run([rerun, "mcap", "convert", str(mcap_file), "-o", str(rrd)], check=True,
                   capture_output=True, timeout=60)
    printed = subprocess.run([rerun, "rrd", "print", str(rrd)], check=True,
                             capture_output=True, text=True, timeout=60).stdout
    entities: dict[str, str] = {}
    for line in printed.splitlines():
        if " - /" in line and "data columns:" in line:
            entity = line.split(" - ", 1)[1].split(" - data columns:")[0]
            entities[entity] = entities.get(entity, "") + line
    return entities


def test_rerun_converts_an_episode(tmp_path: Path) -> None:
    rerun = _rerun()
    seed = next(s for s in range(100) if (e := random_episode(s)).scene is not None
                and len(e.frames) >= 2 and len(e.scene.obstacles_xy_m) > 0
                and e.path is not None and len(e.scene.people) > 0)
    episode = write_episode(random_episode(seed), tmp_path / "ep.mcap")
    entities = _convert(rerun, episode)
    assert "GridMap:" in entities[t.INPUT_GRID]
    assert "GridMap:" in entities[t.LABEL_GRID]
    assert "Points3D:positions" in entities[t.SCENE_OBSTACLES]
    assert "Points3D:positions" in entities[t.FRAME_OBSTACLES]
    assert "InstancePoses3D:" in entities[t.SCENE_ROBOT]
    assert "InstancePoses3D:" in entities[t.FRAME_ROBOT]
    assert "Transform3D:" in entities[t.TF]
    # what Rerun draws of the people, the goal and the demonstrated path: their point
    # copies (the PoseArray and the Path stay reflection-decoded: nothing drawn)
    for topic in t.VIEW_TOPICS:
        assert "Points3D:positions" in entities[topic], topic
    assert "Points3D" not in entities[t.SCENE_PEOPLE]
    assert "Points3D" not in entities[t.DEMO_PATH]


def _log_times(rrd: Path) -> set[int]:
    from tests.inspect.recording import Recording

    rec = Recording(rrd)
    return {int(row["message_log_time"]) for e in rec.entities for row in rec._rows[e]
            if row.get("message_log_time") is not None}


def test_rerun_puts_a_result_on_its_episodes_timeline(tmp_path: Path) -> None:
    rerun = _rerun()
    from hapdata.plan.batch import make_options, plan_episode
    from tests.episodes import FRAME_NS, T0_NS, make_episode

    episode = write_episode(make_episode("ep-a", frames=5), tmp_path / "ep-a.mcap")
    result = plan_episode(episode, make_options(tmp_path / "res", cost="social",
                                                iterations=500)).result_file
    entities = _convert(rerun, result)
    assert "Points3D:positions" in entities[t.RESULT_PATH_POINTS]
    _convert(rerun, episode)
    episode_times = _log_times(episode.with_suffix(".rrd"))
    result_times = _log_times(result.with_suffix(".rrd"))
    assert (min(episode_times), max(episode_times)) == (T0_NS, T0_NS + 4 * FRAME_NS)
    # at the episode's first stamp, but for the cost curve's points: within the plan's time
    planned = read_result(result)
    assert min(result_times) == T0_NS
    assert max(result_times) <= T0_NS + round(planned.stats.planning_time_s * 1e9)
    assert result_times - {T0_NS} == {
        T0_NS + round(t * 1e9) for t in planned.stats.cost_curve_time_s if t > 0}
