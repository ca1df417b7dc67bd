"""Portable references (hapdata.references): records name files relative to themselves, so a
dataset folder moved with its results and runs keeps ``eval``, ``inspect`` and ``plan
--model`` working; older records with absolute paths still read."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from hapdata.cli.main import main
from hapdata.dataset import index_dataset, write_split
from hapdata.dataset.split import Split
from hapdata.manifest import claim_folder
from hapdata.mcapio import McapFile, read_result, write_episode, write_result
from hapdata.references import relative_reference, resolve_entry, resolve_from
from hapdata.scene import Pose2D
from hapdata.train import TrainConfig, load_config, train
from hapdata.train.config import FLAT_GROUPS
from tests.episodes import make_episode

GOALS = {"ep-a": Pose2D(3.0, -1.0, 0.3), "ep-b": Pose2D(2.5, 2.0, 0.0),
         "ep-c": Pose2D(-2.0, 3.0, 1.0), "ep-d": Pose2D(3.5, 0.5, 0.0)}


def test_relative_reference_and_back(tmp_path: Path) -> None:
    target = tmp_path / "data" / "episodes" / "a.mcap"
    folder = tmp_path / "data" / "results" / "set1" / "fcn"
    rel = relative_reference(target, folder)
    assert rel == "../../../episodes/a.mcap"
    assert resolve_from(rel, folder) == folder / rel
    assert relative_reference("pretrained:upo-set1", folder) == "pretrained:upo-set1"
    assert relative_reference("", folder) == ""
    # an older record's entry is read as it was written
    assert resolve_from("/abs/a.mcap", folder) == Path("/abs/a.mcap")
    assert resolve_entry("eps/a.mcap", folder, relative_to_record=False) == "eps/a.mcap"


def test_resolve_entry_spells_paths_from_the_working_folder(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "r").mkdir(parents=True)
    assert resolve_entry("../../data", tmp_path / "runs" / "r") == "data"
    assert resolve_entry("../../data", "runs/r") == "data"
    outside = resolve_entry("../../../elsewhere", tmp_path / "runs" / "r")
    assert outside == str((tmp_path.parent / "elsewhere").resolve())


@pytest.fixture
def study(tmp_path: Path) -> Path:
    """A dataset folder with its run and two approaches' results, all inside one folder:
    ``study/{episodes,runs/m,results/all/{fcn,social}}``, made with absolute paths."""
    root = tmp_path / "before" / "study"
    eps = root / "episodes"
    eps.mkdir(parents=True)
    for name, goal in GOALS.items():
        write_episode(make_episode(name, goal=goal), eps / f"{name}.mcap")
    index_dataset(eps, progress="never")
    write_split(eps, Split("all", {"train": ("ep-a", "ep-b"), "val": ("ep-c",),
                                   "test": ("ep-d",)}))
    run = root / "runs" / "m"
    train(TrainConfig.build(dataset_dir=str(eps), split="all", run_dir=str(run), epochs=1,
                      batch_size=2, seed=0), progress="never")
    common = ["--iterations", "800", "--workers", "1", "--no-progress"]
    assert main(["plan", str(eps), "-o", str(root / "results" / "all" / "fcn"),
                 "--model", str(run), *common]) == 0
    assert main(["plan", str(eps), "-o", str(root / "results" / "all" / "social"),
                 "--cost", "social", *common]) == 0
    return root


def _record_texts(root: Path) -> list[str]:
    """Every record hapdata wrote about the study: result metadata, plan and run records."""
    texts = []
    for f in sorted((root / "results").rglob("*.mcap")):
        with McapFile(f) as file:
            texts.append(json.dumps(file.record))
    texts += [p.read_text() for p in sorted(root.rglob("*.json"))
              if p.parent.name != "splits" and ".cache" not in p.parts]
    return texts


def test_no_record_holds_an_absolute_path(study: Path) -> None:
    texts = _record_texts(study)
    assert len(texts) >= 8 + 2 + 3  # 8 results, 2 plan.json, config + best + last
    for text in texts:
        assert str(study.parent.parent) not in text
    result = read_result(study / "results" / "all" / "fcn" / "ep-a.mcap")
    assert result.metadata.episode_file == "../../../episodes/ep-a.mcap"
    assert result.metadata.model == "../../../runs/m"
    assert len(result.metadata.episode_sha256) == 64
    config = json.loads((study / "runs" / "m" / "config.json").read_text())
    assert (config["version"], config["config"]["data"]["dataset_dir"]) == (3, "../../episodes")
    plan = json.loads((study / "results" / "all" / "fcn" / "plan.json").read_text())
    assert plan["model"] == "../../../runs/m"


def test_a_moved_study_keeps_eval_inspect_and_plan_working(
        study: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    moved = tmp_path / "after" / "elsewhere"
    moved.parent.mkdir()
    shutil.move(study, moved)
    assert not study.exists()
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)  # and another working folder than the one the study was made in
    results = moved / "results" / "all"
    capsys.readouterr()

    # eval finds each result's episode through the result's own relative reference
    assert main(["eval", str(results / "fcn"), str(results / "social"), "-o", "report",
                 "--workers", "1", "--no-progress"]) == 0
    table = pd.read_csv(work / "report" / "metrics.csv")
    assert len(table) == 8
    assert all(Path(f).resolve().parent == (moved / "episodes").resolve()
               for f in table["episode_file"])

    # inspect pairs results with their episodes (given only the results), and the run
    # draws its sample predictions from the dataset its config names
    assert main(["inspect", str(results / "fcn"), str(moved / "runs" / "m"), "--save",
                 "all.rrd", "-q"]) == 0
    out = capsys.readouterr()
    assert "4 episodes" in out.out
    assert "no sample predictions" not in out.err

    # plan --model with the moved run, and the run's config finds the moved dataset
    assert main(["plan", str(moved / "episodes"), "-o", str(results / "fcn-again"),
                 "--model", str(moved / "runs" / "m"), "--iterations", "500", "--workers",
                 "1", "--no-progress"]) == 0
    again = read_result(results / "fcn-again" / "ep-d.mcap")
    assert again.prediction is not None
    config = load_config(moved / "runs" / "m")
    assert Path(config.data.dataset_dir).resolve() == (moved / "episodes").resolve()
    from hapdata.train import evaluate

    scored = evaluate(moved / "runs" / "m", "test", progress="never", write=False)
    assert scored.episodes == 1
    assert main(["train", str(moved / "episodes"), "-o", str(moved / "runs" / "m"),
                 "--resume", "--epochs", "2", "--no-progress", "-q"]) == 0
    assert json.loads((moved / "runs" / "m" / "last.json").read_text())["epoch"] == 2


def test_older_records_with_absolute_paths_still_read(tmp_path: Path) -> None:
    """Results and run configs written before references were relative: absolute paths, no
    hash; they are found where they say."""
    eps = tmp_path / "episodes"
    eps.mkdir()
    episode = write_episode(make_episode("ep-a"), eps / "ep-a.mcap")
    out = tmp_path / "results" / "x" / "social"
    assert main(["plan", str(episode), "-o", str(out), "--cost", "social", "--iterations",
                 "500", "--workers", "1", "--no-progress"]) == 0
    result = read_result(out / "ep-a.mcap")
    old = dataclasses.replace(result.metadata, episode_file=str(episode), episode_sha256="")
    legacy = tmp_path / "legacy" / "social"
    legacy.mkdir(parents=True)
    write_result(dataclasses.replace(result, metadata=old), legacy / "ep-a.mcap")
    assert main(["eval", str(legacy), "-o", str(tmp_path / "r"), "--workers", "1",
                 "--no-progress"]) == 0
    table = pd.read_csv(tmp_path / "r" / "metrics.csv")
    assert table["episode_file"].tolist() == [str(episode)]

    run = tmp_path / "old-run"
    claim_folder(run, "fcn-run")  # (a 0.1 run folder, its manifest added as the docs say)
    grouped = TrainConfig.build(dataset_dir=str(eps), split="s", run_dir=str(run)).to_dict()
    flat = {k: v for g in FLAT_GROUPS for k, v in grouped.pop(g).items()} | grouped
    (run / "config.json").write_text(json.dumps({"format": "hapdata.train-config",
                                                 "version": 1, "config": flat}))
    assert load_config(run).data.dataset_dir == str(eps)
