"""``hapdata synth``: the thin command over generate_dataset and build_recipe."""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.cli import synth as synth_cli
from hapdata.cli.main import main
from hapdata.synth import EXPERTS, PROCEDURAL_KINDS
from tests.synth.worlds import room_grey, write_map


def test_choices_match_the_library() -> None:
    assert synth_cli.EXPERTS == EXPERTS
    assert synth_cli.PROCEDURAL_KINDS == PROCEDURAL_KINDS


def test_synth_with_a_map_and_a_preview(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    yaml = write_map(tmp_path, "room", room_grey())
    out = tmp_path / "out"
    code = main(["synth", "-n", "3", "-o", str(out), "--seed", "7", "--map", str(yaml),
                 "--workers", "1", "--no-progress", "--preview", "2"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "3 done, 0 failed" in captured.out
    assert "preview of 2 episodes" in captured.out
    assert sorted(p.name for p in out.glob("*.mcap")) == [
        "synth-7-000000.mcap", "synth-7-000001.mcap", "synth-7-000002.mcap"]
    assert (out / "preview.png").is_file()
    assert (out / "synth.json").is_file()


def test_recipe_with_fewer_episodes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    recipe = tmp_path / "r.toml"
    recipe.write_text('episodes = 10\nseed = 2\n[synth]\nprocedural = ["rooms"]\n'
                      'expert = "rrtstar"\nrrt_iterations = 1000\n'
                      '[split]\nname = "s"\n[split.parts]\ntrain = 8\ntest = 2\n',
                      encoding="utf-8")
    code = main(["synth", "--recipe", str(recipe), "-n", "5", "-o", str(tmp_path / "o"),
                 "--workers", "1", "--no-progress"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "split s: train 4 / test 1" in captured.out
    assert (tmp_path / "o" / "splits" / "s.json").is_file()
    # indexed too: the dataset trains right away
    from hapdata.dataset import load_index

    assert "indexed" in captured.out
    assert sorted(load_index(tmp_path / "o")["episode_id"].astype(str)) == [
        f"synth-2-00000{i}" for i in range(5)]


def test_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("image: x.pgm\n", encoding="utf-8")
    assert main(["synth", "-n", "2", "-o", str(tmp_path / "o"), "--map", str(bad)]) == 1
    err = capsys.readouterr().err.strip()
    assert err == f"hapdata synth: error: {bad}: missing key 'resolution'"
    assert main(["synth", "-o", str(tmp_path / "o")]) == 2  # a usage error
    assert "-n: the number of episodes is required" in capsys.readouterr().err
    assert main(["synth", "-n", "1", "-o", str(tmp_path / "o"), "--procedural", "maze"]) == 1
    assert "expected one of 'rooms', 'corridors', 'open', got 'maze'" in capsys.readouterr().err
