"""hapdata.exports.lerobot: the demonstrations in LeRobot's dataset format v3.0.

The format is checked field by field against LeRobot's source (lerobot 0.4.4,
``lerobot/datasets/utils.py`` and ``lerobot_dataset.py``: the paths ``INFO_PATH``,
``STATS_PATH``, ``DEFAULT_TASKS_PATH``, ``DEFAULT_EPISODES_PATH``, ``DEFAULT_DATA_PATH``,
``create_empty_dataset_info``'s keys, ``DEFAULT_FEATURES``, the episode columns
``LeRobotDatasetMetadata.save_episode`` writes, ``compute_stats``' shapes) with pyarrow and
pandas; where lerobot is installed, ``LeRobotDataset`` loads it and its Rerun visualiser
opens it.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from PIL import Image

from hapdata.errors import ConfigError
from hapdata.exports import export_lerobot
from hapdata.exports import lerobot_stats as st
from hapdata.exports.lerobot import LeRobotExportReport
from hapdata.exports.timeseries import frame_raster
from hapdata.mcapio import read_episode, write_episode
from tests.episodes import T0_NS, make_episode
from tests.exports.datasets import FRAMES, PARTS, PEOPLE, write_dataset

ORDER = [*PARTS["train"], *PARTS["test"]]
N_FRAMES = sum(FRAMES.values())
INFO_KEYS = {"codebase_version", "robot_type", "total_episodes", "total_frames",
             "total_tasks", "chunks_size", "data_files_size_in_mb", "video_files_size_in_mb",
             "fps", "splits", "data_path", "video_path", "features"}
DEFAULT_FEATURES = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}
EPISODE_COLUMNS = {"episode_index", "tasks", "length", "data/chunk_index", "data/file_index",
                   "dataset_from_index", "dataset_to_index", "meta/episodes/chunk_index",
                   "meta/episodes/file_index"}


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, LeRobotExportReport]:
    root = tmp_path_factory.mktemp("lerobot")
    ds = write_dataset(root / "ds")
    return ds, root / "out", export_lerobot(ds, root / "out", split="halves",
                                            progress="never")


def _info(out: Path) -> dict:  # type: ignore[type-arg]
    info: dict = json.loads((out / "meta" / "info.json").read_text())  # type: ignore[type-arg]
    return info


def _episode_stats(out: Path, features: object) -> list[dict[str, dict[str, np.ndarray]]]:
    """The ``stats/*`` columns of ``meta/episodes``, per episode, as LeRobot's arrays."""
    rows = pq.read_table(out / "meta" / "episodes" / "chunk-000" / "file-000.parquet")
    return [{f: {k: np.array(row[f"stats/{f}/{k}"]) for k in st.STAT_KEYS}
             for f in features}  # type: ignore[attr-defined]
            for row in rows.to_pylist()]


def _episode_file(ds: Path, eid: str) -> Path:
    return ds / ("sub" if eid == "ep-d" else "") / f"{eid}.mcap"


def test_the_layout_and_the_report(exported: tuple[Path, Path, LeRobotExportReport]) -> None:
    _, out, report = exported
    files = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert files == ["README.md", "data/chunk-000/file-000.parquet", "hapdata.json",
                     "meta/episodes/chunk-000/file-000.parquet", "meta/hapdata.json",
                     "meta/info.json", "meta/stats.json", "meta/tasks.parquet"]
    assert report.ok
    assert (report.episodes, report.frames, report.fps) == (5, N_FRAMES, 10)
    assert report.splits == {"train": "0:3", "test": "3:5"}


def test_info_json(exported: tuple[Path, Path, LeRobotExportReport]) -> None:
    _, out, _ = exported
    info = _info(out)
    assert set(info) == INFO_KEYS
    assert info["codebase_version"] == "v3.0"
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (5, N_FRAMES, 4)
    assert info["fps"] == 10
    assert isinstance(info["fps"], int)
    assert info["splits"] == {"train": "0:3", "test": "3:5"}
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["video_path"] is None
    assert (info["chunks_size"], info["data_files_size_in_mb"]) == (1000, 100)
    features = info["features"]
    assert {k: features[k] for k in DEFAULT_FEATURES} == DEFAULT_FEATURES
    assert list(features)[-5:] == list(DEFAULT_FEATURES)
    assert features["observation.images.raster"] == {
        "dtype": "image", "shape": [200, 200, 3], "names": ["height", "width", "channels"]}
    assert features["observation.state"]["names"] == ["x", "y", "yaw"]
    assert features["action"]["names"] == ["linear.x", "linear.y", "angular.z"]
    assert features["observation.environment_state"]["shape"] == [4 * max(PEOPLE.values())]
    for name, ft in features.items():
        assert "/" not in name
        assert set(ft) == {"dtype", "shape", "names"}


def test_the_frames(exported: tuple[Path, Path, LeRobotExportReport]) -> None:
    ds, out, _ = exported
    info = _info(out)
    path = out / "data" / "chunk-000" / "file-000.parquet"
    table = pq.read_table(path)
    assert table.column_names == list(info["features"])
    assert pq.ParquetFile(path).metadata.num_row_groups == 5  # one per episode
    hf = json.loads(table.schema.metadata[b"huggingface"])["info"]["features"]
    assert hf["observation.images.raster"] == {"_type": "Image"}
    assert hf["action"] == {"feature": {"dtype": "float32", "_type": "Value"}, "length": 3,
                            "_type": "Sequence"}
    rows = table.to_pandas()
    assert rows["index"].tolist() == list(range(N_FRAMES))
    tasks = pd.read_parquet(out / "meta" / "tasks.parquet")
    first = 0
    for e, eid in enumerate(ORDER):
        episode = read_episode(_episode_file(ds, eid))
        assert episode.scene is not None
        n = len(episode.frames)
        ep = rows.iloc[first:first + n]
        assert (ep["episode_index"] == e).all()
        assert ep["frame_index"].tolist() == list(range(n))
        np.testing.assert_array_equal(ep["timestamp"].to_numpy(),
                                      (np.arange(n) / 10).astype(np.float32))
        assert ep["stamp_ns"].tolist() == [f.stamp_ns for f in episode.frames]
        state = np.stack(ep["observation.state"].to_numpy())
        np.testing.assert_array_equal(state, np.array(
            [[f.robot.x_m, f.robot.y_m, f.robot.yaw_rad] for f in episode.frames], np.float32))
        goal = episode.scene.goal
        np.testing.assert_array_equal(np.stack(ep["observation.goal"].to_numpy())[0], np.array(
            [goal.x_m, goal.y_m, goal.yaw_rad], np.float32))
        action = np.stack(ep["action"].to_numpy())
        np.testing.assert_allclose(action[:-1, 0] / 10, np.diff(state[:, 0]) * np.cos(
            state[:-1, 2]) + np.diff(state[:, 1]) * np.sin(state[:-1, 2]), atol=1e-6)
        np.testing.assert_array_equal(action[-1], 0.0)
        people = np.stack(ep["observation.environment_state"].to_numpy()).reshape(n, -1, 4)
        assert people[:, :, 3].sum(axis=1).tolist() == [len(f.people) for f in episode.frames]
        for k in (0, n - 1):
            image = np.asarray(Image.open(io.BytesIO(ep["observation.images.raster"].iloc[k][
                "bytes"])))
            assert image.shape == (200, 200, 3)
            assert image.dtype == np.uint8
            raster = frame_raster(episode.frames[k], goal, episode.grid, episode.style)
            for c in range(3):
                np.testing.assert_array_equal(image[:, :, c], raster)
        (task_index,) = set(ep["task_index"])
        assert tasks.index[tasks["task_index"] == task_index].tolist() == [
            f"go to the goal at x = {goal.x_m:.2f} m, y = {goal.y_m:.2f} m, heading "
            f"{goal.yaw_rad:.2f} rad (the robot starts at the origin facing +x)"]
        first += n


def test_tasks_episodes_and_stats(exported: tuple[Path, Path, LeRobotExportReport]) -> None:
    _, out, _ = exported
    tasks = pd.read_parquet(out / "meta" / "tasks.parquet")
    assert tasks.index.name == "task"
    assert list(tasks.columns) == ["task_index"]
    episodes = pd.read_parquet(out / "meta" / "episodes" / "chunk-000" / "file-000.parquet")
    features = _info(out)["features"]
    stat_columns = {f"stats/{f}/{k}" for f in features for k in st.STAT_KEYS}
    assert set(episodes.columns) == EPISODE_COLUMNS | stat_columns | {
        "episode_id", "source", "source_sha256", "split"}
    assert episodes["episode_id"].tolist() == ORDER
    assert episodes["length"].tolist() == [FRAMES[e] for e in ORDER]
    assert episodes["split"].tolist() == ["train"] * 3 + ["test"] * 2
    ends = np.cumsum(episodes["length"])
    assert episodes["dataset_to_index"].tolist() == ends.tolist()
    assert episodes["dataset_from_index"].tolist() == [0, *ends[:-1].tolist()]
    assert (episodes["data/file_index"] == 0).all()
    task_of = dict(zip(tasks["task_index"], tasks.index, strict=True))
    assert [list(t) for t in episodes["tasks"]] == [[task_of[i]] for i in (0, 1, 2, 3, 0)]
    stats = st.stats_of_json(json.loads((out / "meta" / "stats.json").read_text()))
    assert set(stats) == set(features)
    for name, ft in features.items():
        shape = (3, 1, 1) if ft["dtype"] == "image" else tuple(ft["shape"])
        assert {k: v.shape for k, v in stats[name].items()} == {
            k: (1,) if k == "count" else shape for k in st.STAT_KEYS}
        assert stats[name]["count"].tolist() == [N_FRAMES]
    assert stats["index"]["max"].tolist() == [N_FRAMES - 1]
    image = stats["observation.images.raster"]
    assert 0 < image["mean"][0, 0, 0] < 1
    assert image["max"][0, 0, 0] == 204 / 255
    # Merged pairwise while writing, all at once here: equal but for rounding (the stds of
    # stamp_ns, ~1.7e18 ns, lose ~1e-8 of their value in LeRobot's variance formula).
    merged = st.aggregate(_episode_stats(out, features))
    for f in features:
        for k in st.STAT_KEYS:
            np.testing.assert_allclose(merged[f][k], stats[f][k], rtol=1e-6)


def test_provenance_and_card(exported: tuple[Path, Path, LeRobotExportReport]) -> None:
    _, out, _ = exported
    prov = json.loads((out / "meta" / "hapdata.json").read_text())
    assert prov["action"].startswith("derived from the poses")
    assert prov["fps"] == 10
    assert prov["recording_rate_hz"]["median"] == pytest.approx(10.0)
    assert prov["command"] == "hapdata export lerobot ds -o out --split halves"
    card = (out / "README.md").read_text()
    assert "derived from the poses" in card
    assert "configs:\n- config_name: default\n" \
        "  data_files: data/*/*.parquet\n" in card


def _write(ds: Path, episode: object, name: str) -> None:
    write_episode(episode, ds / f"{name}.mcap")  # type: ignore[arg-type]


def test_episodes_that_cannot_be_a_time_series_fail_alone(tmp_path: Path) -> None:
    from hapdata.dataset import index_dataset

    ds = write_dataset(tmp_path / "ds")
    slow = make_episode("ep-slow", frames=5)
    slow = dataclasses.replace(slow, frames=tuple(
        dataclasses.replace(f, stamp_ns=T0_NS + 3 * (f.stamp_ns - T0_NS)) for f in slow.frames))
    _write(ds, slow, "ep-slow")
    _write(ds, make_episode("ep-grid", scene=False), "ep-grid")
    index_dataset(ds, progress="never")
    write_episode(make_episode("ep-other"), _episode_file(ds, "ep-c"))  # a stale index
    report = export_lerobot(ds, tmp_path / "out", progress="never")
    assert report.episodes == 4
    errors = sorted(f.error for f in report.failures)
    assert errors == [f"{_episode_file(ds, 'ep-c')}: episode id 'ep-other', the index says "
                      f"'ep-c': run 'hapdata index' again",
                      f"{ds / 'ep-grid.mcap'}: no frames: a grid-only or synthetic episode "
                      f"has no time series to export (FileError)",
                      f"{ds / 'ep-slow.mcap'}: recorded at 3.33 Hz, the export's rate is "
                      f"10 fps"]
    assert _info(tmp_path / "out")["splits"] == {"train": "0:4"}


def test_nothing_is_written_when_nothing_can_be_exported(tmp_path: Path) -> None:
    ds = write_dataset(tmp_path / "ds")
    with pytest.raises(ConfigError, match=r"no episode to export \(5 failed\): .*ep-a.mcap: "
                                          r"recorded at 10.00 Hz, the export's rate is 5 fps"):
        export_lerobot(ds, tmp_path / "out", fps=5, progress="never")
    for p in ds.rglob("*.mcap"):
        p.write_bytes(b"")
    with pytest.raises(ConfigError, match="no episode to export"):
        export_lerobot(ds, tmp_path / "out", progress="never")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds"]


# --- with the real libraries ----------------------------------------------------------------

def _offline_env(tmp_path: Path) -> dict[str, str]:
    return {**os.environ, "HF_HUB_OFFLINE": "1", "HF_DATASETS_OFFLINE": "1",
            "HF_HOME": str(tmp_path / "hf-home"), "HF_LEROBOT_HOME": str(tmp_path / "lr-home")}


def test_lerobot_loads_it(exported: tuple[Path, Path, LeRobotExportReport]) -> None:
    lerobot_dataset = pytest.importorskip("lerobot.datasets.lerobot_dataset")
    compute_stats = pytest.importorskip("lerobot.datasets.compute_stats")
    ds_dir, out, _ = exported
    ds = lerobot_dataset.LeRobotDataset("hapdata/ds", root=out)
    assert (ds.num_episodes, ds.num_frames, ds.fps) == (5, N_FRAMES, 10)
    assert ds.meta.camera_keys == ["observation.images.raster"]
    item = ds[FRAMES[ORDER[0]]]  # the first frame of the second episode
    assert item["episode_index"].item() == 1
    assert item["frame_index"].item() == 0
    image = item["observation.images.raster"]
    assert tuple(image.shape) == (3, 200, 200)
    episode = read_episode(_episode_file(ds_dir, ORDER[1]))
    assert episode.scene is not None
    raster = frame_raster(episode.frames[0], episode.scene.goal, episode.grid, episode.style)
    np.testing.assert_allclose(image[0].numpy(), raster / 255.0, atol=1e-6)
    assert item["task"].startswith("go to the goal at")
    assert tuple(item["observation.state"].shape) == (3,)
    # Windows of frames (what policies train on) work across the episode's bounds.
    windowed = lerobot_dataset.LeRobotDataset(
        "hapdata/ds", root=out, episodes=[4],
        delta_timestamps={"action": [0.0, 0.1, 0.2], "observation.state": [-0.1, 0.0]})
    sample = windowed[0]
    assert tuple(sample["action"].shape) == (3, 3)
    assert sample["observation.state_is_pad"].tolist() == [True, False]
    # LeRobot's own merge of the episodes' statistics gives stats.json.
    theirs = compute_stats.aggregate_stats(_episode_stats(out, ds.features))
    for f in ds.features:
        for k in st.STAT_KEYS:
            np.testing.assert_allclose(theirs[f][k], ds.meta.stats[f][k], rtol=1e-6)


def test_lerobots_rerun_visualiser_opens_it(exported: tuple[Path, Path, LeRobotExportReport],
                                            tmp_path: Path) -> None:
    pytest.importorskip("lerobot.scripts.lerobot_dataset_viz")
    _, out, _ = exported
    run = subprocess.run(
        [sys.executable, "-m", "lerobot.scripts.lerobot_dataset_viz", "--repo-id",
         "hapdata/ds", "--root", str(out), "--episode-index", "1", "--save", "1",
         "--output-dir", str(tmp_path), "--num-workers", "0", "--batch-size", "8"],
        capture_output=True, text=True, env=_offline_env(tmp_path), timeout=300, check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    (rrd,) = tmp_path.glob("*.rrd")
    printed = subprocess.run([sys.executable, "-m", "rerun", "rrd", "print", str(rrd)],
                             capture_output=True, text=True, timeout=120, check=True).stdout
    for entity in ("/observation.images.raster", "/action/2", "/state/0"):
        assert entity in printed


def test_datasets_reads_the_frames(exported: tuple[Path, Path, LeRobotExportReport],
                                   tmp_path: Path) -> None:
    datasets = pytest.importorskip("datasets")
    _, out, _ = exported
    frames = datasets.load_dataset(str(out), split="train", cache_dir=str(tmp_path))
    assert len(frames) == N_FRAMES
    assert isinstance(frames.features["observation.images.raster"], datasets.Image)
    assert frames[0]["observation.images.raster"].mode == "RGB"
    assert math.isclose(frames[1]["timestamp"], 0.1, rel_tol=1e-6)
