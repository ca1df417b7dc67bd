"""``hapdata reproduce upo-real`` on a tiny subset: fixture bags (the authors' layout,
written with rosbags) named as bags of the paper's lists, and a few real bags when
../shared/data is there. One epoch, tiny planning budgets; a second run skips every step."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hapdata.cli.main import main
from hapdata.errors import ConfigError
from hapdata.pipeline import RunOptions, UpoRealOptions, reproduce_upo_real
from hapdata.pipeline.upo_real import APPROACHES
from hapdata.scene import Pose2D
from tests.ingest.bags import Demo, UpoBag, write_upo_bag

LEARNING = ("sc1-2017-08-11_10:32:23.bag", "sc1-2017-08-11_10:36:59.bag",
            "sc1-2017-08-14_10:57:20.bag")
"""Three of set1's learning bags (two of them in set2's test part, one in its learning)."""
TEST = "sc10-2017-08-29_17:38:30.bag"
"""One of set1's test bags (in set2's learning part)."""
REAL_LEARNING = ("sc1-2017-08-11_10:36:59.bag", "sc1-2017-08-14_10:57:20.bag",
                 "sc1-2017-08-15_16:25:17.bag")
REAL_TEST = "sc10-2017-08-16_12:45:14.bag"
"""Real bags of set1 (learning, test) among the 89 in ../shared/data."""
QUICK = RunOptions(epochs=1, batch_size=2, iterations=400, time_s=0.0, workers=1,
                   progress="never", irl_epochs=1, irl_iterations=1500, medirl_epochs=1,
                   medirl_iterations=400)


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("bags")
    for i, name in enumerate((*LEARNING, TEST)):
        demo = Demo(goal_scene=Pose2D(3.0, 0.4 + 0.3 * i, 0.25))
        write_upo_bag(folder / name, UpoBag(demo=demo))
    return folder


def test_reproduce_on_fixture_bags_then_resume(bags: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "repro"
    options = UpoRealOptions(bags=(bags,), out=out, sets=("set1", "set2"), min_learning=3,
                             run=QUICK)
    first = reproduce_upo_real(options)
    assert first.sets == ("set1",)
    assert len(first.left_out) == 1
    assert first.left_out[0].startswith("set2: 2 of 250 learning")
    assert first.skipped == []
    assert first.ran == ["ingest", "index", "split", "train-set1", "irl-set1-rtirl",
                         "irl-set1-rlt", "irl-set1-medirl",
                         *(f"plan-set1-{a.name}" for a in APPROACHES),
                         "report"]
    for a in APPROACHES:
        assert (out / "results" / "set1" / a.name / TEST.replace(".bag", ".mcap")).is_file()
    assert (out / "models" / "set1" / "best.safetensors").is_file()
    table = pd.read_csv(out / "report" / "metrics.csv")
    assert set(table["approach"]) == {a.name for a in APPROACHES}
    for method in ("rtirl", "rlt"):  # the IRL runs planned with their learned weights
        run = out / "models" / f"set1-{method}"
        assert (run / "social_cost.json").is_file()
        result = table.loc[table["approach"] == f"{method}-rrtstar"].iloc[0]
        assert result["success"] == 1.0
    # the medirl run planned on its learned cost map, which is no path grid (no grid MSE)
    assert (out / "models" / "set1-medirl" / "best.safetensors").is_file()
    medirl = table.loc[table["approach"] == "medirl-rrtstar"].iloc[0]
    assert medirl["success"] == 1.0
    assert np.isnan(medirl["grid_mse"])
    assert set(table["test_set"]) == {"set1"}
    assert set(table["episode_id"]) == {TEST.removesuffix(".bag")}
    assert table.loc[table["approach"] == "fcn-rrtstar", "grid_mse"].notna().all()
    md = (out / "report" / "summary.md").read_text()
    assert "rrtstar-social (baseline)" in md
    train = next(s for s in first.steps if s.name == "train-set1")
    assert train.outputs["train_episodes"] + train.outputs["val_episodes"] == 3
    assert train.outputs["test_episodes"] == 1
    capsys.readouterr()

    t0 = time.perf_counter()
    second = reproduce_upo_real(options)
    assert second.ran == []
    assert second.skipped == first.ran
    assert time.perf_counter() - t0 < 10
    said = capsys.readouterr().out
    assert said.count("[done]") == len(first.ran)

    # A longer planning budget re-runs the plans and the report, not the training.
    more = reproduce_upo_real(UpoRealOptions(bags=(bags,), out=out, sets=("set1",),
                                             run=RunOptions(**{**QUICK.__dict__,
                                                               "iterations": 500})))
    assert more.ran == [*(f"plan-set1-{a.name}" for a in APPROACHES), "report"]


def test_reproduce_cli_quick_run(bags: Path, tmp_path: Path,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    code = main(["reproduce", "upo-real", "--bags", str(bags), "-o", str(out), "--sets", "1",
                 "--epochs", "1", "--batch-size", "2", "--iterations", "300",
                 "--irl-epochs", "1", "--irl-iterations", "1500", "--medirl-epochs", "1",
                 "--medirl-iterations", "400", "--workers", "1", "--no-progress"])
    assert code == 0
    stdout = capsys.readouterr().out
    assert f"hapdata reproduce: report: {out / 'report' / 'summary.md'}" in stdout
    assert "set1: FCN trained on" in stdout
    assert "set1: RTIRL learned on 2 (+1 validation): goal " in stdout
    assert "set1: medirl cost map learned on 2 (+1 validation): best epoch 1" in stdout
    # The real data's default: the FCN starts from the shipped synthetic pretraining.
    config = json.loads((out / "models" / "set1" / "config.json").read_text(encoding="utf-8"))
    assert config["config"]["init_from"] == "pretrained:synthetic-paper-10k-ladder"
    assert config["config"]["model"]["architecture"] == "ladder"  # the network it starts from
    assert config["config"]["optim"]["patience"] == 8
    # and keeps the epoch whose predictions plan closest to the validation demonstration,
    # planned as the test plans are (the run's iterations, bias, scale and α)
    assert config["config"]["selection"] == {"by": "mu", "iterations": 300, "bias": 0.7,
                                             "prediction_scale": "max", "alpha": 30.0,
                                             "robot_radius_m": 0.2, "seeds": 1, "smooth": 1}
    from hapdata.train.history import FCN_TABLE

    rows = FCN_TABLE.read(out / "models" / "set1" / "metrics.csv")
    assert [r["val_solved"] for r in rows] == [1]
    assert rows[0]["val_mu_m"] > 0
    # and the medirl cost network from the same pretraining's features
    medirl = json.loads((out / "models" / "set1-medirl" / "config.json").read_text(
        encoding="utf-8"))
    assert medirl["config"]["init_from"] == "pretrained:synthetic-paper-10k"
    assert main(["reproduce", "upo-real", "--bags", str(bags), "-o", str(out), "--sets", "4",
                 "--no-progress"]) == 1
    assert "--sets" in capsys.readouterr().err


def test_no_bags_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "empty").mkdir()
    code = main(["reproduce", "upo-real", "--bags", str(tmp_path / "empty"), "-o",
                 str(tmp_path / "o"), "--no-progress"])
    assert code == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("hapdata reproduce upo-real: error: ")
    assert len(err.splitlines()) == 1


@pytest.mark.shared_data
def test_reproduce_on_real_bags(shared_data: Path, tmp_path: Path) -> None:
    real = shared_data / "upo_real_trajs" / "bags"
    subset = tmp_path / "bags"
    subset.mkdir()
    for name in (*REAL_LEARNING, REAL_TEST):
        if not (real / name).is_file():
            pytest.skip(f"{name} is not in {real}")
        (subset / name).symlink_to(real / name)
    result = reproduce_upo_real(UpoRealOptions(bags=(subset,), out=tmp_path / "o",
                                               sets=("set1",), run=QUICK))
    table = pd.read_csv(result.report.parent / "metrics.csv")
    assert set(table["episode_id"]) == {REAL_TEST.removesuffix(".bag")}
    assert len(table) == len(APPROACHES)
    assert table["demo_path_length_m"].gt(1.0).all()


def test_a_broken_bag_is_reported_and_the_others_go_on(bags: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    mixed = tmp_path / "bags"
    mixed.mkdir()
    for f in bags.iterdir():
        (mixed / f.name).symlink_to(f)
    data = (bags / TEST).read_bytes()
    (mixed / "sc1-2017-08-15_16:25:17.bag").write_bytes(data[: len(data) // 3])  # truncated
    options = UpoRealOptions(bags=(mixed,), out=tmp_path / "o", sets=("set1",), run=QUICK)
    result = reproduce_upo_real(options)
    out = capsys.readouterr().out
    assert "failed: " in out
    assert "sc1-2017-08-15_16:25:17.bag" in out
    assert "[part] ingest" in out
    assert result.sets == ("set1",)
    assert (result.report).is_file()
    again = reproduce_upo_real(options)
    assert again.ran == ["ingest"]  # no marker for a batch with a failure: tried again


def test_the_published_model_is_an_approach_and_the_baseline(bags: Path,
                                                            tmp_path: Path) -> None:
    pytest.importorskip("h5py")
    import torch

    from hapdata.model.config import ModelConfig
    from hapdata.model.network import build_model
    from tests.model.keras_h5 import write_keras_h5

    torch.manual_seed(0)
    published = tmp_path / "published"
    published.mkdir()
    write_keras_h5(published / "real_set1.h5", build_model(ModelConfig(pool_origin=-1)))
    out = tmp_path / "repro"
    result = reproduce_upo_real(UpoRealOptions(bags=(bags,), out=out, sets=("set1",),
                                               min_learning=3, run=QUICK,
                                               published=published))
    assert "plan-set1-published-rrtstar" in result.ran
    table = pd.read_csv(out / "report" / "metrics.csv")
    assert set(table["approach"]) == {*(a.name for a in APPROACHES), "published-rrtstar"}
    # The published model's prediction is stored with its plans, as hapdata's is.
    assert table.loc[table["approach"] == "published-rrtstar", "grid_mse"].notna().all()
    assert "published-rrtstar (baseline)" in (out / "report" / "summary.md").read_text()
    paired = pd.read_csv(out / "report" / "paired.csv")
    assert set(paired["baseline"]) == {"published-rrtstar"}
    assert "fcn-rrtstar" in set(paired["approach"])
    # Both networks went through the same planner.
    plans = {a: json.loads((out / "results" / "set1" / a / "plan.json").read_text())
             for a in ("fcn-rrtstar", "published-rrtstar")}
    assert plans["fcn-rrtstar"]["config"] == plans["published-rrtstar"]["config"]


def test_published_must_be_a_folder(bags: Path, tmp_path: Path) -> None:
    not_a_folder = tmp_path / "real_set1.h5"
    not_a_folder.write_bytes(b"")
    with pytest.raises(ConfigError, match="--published must be a folder"):
        reproduce_upo_real(UpoRealOptions(bags=(bags,), out=tmp_path / "o", sets=("set1",),
                                          min_learning=3, run=QUICK, published=not_a_folder))


def test_selection_by_mu_is_part_of_the_training_steps_identity() -> None:
    # the paper's selection leaves the training parameters as they were (the finished steps
    # of earlier runs keep their digests); by μ, the validation plans' settings are in it
    paper = RunOptions(epochs=3, seed=1)
    assert not any(k.startswith("select") for k in paper.train_params())
    by_mu = RunOptions(epochs=3, seed=1, select_by="mu", prediction_scale="max", alpha=30.0)
    params = by_mu.train_params()
    assert params["select_by"] == "mu"
    assert params["select_plan"] == {"by": "mu", "iterations": 30000, "bias": 0.7,
                                     "prediction_scale": "max", "alpha": 30.0}
    fixed = RunOptions(epochs=3, seed=1, select_by="mu", iterations=5000, time_s=0.0)
    assert fixed.train_params()["select_plan"]["iterations"] == 5000
    with pytest.raises(ConfigError, match="select_by"):
        RunOptions(select_by="mse")
