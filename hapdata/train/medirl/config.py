"""The settings of the deep maximum-entropy IRL objective (``hapdata train --objective medirl``).

:class:`MedirlConfig` is a field of :class:`~hapdata.train.config.TrainConfig` (``medirl``),
saved with the run; it only matters when the run's ``objective`` is ``medirl``. What each
setting does, and why the defaults are what they are: docs/medirl.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal

from hapdata.config import (
    Fraction,
    NonNegative,
    Positive,
    PositiveInt,
    check_fields,
    from_mapping,
    in_range,
    to_mapping,
)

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

Mass = Literal["unit", "raw"]
"""How the visitations are scaled in the gradient (:attr:`MedirlConfig.mass`)."""

Visitations = Literal["rrtstar", "exact"]
"""How the expected visitation of the gradient is estimated (:attr:`MedirlConfig.visitations`)."""


@dataclass(frozen=True)
class MedirlConfig:
    """How the planner in the loop plans (the network is ``TrainConfig.model``, with the
    ``cost`` head)."""

    repetitions: PositiveInt = 2
    """RRT* paths planned per sample and step on the current cost map (``K``; RRT_MEDIRL's
    ``N_REP_NET`` is 2); their mean visitation is subtracted from the demonstration's."""
    iterations: PositiveInt = 5000
    """RRT* iterations of every learning plan (an iteration limit: reproducible plans)."""
    val_iterations: PositiveInt = 10000
    """RRT* iterations of the validation plans (one per validation sample and epoch, the same
    seed every epoch, so validation μ compares cost maps, not luck)."""
    bias: Fraction = 0.5
    """Share of the learning and validation plans' samples drawn from the cost map's cheap
    cells (density ``(max c − c) / (max c − min c)``, as ``hapdata plan --model RUN --bias``
    draws them): uniform RRT* at a few thousand iterations seldom finds a narrow cheap
    corridor, and a gradient from plans that cannot follow the map is noise."""
    robot_radius_m: NonNegative = 0.20
    """Robot radius of the collision check, metres (``hapdata plan``'s default)."""
    lr_final: Annotated[float, in_range(0, 1, low_open=True)] = 1.0
    """The learning rate of the last epoch as a share of ``TrainConfig.lr``: each epoch's
    rate follows a half cosine from ``lr`` down to ``lr · lr_final`` (1: constant, the
    default). A function of the epoch alone, so a resumed run keeps its schedule."""
    weight_decay: NonNegative = 0.0
    """Decoupled weight decay of the optimiser (AdamW's; 0: Adam, the default), a brake on a
    network that memorises its few demonstrations."""
    mass: Mass = "unit"
    """How the demonstration's and the plans' visitations enter the gradient: ``unit`` (each
    scaled to unit mass, so a path shorter than the demonstration does not lower the whole
    map) or ``raw`` (as rasterised: the maximum-entropy gradient itself, cell for cell;
    :func:`hapdata.train.medirl.trainer.surrogate_loss` says what each does)."""

    visitations: Visitations = "rrtstar"
    """The estimator of the expected visitation in the gradient: ``rrtstar`` (the mean of
    ``repetitions`` RRT* plans, rasterised as the labels are drawn; RRT_MEDIRL's) or
    ``exact`` (the maximum-entropy path distribution's own expectation on the grid, no
    sampling: :mod:`hapdata.irl.visitations`; the demonstration's visitation is then its
    length in each cell, not the label). Validation plans are RRT* either way."""
    beta: Positive = 80.0
    """``exact`` only: the inverse temperature of the path distribution ``P(ζ) ∝ exp(−β ∫ c
    ds)``, nats per unit of path cost (cost per metre x metres). Only ``β c`` matters: the
    larger, the closer the distribution to the cheapest paths. The sums over paths converge
    when ``β · (cheapest cell) · resolution`` exceeds about 1.78 nats (≥ 36 for the ``cost``
    head's floor of 1 at 0.05 m cells; a ``logcost`` map's cells go down to e^-3)."""

    def __post_init__(self) -> None:
        check_fields(self)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: object) -> MedirlConfig:
        return from_mapping(cls, data)
