"""The model-kind reproductions of issue 28, as a user runs them: every run and model says
what it is (its folder's manifest), commands refuse folders of another kind with one line,
and ensembles keep to one kind (tests that failed before the model layer)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from hapdata.cli.main import main
from hapdata.manifest import read_manifest
from hapdata.mcapio import read_result
from hapdata.model.reference import resolve_model
from hapdata.plan.batch import make_options, plan_episodes
from tests.irl.conftest import SPLIT
from tests.irl.test_medirl import medirl_config

TRAIN = ["--epochs", "1", "--batch-size", "4", "--device", "cpu", "--precision", "fp32",
         "--test-split-part", "-", "--no-progress"]
IRL = ["--epochs", "1", "--batch-size", "4", "--repetitions", "1", "--iterations", "1500",
       "--workers", "1", "--no-progress"]


def _refusal(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    assert len(err.splitlines()) == 1, err
    return err


def test_a_train_run_and_an_irl_run_never_share_a_folder(
        dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``train -o R`` then ``irl fit -o R`` used to overwrite R's config.json (train --resume
    then failed, plan --model R planned on the IRL cost without saying so); the reverse
    order broke ``irl fit --resume``."""
    run = tmp_path / "R"
    assert main(["train", str(dataset), "--split", SPLIT, "-o", str(run), *TRAIN]) == 0
    before = (run / "config.json").read_bytes()
    assert main(["irl", "fit", str(dataset), "--split", SPLIT, "-o", str(run), *IRL]) != 0
    err = _refusal(capsys)
    assert "an FCN training run (hapdata train)" in err
    assert "an IRL run (hapdata irl fit)" in err
    assert (run / "config.json").read_bytes() == before
    assert resolve_model(run).kind == "path-prediction"
    assert main(["train", str(dataset), "--split", SPLIT, "-o", str(run), "--resume",
                 *TRAIN[:-1], "--epochs", "2"]) == 0

    learned = tmp_path / "Q"
    assert main(["irl", "fit", str(dataset), "--split", SPLIT, "-o", str(learned), *IRL]) == 0
    capsys.readouterr()
    assert main(["train", str(dataset), "--split", SPLIT, "-o", str(learned), *TRAIN]) != 0
    err = _refusal(capsys)
    assert "is an IRL run (hapdata irl fit)" in err
    assert resolve_model(learned).kind == "social-cost"
    assert main(["irl", "fit", str(dataset), "--split", SPLIT, "-o", str(learned), "--resume",
                 *IRL]) == 0


def test_an_unfinished_run_says_what_it_is(dataset: Path, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """An IRL run without its social cost (or a train run before its first epoch) given as a
    model used to fail with "best.json: no such checkpoint file"."""
    from hapdata.manifest import claim_folder

    claim_folder(tmp_path / "irl", "irl-run")
    claim_folder(tmp_path / "fcn", "fcn-run")
    episode = sorted(dataset.glob("*.mcap"))[0]
    for folder, words in (("irl", "an IRL run that has not finished"),
                          ("fcn", "that has not finished an epoch yet")):
        assert main(["plan", str(episode), "-o", str(tmp_path / f"out-{folder}"), "--model",
                     str(tmp_path / folder), "--iterations", "100", "--no-progress"]) != 0
        assert words in _refusal(capsys)
        assert not (tmp_path / f"out-{folder}").exists()  # nothing written before the refusal


@pytest.fixture(scope="module")
def medirl_runs(dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two one-epoch medirl runs (cost maps) of two seeds."""
    from hapdata.irl.planned_training import fit_medirl

    root = tmp_path_factory.mktemp("medirl")
    runs = []
    for seed in (1, 2):
        run = root / f"me{seed}"
        fit_medirl(medirl_config(dataset, run, epochs=1, seed=seed), workers=1,
                   progress="never")
        runs.append(run)
    return runs


def test_an_ensemble_of_cost_maps_plans_as_a_cost_map(
        dataset: Path, medirl_runs: list[Path], tmp_path: Path) -> None:
    """It used to plan as a path prediction (cost "prediction", bias 0.7, cost_map false)."""
    out = tmp_path / "E"
    assert main(["ensemble", *map(str, medirl_runs), "-o", str(out)]) == 0
    manifest = read_manifest(out)
    assert manifest is not None
    assert manifest.fields["members_kind"] == "cost-map"
    ref = resolve_model(out)
    assert (ref.kind, ref.source, ref.sampling_bias) == ("cost-map", "ensemble", 0.5)
    options = make_options(tmp_path / "plans", model=out, iterations=800)
    assert options.cost_map
    assert (options.config.cost, options.config.bias) == ("social", 0.5)
    test = sorted(dataset.glob("*.mcap"))[-1:]
    report = plan_episodes(list[str | os.PathLike[str]](test), options, workers=1,
                           progress="never")
    assert report.ok
    record = json.loads((tmp_path / "plans" / "plan.json").read_text(encoding="utf-8"))
    assert (record["config"]["cost"], record["cost_map"]) == ("social", True)
    assert record["model_ref"]["kind"] == "cost-map"
    result = read_result(tmp_path / "plans" / test[0].name)
    assert result.metadata.params["cost_map"] is True


def test_an_ensemble_of_two_kinds_is_refused(medirl_runs: list[Path], tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """An FCN and a medirl run used to be averaged, a probability with a cost, silently."""
    assert main(["ensemble", "pretrained:synthetic-paper", str(medirl_runs[0]), "-o",
                 str(tmp_path / "mixed")]) != 0
    err = _refusal(capsys)
    assert "members are of one kind" in err
    assert "an FCN path prediction" in err
    assert "a learned cost map (medirl)" in err
    assert not (tmp_path / "mixed").exists()


def test_both_learned_signals_in_one_planner(dataset: Path, medirl_runs: list[Path],
                                             tmp_path: Path) -> None:
    """``plan --model FCN --cost-model MEDIRL``: the FCN's prediction is the sampling density
    (bias 0.7) and the result's prediction, the medirl run's cost map the cost: the planned
    path's cost is its line integral over that map."""
    import numpy as np

    from hapdata.mcapio import read_episode
    from hapdata.model.loading import load_predictor
    from hapdata.plan.batch import cost_map_problem_inputs
    from hapdata.plan.cost import path_cost

    out = tmp_path / "both"
    assert main(["plan", str(sorted(dataset.glob("*.mcap"))[-1]), "-o", str(out), "--model",
                 "pretrained:synthetic-paper", "--cost-model", str(medirl_runs[0]),
                 "--iterations", "1500", "--workers", "1", "--no-progress"]) == 0
    record = json.loads((out / "plan.json").read_text(encoding="utf-8"))
    assert (record["config"]["cost"], record["config"]["bias"]) == ("social", 0.7)
    assert record["cost_model_ref"]["kind"] == "cost-map"
    episode_file = sorted(dataset.glob("*.mcap"))[-1]
    result = read_result(out / episode_file.name)
    assert result.metadata.params["cost_model"].endswith("me1")
    episode = read_episode(episode_file, frames=False)
    fcn = load_predictor("pretrained:synthetic-paper").predict(episode.input_grid,
                                                               episode.grid)
    assert result.prediction is not None
    np.testing.assert_allclose(result.prediction.values, fcn.values, atol=1e-6)
    cost_map = load_predictor(medirl_runs[0]).predict(episode.input_grid, episode.grid)
    _, grid = cost_map_problem_inputs(cost_map, 0.0)
    assert result.path is not None
    assert result.stats.final_cost == pytest.approx(
        path_cost(result.path.xy_m, grid, episode.grid), rel=1e-6)
    with pytest.raises(Exception, match="needs a path-predicting --model"):
        make_options(tmp_path / "x", model=medirl_runs[1], cost_model=medirl_runs[0])
