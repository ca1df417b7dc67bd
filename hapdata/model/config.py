"""The network's configuration: which MSFCN8 variant, and what its output means.

:class:`ModelConfig` fixes the network (the paper's MSFCN8 by default, hapdata's variants by
field) and round-trips through ``to_dict`` / ``from_dict`` exactly, checked by its field
annotations (:mod:`hapdata.config`). The head says what the output is: a path prediction
(``relu``, ``sigmoid``) or a cost map (``cost``, ``logcost``, the medirl objective's), with
the constants that bound a cost map. Torch-free: the model reference reads it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal, get_args

from hapdata.config import (
    Checked,
    PositiveInt,
    in_range,
    one_of,
)

Head = Literal["relu", "sigmoid", "cost", "logcost"]
Architecture = Literal["msfcn8", "ladder"]
ARCHITECTURES: tuple[str, ...] = get_args(Architecture)
COST_HEADS = ("cost", "logcost")
"""The heads whose output is a cost map (the medirl objective's, and only its)."""
HEADS: tuple[str, ...] = get_args(Head)
POOL_ORIGINS = (0, -1)

MODEL_DOWNSAMPLE = 8
"""Three 2x2 poolings: grid sides must be multiples of 8 (the paper's 200 is)."""

COST_RANGE = 10.0
"""The cost head's map is ``1 + COST_RANGE · sigmoid(z − mean z)`` per metre, in (1, 11) (the
logits centred per map: measured without, on set2 every cell drifted to 11 within 6 epochs
and the gradient died in the sigmoid's flat end, docs/medirl.md): a floor of 1
keeps every metre priced (RRT*'s rewiring needs positive edge costs, and of two ways along
cheap cells the shorter wins), and the bound keeps the maximum-entropy gradient from driving
the contrast without limit where the planner cannot follow the demonstration (measured with
an unbounded, mean-normalised softplus head on set1: validation μ 0.40 m after 6 epochs,
1.1 m after 16, docs/medirl.md)."""

LOG_COST_RANGE = 3.0
"""The ``logcost`` head's map is ``exp(R tanh((z − mean z) / R))`` per metre with ``R =
LOG_COST_RANGE``: the mean cell costs 1, every cell lies in (e^-R, e^R) ≈ (0.05, 20). Bounded
as the ``cost`` head is, but symmetric in log space: a cell may be as many times dearer than
the map's typical cell as another is cheaper. Measured on the check's true cost
(docs/medirl.md): its free cells span a factor of 30-50 and most of them lie near its cheap
end, which ``1 + 10 sigmoid(·)`` with its mean cell at 6 reaches only by saturating."""


@dataclass(frozen=True)
class ModelConfig(Checked):
    """The network. Defaults are the authors' MSFCN8 (108,161 parameters)."""

    in_channels: PositiveInt = 1
    """Input channels: 1 for the five/six-category encodings, more for multi-channel."""
    coarse_width: PositiveInt = 16
    """Filters of every coarse-branch conv (paper 16; a wider variant uses more)."""
    fine_width: PositiveInt = 32
    """Filters of the two fine-branch 3x3 convs (paper 32)."""
    dropout: Annotated[float, in_range(0, 1, high_open=True)] = 0.1
    """Dropout after every conv but the last (paper 0.1); identity in eval mode."""
    head: Head = "relu"
    """Activation of the last 1x1 conv: ``relu`` (paper, with MSE), ``sigmoid`` (BCE/Dice;
    the network outputs logits and the sigmoid is applied at prediction time) or ``cost``
    (a cost map, ``objective='medirl'``: logits ``z``, and ``1 + 10 sigmoid(z − mean z)``
    per metre at prediction time, :mod:`hapdata.train.medirl`) or ``logcost`` (a cost map
    bounded in log space, ``exp(3 tanh((z − mean z) / 3))`` per metre: the mean cell 1, every
    cell in (e^-3, e^3), docs/medirl.md)."""
    pool_origin: Annotated[int, one_of(POOL_ORIGINS)] = 0
    """Where the 2x2/stride-2 max-pool windows start: 0 (PyTorch/TensorFlow: window i covers
    cells 2i, 2i+1) or -1 (Keras-Theano 'same' pooling: cells 2i-1, 2i; use it to run weights
    trained with Keras on Theano, such as the authors' published models)."""
    architecture: Architecture = "msfcn8"
    """The layer schedule (:func:`~hapdata.model.architecture.msfcn8_layers`): ``msfcn8``,
    the paper's (the coarse branch upsampled x8 in one step), or ``ladder``, the same
    branches with the coarse one climbing back in three x2 steps, each 1/4 and 1/2 step a 3x3
    conv on the upsampled features and the coarse branch's own features of that scale (U-Net
    skips; 117,409 parameters at the paper's widths, 9,248 more, docs/training.md)."""

