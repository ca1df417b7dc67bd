"""hapdata.exports.huggingface: a dataset folder that datasets.load_dataset loads as it is."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from hapdata.command_report import Report
from hapdata.dataset import load_index
from hapdata.errors import ConfigError
from hapdata.exports import export_hf
from hapdata.exports.huggingface import HfExportReport
from hapdata.mcapio import read_episode
from tests.exports.datasets import IDS, PARTS, write_dataset


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, HfExportReport]:
    root = tmp_path_factory.mktemp("hf")
    ds = write_dataset(root / "ds")
    report = export_hf(ds, root / "out", split="halves", progress="never")
    return ds, root / "out", report


def test_the_export_reports_what_it_wrote(exported: tuple[Path, Path, HfExportReport]) -> None:
    _, out, report = exported
    assert isinstance(report, Report)
    assert report.ok
    assert report.splits == {"train": 3, "test": 2}
    assert report.shards == ("data/train-00000-of-00001.parquet",
                             "data/test-00000-of-00001.parquet")
    assert sorted(p.name for p in out.iterdir()) == ["README.md", "data", "hapdata.json"]
    assert report.summary_lines() == [f"wrote {out}: 5 examples (train 3, test 2) in 2 "
                                      f"parquet shards, 0 failed"]


def test_the_shards_hold_the_grids_as_png_and_the_index_columns(
        exported: tuple[Path, Path, HfExportReport]) -> None:
    ds, out, _ = exported
    table = pq.read_table(out / "data" / "train-00000-of-00001.parquet")
    index = load_index(ds).set_index("episode_id")
    assert table.column("episode_id").to_pylist() == list(PARTS["train"])
    assert table.column_names == ["episode_id", "input_grid", "label_grid",
                                  *[c for c in index.reset_index().columns if c != "episode_id"]]
    features = json.loads(table.schema.metadata[b"huggingface"])["info"]["features"]
    assert features["input_grid"] == {"_type": "Image"}
    assert features["n_people"] == {"dtype": "int64", "_type": "Value"}
    for row in table.to_pylist():
        assert row["input_grid"]["bytes"].startswith(b"\x89PNG")
        assert row["file"] == index.loc[row["episode_id"], "file"]
        assert row["path_length_m"] == index.loc[row["episode_id"], "path_length_m"]


def test_datasets_loads_it_unchanged(exported: tuple[Path, Path, HfExportReport],
                                     tmp_path: Path) -> None:
    datasets = pytest.importorskip("datasets")
    ds, out, _ = exported
    loaded = datasets.load_dataset(str(out), cache_dir=str(tmp_path / "cache"))
    assert set(loaded) == {"train", "test"}
    assert loaded["test"]["episode_id"] == list(PARTS["test"])
    assert isinstance(loaded["train"].features["input_grid"], datasets.Image)
    for part in ("train", "test"):
        for example in loaded[part]:
            episode = read_episode(ds / example["file"], frames=False)
            assert example["episode_id"] == episode.episode_id
            assert example["input_grid"].mode == "L"
            np.testing.assert_array_equal(np.asarray(example["input_grid"]),
                                          episode.input_grid)
            np.testing.assert_array_equal(np.asarray(example["label_grid"]),
                                          episode.label_grid)
    arrays = loaded["train"].with_format("numpy")[0]
    assert arrays["input_grid"].dtype == np.uint8
    assert arrays["input_grid"].shape == (200, 200)
    plain = datasets.load_dataset("parquet", data_dir=str(out / "data"),
                                  cache_dir=str(tmp_path / "cache2"))
    assert {k: len(v) for k, v in plain.items()} == {"train": 3, "test": 2}
    assert isinstance(plain["train"].features["label_grid"], datasets.Image)


def test_the_card(exported: tuple[Path, Path, HfExportReport]) -> None:
    yaml = pytest.importorskip("yaml")
    _, out, _ = exported
    text = (out / "README.md").read_text()
    assert text.startswith("---\n")
    front = yaml.safe_load(text.split("---\n")[1])
    assert front["license"] == "cc0-1.0"  # the factory's episodes are CC0
    assert front["configs"] == [{"config_name": "default", "data_files": [
        {"split": "train", "path": "data/train-*"}, {"split": "test", "path": "data/test-*"}]}]
    names = [f["name"] for f in front["dataset_info"]["features"]]
    schema = pq.read_schema(out / "data" / "test-00000-of-00001.parquet")
    assert names == schema.names
    assert [(s["name"], s["num_examples"]) for s in front["dataset_info"]["splits"]] == [
        ("train", 3), ("test", 2)]
    assert "`hapdata export hf ds -o out --split halves`" in text
    assert "push_to_hub" in text
    assert "CC0: 5 episodes" in text


def test_without_a_split_one_train_split_and_bounded_shards(tmp_path: Path) -> None:
    ds = write_dataset(tmp_path / "ds")
    report = export_hf(ds, tmp_path / "out", shard_rows=2, progress="never")
    assert report.splits == {"train": 5}
    assert report.shards == tuple(f"data/train-0000{i}-of-00003.parquet" for i in range(3))
    ids = [pq.read_table(tmp_path / "out" / s).column("episode_id").to_pylist()
           for s in report.shards]
    assert ids == [list(IDS[:2]), list(IDS[2:4]), list(IDS[4:])]


def test_a_bad_episode_is_one_failure_and_the_export_goes_on(tmp_path: Path) -> None:
    ds = write_dataset(tmp_path / "ds")
    (ds / "ep-b.mcap").write_bytes(b"not an mcap file")
    report = export_hf(ds, tmp_path / "out", split="halves", progress="never")
    assert report.splits == {"train": 2, "test": 2}
    assert [f.item for f in report.failures] == [str(ds / "ep-b.mcap")]
    assert "\n" not in report.failures[0].error
    assert "ep-b.mcap" in report.failures[0].error


def test_nothing_is_written_when_nothing_can_be_exported(tmp_path: Path) -> None:
    ds = write_dataset(tmp_path / "ds")
    for eid in IDS:
        path = ds / ("sub" if eid == "ep-d" else "") / f"{eid}.mcap"
        path.write_bytes(b"")
    with pytest.raises(ConfigError, match="no episode to export"):
        export_hf(ds, tmp_path / "out", progress="never")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds"]


def test_a_part_name_datasets_refuses(tmp_path: Path) -> None:
    from hapdata.dataset import Split, write_split

    ds = write_dataset(tmp_path / "ds")
    write_split(ds, Split("odd", {"fold-1": ("ep-a",)}))
    with pytest.raises(ConfigError, match="'fold-1' is not a dataset split name"):
        export_hf(ds, tmp_path / "out", split="odd", progress="never")


def test_episodes_in_no_part_are_left_out_and_said_so(tmp_path: Path) -> None:
    from hapdata.dataset import Split, write_split

    ds = write_dataset(tmp_path / "ds")
    write_split(ds, Split("few", {"val": ("ep-b", "ep-e")}))
    report = export_hf(ds, tmp_path / "out", split="few", progress="never")
    assert report.splits == {"val": 2}
    assert report.left_out == 3
    assert report.summary_lines()[1] == "3 indexed episodes are in no part of the split"
