"""Where a medirl run starts: a path predictor's features under a fresh (zero) cost head, or a
cost-map run's weights as they are; a network that differs in more than the head refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from hapdata.errors import ConfigError
from hapdata.manifest import claim_folder
from hapdata.model.checkpoint import save_checkpoint
from hapdata.model.config import COST_RANGE, ModelConfig
from hapdata.model.loading import load_weights
from hapdata.model.network import build_model
from hapdata.train.medirl.init import initial_cost_weights, last_conv

COST = ModelConfig(head="cost")


def test_a_path_predictor_gives_its_features_and_a_flat_cost_map() -> None:
    source = load_weights("pretrained:synthetic-paper")
    assert source.model_config.head == "relu"
    state = initial_cost_weights("pretrained:synthetic-paper", COST)
    out = last_conv(COST)
    assert out == "out"  # (MSFCN8's output convolution)
    for name, tensor in state.items():
        if name.startswith(f"{out}."):
            assert torch.count_nonzero(tensor) == 0, name
        else:
            torch.testing.assert_close(tensor, source.model_state[name])
    model = build_model(COST)
    model.load_state_dict(state)
    model.eval()
    grid = torch.rand(1, 1, 200, 200)
    with torch.inference_mode():
        cost = model.predict_tensor(grid)
    # flat: every cell 1 + COST_RANGE / 2 per metre, the plans start as length's
    torch.testing.assert_close(cost, torch.full_like(cost, 1.0 + COST_RANGE / 2))
    # and the features are the predictor's: the output layer's input is not what a fresh
    # network computes
    assert not torch.equal(state["coarse.0.weight"], build_model(COST).state_dict()[
        "coarse.0.weight"])


def test_a_cost_map_run_continues_as_it_is(tmp_path: Path) -> None:
    torch.manual_seed(4)
    model = build_model(COST)
    claim_folder(tmp_path, "medirl-run")
    save_checkpoint(tmp_path, "best", model=model, model_config=COST, epoch=3,
                    train_config={"objective": "medirl"}, optimizer=None, scaler_state=None,
                    progress={}, metrics={})
    state = initial_cost_weights(str(tmp_path), COST)
    for name, tensor in model.state_dict().items():
        np.testing.assert_array_equal(state[name].numpy(), tensor.numpy())


def test_another_network_is_refused_in_one_line() -> None:
    wider = ModelConfig(head="cost", coarse_width=32)
    with pytest.raises(ConfigError, match=r"^--init-from pretrained:synthetic-paper: its "
                                          r"network .* \(only the head may differ\)$"):
        initial_cost_weights("pretrained:synthetic-paper", wider)
