"""Which epoch's weights a run keeps as ``best``: by validation loss, or by μ through the planner.

The paper keeps the weights of the lowest validation MSE. But the planner is what uses the
prediction, and on the real demonstrations a lower grid MSE did not mean plans closer to the
demonstrator's (docs/results.md: with the shipped pretraining, the epoch of the lowest
validation μ gave test μ 0.193 / 0.279 m on set1 / set2 where the epoch of the lowest
validation MSE gave 0.266 / 0.287). With :attr:`SelectionConfig.by` ``mu``, every epoch
plans one RRT* path per validation episode on the eval-mode prediction, as ``hapdata plan
--model RUN`` would plan on it (the settings below; the same seed per episode every epoch,
so epochs differ by their predictions, not by luck), and the mean μ of the solved plans to
the demonstrations is the score that picks ``best`` and that ``patience`` counts.

:mod:`hapdata.train.planned_validation` plans and measures in the loop. Planning is the
plan stage's, which sits above train in the layers: the caller passes a :class:`PathPlanner`
in (``hapdata.eval.validation`` has one; ``hapdata train`` and ``reproduce`` wire it in).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Protocol, get_args

import numpy as np
import numpy.typing as npt

from hapdata.config import (
    Fraction,
    NonNegative,
    PositiveInt,
    check_fields,
    from_mapping,
    one_of,
    to_mapping,
)

Float32Array = npt.NDArray[np.float32]
SelectBy = Literal["loss", "mu"]
SELECT_BY: tuple[str, ...] = get_args(SelectBy)
SCALES = ("raw", "max")
"""``hapdata.plan.PREDICTION_SCALES`` (the plan stage is above train: named again here)."""


@dataclass(frozen=True)
class SelectionConfig:
    """How a run picks its ``best`` checkpoint (a field of
    :class:`~hapdata.train.config.TrainConfig`, saved with the run). The planner settings
    matter only with ``by = 'mu'``; they should be those the model will be planned with
    (defaults: ``hapdata plan``'s, but an iteration budget, so that validation is
    reproducible)."""

    by: SelectBy = "loss"
    """``loss`` (the paper: the lowest validation loss) or ``mu`` (the lowest mean μ of
    validation plans on the prediction)."""
    iterations: PositiveInt = 30000
    """RRT* iterations of each validation plan (about what 1 s plans reach on these grids)."""
    bias: Fraction = 0.7
    """Share of the samples drawn from the prediction (the paper's 0.7)."""
    prediction_scale: Annotated[str, one_of(SCALES)] = "raw"
    """How the prediction becomes a cost and a density (``hapdata plan --prediction-scale``)."""
    alpha: NonNegative = 3.0
    """α of the prediction cost ``1 + α (1 − p)`` (``hapdata plan --alpha``)."""
    robot_radius_m: NonNegative = 0.20
    """Robot radius of the collision check, metres (``hapdata plan``'s default)."""

    def __post_init__(self) -> None:
        check_fields(self)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: object) -> SelectionConfig:
        return from_mapping(cls, data)


class PathPlanner(Protocol):
    """Plans on predictions and measures the plans (``hapdata.eval.validation`` has one)."""

    def plan_mu(self, files: Sequence[str], predictions: Float32Array, seeds: Sequence[int],
                settings: SelectionConfig) -> tuple[npt.NDArray[np.float64],
                                                    npt.NDArray[np.bool_]]:
        """For each episode file ``files[i]`` and its prediction ``predictions[i]`` (``(H,
        W)``, the episode's grid), one RRT* plan seeded ``seeds[i]`` as ``settings`` say: μ of
        the plan to the demonstration ``(N,)`` (NaN where unsolved or the episode has no
        demonstration) and whether it was solved ``(N,)``."""
        ...


def selection_seed(seed: int, episode_id: str) -> int:
    """Seed of the validation plan on ``episode_id`` (the same every epoch)."""
    digest = hashlib.sha256(f"hapdata-select:{seed}:{episode_id}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1
