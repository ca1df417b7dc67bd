"""Exports of two dataset folders merge as LeRobot merges datasets, given one
``--people-slots``.

The checks mirror lerobot 0.4.4's merge (``lerobot-edit-dataset merge`` ->
``lerobot/datasets/dataset_tools.py: merge_datasets`` -> ``lerobot/datasets/aggregate.py``):
``validate_all_metadata`` (:mod:`tests.exports.lerobot_checks`) requires every dataset's
``fps``, ``robot_type`` and ``features`` to equal the first one's ("Same features is
expected");
``aggregate_data`` / ``update_data_df`` then concatenate the frames, shifting
``episode_index`` and ``index`` by the totals so far and mapping ``task_index`` through the
union of the tasks; ``aggregate_metadata`` concatenates the episode rows, shifting the same
indices; ``finalize_aggregation`` sums the totals. The real merge, where lerobot is
installed, is ``test_lerobot_merges_them``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from hapdata.cli.main import main
from hapdata.dataset import index_dataset
from hapdata.errors import ConfigError
from hapdata.exports import export_lerobot
from hapdata.mcapio import write_episode
from hapdata.scene import Pose2D
from tests.episodes import make_episode
from tests.exports.datasets import FRAMES, PEOPLE, write_dataset
from tests.exports.lerobot_checks import load_info, validate_all_metadata

DATA = "data/chunk-000/file-000.parquet"
EPISODES = "meta/episodes/chunk-000/file-000.parquet"
MOST = max(PEOPLE.values())  # 3, in ep-b
OTHER = {"ep-x": (1, 4), "ep-y": (0, 3)}
"""The second folder's episodes: people, frames."""


def _other_dataset(folder: Path) -> Path:
    folder.mkdir(parents=True)
    for eid, (people, frames) in OTHER.items():
        write_episode(make_episode(eid, people=people, frames=frames,
                                   goal=Pose2D(1.0, 2.0, 0.5), source_kind="rosbag1"),
                      folder / f"{eid}.mcap")
    index_dataset(folder, progress="never")
    return folder


def _merge(outs: list[Path]) -> tuple[pa.Table, pd.DataFrame, pd.DataFrame]:
    """The frames, episode rows and tasks of the merged dataset, as ``aggregate_data``,
    ``aggregate_metadata`` and ``aggregate_datasets`` make them (the frames kept in Arrow,
    where a schema mismatch cannot pass unnoticed)."""
    tasks = [pd.read_parquet(out / "meta" / "tasks.parquet") for out in outs]
    unique = pd.concat(tasks).index.unique()
    merged_tasks = pd.DataFrame({"task_index": range(len(unique))}, index=unique)
    frames, episodes = [], []
    total_episodes = total_frames = 0
    for out, own_tasks in zip(outs, tasks, strict=True):
        data = pq.read_table(out / DATA)
        names = own_tasks.index.take(data.column("task_index").to_numpy())
        shifted = {
            "episode_index": pa.array(data.column("episode_index").to_numpy()
                                      + total_episodes),
            "index": pa.array(data.column("index").to_numpy() + total_frames),
            "task_index": pa.array(merged_tasks.loc[names, "task_index"].to_numpy()),
        }
        for name, column in shifted.items():
            data = data.set_column(data.schema.get_field_index(name), name, column)
        frames.append(data)
        rows = pd.read_parquet(out / EPISODES)
        for col in ("episode_index",):
            rows[col] += total_episodes
        for col in ("dataset_from_index", "dataset_to_index"):
            rows[col] += total_frames
        episodes.append(rows)
        info = load_info(out)
        total_episodes += info["total_episodes"]
        total_frames += info["total_frames"]
    return pa.concat_tables(frames), pd.concat(episodes, ignore_index=True), merged_tasks


@pytest.fixture(scope="module")
def folders(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    root = tmp_path_factory.mktemp("merge")
    return write_dataset(root / "ds"), _other_dataset(root / "other"), root


def test_without_people_slots_the_features_differ(folders: tuple[Path, Path, Path]) -> None:
    """The defect reported: each export's width is its own most people."""
    ds, other, root = folders
    a = export_lerobot(ds, root / "a0", progress="never")
    b = export_lerobot(other, root / "b0", progress="never")
    assert (a.people_slots, b.people_slots) == (MOST, 1)
    assert load_info(root / "a0")["features"]["observation.environment_state"]["shape"] == (
        4 * MOST,)
    with pytest.raises(ValueError, match="Same features is expected"):
        validate_all_metadata([root / "a0", root / "b0"])


def test_with_one_people_slots_they_merge(folders: tuple[Path, Path, Path]) -> None:
    ds, other, root = folders
    a = export_lerobot(ds, root / "a", people_slots=MOST, progress="never")
    b = export_lerobot(other, root / "b", people_slots=MOST, progress="never")
    assert (a.people_slots, a.people_max, b.people_slots, b.people_max) == (MOST, MOST, MOST, 1)
    outs = [root / "a", root / "b"]
    validate_all_metadata(outs)
    assert pq.read_schema(root / "a" / DATA).equals(pq.read_schema(root / "b" / DATA),
                                                    check_metadata=True)
    frames, episodes, tasks = _merge(outs)
    n = sum(FRAMES.values()) + sum(f for _, f in OTHER.values())
    assert frames.num_rows == n
    assert frames.column("index").to_pylist() == list(range(n))
    assert episodes["episode_index"].tolist() == list(range(len(FRAMES) + len(OTHER)))
    assert episodes["dataset_to_index"].tolist() == np.cumsum(episodes["length"]).tolist()
    assert len(tasks) == 5  # the first folder's 4 goals and the second's one
    # The second folder's frames: one person in slot 0, the other two slots padded.
    people = np.stack(frames.column("observation.environment_state").to_numpy(
        zero_copy_only=False)[sum(FRAMES.values()):]).reshape(-1, MOST, 4)
    assert people[:, 1:, :].tolist() == np.zeros_like(people[:, 1:, :]).tolist()
    assert people[: OTHER["ep-x"][1], 0, 3].tolist() == [1.0] * OTHER["ep-x"][1]
    prov = json.loads((root / "b" / "meta" / "hapdata.json").read_text())
    assert (prov["people_slots"], prov["people_slots_source"], prov["people_max"]) == (
        MOST, "given", 1)


def test_more_people_than_the_slots_refuse_the_dataset(folders: tuple[Path, Path, Path],
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    ds, _, root = folders
    with pytest.raises(ConfigError, match=r"ep-b.mcap: 3 people, more than --people-slots 1 "
                                          r"\(and 2 more episodes\); export with "
                                          r"--people-slots 3 or more"):
        export_lerobot(ds, root / "refused", people_slots=1, progress="never")
    assert not (root / "refused").exists()
    assert main(["export", "lerobot", str(ds), "-o", str(root / "refused"),
                 "--people-slots", "2", "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].endswith(f"{ds / 'ep-b.mcap'}: 3 people, more than --people-slots 2; export "
                           f"with --people-slots 3 or more")
    assert not (root / "refused").exists()
    with pytest.raises(ConfigError, match="--people-slots 0: must be at least 1"):
        export_lerobot(ds, root / "refused", people_slots=0, progress="never")


def test_the_cli_records_the_slots(folders: tuple[Path, Path, Path],
                                   capsys: pytest.CaptureFixture[str]) -> None:
    _, other, root = folders
    out = root / "cli"
    assert main(["export", "lerobot", str(other), "-o", str(out), "--people-slots", "4",
                 "--no-progress"]) == 0
    assert "4 people slots (most people in an episode: 1)" in capsys.readouterr().out
    assert load_info(out)["features"]["observation.environment_state"]["shape"] == (16,)
    assert "--people-slots 4" in (out / "README.md").read_text()


def test_lerobot_merges_them(folders: tuple[Path, Path, Path]) -> None:
    """The real merge (lerobot 0.4.4's ``merge_datasets``), where lerobot is installed."""
    tools = pytest.importorskip("lerobot.datasets.dataset_tools")
    lerobot_dataset = pytest.importorskip("lerobot.datasets.lerobot_dataset")
    ds, other, root = folders
    for name, folder in (("la", ds), ("lb", other)):
        export_lerobot(folder, root / name, people_slots=MOST, progress="never")
    sources = [lerobot_dataset.LeRobotDataset(f"hapdata/{n}", root=root / n)
               for n in ("la", "lb")]
    merged = tools.merge_datasets(sources, output_repo_id="hapdata/merged",
                                  output_dir=root / "merged")
    n = sum(FRAMES.values()) + sum(f for _, f in OTHER.values())
    assert (merged.num_episodes, merged.num_frames) == (len(FRAMES) + len(OTHER), n)
    last = merged[n - 1]
    assert tuple(last["observation.environment_state"].shape) == (4 * MOST,)
