"""The medirl objective's torch side: the surrogate's gradient is the maximum-entropy one,
the cost head's map is bounded, the config refuses a head that is not a cost."""

from __future__ import annotations

import itertools
import math

import pytest
import torch

from hapdata.errors import ConfigError
from hapdata.model.config import COST_RANGE, LOG_COST_RANGE, ModelConfig
from hapdata.model.network import build_model
from hapdata.train import MedirlConfig, TrainConfig
from hapdata.train.config import Mass
from hapdata.train.medirl.trainer import (
    epoch_lr,
    make_optimizer,
    plan_seed,
    surrogate_loss,
    validation_seed,
)


def test_surrogate_gradient_is_demo_minus_planned_visitation() -> None:
    gen = torch.Generator().manual_seed(0)
    cost = (1.0 + torch.rand(3, 8, 8, generator=gen)).requires_grad_(True)
    demo = (torch.rand(3, 8, 8, generator=gen) > 0.7).float()
    visits = torch.rand(3, 8, 8, generator=gen)
    solved = torch.tensor([2, 0, 1])
    surrogate_loss(cost, demo, visits, solved).backward()  # type: ignore[no-untyped-call]
    assert cost.grad is not None
    for i in (0, 2):  # solved samples: (v_demo / |v_demo| - v_plan / |v_plan|) / B
        expected = (demo[i] / demo[i].sum() - visits[i] / visits[i].sum()) / 3
        torch.testing.assert_close(cost.grad[i], expected)
    assert torch.count_nonzero(cost.grad[1]) == 0  # no plan reached the goal: no gradient


def test_surrogate_is_zero_when_the_plans_follow_the_demonstration() -> None:
    demo = torch.zeros(1, 6, 6)
    demo[0, 2, :] = 1.0
    cost = torch.full((1, 6, 6), 2.0)
    assert float(surrogate_loss(cost, demo, demo.clone(), torch.tensor([1]))) == 0.0
    # a uniform cost map gets no push up or down, however long the plans are
    short = torch.zeros(1, 6, 6)
    short[0, 4, :3] = 1.0
    flat = torch.full((1, 6, 6), 3.0, requires_grad=True)
    surrogate_loss(flat, demo, short, torch.tensor([1])).backward()  # type: ignore[no-untyped-call]
    assert flat.grad is not None
    assert abs(float(flat.grad.sum())) < 1e-6


def test_raw_mass_gradient_cancels_on_the_cells_every_path_crosses() -> None:
    demo = torch.zeros(1, 6, 6)
    demo[0, 0, :] = 1.0  # the start row, then a long way round
    demo[0, 1:, 5] = 1.0
    short = torch.zeros(1, 6, 6)
    short[0, 0, :] = 1.0  # the same start row, then straight down at once
    short[0, 1:3, 0] = 1.0
    cases: tuple[tuple[Mass, bool], ...] = (("unit", True), ("raw", False))
    for mass, start_push in cases:
        cost = torch.full((1, 6, 6), 2.0, requires_grad=True)
        loss = surrogate_loss(cost, demo, short, torch.tensor([1]), mass)
        loss.backward()  # type: ignore[no-untyped-call]
        assert cost.grad is not None
        start = cost.grad[0, 0, 1:5]
        # unit masses: the shorter plan's cells weigh more, so the shared start is pushed
        # up (a negative gradient); raw visitations: no push where both paths go
        assert bool((start < 0).all()) is start_push
        assert bool((start == 0).all()) is not start_push
        if mass == "raw":  # where only the demonstration went: cheaper, one unit a cell
            torch.testing.assert_close(cost.grad[0, 1:, 5], torch.ones(5))
        assert bool((cost.grad[0, 1:3, 0] < 0).all())  # where only the plan went: dearer


def test_cost_head_is_bounded_and_positive() -> None:
    torch.manual_seed(0)
    model = build_model(ModelConfig(head="cost"))
    x = torch.rand(2, 1, 48, 48)
    model.eval()
    with torch.inference_mode():
        c = model.predict_tensor(x)
    assert float(c.min()) >= 1.0
    assert float(c.max()) <= 1.0 + COST_RANGE
    assert float(c.max()) > float(c.min())  # (not saturated at the start)


def test_logcost_head_is_bounded_in_log_space_and_centred() -> None:
    torch.manual_seed(0)
    model = build_model(ModelConfig(head="logcost"))
    big = torch.linspace(-40.0, 40.0, 64).reshape(1, 1, 8, 8)
    c = model.activate(big)
    # (the bound, e^±3, holds however far the logits go; a map's typical cell costs 1)
    assert float(c.min()) > math.exp(-LOG_COST_RANGE) * 0.999
    assert float(c.max()) < math.exp(LOG_COST_RANGE) * 1.001
    assert float(c.max()) / float(c.min()) > 300
    torch.testing.assert_close(model.activate(torch.full((1, 1, 4, 4), 7.0)),
                               torch.ones(1, 1, 4, 4))
    # symmetric in log space: a logit as far above the map's mean as another is below gives
    # a cost as many times dearer as the other is cheaper
    pair = model.activate(torch.tensor([[[[2.0, -2.0]]]]))
    torch.testing.assert_close(pair[0, 0, 0, 0] * pair[0, 0, 0, 1], torch.tensor(1.0))


def test_objective_and_head_go_together(tmp_path: object) -> None:
    with pytest.raises(ConfigError, match="objective"):
        TrainConfig.build(dataset_dir="d", split="s", run_dir="r", objective="medirl")
    with pytest.raises(ConfigError, match="objective"):
        TrainConfig.build(dataset_dir="d", split="s", run_dir="r", model=ModelConfig(head="cost"))
    with pytest.raises(ConfigError, match="objective"):
        TrainConfig.build(dataset_dir="d", split="s", run_dir="r",
                          model=ModelConfig(head="logcost"))
    for head in ("cost", "logcost"):
        config = TrainConfig.build(dataset_dir="d", split="s", run_dir="r", objective="medirl",
                             model=ModelConfig(head=head))
        assert TrainConfig.from_dict(config.to_dict()) == config


def test_learning_rate_follows_a_half_cosine_to_its_final_share() -> None:
    config = TrainConfig.build(dataset_dir="d", split="s", run_dir="r", objective="medirl",
                         model=ModelConfig(head="cost"), lr=1e-3, epochs=5,
                         medirl=MedirlConfig(lr_final=0.1))
    rates = [epoch_lr(config.optim, config.medirl, e) for e in range(5)]
    assert rates[0] == pytest.approx(1e-3)
    assert rates[-1] == pytest.approx(1e-4)
    assert rates[2] == pytest.approx(5.5e-4)  # halfway down the cosine
    assert all(a > b for a, b in itertools.pairwise(rates))
    constant = TrainConfig.build(dataset_dir="d", split="s", run_dir="r", objective="medirl",
                           model=ModelConfig(head="cost"), lr=1e-3, epochs=5)
    assert {epoch_lr(constant.optim, constant.medirl, e) for e in range(5)} == {1e-3}
    with pytest.raises(ConfigError, match="lr_final"):
        MedirlConfig(lr_final=0.0)


def test_weight_decay_switches_to_adamw() -> None:
    model = build_model(ModelConfig(head="cost"))
    base = TrainConfig.build(dataset_dir="d", split="s", run_dir="r", objective="medirl",
                             model=ModelConfig(head="cost"), lr=1e-3)
    plain = make_optimizer(model, base.optim, base.medirl)
    assert type(plain) is torch.optim.Adam
    decayed = make_optimizer(model, base.optim, MedirlConfig(weight_decay=1e-2))
    assert type(decayed) is torch.optim.AdamW
    assert decayed.param_groups[0]["weight_decay"] == 1e-2
    with pytest.raises(ConfigError, match="weight_decay"):
        MedirlConfig(weight_decay=-1.0)


def test_plan_seeds_differ_by_epoch_episode_and_repetition() -> None:
    seeds = {plan_seed(0, e, i, k) for e in range(2) for i in ("a", "b") for k in range(2)}
    assert len(seeds) == 8
    assert validation_seed(0, "a") == validation_seed(0, "a") != validation_seed(1, "a")
