"""Training whose loop plans: the two ways ``hapdata train`` puts RRT* inside the epochs.

- :func:`fit`: the FCN objective (:func:`hapdata.train.train`); with ``selection.by =
  'mu'`` every epoch plans the validation episodes on the network's predictions
  (:class:`hapdata.eval.validation.PredictionPlanner`) and the epoch whose plans come
  closest to the demonstrations is kept.
- :func:`fit_medirl`: the medirl objective (:func:`hapdata.train.train_medirl`), whose
  gradient is the visitations of RRT* plans on the current cost maps
  (:class:`hapdata.irl.medirl.RRTStarVisitations`) or, with ``visitations = 'exact'``, the
  maximum-entropy path distribution's exact expectation
  (:class:`hapdata.irl.medirl.ExactVisitations`).

Both hold one :class:`~hapdata.executor.WorkerPool` for the run (local processes, default
every CPU, or Ray) and hand its planner to the trainer, which sits below plan in the layers
and takes planners as protocols (:mod:`hapdata.train.planners`). torch is imported when a
run is trained, the planner (and numba's kernels) only when the run plans.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from hapdata.executor import ExecutorKind, WorkerPool
from hapdata.progress import ProgressMode

if TYPE_CHECKING:
    from hapdata.train import EpochLog, EpochRecord, TrainConfig, TrainResult


def fit(config: TrainConfig, *, resume: bool = False, workers: int | None = None,
        executor: ExecutorKind = "local", address: str | None = None,
        progress: ProgressMode = "auto",
        on_epoch: Callable[[EpochRecord], None] | None = None,
        epoch_log: Callable[[], EpochLog] | None = None) -> TrainResult:
    """Train the FCN run ``config`` describes, its validation plans on ``workers`` when it
    selects by μ (``epoch_log``: :func:`hapdata.train.train`'s)."""
    from hapdata.train import train

    if config.selection.by != "mu":  # (the planner, and numba's kernels, not even imported)
        return train(config, resume=resume, progress=progress, on_epoch=on_epoch,
                     epoch_log=epoch_log)
    from hapdata.eval.validation import PredictionPlanner

    with WorkerPool(workers, executor=executor, address=address) as pool:
        return train(config, resume=resume, progress=progress, on_epoch=on_epoch,
                     planner=PredictionPlanner(pool), epoch_log=epoch_log)


def fit_medirl(config: TrainConfig, *, resume: bool = False, workers: int | None = None,
               executor: ExecutorKind = "local", address: str | None = None,
               progress: ProgressMode = "auto",
               on_epoch: Callable[[EpochRecord], None] | None = None) -> TrainResult:
    """Train the medirl run ``config`` describes (``config.objective == 'medirl'``), its plans
    on ``workers``."""
    from hapdata.irl.medirl import ExactVisitations, RRTStarVisitations
    from hapdata.train import train_medirl

    with WorkerPool(workers, executor=executor, address=address) as pool:
        settings = config.medirl
        sampled = RRTStarVisitations(pool, settings.robot_radius_m, progress)
        planner: RRTStarVisitations | ExactVisitations = sampled
        if settings.visitations == "exact":  # (validation plans stay the sampled RRT*'s)
            planner = ExactVisitations(pool, settings.robot_radius_m, settings.beta, sampled)
        return train_medirl(config, planner, resume=resume, progress=progress,
                            on_epoch=on_epoch)
