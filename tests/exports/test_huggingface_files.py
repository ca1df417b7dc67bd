"""The Hugging Face export's loose ends, with the real ``datasets``: ``load_from_disk`` is
not the way to open it (the card says so and gives the way that works), and the ``file``
column's MCAP files are either named as relative to the source folder or, with
``--with-episodes``, shipped in the export."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hapdata.cli.main import main
from hapdata.exports import export_hf
from hapdata.mcapio import read_episode
from tests.exports.datasets import IDS, PARTS, write_dataset

datasets = pytest.importorskip("datasets")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_dataset(tmp_path_factory.mktemp("hf") / "ds")


def test_load_from_disk_refuses_it_and_the_cards_recipe_works(dataset: Path,
                                                              tmp_path: Path) -> None:
    out = tmp_path / "out"
    export_hf(dataset, out, split="halves", progress="never")
    with pytest.raises(FileNotFoundError, match="neither a `Dataset` directory nor a "
                                                "`DatasetDict` directory"):
        datasets.load_from_disk(str(out))
    text = (out / "README.md").read_text()
    assert "`load_dataset` is\nthe way" in text
    assert 'load_dataset("path/to/this/folder").save_to_disk("DIR")' in text
    # the recipe, run
    loaded = datasets.load_dataset(str(out), cache_dir=str(tmp_path / "cache"))
    loaded.save_to_disk(str(tmp_path / "arrow"))
    again = datasets.load_from_disk(str(tmp_path / "arrow"))
    assert again["test"]["episode_id"] == list(PARTS["test"])
    np.testing.assert_array_equal(np.asarray(again["train"][0]["input_grid"]),
                                  np.asarray(loaded["train"][0]["input_grid"]))


def test_without_the_episodes_the_card_says_what_file_is_relative_to(dataset: Path,
                                                                     tmp_path: Path) -> None:
    out = tmp_path / "out"
    export_hf(dataset, out, progress="never")
    assert not (out / "episodes").exists()
    text = (out / "README.md").read_text()
    assert "`file` is relative to the source dataset folder `ds`" in " ".join(text.split())
    assert "relative to the source dataset folder" in text  # the column's description


def test_with_episodes_the_files_are_in_the_export(dataset: Path, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["export", "hf", str(dataset), "-o", str(out), "--with-episodes",
                 "--no-progress"]) == 0
    capsys.readouterr()
    loaded = datasets.load_dataset(str(out), split="train", cache_dir=str(tmp_path / "c"))
    assert loaded["episode_id"] == sorted(IDS)
    assert sorted(p.relative_to(out / "episodes").as_posix()
                  for p in (out / "episodes").rglob("*.mcap")) == sorted(loaded["file"])
    for example in loaded:
        shipped = out / "episodes" / example["file"]
        assert shipped.read_bytes() == (dataset / example["file"]).read_bytes()
        assert read_episode(shipped, frames=False).episode_id == example["episode_id"]
    text = (out / "README.md").read_text()
    assert "`hapdata export hf ds -o out --with-episodes`" in text
    assert "The episodes' MCAP files are in `episodes/`" in text


def test_a_failed_episode_is_not_shipped(tmp_path: Path) -> None:
    ds = write_dataset(tmp_path / "ds")
    (ds / "ep-b.mcap").write_bytes(b"not an mcap file")
    report = export_hf(ds, tmp_path / "out", with_episodes=True, progress="never")
    assert [f.item for f in report.failures] == [str(ds / "ep-b.mcap")]
    shipped = sorted(p.name for p in (tmp_path / "out" / "episodes").rglob("*.mcap"))
    assert shipped == sorted(f"{e}.mcap" for e in IDS if e != "ep-b")
