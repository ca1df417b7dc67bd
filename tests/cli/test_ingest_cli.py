"""``hapdata ingest rosbag|images``: exit codes, summaries, one-line errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.cli.main import main
from hapdata.mcapio import read_episode
from tests.ingest.bags import UpoBag, write_upo_bag


def test_ingest_rosbag_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bags = tmp_path / "bags"
    write_upo_bag(bags / "sc1-2017-08-11_10:36:59.bag")
    write_upo_bag(bags / "sc2-2017-08-11_10:40:00.bag", UpoBag(empty_cloud_at=(0,)))
    out = tmp_path / "out"
    argv = ["ingest", "rosbag", str(bags), "-o", str(out), "--workers", "1", "--no-progress"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("2 episodes written, 0 skipped")
    assert "warning: sc2-2017-08-11_10:40:00.bag: no obstacle points" in captured.err
    ep = read_episode(out / "sc1-2017-08-11_10:36:59.mcap", frames=False)
    assert ep.metadata.scenario == "sc1"
    assert main(argv) == 0
    assert capsys.readouterr().out.startswith("0 episodes written, 2 skipped")
    assert main([*argv, "--overwrite", "--licence", "CC0"]) == 0
    assert read_episode(out / "sc1-2017-08-11_10:36:59.mcap",
                        frames=False).metadata.licence == "CC0"


def test_ingest_rosbag_cli_failure_exit_code(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_upo_bag(tmp_path / "sc1-x.bag", UpoBag(drop_topics=("obstacles",)))
    good = write_upo_bag(tmp_path / "sc2-y.bag")
    argv = ["ingest", "rosbag", str(bag), str(good), "-o", str(tmp_path / "out"), "--workers",
            "1", "--no-progress"]
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith("1 episodes written, 0 skipped (already ingested), 1 failed")
    (line,) = [x for x in captured.err.splitlines() if x.startswith("failed:")]
    assert line.startswith(f"failed: {bag}: missing topic 'obstacles'")


def test_ingest_rosbag_cli_bad_profile(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    prof = tmp_path / "p.toml"
    prof.write_text('name = 1\n[robot]\ntopic = "robot"\n')
    bag = write_upo_bag(tmp_path / "a.bag")
    assert main(["ingest", "rosbag", str(bag), "-o", str(tmp_path), "--profile", str(prof)]) == 1
    err = capsys.readouterr().err.strip()
    assert err == f"hapdata ingest rosbag: error: {prof}: name: expected a string, got 1"


def test_export_onnx_of_a_missing_run(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "no-run"
    assert main(["export", "onnx", str(run), "-o", str(tmp_path / "m.onnx")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("hapdata export onnx: error: ")
    assert str(run) in err
    assert "\n" not in err
    assert not (tmp_path / "m.onnx").exists()
