"""`hapdata plan` on episode files: results MCAPs, baselines, failures, determinism."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hapdata.cli.main import main
from hapdata.episode import Episode, EpisodeMetadata
from hapdata.errors import ConfigError
from hapdata.grid import PAPER_GRID
from hapdata.mcapio import read_result, write_episode
from hapdata.plan.batch import make_options, plan_episode, plan_episodes
from hapdata.raster import rasterize_path, rasterize_scene
from hapdata.scene import Path2D, People, Pose2D, Scene


def scene_episode(episode_id: str, goal: tuple[float, float]) -> Episode:
    """A wall with a gap, a person beside the straight line, a goal behind the wall."""
    wall_y = np.concatenate([np.linspace(-5.0, -0.6, 60), np.linspace(0.6, 5.0, 60)])
    wall = np.stack([np.full_like(wall_y, 2.0), wall_y], axis=1)
    people = People(np.array([1]), np.array([[1.0, 1.5]]), np.array([-np.pi / 2]))
    scene = Scene(wall, people, Pose2D(*goal))
    demo = np.array([[0.0, 0.0], [2.0, 0.0], list(goal)])
    meta = EpisodeMetadata(episode_id=episode_id, source=f"{episode_id}.bag",
                           source_kind="test")
    return Episode(meta, rasterize_scene(scene), rasterize_path(demo), scene=scene,
                   path=Path2D(demo))


@pytest.fixture
def episodes(tmp_path: Path) -> list[Path]:
    folder = tmp_path / "episodes"
    folder.mkdir()
    return [write_episode(scene_episode(f"ep{i}", goal), folder / f"ep{i}.mcap")
            for i, goal in enumerate([(3.5, 0.5), (3.0, -2.0), (4.0, 3.0)])]


def test_social_baseline_writes_a_solved_result_per_episode(episodes: list[Path],
                                                             tmp_path: Path) -> None:
    options = make_options(tmp_path / "social", cost="social", iterations=3000)
    report = plan_episodes([episodes[0].parent], options, workers=1, progress="never")
    assert report.n_failed == 0
    assert [p.result_file.name for p in report.done] == [e.name for e in episodes]
    for planned in report.done:
        result = read_result(planned.result_file)
        assert result.metadata.cost == "social"
        assert result.metadata.bias == 0.0
        assert result.stats.success
        assert result.path is not None
        assert np.allclose(result.path.xy_m[0], [0.0, 0.0])
        assert len(result.tree) > 0
        assert result.prediction is None
    assert (tmp_path / "social" / "plan.json").is_file()


def test_result_ends_in_the_goal_region(episodes: list[Path], tmp_path: Path) -> None:
    options = make_options(tmp_path / "len", iterations=2000)
    planned = plan_episode(episodes[1], options)
    result = read_result(planned.result_file)
    assert result.path is not None
    assert np.linalg.norm(result.path.xy_m[-1] - [3.0, -2.0]) <= options.config.goal_radius_m
    assert result.metadata.episode_id == "ep1"
    # The episode is named relative to the result (a moved pair of folders stays paired),
    # with the hash of the file planned on.
    assert result.metadata.episode_file == "../episodes/ep1.mcap"
    assert result.metadata.episode_sha256 == hashlib.sha256(episodes[1].read_bytes()).hexdigest()


def test_same_seed_same_result(episodes: list[Path], tmp_path: Path) -> None:
    a = read_result(plan_episode(episodes[2], make_options(tmp_path / "a", iterations=1500,
                                                           seed=3)).result_file)
    b = read_result(plan_episode(episodes[2], make_options(tmp_path / "b", iterations=1500,
                                                           seed=3)).result_file)
    assert a.path is not None
    assert b.path is not None
    assert np.array_equal(a.path.xy_m, b.path.xy_m)
    assert np.array_equal(a.tree.segments_xy_m, b.tree.segments_xy_m)


def test_bias_without_a_model_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="samples from a network"):
        make_options(tmp_path, bias=0.7)
    with pytest.raises(ConfigError, match="needs a path-predicting network"):
        make_options(tmp_path, cost="prediction")


def test_cli_reports_a_bad_episode_and_goes_on(episodes: list[Path], tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    grid_only = EpisodeMetadata(episode_id="g", source="g.jpg", source_kind="images")
    blank = np.zeros(PAPER_GRID.shape, np.uint8)
    bad_social = write_episode(Episode(grid_only, blank, blank), tmp_path / "g.mcap")
    truncated = tmp_path / "cut.mcap"
    truncated.write_bytes(episodes[0].read_bytes()[:500])
    out = tmp_path / "out"
    code = main(["plan", str(episodes[0]), str(bad_social), str(truncated), "-o", str(out),
                 "--cost", "social", "--iterations", "1000", "--workers", "1",
                 "--no-progress"])
    captured = capsys.readouterr()
    assert code == 1
    assert "1 solved" in captured.out
    assert "2 failed" in captured.out
    failed = [line for line in captured.err.splitlines() if "failed:" in line]
    assert len(failed) == 2
    assert any("g.mcap" in line and "grid-only" in line for line in failed)
    assert any("cut.mcap" in line for line in failed)
    assert (out / episodes[0].name).is_file()
    assert not (out / "g.mcap").exists()


def test_a_result_opens_in_rerun(episodes: list[Path], tmp_path: Path) -> None:
    rerun = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    if rerun is None:
        pytest.skip("the rerun executable is not installed")
    planned = plan_episode(episodes[0], make_options(tmp_path / "r", iterations=1000))
    rrd = tmp_path / "r.rrd"
    subprocess.run([rerun, "mcap", "convert", str(planned.result_file), "-o", str(rrd)],
                   check=True, capture_output=True, timeout=60)
    printed = subprocess.run([rerun, "rrd", "print", str(rrd)], check=True,
                             capture_output=True, text=True, timeout=60).stdout
    assert "/result/path" in printed
    assert "/result/tree" in printed
    assert main(["info", str(planned.result_file)]) == 0


def test_with_a_model_the_prediction_is_cost_bias_and_output(episodes: list[Path],
                                                             tmp_path: Path) -> None:
    from hapdata.dataset import index_dataset, write_split
    from hapdata.dataset.split import Split
    from hapdata.train import TrainConfig, train

    folder = episodes[0].parent
    index_dataset(folder)
    write_split(folder, Split("all", {"train": ("ep0", "ep1"), "val": ("ep2",)}))
    run = tmp_path / "run"
    train(TrainConfig.build(dataset_dir=str(folder), split="all", run_dir=str(run), epochs=1,
                      batch_size=2, seed=0), progress="never")
    out = tmp_path / "fcn"
    code = main(["plan", str(folder), "-o", str(out), "--model", str(run), "--iterations",
                 "8000", "--workers", "1", "--no-progress"])
    assert code == 0
    result = read_result(out / "ep2.mcap")
    assert result.metadata.cost == "prediction"
    assert result.metadata.bias == 0.7
    assert result.metadata.model == "../run"  # relative to the result
    assert result.prediction is not None
    assert result.prediction.values.shape == PAPER_GRID.shape
    assert result.prediction.values.dtype == np.float32
    # An untrained model's prediction is poor: the 30 % uniform samples still find a path.
    assert result.stats.success


def test_folders_are_searched_recursively_and_outputs_kept_apart(episodes: list[Path],
                                                                  tmp_path: Path) -> None:
    folder = episodes[0].parent
    (folder / "more").mkdir()
    deeper = write_episode(scene_episode("ep9", (3.5, 0.5)), folder / "more" / "ep9.mcap")
    report = plan_episodes([folder], make_options(tmp_path / "out", iterations=300),
                           workers=1, progress="never")
    assert [p.episode_file for p in report.done] == [*episodes, deeper]
    # Results inside the searched folder would be found as episodes by the next run.
    with pytest.raises(ConfigError, match="is inside this folder of episodes"):
        plan_episodes([folder], make_options(folder / "results", iterations=300),
                      workers=1, progress="never")
    # Two episodes of one file name would write one result.
    write_episode(scene_episode("ep0-again", (3.5, 0.5)), folder / "more" / "ep0.mcap")
    with pytest.raises(ConfigError, match="same file name as"):
        plan_episodes([folder], make_options(tmp_path / "out2", iterations=300),
                      workers=1, progress="never")
    assert not (folder / "results").exists()
    assert not (tmp_path / "out2").exists()


def test_the_cli_copies_of_the_planner_constants_match() -> None:
    from hapdata.cli import plan as plan_cli
    from hapdata.plan import DEFAULT_PREDICTION_ALPHA, PREDICTION_SCALES

    assert plan_cli.PREDICTION_SCALES == PREDICTION_SCALES
    assert plan_cli.DEFAULT_PREDICTION_ALPHA == DEFAULT_PREDICTION_ALPHA
