"""Training losses on the network's raw output, aware of its head.

``mse`` (the paper) compares the prediction with the 0/1 label; ``bce`` is binary
cross-entropy on the logits of a sigmoid head (numerically stable, autocast-safe); ``dice``
is one minus the soft Dice coefficient per grid, ``(2 sum(p y) + 1) / (sum p + sum y + 1)``,
averaged over the batch (the +1 keeps an empty label and an empty prediction at loss 0).
"""

from __future__ import annotations

from collections.abc import Callable

import torch
import torch.nn.functional as nnf

from hapdata.errors import ConfigError
from hapdata.model.network import MSFCN8

LossFn = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]

DICE_SMOOTH = 1.0


def dice_loss(prob: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """``1 - soft Dice`` per grid of ``(N, 1, H, W)`` probabilities, mean over the batch."""
    dims = tuple(range(1, prob.ndim))
    inter = (prob * target).sum(dims)
    total = prob.sum(dims) + target.sum(dims)
    return (1.0 - (2.0 * inter + DICE_SMOOTH) / (total + DICE_SMOOTH)).mean()


def loss_function(name: str, model: MSFCN8) -> LossFn:
    """``loss(raw_output, label)`` for ``hapdata train --loss NAME``, in float32."""
    if name == "mse":
        return lambda out, y: nnf.mse_loss(model.activate(out.float()), y)
    if model.config.head != "sigmoid":
        raise ConfigError(f"--loss {name} needs the sigmoid head, the model has "
                          f"{model.config.head!r}")
    if name == "bce":
        return lambda out, y: nnf.binary_cross_entropy_with_logits(out.float(), y)
    if name == "dice":
        return lambda out, y: dice_loss(torch.sigmoid(out.float()), y)
    raise ConfigError(f"--loss: unknown loss {name!r} (mse, bce, dice)")
