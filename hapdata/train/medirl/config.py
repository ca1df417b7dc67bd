"""The settings of the deep maximum-entropy IRL objective (``hapdata train --objective medirl``).

:class:`MedirlConfig` is a field of :class:`~hapdata.train.config.TrainConfig` (``medirl``),
saved with the run; it only matters when the run's ``objective`` is ``medirl``. What each
setting does, and why the defaults are what they are: docs/medirl.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hapdata.config import NonNegative, PositiveInt, check_fields, from_mapping, to_mapping

COST_FLOOR = 0.05
"""Lowest cost per metre the cost head outputs (``softplus(z) + COST_FLOOR``): RRT*'s rewiring
needs strictly positive edge costs (``hapdata.plan.MIN_CELL_COST`` is 0.01), and a floor
bounds how much cheaper than the rest a cell can become."""


@dataclass(frozen=True)
class MedirlConfig:
    """How the planner in the loop plans (the network is ``TrainConfig.model``, with the
    ``softplus`` head)."""

    repetitions: PositiveInt = 2
    """RRT* paths planned per sample and step on the current cost map (``K``; RRT_MEDIRL's
    ``N_REP_NET`` is 2); their mean visitation is subtracted from the demonstration's."""
    iterations: PositiveInt = 5000
    """RRT* iterations of every learning plan (an iteration limit: reproducible plans)."""
    val_iterations: PositiveInt = 10000
    """RRT* iterations of the validation plans (one per validation sample and epoch, the same
    seed every epoch, so validation μ compares cost maps, not luck)."""
    robot_radius_m: NonNegative = 0.20
    """Robot radius of the collision check, metres (``hapdata plan``'s default)."""

    def __post_init__(self) -> None:
        check_fields(self)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: object) -> MedirlConfig:
        return from_mapping(cls, data)
