"""The episode table and its mergeable stats."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hapdata.dataset import IndexStats, index_dataset, load_index
from hapdata.dataset.rows import COLUMNS
from hapdata.mcapio import write_episode
from hapdata.scene import Pose2D
from tests.dataset.episodes import write_dataset
from tests.episodes import make_episode


def test_index_rows(tmp_path: Path) -> None:
    # A straight 3 m path along +x (11 points, 1 s), people at (1, 1) and (1, 2), a wall at
    # y = -1.
    wall = [(float(x), -1.0) for x in np.linspace(-1.0, 3.0, 9)]
    write_episode(make_episode("sc2-b", scenario="sc2", people=[(1.0, 1.0), (1.0, 2.0)],
                               goal=Pose2D(3.0, 0.0), path_points=11, frames=0,
                               obstacles=wall), tmp_path / "sc2-b.mcap")
    (tmp_path / "sub").mkdir()
    write_episode(make_episode("img", scene=False), tmp_path / "sub" / "img.mcap")
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap")
    result = index_dataset(tmp_path, progress="never")
    assert result.path == tmp_path / "index.parquet"
    assert len(result.failures) == 1
    assert result.failures[0].item == str(tmp_path / "junk.mcap")
    assert result.failures[0].error.startswith(str(tmp_path / "junk.mcap"))
    t = load_index(tmp_path)
    assert list(t.columns) == list(COLUMNS)
    assert t["episode_id"].tolist() == ["img", "sc2-b"]
    row = t.set_index("episode_id").loc["sc2-b"]
    assert row["file"] == "sc2-b.mcap"
    assert row["scenario"] == "sc2"
    assert row["n_people"] == 2
    assert row["path_length_m"] == pytest.approx(3.0)
    assert row["straight_line_m"] == pytest.approx(3.0)
    assert row["goal_distance_m"] == pytest.approx(3.0)
    assert row["min_person_distance_m"] == pytest.approx(1.0)  # (1, 1) above the path
    assert row["min_obstacle_distance_m"] == pytest.approx(1.0)  # the wall at y = -1
    assert row["duration_s"] == pytest.approx(1.0)
    assert (row["grid_rows"], row["grid_cols"], row["resolution_m"]) == (200, 200, 0.05)
    img = t[t["episode_id"] == "img"].to_dict("records")[0]
    assert img["file"] == "sub/img.mcap"
    assert not img["has_scene"]
    assert math.isnan(img["path_length_m"])
    assert result.stats.n_episodes == 2
    assert result.stats.n_with_scene == 1


def test_stats_merge_of_halves_equals_whole(tmp_path: Path) -> None:
    specs = [(f"sc{k % 3}-e{k}", f"sc{k % 3}") for k in range(7)]
    write_dataset(tmp_path, specs)
    t: pd.DataFrame = index_dataset(tmp_path, progress="never").table
    rows = [{str(k): v for k, v in r.items()} for r in t.to_dict("records")]
    whole = IndexStats.of_rows(rows)
    merged = IndexStats.of_rows(rows[:3]).merge(IndexStats.of_rows(rows[3:]))
    assert merged.n_episodes == whole.n_episodes == 7
    assert merged.by_scenario == whole.by_scenario == {"sc0": 3, "sc1": 2, "sc2": 2}
    assert merged.by_kind == whole.by_kind
    for name, f in whole.fields.items():
        g = merged.fields[name]
        assert (g.count, g.min, g.max) == (f.count, f.min, f.max), name
        assert g.sum == pytest.approx(f.sum), name
    assert IndexStats().merge(whole) == whole


def test_index_of_not_a_folder(tmp_path: Path) -> None:
    from hapdata.errors import ConfigError

    with pytest.raises(ConfigError, match="not a folder"):
        index_dataset(tmp_path / "nope")
    with pytest.raises(ConfigError, match="run 'hapdata index"):
        load_index(tmp_path)


def test_a_process_that_read_the_index_exits_cleanly(tmp_path: Path) -> None:
    """Read through a Python file object (the first fix for paths with a colon), parquet
    made some processes abort at exit ("terminate called without an active exception",
    exit 134: 3 of 30 runs of experiments/parts.py on the authors' 245-episode index, 8 of
    30 reads of a 2,450-row one, by hand); the index is now read by path, on the local file
    system. (This synthetic index did not make the old reader abort in 16 runs: the test
    guards the clean exit, the runs by hand showed the abort.)"""
    import subprocess
    import sys

    root = tmp_path / "ds:1"  # (a colon: the path is still a local one)
    write_dataset(root, [("a", "s1"), ("b", "s1"), ("c", "s2")])
    table = index_dataset(root).table
    # A test set's size of rows, distinct ids (the abort came more often with more rows).
    big = pd.concat([table] * 800, ignore_index=True)
    rng = np.random.default_rng(0)
    big["episode_id"] = [f"ep{i:05d}-{rng.integers(1 << 62):x}" for i in range(len(big))]
    big["path_length_m"] = rng.random(len(big))
    big.to_parquet(root / "index.parquet", index=False)
    code = "import sys; from hapdata.dataset import load_index; print(len(load_index(sys.argv[1])))"
    for _ in range(8):
        done = subprocess.run([sys.executable, "-c", code, str(root)], capture_output=True,
                              text=True, timeout=120, check=False)
        assert (done.returncode, done.stdout.strip()) == (0, "2400"), done.stderr
