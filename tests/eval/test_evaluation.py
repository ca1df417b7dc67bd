"""The report: files, tables, figures, failures, split filter, baseline (hapdata.eval)."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from hapdata.dataset import index_dataset, write_split
from hapdata.dataset.split import Split
from hapdata.errors import ConfigError
from hapdata.eval import DEMONSTRATION, EvalOptions, SplitFilter, evaluate_results
from hapdata.mcapio import read_result, write_result

REPORT_FILES = ("summary.md", "summary.csv", "metrics.csv", "paired.csv", "cdf_mu.png",
                "cdf_feature_diff.png", "bar_mu.png", "report.json")


def assert_real_image(path: Path) -> None:
    """Pillow opens it, it has pixels, and more than one colour."""
    assert path.stat().st_size > 0
    with Image.open(path) as image:
        image.load()
        assert image.format == "PNG"
        assert image.width > 100
        assert image.height > 100
        pixels = np.asarray(image.convert("RGB"))
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 10


def test_report_files_tables_and_figures(planned: tuple[list[Path], list[Path]],
                                         tmp_path: Path) -> None:
    _, dirs = planned
    report = evaluate_results(dirs, EvalOptions(tmp_path / "r", baseline="rrtstar-length"),
                              progress="never")
    for name in REPORT_FILES:
        assert (tmp_path / "r" / name).is_file(), name
    for name in ("cdf_mu.png", "cdf_feature_diff.png", "bar_mu.png"):
        assert_real_image(tmp_path / "r" / name)
    assert not report.failures
    table = pd.read_csv(tmp_path / "r" / "metrics.csv")
    assert len(table) == 6
    assert set(table["approach"]) == {"rrtstar-social", "rrtstar-length"}
    assert set(table["test_set"]) == {"setA"}
    assert (table["success"] == 1).all()
    summary = pd.read_csv(tmp_path / "r" / "summary.csv")
    assert list(summary.columns) == ["test_set", "approach", "metric", "n", "mean", "se",
                                     "median"]
    mu = summary[(summary["metric"] == "mu_m") & (summary["approach"] == "rrtstar-social")]
    assert mu["n"].item() == 3
    values = table.loc[table["approach"] == "rrtstar-social", "mu_m"]
    assert mu["mean"].item() == pytest.approx(values.mean())
    assert mu["se"].item() == pytest.approx(values.std(ddof=1) / np.sqrt(3))
    assert mu["median"].item() == pytest.approx(values.median())
    demo = summary[summary["approach"] == DEMONSTRATION]
    assert set(demo["metric"]) >= {"path_length_m", "min_person_distance_m"}
    assert "mu_m" not in set(demo["metric"])
    paired = pd.read_csv(tmp_path / "r" / "paired.csv")
    assert set(paired["approach"]) == {"rrtstar-social"}
    assert (paired["baseline"] == "rrtstar-length").all()
    md = (tmp_path / "r" / "summary.md").read_text()
    assert "## setA" in md
    assert "rrtstar-length (baseline)" in md
    assert "![CDF of μ" in md
    # the baseline comes first in the table's columns
    header = next(line for line in md.splitlines() if line.startswith("| metric |"))
    assert header.index("rrtstar-length") < header.index("rrtstar-social")


def test_sets_come_from_the_parent_folder(planned: tuple[list[Path], list[Path]],
                                          tmp_path: Path) -> None:
    episodes, dirs = planned
    other = tmp_path / "setB" / "rrtstar-social"
    shutil.copytree(dirs[0], other)
    # (results copied away from their episodes find them with --episodes: they name them
    # relative to themselves)
    report = evaluate_results([*dirs, other], EvalOptions(tmp_path / "r",
                                                          episodes_dir=episodes[0].parent),
                              progress="never")
    assert list(dict.fromkeys(report.table["test_set"])) == ["setA", "setB"]
    one = evaluate_results([*dirs], EvalOptions(tmp_path / "r1", sets="none"),
                           progress="never")
    assert set(one.table["test_set"]) == {"all"}
    assert_real_image(tmp_path / "r" / "cdf_mu.png")
    with pytest.raises(ConfigError, match="also"):
        evaluate_results([dirs[0], dirs[0]], EvalOptions(tmp_path / "r2"), progress="never")


def test_bad_results_are_reported_and_the_rest_evaluated(
        planned: tuple[list[Path], list[Path]], tmp_path: Path) -> None:
    _, dirs = planned
    broken = tmp_path / "setA" / "broken"
    shutil.copytree(dirs[1], broken)
    (broken / "ep0.mcap").write_bytes(b"")                      # empty
    data = (broken / "ep1.mcap").read_bytes()
    (broken / "ep1.mcap").write_bytes(data[: len(data) // 2])   # truncated
    (broken / "ep2.mcap").write_text("not an mcap")             # wrong type
    (tmp_path / "setA" / "empty").mkdir()
    report = evaluate_results([dirs[0], broken, tmp_path / "setA" / "empty"],
                              EvalOptions(tmp_path / "r"), progress="never")
    assert len(report.table) == 3
    assert len(report.failures) == 4
    for name in ("ep0.mcap", "ep1.mcap", "ep2.mcap"):
        line = next(f.error for f in report.failures if name in f.error)
        assert str(broken / name) in line
        assert "\n" not in line
    assert any("no results files" in f.error for f in report.failures)
    assert "Not evaluated (4)" in (tmp_path / "r" / "summary.md").read_text()


def test_a_missing_episode_is_one_line_and_episodes_dir_finds_it(
        planned: tuple[list[Path], list[Path]], tmp_path: Path) -> None:
    episodes, dirs = planned
    moved = tmp_path / "moved"
    shutil.copytree(episodes[0].parent, moved)
    results = tmp_path / "setA" / "copy"
    shutil.copytree(dirs[0], results)
    for f in results.glob("*.mcap"):  # point the results at a file that is not there
        r = read_result(f)
        meta = dataclasses.replace(r.metadata, episode_file=str(tmp_path / "gone" / f.name))
        write_result(dataclasses.replace(r, metadata=meta), f)
    with pytest.raises(ConfigError, match="nothing to evaluate"):
        evaluate_results([results], EvalOptions(tmp_path / "r"), progress="never")
    report = evaluate_results([results], EvalOptions(tmp_path / "r", episodes_dir=moved),
                              progress="never")
    assert len(report.table) == 3
    assert all(Path(f).parent == moved for f in report.table["episode_file"])


def test_split_filter_keeps_a_part_and_names_the_set(planned: tuple[list[Path], list[Path]],
                                                     tmp_path: Path) -> None:
    episodes, dirs = planned
    data = tmp_path / "data"
    shutil.copytree(episodes[0].parent, data)
    index_dataset(data, progress="never")
    write_split(data, Split("mine", {"train": ("ep0",), "test": ("ep1", "ep2")}))
    report = evaluate_results(dirs, EvalOptions(
        tmp_path / "r", split=SplitFilter.from_file(data / "splits" / "mine.json")),
        progress="never")
    assert sorted(set(report.table["episode_id"])) == ["ep1", "ep2"]
    assert set(report.table["test_set"]) == {"mine"}
    assert report.skipped == 2
    with pytest.raises(ConfigError, match="no part"):
        evaluate_results(dirs, EvalOptions(tmp_path / "r", split=SplitFilter(data, "mine",
                                                                               "val")),
                         progress="never")
    with pytest.raises(ConfigError, match="splits"):
        SplitFilter.from_file(tmp_path / "mine.json")


def test_unknown_baseline_names_the_approaches(planned: tuple[list[Path], list[Path]],
                                               tmp_path: Path) -> None:
    _, dirs = planned
    with pytest.raises(ConfigError, match="rrtstar-social"):
        evaluate_results(dirs, EvalOptions(tmp_path / "r", baseline="nope"), progress="never")


def test_descriptions_per_approach_name_the_sets_where_they_differ() -> None:
    from hapdata.eval import ResultsDir
    from hapdata.eval.evaluation import approach_descriptions

    dirs = [ResultsDir(Path("a"), "fcn", "set1", "model set1", ()),
            ResultsDir(Path("b"), "fcn", "set2", "model set2", ()),
            ResultsDir(Path("c"), "len", "set1", "length", ()),
            ResultsDir(Path("d"), "len", "set2", "length", ())]
    assert approach_descriptions(dirs) == {"fcn": "set1: model set1; set2: model set2",
                                           "len": "length"}


def test_a_folder_of_approaches_given_as_one_is_refused(planned: tuple[list[Path], list[Path]],
                                                        tmp_path: Path) -> None:
    """Results directories are searched recursively: ``results/setA`` (holding both
    approaches' folders) is not one approach with two results per episode."""
    episodes, dirs = planned
    set_dir = dirs[0].parent
    with pytest.raises(ConfigError, match="a second result of episode 'ep0'"):
        evaluate_results([set_dir], EvalOptions(tmp_path / "r"), progress="never")
    # A results directory with its results in a sub-folder is read whole.
    nested = tmp_path / "setB" / "nested"
    shutil.copytree(dirs[0], nested / "part")
    report = evaluate_results([nested], EvalOptions(tmp_path / "r2",
                                                    episodes_dir=episodes[0].parent),
                              progress="never")
    assert report.ok
    assert len(report.table) == 3
