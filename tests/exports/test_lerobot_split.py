"""One part of a ``--split`` LeRobot export loads as LeRobot users load one: by its episodes
(``LeRobotDataset(..., episodes=...)``, the card's recipe, from ``info.json``'s
``splits``), or, with ``--dataset-per-part``, as a dataset of its own (``OUT/PART``, as
``lerobot-edit-dataset split`` writes).

LeRobot 0.4.4 ignores ``splits``: ``LeRobotDataset`` reads every ``data/*/*.parquet``
(``load_nested_dataset``), filtered by ``episode_index`` only when ``episodes=`` is given.
That loader is mirrored in :mod:`tests.exports.lerobot_checks` and run here with the real
``datasets`` library; where lerobot is installed, ``LeRobotDataset`` itself loads them.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from hapdata.errors import ConfigError
from hapdata.exports import export_lerobot
from hapdata.exports.lerobot import LeRobotExportReport
from tests.exports.datasets import FRAMES, PARTS, write_dataset
from tests.exports.lerobot_checks import load_frames, load_info, validate_all_metadata

pytest.importorskip("datasets")

EPISODES = "meta/episodes/chunk-000/file-000.parquet"


@pytest.fixture(scope="module")
def exports(tmp_path_factory: pytest.TempPathFactory
            ) -> tuple[Path, LeRobotExportReport, LeRobotExportReport]:
    root = tmp_path_factory.mktemp("split")
    ds = write_dataset(root / "ds")
    one = export_lerobot(ds, root / "one", split="halves", progress="never")
    per = export_lerobot(ds, root / "per", split="halves", dataset_per_part=True,
                         progress="never")
    return root, one, per


def _card_episodes(out: Path, part: str) -> list[int]:
    """The card's recipe: the part's episode range from ``info.json``'s ``splits``."""
    a, b = map(int, json.loads((out / "meta" / "info.json").read_text())["splits"][
        part].split(":"))
    return list(range(a, b))


def test_without_episodes_every_frame_loads(exports: tuple[Path, LeRobotExportReport,
                                                          LeRobotExportReport]) -> None:
    """The defect reported: whatever ``splits`` says, LeRobot's loader gets every frame."""
    root, _, _ = exports
    frames = load_frames(root / "one", None, root / "cache")
    assert len(frames) == sum(FRAMES.values())


def test_a_part_loads_by_its_episodes(exports: tuple[Path, LeRobotExportReport,
                                                    LeRobotExportReport]) -> None:
    root, _, _ = exports
    out = root / "one"
    rows = pd.read_parquet(out / EPISODES)
    for part, ids in PARTS.items():
        episodes = _card_episodes(out, part)
        frames = load_frames(out, episodes, root / "cache")
        assert len(frames) == sum(FRAMES[e] for e in ids)
        assert sorted(set(frames["episode_index"])) == episodes
        # the episode rows of those indices are the part's episodes, in the export's order
        chosen = rows.set_index("episode_index").loc[episodes]
        assert chosen["episode_id"].tolist() == list(ids)
        assert set(chosen["split"]) == {part}
        # what __getitem__ and windows use: absolute indices inside each episode's range
        for ep, start, stop in zip(chosen.index, chosen["dataset_from_index"],
                                   chosen["dataset_to_index"], strict=True):
            index = [i for i, e in zip(frames["index"], frames["episode_index"], strict=True)
                     if e == ep]
            assert index == list(range(start, stop))
    assert "episodes=list(range(a, b))" in (out / "README.md").read_text()


def test_each_part_is_a_dataset_of_its_own(exports: tuple[Path, LeRobotExportReport,
                                                         LeRobotExportReport]) -> None:
    root, one, per = exports
    out = root / "per"
    assert per.datasets == ("train", "test")
    assert (per.episodes, per.frames) == (one.episodes, one.frames)
    assert sorted(p.name for p in out.iterdir()) == ["hapdata.json", "test", "train"]
    validate_all_metadata([out / "train", out / "test"])  # they merge back
    assert load_info(out / "train")["features"] == load_info(root / "one")["features"]
    for part, ids in PARTS.items():
        info = load_info(out / part)
        n = sum(FRAMES[e] for e in ids)
        assert (info["total_episodes"], info["total_frames"]) == (len(ids), n)
        assert info["splits"] == {part: f"0:{len(ids)}"}
        frames = load_frames(out / part, None, root / "cache")
        assert frames["index"] == list(range(n))
        rows = pd.read_parquet(out / part / EPISODES)
        assert rows["episode_index"].tolist() == list(range(len(ids)))
        assert rows["episode_id"].tolist() == list(ids)
        assert rows["dataset_to_index"].tolist()[-1] == n
        tasks = pd.read_parquet(out / part / "meta" / "tasks.parquet")
        assert sorted(tasks["task_index"]) == list(range(len(tasks)))
        stats = json.loads((out / part / "meta" / "stats.json").read_text())
        assert stats["index"]["count"] == [n]
        prov = json.loads((out / part / "meta" / "hapdata.json").read_text())
        assert (prov["split"], prov["part"]) == ("halves", part)
        card = (out / part / "README.md").read_text()
        assert f'LeRobotDataset("hapdata/ds_{part}", root=' in card
        assert "--dataset-per-part" in card


def test_dataset_per_part_needs_a_split(tmp_path: Path) -> None:
    ds = write_dataset(tmp_path / "ds")
    with pytest.raises(ConfigError, match="--dataset-per-part needs --split"):
        export_lerobot(ds, tmp_path / "out", dataset_per_part=True, progress="never")
    assert not (tmp_path / "out").exists()


def test_lerobot_loads_a_part(exports: tuple[Path, LeRobotExportReport,
                                             LeRobotExportReport]) -> None:
    """``LeRobotDataset`` itself, where lerobot is installed."""
    lerobot_dataset = pytest.importorskip("lerobot.datasets.lerobot_dataset")
    root, _, _ = exports
    test = lerobot_dataset.LeRobotDataset("hapdata/ds", root=root / "one",
                                          episodes=_card_episodes(root / "one", "test"))
    n = sum(FRAMES[e] for e in PARTS["test"])
    assert test.num_frames == n
    assert {int(test[i]["episode_index"]) for i in range(n)} == {3, 4}
    own = lerobot_dataset.LeRobotDataset("hapdata/ds_test", root=root / "per" / "test")
    assert (own.num_episodes, own.num_frames) == (2, n)
