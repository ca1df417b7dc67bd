"""Where a medirl run's weights start from: ``hapdata train --objective medirl --init-from``.

From another medirl run with the same head: its weights as they are (fine-tuning a cost map,
e.g. one learned on synthetic scenes, on other demonstrations). From a run with another head
(the FCN, ``relu`` or ``sigmoid``, e.g. ``pretrained:synthetic-paper``, or a cost map of the
other cost head): every layer but the last, which starts at zero, so the cost map starts
flat (``1 + COST_RANGE / 2`` per metre everywhere for ``cost``, 1 for ``logcost``: the
plans length's) on the predictor's features: what the network learned
about obstacles, people and the goal transfers, the cost is learned from the demonstrations.
(Negating the predictor's last layer instead, a cost cheap where it predicts the path, was
measured on set1's validation bags: μ 0.43-0.76 m depending on its scale, against 0.39 for the
same network as a prediction: its output below the ReLU was never trained and comes out as
noise across the map, docs/medirl.md.)
"""

from __future__ import annotations

import dataclasses

import torch

from hapdata.errors import ConfigError
from hapdata.model.architecture import Conv
from hapdata.model.config import ModelConfig
from hapdata.model.loading import load_weights
from hapdata.model.network import build_model
from hapdata.model.reference import resolve_model


def last_conv(config: ModelConfig) -> str:
    """The module name of the network's output convolution."""
    convs = [layer.module for layer in build_model(config).layers if isinstance(layer, Conv)]
    return convs[-1]


def initial_cost_weights(init_from: str, model: ModelConfig) -> dict[str, torch.Tensor]:
    """The starting weights of a medirl network ``model`` (the ``cost`` head) from the best
    checkpoint of ``init_from`` (module docstring); ``ConfigError`` when its network differs
    in more than the head and the dropout rate."""
    ckpt = load_weights(resolve_model(init_from, kinds=("path-prediction", "cost-map"),
                                      what="--init-from"))
    theirs = ckpt.model_config
    if dataclasses.replace(theirs, head=model.head, dropout=model.dropout) != model:
        raise ConfigError(f"--init-from {init_from}: its network "
                          f"{dataclasses.asdict(theirs)} is not this run's "
                          f"{dataclasses.asdict(model)} (only the head may differ)")
    state = dict(ckpt.model_state)
    if theirs.head != model.head:
        out = last_conv(model)
        for name in (f"{out}.weight", f"{out}.bias"):
            state[name] = torch.zeros_like(state[name])
    return state
