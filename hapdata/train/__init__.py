"""hapdata.train: training, and only training, of the networks of :mod:`hapdata.model`.

``train(TrainConfig(...))`` runs ``hapdata train``: a fixed-record grid store built once
per set of episode files (:mod:`~hapdata.train.store`), per-epoch validation,
``metrics.csv`` and ``loss.png``, ``best``/``last`` checkpoints (the format is the model
layer's, :mod:`hapdata.model.checkpoint`), exact resume. ``evaluate(run_dir, part)`` scores a
run on a split part; ``train_medirl(config, planner)`` learns a cost map through a planner
instead (deep maximum-entropy IRL, :mod:`~hapdata.train.medirl`, docs/medirl.md); with
``TrainConfig(selection=SelectionConfig(by="mu"))``, ``train(config, planner=...)`` keeps the
epoch whose predictions plan closest to the validation demonstrations
(:mod:`~hapdata.train.selection`).

What a trained run *is* (its kind, its network, loading it to predict, ensembles, published
and shipped models, ONNX export) is the model layer's, :mod:`hapdata.model`, which imports
nothing of this package: planning with a model never imports the trainer.
"""

from hapdata.errors import TrainingDivergedError
from hapdata.train.config import TrainConfig, load_config, save_config
from hapdata.train.data import GridDataset, Parts, carve_validation, resolve_parts
from hapdata.train.evaluation import EvalResult, evaluate
from hapdata.train.medirl import MedirlConfig
from hapdata.train.medirl.trainer import VisitationPlanner, cost_maps, train_medirl
from hapdata.train.selection import PathPlanner, SelectionConfig
from hapdata.train.store import GridStore, open_store
from hapdata.train.trainer import EpochRecord, TrainResult, train

__all__ = [
    "EpochRecord",
    "EvalResult",
    "GridDataset",
    "GridStore",
    "MedirlConfig",
    "Parts",
    "PathPlanner",
    "SelectionConfig",
    "TrainConfig",
    "TrainResult",
    "TrainingDivergedError",
    "VisitationPlanner",
    "carve_validation",
    "cost_maps",
    "evaluate",
    "load_config",
    "open_store",
    "resolve_parts",
    "save_config",
    "train",
    "train_medirl",
]
