"""What a training loop calls but does not own, as protocols: planners, and an epoch log.

Two objectives need a planner inside the loop, and the caller passes it in (``hapdata
train`` and ``reproduce`` wire them; the layers do not let train import plan):

- :class:`PathPlanner`: a run that keeps the epoch whose predictions plan closest to the
  validation demonstrations (``selection.by = 'mu'``). The paper keeps the weights of the
  lowest validation MSE; but the planner is what uses the prediction, and on the real
  demonstrations a lower grid MSE did not mean plans closer to the demonstrator's
  (docs/results.md: with the shipped pretraining, the epoch of the lowest validation μ gave
  test μ 0.193 / 0.279 m on set1 / set2 where the epoch of the lowest validation MSE gave
  0.266 / 0.287). Every epoch then plans one RRT* path per validation episode on the
  eval-mode prediction, as ``hapdata plan --model RUN`` would (the same seed per episode
  every epoch, :func:`selection_seed`, so epochs differ by their predictions, not by luck);
  the mean μ of the solved plans is the score that picks ``best`` and that ``patience``
  counts (:mod:`hapdata.train.planned_validation`; ``hapdata.eval.validation`` has one).
- :class:`VisitationPlanner`: the medirl objective's visitations of plans on the current
  cost maps (``hapdata.irl.medirl`` has one).

And one more thing handed in, for the same reason (the viewer's layer is above train):
:class:`EpochLog`, what ``--rerun`` logs every epoch to.

Torch-free.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from typing import Protocol

import numpy as np
import numpy.typing as npt

from hapdata.train.config import SelectionConfig

Float32Array = npt.NDArray[np.float32]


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


def selection_seed(seed: int, episode_id: str, plan: int = 0) -> int:
    """Seed of validation plan ``plan`` (0-based, ``selection.seeds`` of them) on
    ``episode_id``, the same every epoch (plan 0's is that of a run with one plan)."""
    key = f"{seed}:{episode_id}" if plan == 0 else f"{seed}:{episode_id}:{plan}"
    digest = hashlib.sha256(f"hapdata-select:{key}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


class VisitationPlanner(Protocol):
    """Plans on cost maps and returns the visitations (``hapdata.irl.medirl`` has one)."""

    def visitations(self, files: Sequence[str], costs: Float32Array,
                    seeds: Sequence[Sequence[int]], iterations: int, *, measure: bool,
                    bias: float = 0.0,
                    ) -> tuple[Float32Array, npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        """For each episode file ``files[i]`` and its cost map ``costs[i]`` (per metre, ``(H,
        W)``), one RRT* plan per seed of ``seeds[i]`` with ``iterations`` iterations (a share
        ``bias`` of the samples drawn from the map's cheap cells): the mean
        rasterised visitation of the solved plans ``(N, H, W)`` (0 where none was solved),
        the number solved ``(N,)`` and, with ``measure``, their mean μ to the demonstration
        ``(N,)`` (NaN otherwise)."""
        ...

    def demonstrations(self, files: Sequence[str]) -> Float32Array | None:
        """The demonstrations' own visitations ``(N, H, W)`` in the unit of
        :meth:`visitations`' learning ones, in the episodes' frame; None: the labels are (a
        planner that rasterises its plans as the labels are drawn)."""
        ...


class EpochLog(Protocol):
    """What logs a run's epochs elsewhere (``--rerun``:
    :class:`hapdata.inspect.training_log.RerunLog`, which the caller hands in; train does not
    import the viewer's layer)."""

    def epoch(self, epoch: int, row: dict[str, float], grid: npt.NDArray[np.uint8],
              label: npt.NDArray[np.uint8], prediction: npt.NDArray[np.float32]) -> None: ...

    def close(self) -> None: ...
