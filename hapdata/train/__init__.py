"""hapdata.train: training, and only training, of the networks of :mod:`hapdata.model`.

``train(TrainConfig(...))`` runs ``hapdata train``'s FCN objective (:mod:`~hapdata.train.fcn`);
``train_medirl(config, planner)`` learns a cost map through a planner instead (deep
maximum-entropy IRL, :mod:`~hapdata.train.medirl`, docs/medirl.md); both run in one scaffold
(:mod:`~hapdata.train.loop`: the run folder, exact resume, best/last checkpoints, patience,
the history and its plot). ``evaluate(run_dir, part)`` scores a run on a split part. With
``TrainConfig(selection=SelectionConfig(by="mu"))``, ``train(config, planner=...)`` keeps
the epoch whose predictions plan closest to the validation demonstrations
(:mod:`~hapdata.train.planners`).

The rooms: :mod:`~hapdata.train.config` (the configuration, one dataclass per concern),
:mod:`~hapdata.train.data` (the grid store and the batches), :mod:`~hapdata.train.parallel`
(data-parallel ranks), the loop and the objectives. What a trained run *is* (its kind, its
network, loading it to predict, ensembles, published and shipped models, ONNX export) is the
model layer's, :mod:`hapdata.model`, which imports nothing of this package: planning with a
model never imports the trainer.

This ``__init__`` is torch-free: the configurations and records load without torch, and
:func:`train`, :func:`train_medirl` and :func:`evaluate` import their modules (and torch)
when called.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TYPE_CHECKING

from hapdata.errors import TrainingDivergedError
from hapdata.train.config import (
    DataConfig,
    LogConfig,
    MedirlConfig,
    OptimConfig,
    ParallelConfig,
    RuntimeConfig,
    SelectionConfig,
    TrainConfig,
    load_config,
    save_config,
)
from hapdata.train.planners import EpochLog, PathPlanner, VisitationPlanner
from hapdata.train.results import EpochRecord, EvalResult, TrainResult

if TYPE_CHECKING:
    from hapdata.progress import ProgressMode

__all__ = [
    "DataConfig",
    "EpochLog",
    "EpochRecord",
    "EvalResult",
    "LogConfig",
    "MedirlConfig",
    "OptimConfig",
    "ParallelConfig",
    "PathPlanner",
    "RuntimeConfig",
    "SelectionConfig",
    "TrainConfig",
    "TrainResult",
    "TrainingDivergedError",
    "VisitationPlanner",
    "evaluate",
    "load_config",
    "save_config",
    "train",
    "train_medirl",
]


def train(config: TrainConfig, *, resume: bool = False, progress: ProgressMode = "auto",
          on_epoch: Callable[[EpochRecord], None] | None = None,
          planner: PathPlanner | None = None, epoch_log: Callable[[], EpochLog] | None = None
          ) -> TrainResult:
    """:func:`hapdata.train.fcn.train` (the FCN objective)."""
    from hapdata.train.fcn import train as run

    return run(config, resume=resume, progress=progress, on_epoch=on_epoch, planner=planner,
               epoch_log=epoch_log)


def train_medirl(config: TrainConfig, planner: VisitationPlanner, *, resume: bool = False,
                 progress: ProgressMode = "auto",
                 on_epoch: Callable[[EpochRecord], None] | None = None) -> TrainResult:
    """:func:`hapdata.train.medirl.trainer.train_medirl` (the medirl objective)."""
    from hapdata.train.medirl.trainer import train_medirl as run

    return run(config, planner, resume=resume, progress=progress, on_epoch=on_epoch)


def evaluate(run_dir: str | os.PathLike[str], part: str = "test", *,
             dataset_dir: str | os.PathLike[str] | None = None, split: str | None = None,
             checkpoint: str = "best", batch_size: int | None = None, device: str = "auto",
             precision: str | None = None, cache_dir: str | os.PathLike[str] | None = None,
             progress: ProgressMode = "auto", write: bool = True,
             model_path: str | os.PathLike[str] | None = None) -> EvalResult:
    """:func:`hapdata.train.evaluation.evaluate` (a run's scores on a part of a split)."""
    from hapdata.train.evaluation import evaluate as run

    return run(run_dir, part, dataset_dir=dataset_dir, split=split, checkpoint=checkpoint,
               batch_size=batch_size, device=device, precision=precision, cache_dir=cache_dir,
               progress=progress, write=write, model_path=model_path)
