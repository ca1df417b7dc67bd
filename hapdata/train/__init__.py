"""hapdata.train: the authors' FCN (MSFCN8) and its variants, trained on episode grids.

``train(TrainConfig(...))`` runs ``hapdata train``: a fixed-record grid store built once
per set of episode files (:mod:`~hapdata.train.store`), on-the-fly encodings
(:mod:`~hapdata.train.encoding`), per-epoch validation, ``metrics.csv`` and ``loss.png``,
``best``/``last`` checkpoints in safetensors + JSON (:mod:`~hapdata.train.checkpoint`,
never unpickled), exact resume. ``evaluate(run_dir, part)`` scores a run on a split part;
``train_medirl(config, planner)`` learns a cost map through a planner instead (deep
maximum-entropy IRL, :mod:`~hapdata.train.medirl`, docs/medirl.md); with
``TrainConfig(selection=SelectionConfig(by="mu"))``, ``train(config, planner=...)`` keeps the
epoch whose predictions plan closest to the validation demonstrations
(:mod:`~hapdata.train.selection`).
``load_model(run_dir)`` gives a :class:`Predictor` whose ``predict(grid_u8)`` returns a
:class:`~hapdata.results.PredictionGrid`; ``export_onnx(run_dir, out)`` writes ONNX.

torch lives in this package only (the planner imports it lazily through ``load_model``).
"""

from hapdata.errors import TrainingDivergedError
from hapdata.train.architecture import conv_macs
from hapdata.train.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from hapdata.train.config import (
    COST_HEADS,
    Head,
    ModelConfig,
    TrainConfig,
    load_config,
    save_config,
)
from hapdata.train.data import GridDataset, Parts, carve_validation, resolve_parts
from hapdata.train.encoding import ENCODING_NAMES, GridEncoder, encoding_channels
from hapdata.train.ensemble import Ensemble, write_ensemble
from hapdata.train.evaluation import EvalResult, evaluate
from hapdata.train.medirl import COST_RANGE, LOG_COST_RANGE, MedirlConfig
from hapdata.train.medirl.trainer import VisitationPlanner, cost_maps, train_medirl
from hapdata.train.model import MSFCN8, build_model, parameter_count
from hapdata.train.onnx_export import export_onnx
from hapdata.train.predictor import Predictor, load_model, load_predictor
from hapdata.train.pretrained import model_card, pretrained_names, resolve_model_path
from hapdata.train.selection import PathPlanner, SelectionConfig
from hapdata.train.store import GridStore, open_store
from hapdata.train.trainer import EpochRecord, TrainResult, train

__all__ = [
    "COST_HEADS",
    "COST_RANGE",
    "ENCODING_NAMES",
    "LOG_COST_RANGE",
    "MSFCN8",
    "Checkpoint",
    "Ensemble",
    "EpochRecord",
    "EvalResult",
    "GridDataset",
    "GridEncoder",
    "GridStore",
    "Head",
    "MedirlConfig",
    "ModelConfig",
    "Parts",
    "PathPlanner",
    "Predictor",
    "SelectionConfig",
    "TrainConfig",
    "TrainResult",
    "TrainingDivergedError",
    "VisitationPlanner",
    "build_model",
    "carve_validation",
    "conv_macs",
    "cost_maps",
    "encoding_channels",
    "evaluate",
    "export_onnx",
    "load_checkpoint",
    "load_config",
    "load_model",
    "load_predictor",
    "model_card",
    "open_store",
    "parameter_count",
    "pretrained_names",
    "resolve_model_path",
    "resolve_parts",
    "save_checkpoint",
    "save_config",
    "train",
    "train_medirl",
    "write_ensemble",
]
