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
    PositiveInt,
    check_fields,
    from_mapping,
    in_range,
    to_mapping,
)

Mass = Literal["unit", "raw"]
"""How the visitations are scaled in the gradient (:attr:`MedirlConfig.mass`)."""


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

    def __post_init__(self) -> None:
        check_fields(self)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: object) -> MedirlConfig:
        return from_mapping(cls, data)
