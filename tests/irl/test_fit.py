"""hapdata.irl.fit end to end on a small synthetic dataset: the run folder, exact resume,
the same weights in this process, a pool and Ray, and plan --model on the run."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from hapdata.cli.main import main
from hapdata.dataset import index_dataset, write_split
from hapdata.dataset.split import Split
from hapdata.errors import ConfigError, FileError, HapdataError
from hapdata.irl import IRLResult, UpdateRecord, fit
from hapdata.irl.history import COLUMNS, IRL_TABLE
from hapdata.mcapio import read_result, write_episode
from hapdata.model.social import load_social_model
from hapdata.plan.batch import make_options, plan_episodes
from hapdata.references import resolve_from
from tests.episodes import make_episode
from tests.irl.conftest import N_LEARN, small_config


def _comparable(result: IRLResult) -> list[dict[str, float | None]]:
    """The history without the wall and CPU times, NaN as None (NaN is not equal to itself)."""
    return [{k: None if math.isnan(v) else float(v) for k, v in row.items()
             if k not in ("seconds", "cpu_s")} for row in result.history]


@pytest.fixture(scope="module")
def serial(dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> IRLResult:
    """The reference run: RTIRL, 4 updates, in this process."""
    return fit(small_config(dataset, tmp_path_factory.mktemp("serial") / "run"), workers=1,
               progress="never")


def test_the_run_folder_holds_what_the_docs_say(serial: IRLResult) -> None:
    run = serial.run_dir
    for name in ("config.json", "demos.csv", "history.csv", "history.png", "state.json",
                 "social_cost.json"):
        assert (run / name).is_file(), name
    assert (run / "history.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = IRL_TABLE.read(run / "history.csv")
    assert len(rows) == 5
    assert [r["update"] for r in rows] == [0, 1, 2, 3, 4]
    assert [r["epoch"] for r in rows] == [0, 1, 1, 2, 2]
    assert [r["stabilizer"] for r in rows[1:]] == [1.0, 1.0, 1.1, 1.1]
    assert set(rows[0]) == set(COLUMNS)
    assert math.isnan(rows[0]["dF_l1"])
    for r in rows:
        w = [r[f"w_{n}"] for n in ("goal", "obstacle", "front", "back", "side")]
        assert sum(w) == pytest.approx(1.0)
        assert min(w) >= 0
        assert math.isfinite(r["val_mu_m"])
        assert r["val_solved"] == 1.0
    for r in rows[1:]:
        assert math.isfinite(r["dF_l1"])
        assert r["plans"] in (3.0, 4.0)
    learned = load_social_model(run)
    assert learned.weights == serial.weights
    assert learned.source["method"] == "rtirl"
    assert np.allclose(serial.weights.as_array(), [rows[-1][f"w_{n}"] for n in
                                                   ("goal", "obstacle", "front", "back", "side")])
    assert all(r["cpu_s"] > 0 for r in rows)
    assert serial.cpu_s == pytest.approx(sum(r["cpu_s"] for r in rows))
    demos = (run / "demos.csv").read_text().splitlines()
    assert len(demos) == 1 + N_LEARN
    assert sum(",validation," in d for d in demos) == 1
    state = json.loads((run / "state.json").read_text())
    assert state["update"] == 4
    assert state["done"]


def test_a_pool_of_two_gives_the_serial_weights(dataset: Path, serial: IRLResult,
                                                tmp_path: Path) -> None:
    pooled = fit(small_config(dataset, tmp_path / "run"), workers=2, progress="never")
    assert pooled.weights == serial.weights
    assert _comparable(pooled) == _comparable(serial)


@pytest.mark.slow
def test_ray_gives_the_serial_weights(dataset: Path, serial: IRLResult, tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="Ray is not installed")
    on_ray = fit(small_config(dataset, tmp_path / "run"), workers=2, executor="ray",
                 progress="never")
    assert _comparable(on_ray) == _comparable(serial)


def test_a_resumed_run_ends_as_an_uninterrupted_one(dataset: Path, serial: IRLResult,
                                                    tmp_path: Path) -> None:
    config = small_config(dataset, tmp_path / "run")

    def stop_after_two(record: UpdateRecord) -> None:
        if record.row["update"] == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        fit(config, workers=1, progress="never", on_update=stop_after_two)
    assert json.loads((tmp_path / "run" / "state.json").read_text())["update"] == 2
    assert not (tmp_path / "run" / "social_cost.json").exists()  # not finished: no model
    with pytest.raises(ConfigError, match="already holds an irl run"):
        fit(config, workers=1, progress="never")
    with pytest.raises(ConfigError, match="started with alpha"):
        fit(small_config(dataset, tmp_path / "run", alpha=0.5), resume=True, progress="never")
    resumed = fit(config, resume=True, workers=1, progress="never")
    assert resumed.weights == serial.weights
    assert _comparable(resumed) == _comparable(serial)
    longer = fit(small_config(dataset, tmp_path / "run", epochs=3), resume=True, workers=1,
                 progress="never")
    assert len(longer.history) == 7
    assert _comparable(longer)[:5] == _comparable(resumed)


def test_resuming_a_folder_without_a_run_leaves_nothing(dataset: Path, tmp_path: Path) -> None:
    with pytest.raises(FileError, match=r"none: no such folder \(expected an IRL run"):
        fit(small_config(dataset, tmp_path / "none"), resume=True, progress="never")
    assert not (tmp_path / "none").exists()


def test_rlt_learns_on_the_loss_augmented_cost(dataset: Path, serial: IRLResult,
                                               tmp_path: Path) -> None:
    rlt = fit(small_config(dataset, tmp_path / "run", method="rlt"), workers=1,
              progress="never")
    assert rlt.weights != serial.weights
    assert _comparable(rlt)[0] == _comparable(serial)[0]  # the same start and validation
    assert load_social_model(rlt.run_dir).source["method"] == "rlt"


def test_plan_with_an_irl_run_plans_on_its_learned_cost(dataset: Path, serial: IRLResult,
                                                        tmp_path: Path) -> None:
    options = make_options(tmp_path / "out", model=serial.run_dir, iterations=2000)
    assert (options.config.cost, options.config.bias) == ("social", 0.0)
    assert options.social is not None
    assert options.social.weights == serial.weights
    test = sorted(dataset.glob("*.mcap"))[-2:]
    report = plan_episodes(list[str | os.PathLike[str]](test), options, workers=1,
                           progress="never")
    assert report.ok
    result = read_result(tmp_path / "out" / test[0].name)
    assert result.metadata.cost == "social"
    # The result names its model relative to itself (hapdata.references).
    model = resolve_from(result.metadata.model or "", tmp_path / "out")
    assert model.resolve() == Path(serial.run_dir).resolve()
    assert result.prediction is None
    with pytest.raises(ConfigError, match="plans with --cost social"):
        make_options(tmp_path / "o2", model=serial.run_dir, cost="prediction")
    # the CLI takes the same run
    assert main(["plan", str(test[0]), "-o", str(tmp_path / "cli"), "--model",
                 str(serial.run_dir), "--iterations", "2000", "--workers", "1",
                 "--no-progress"]) == 0


def test_the_cli_learns_and_a_grid_only_dataset_is_one_line(
        dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["irl", "fit", str(dataset), "--split", "small", "-o", str(tmp_path / "run"),
                 "--epochs", "1", "--batch-size", "8", "--repetitions", "1", "--iterations",
                 "2000", "--workers", "1", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0
    assert "update 1/1: w = [" in out
    assert "learned rtirl weights" in out
    pairs = tmp_path / "pairs"
    pairs.mkdir()
    for i in range(3):
        write_episode(make_episode(f"pair{i}", scene=False), pairs / f"pair{i}.mcap")
    index_dataset(pairs, progress="never")
    write_split(pairs, Split("s", {"train": ("pair0", "pair1", "pair2")}))
    code = main(["irl", "fit", str(pairs), "--split", "s", "-o", str(tmp_path / "bad"),
                 "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 1
    assert len(err.splitlines()) == 1
    assert "pair" in err
    assert "grid-only episode" in err
    assert "(and 2 more" in err


def test_a_missing_split_is_a_config_error(dataset: Path, tmp_path: Path) -> None:
    config = dataclasses.replace(small_config(dataset, tmp_path / "run"), split="nope")
    with pytest.raises(HapdataError, match="nope"):
        fit(config, progress="never")
    assert not (tmp_path / "run").exists()
