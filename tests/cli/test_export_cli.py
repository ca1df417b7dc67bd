"""``hapdata export hf`` and ``hapdata export lerobot``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hapdata.cli.main import main
from tests.exports.datasets import write_dataset


def test_export_hf_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ds = write_dataset(tmp_path / "ds")
    out = tmp_path / "hf"
    assert main(["export", "hf", str(ds), "-o", str(out), "--split", "halves",
                 "--shard-rows", "2", "--no-progress"]) == 0
    assert capsys.readouterr().out == (f"wrote {out}: 5 examples (train 3, test 2) in 3 "
                                       f"parquet shards, 0 failed\n")
    assert "`hapdata export hf ds -o hf --split halves --shard-rows 2`" in (
        out / "README.md").read_text()
    # An existing export is kept unless --overwrite.
    assert main(["export", "hf", str(ds), "-o", str(out), "--no-progress"]) == 1
    assert "exists and is not empty (use --overwrite" in capsys.readouterr().err
    assert main(["export", "hf", str(ds), "-o", str(out), "--overwrite", "--no-progress"]) == 0
    assert sorted(p.name for p in (out / "data").iterdir()) == ["train-00000-of-00001.parquet"]


def test_export_lerobot_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ds = write_dataset(tmp_path / "ds")
    (ds / "ep-b.mcap").write_bytes(b"")
    out = tmp_path / "lr"
    assert main(["export", "lerobot", str(ds), "-o", str(out), "--robot-type", "stage-base",
                 "--no-progress"]) == 1  # one episode failed; the others are exported
    captured = capsys.readouterr()
    assert captured.out.startswith(f"wrote {out}: 4 episodes, ")
    assert captured.err.startswith(f"failed: {ds / 'ep-b.mcap'}: ")
    info = json.loads((out / "meta" / "info.json").read_text())
    assert (info["robot_type"], info["total_episodes"]) == ("stage-base", 4)


def test_export_without_an_index(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "empty").mkdir()
    assert main(["export", "lerobot", str(tmp_path / "empty"), "-o", str(tmp_path / "o")]) == 1
    assert "no index; run 'hapdata index" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()

