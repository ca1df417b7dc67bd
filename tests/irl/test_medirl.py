"""The planner in the loop (hapdata.irl.medirl) and a whole medirl run through it: the run
folder, exact resume, and ``plan --model`` on the learned cost map."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
import torch

from hapdata.executor import WorkerPool
from hapdata.irl.medirl import RRTStarVisitations, VisitTask, plan_visits
from hapdata.irl.planned_training import fit_medirl
from hapdata.mcapio import read_episode, read_result
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.config import ModelConfig
from hapdata.model.loading import load_model, load_weights
from hapdata.raster import clip_path_to_window, rasterize_path
from hapdata.train import MedirlConfig, TrainConfig
from hapdata.train.history import HISTORY_FILE, MEDIRL_TABLE
from tests.irl.conftest import SPLIT


def medirl_config(dataset: Path, run_dir: Path, **fields: object) -> TrainConfig:
    base: dict[str, object] = {"epochs": 2, "batch_size": 4, "seed": 3, "device": "cpu",
                               "precision": "fp32"}
    base["model"] = ModelConfig(head="cost")
    return TrainConfig.build(dataset_dir=str(dataset), split=SPLIT, run_dir=str(run_dir),
                       objective="medirl",
                       medirl=MedirlConfig(repetitions=2, iterations=2000,
                                           val_iterations=2000),
                       **{**base, **fields})  # type: ignore[arg-type]


def _files(dataset: Path) -> list[Path]:
    return sorted(dataset.glob("*.mcap"))


def test_visitation_is_the_label_raster_of_the_plan(dataset: Path) -> None:
    f = _files(dataset)[0]
    episode = read_episode(f, frames=False)
    cost = np.ones(episode.grid.shape, np.float32)
    visits = plan_visits(VisitTask(str(f), cost, (1, 2), 3000, 0.2, measure=True))
    assert visits.solved == 2
    assert np.isfinite(visits.mu_m)
    assert set(np.unique(visits.visitation)) <= {0.0, 0.5, 1.0}
    # the demonstration rasterised by the same rule is the episode's own label
    demo = clip_path_to_window(episode.path.xy_m, episode.grid)  # type: ignore[union-attr]
    drawn = rasterize_path(demo, episode.grid, episode.style)
    np.testing.assert_array_equal(drawn > 127, episode.label_grid > 127)


def test_a_cheap_corridor_draws_the_plans_into_it(dataset: Path) -> None:
    f = _files(dataset)[1]
    episode = read_episode(f, frames=False)
    label = (episode.label_grid > 127).astype(np.float32)
    cost = np.where(label > 0, 1.0, 11.0).astype(np.float32)
    flat = plan_visits(VisitTask(str(f), np.ones_like(cost), (5,), 5000, 0.2, measure=True))
    corridor = plan_visits(VisitTask(str(f), cost, (5,), 5000, 0.2, measure=True, bias=0.5))
    assert corridor.mu_m < flat.mu_m
    assert float((corridor.visitation * label).sum()) > 0.5 * float(corridor.visitation.sum())


def _descend_free_map(f: Path, steps: int, sign: float) -> tuple[float, float]:
    """μ on a flat map and after ``steps`` of gradient descent of the trainer's surrogate on a
    free cost map (no network) of episode ``f``; ``sign`` -1 ascends instead."""
    import torch

    from hapdata.train.medirl.trainer import surrogate_loss

    episode = read_episode(f, frames=False)
    demo = torch.from_numpy((episode.label_grid > 127).astype(np.float32))[None]
    cost = np.full(episode.grid.shape, 6.0, np.float32)
    flat = plan_visits(VisitTask(str(f), cost, (1, 2), 5000, 0.2, measure=True, bias=0.5))
    for k in range(steps):
        visits = plan_visits(VisitTask(str(f), cost, (10 + 2 * k, 11 + 2 * k), 5000, 0.2,
                                       bias=0.5))
        c = torch.from_numpy(cost)[None].requires_grad_()
        surrogate_loss(c, demo, torch.from_numpy(visits.visitation)[None],
                       torch.tensor([visits.solved])).backward()  # type: ignore[no-untyped-call]
        assert c.grad is not None
        # a step of about one cost unit on the cells where the two visitations differ
        step = float(demo.sum()) * c.grad[0].numpy()
        cost = np.clip(cost - sign * step, 1.0, 11.0).astype(np.float32)
    final = plan_visits(VisitTask(str(f), cost, (1, 2), 5000, 0.2, measure=True, bias=0.5))
    return flat.mu_m, final.mu_m


def test_the_surrogate_gradient_through_the_planner_recovers_a_demonstration(
        dataset: Path) -> None:
    # The loop without the network: descending the surrogate on a free cost map (cheaper where
    # the demonstration went, dearer where the plans went) brings the plans onto the
    # demonstration; ascending it drives them away. (Measured on these scenes: μ 0.19 / 0.14 m
    # flat, 0.073 / 0.065 m after 15 steps, 0.23 m ascending; on the medirl check's scenes
    # 0.22-0.49 m flat, under 0.06 m after 25 steps: the planner in the loop and the gradient
    # are sound, and what the check misses is the network's generalisation, docs/medirl.md.)
    for f in _files(dataset)[:2]:
        flat, learned = _descend_free_map(f, 15, 1.0)
        assert learned < 0.6 * flat, (f.name, flat, learned)
    flat, wrong = _descend_free_map(_files(dataset)[0], 15, -1.0)
    assert wrong > flat


def test_run_folder_resume_and_plan_on_the_cost_map(dataset: Path, tmp_path: Path) -> None:
    full = fit_medirl(medirl_config(dataset, tmp_path / "full"), workers=1, progress="never")
    assert full.epochs_done == 2
    run = tmp_path / "full"
    for name in ("config.json", "best.json", "best.safetensors", "last.json",
                 "last.safetensors", HISTORY_FILE, "history.png"):
        assert (run / name).is_file(), name
    rows = MEDIRL_TABLE.read(run / HISTORY_FILE)
    assert [r["epoch"] for r in rows] == [1, 2]
    assert all(r["train_solved"] > 0 and np.isfinite(r["val_loss"]) for r in rows)

    # stopped after one epoch and resumed: the weights of the uninterrupted run
    part = tmp_path / "part"
    fit_medirl(medirl_config(dataset, part, epochs=1), workers=1, progress="never")
    fit_medirl(medirl_config(dataset, part), resume=True, workers=1, progress="never")
    a = load_checkpoint(run, "last").model_state
    b = load_checkpoint(part, "last").model_state
    assert all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)

    # hapdata plan --model RUN: the learned cost map is the cost, recorded as the prediction
    from hapdata.plan.batch import make_options, plan_episodes

    f = _files(dataset)[-1]
    for bias in (0.0, 0.5):
        options = make_options(tmp_path / f"plan{bias}", model=run, iterations=2000,
                               bias=bias)
        assert options.cost_map
        assert options.config.cost == "social"
        report = plan_episodes([f], options, workers=1, progress="never")
        assert report.ok
        result = read_result(report.done[0].result_file)
        assert result.stats.success
        assert result.metadata.params["cost_map"] is True
        episode = read_episode(f, frames=False)
        expected = load_model(run).predict(episode.input_grid).values
        assert result.prediction is not None
        np.testing.assert_array_equal(result.prediction.values, expected)
        # inspect names the plan by its cost map (its prediction view is the cost map)
        from hapdata.inspect.sources import find_sources

        names = [r.name for r in find_sources([report.done[0].result_file]).results]
        assert names == ["rrtstar_costmap" + ("_bias50" if bias else "")]
    assert make_options(tmp_path / "p", model=run, iterations=10).config.bias == 0.5


def test_two_workers_learn_what_one_does(dataset: Path, tmp_path: Path) -> None:
    one = medirl_config(dataset, tmp_path / "one", epochs=1)
    fit_medirl(one, workers=1, progress="never")
    two = dataclasses.replace(one, run_dir=str(tmp_path / "two"))
    fit_medirl(two, workers=2, progress="never")
    a = load_checkpoint(tmp_path / "one", "last").model_state
    b = load_checkpoint(tmp_path / "two", "last").model_state
    assert all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)


def test_the_planner_refuses_a_missing_file(tmp_path: Path) -> None:
    from hapdata.errors import HapdataError

    with WorkerPool(1) as pool, pytest.raises(HapdataError, match="could not be planned"):
        RRTStarVisitations(pool, 0.2).visitations(
            [str(tmp_path / "nope.mcap")], np.ones((1, 200, 200), np.float32), [[1]], 100,
            measure=False)


def test_bad_medirl_options_are_one_line(dataset: Path, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    from hapdata.cli.main import main

    base = ["train", str(dataset), "--split", SPLIT, "-o", str(tmp_path / "r"),
            "--objective", "medirl", "--no-progress"]
    assert main([*base, "--head", "relu"]) == 2  # options that do not go together
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["hapdata train: error: --objective: 'medirl' with model.head = 'relu': the "
                   "medirl objective learns a cost map with a cost head (cost or logcost), and "
                   "only it"]
    with pytest.raises(SystemExit):  # (argparse's own refusal of a choice)
        main([*base, "--mass", "half"])
    assert "--mass: invalid choice: 'half'" in capsys.readouterr().err
    assert main([*base, "--plans", "0"]) == 2
    assert capsys.readouterr().err.strip() == ("hapdata train: error: --plans: expected an "
                                               "integer ≥ 1, got 0")
    assert not (tmp_path / "r").exists()  # refused before the run folder is made


def test_train_cli_starts_from_a_path_predictor(dataset: Path, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    from hapdata.cli.main import main
    from hapdata.train import load_config

    run = tmp_path / "from-fcn"
    monkeypatch.chdir(dataset.parent)  # the dataset given relative to the working folder
    assert main(["train", dataset.name, "--split", SPLIT, "-o", str(run), "--objective",
                 "medirl", "--init-from", "pretrained:synthetic-paper", "--epochs", "1",
                 "--batch-size", "4", "--plans", "1", "--plan-iterations", "1000",
                 "--val-iterations", "1000", "--no-progress"]) == 0
    config = load_config(run)
    assert (config.model.head, config.init_from, config.runtime.device) == (
        "cost", "pretrained:synthetic-paper", "cpu")
    assert config.medirl.repetitions == 1
    # one epoch from the predictor's features: the cost map is no longer flat, and its
    # first layers still carry the predictor's features (a step of Adam moves them a little)
    learned = load_checkpoint(run, "last").model_state
    source = load_weights("pretrained:synthetic-paper").model_state
    assert torch.count_nonzero(learned["out.weight"]) > 0
    w, w0 = learned["coarse.0.weight"], source["coarse.0.weight"]
    assert float((w - w0).abs().max()) < 0.1 * float(w0.abs().max())


class _DemonstrationPlanner:
    """Plans that are the demonstration itself (each episode's label raster, in the episode's
    frame), recording the cost maps it is given: the maximum-entropy gradient is then zero in
    whatever frame the network saw the scene."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, npt.NDArray[np.float32]]] = []

    def visitations(self, files: Sequence[str], costs: npt.NDArray[np.float32],
                    seeds: Sequence[Sequence[int]], iterations: int, *, measure: bool,
                    bias: float = 0.0) -> tuple[npt.NDArray[np.float32],
                                                npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        from hapdata.raster.encoding import encode_label

        labels: npt.NDArray[np.float32] = np.stack(
            [encode_label(read_episode(f, frames=False).label_grid)[0] for f in files])
        self.calls.extend(zip(files, costs.copy(), strict=True))
        n = len(files)
        return labels, np.ones(n, np.int64), np.zeros(n)

    def demonstrations(self, files: Sequence[str]) -> None:
        return None  # the labels


def test_augmented_medirl_turns_the_map_back_for_the_planner_and_the_plans_forward(
        dataset: Path, tmp_path: Path) -> None:
    from hapdata.model.encoding import GridEncoder
    from hapdata.model.network import build_model
    from hapdata.train.data import augment
    from hapdata.train.medirl.trainer import train_medirl

    config = medirl_config(dataset, tmp_path / "aug", epochs=1, augment="dihedral",
                           model=ModelConfig(head="cost", dropout=0.0))
    planner = _DemonstrationPlanner()
    train_medirl(config, planner, progress="never")
    torch.manual_seed(config.optim.seed)
    start = build_model(config.model).eval()
    # the plans were the demonstration in every frame: a zero gradient, the weights unmoved
    end = load_checkpoint(tmp_path / "aug", "last").model_state
    assert all(torch.equal(v, end[k]) for k, v in start.state_dict().items())
    # every map the planner got is the network's map of a turned scene, turned back
    encoder = GridEncoder("five")
    turned = 0
    for f, cost in planner.calls:
        grid = read_episode(f, frames=False).input_grid
        with torch.inference_mode():
            maps = [augment.inverse(start.predict_tensor(encoder.inputs(torch.from_numpy(
                augment.transform(grid, k).copy())[None]))[0, 0].numpy(), k)
                for k in range(8)]
        matches = [k for k, m in enumerate(maps) if np.allclose(m, cost, atol=1e-5)]
        assert matches, f
        turned += 0 not in matches
    assert turned > 0  # (validation plans and identity draws match code 0)
