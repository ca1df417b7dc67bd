"""``hapdata index``, ``hapdata split`` and ``hapdata export images``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from hapdata.cli.main import main
from hapdata.dataset import load_split
from tests.dataset.episodes import write_dataset

REPO = Path(__file__).resolve().parents[2]


def _dataset(tmp_path: Path) -> Path:
    d = tmp_path / "ds"
    write_dataset(d, [(f"sc{k % 4}-e{k}", f"sc{k % 4}") for k in range(12)])
    return d


def test_index_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = _dataset(tmp_path)
    assert main(["index", str(d), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert f"wrote {d / 'index.parquet'}" in out
    assert "12 episodes (12 rosbag1), 12 with a scene, 4 scenarios" in out


def test_split_cli_random_group_by(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = _dataset(tmp_path)
    assert main(["split", str(d), "--scheme", "random", "--ratios", "0.5,0.25,0.25",
                 "--seed", "7", "--group-by", "scenario"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("random: train 6 episodes / 2 groups, val 3 episodes / 1 groups, "
                          "test 3 episodes / 1 groups")
    parts = load_split(d, "random")
    assert sum(map(len, parts.values())) == 12
    data = json.loads((d / "splits" / "random.json").read_text())
    assert data["group_by"] == "scenario"
    assert data["params"] == {"ratios": [0.5, 0.25, 0.25], "seed": 7}


def test_split_cli_kfold_and_list(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = _dataset(tmp_path)
    assert main(["split", str(d), "--scheme", "kfold", "-k", "3"]) == 0
    assert sorted(p.name for p in (d / "splits").iterdir()) == [
        "kfold3-fold0.json", "kfold3-fold1.json", "kfold3-fold2.json"]
    (tmp_path / "train.txt").write_text("# mine\nsc0-e0.bag\nsc1-e1\nnope.bag\n")
    (tmp_path / "test.txt").write_text("sc2-e2\n")
    capsys.readouterr()
    assert main(["split", str(d), "--list", f"train={tmp_path / 'train.txt'}", "--list",
                 f"test={tmp_path / 'test.txt'}", "--name", "mine"]) == 0
    out = capsys.readouterr().out
    assert "train: 2 of 3 listed names present" in out
    assert load_split(d, "mine") == {"train": ["sc0-e0", "sc1-e1"], "test": ["sc2-e2"]}


def test_split_cli_recipe(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = tmp_path / "ds"
    write_dataset(d, [("sc1-2017-08-16_12:32:01", "sc1"), ("sc10-2017-08-16_12:45:14", "sc10")])
    # set3's test list names neither episode: an empty part is an error (exit 1), and that
    # split alone is not written
    assert main(["split", str(d), "--recipe", str(REPO / "datasets" / "upo_real_trajs.toml")]) == 1
    captured = capsys.readouterr()
    assert "set1: train 1 episodes / 1 groups, test 2 episodes / 2 groups" in captured.out
    assert "test: 2 of 50 listed names present; missing: sc10-2017-08-29_17:38:30.bag" \
        in captured.out
    assert "and 43 more" in captured.out
    assert "in more than one part (as listed): sc1-2017-08-16_12:32:01" in captured.err
    assert "error: split 'set3': part 'test' would be empty: none of its 50 listed names" \
        in captured.err
    assert sorted(p.name for p in (d / "splits").iterdir()) == ["set1.json", "set2.json"]


def test_split_cli_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = _dataset(tmp_path)
    assert main(["split", str(d), "--ratios", "a,b"]) == 2  # usage errors
    assert "--ratios 'a,b'" in capsys.readouterr().err
    assert main(["split", str(d), "--scheme", "list"]) == 2
    assert "needs --list" in capsys.readouterr().err
    assert main(["split", str(d), "--group-by", "colour"]) == 1
    assert "not an index column" in capsys.readouterr().err


def test_export_images_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = _dataset(tmp_path)
    out = tmp_path / "png"
    assert main(["export", "images", str(d), "-o", str(out), "--no-progress"]) == 0
    assert "12 episodes exported" in capsys.readouterr().out
    png = out / "input" / "sc0-e0.bag.png"
    assert png.is_file()
    assert (out / "labels" / "sc0-e0.bag.png").is_file()
    with Image.open(png) as img:
        assert img.mode == "L"
        assert np.asarray(img).shape == (200, 200)
