"""The configurations of a model and of a training run: frozen dataclasses saved as JSON.

:class:`ModelConfig` fixes the network (the paper's MSFCN8 by default, hapdata's variants by
field); :class:`TrainConfig` is everything ``hapdata train`` was asked to do. Both round-trip
through ``to_dict`` / ``from_dict`` exactly; both are checked by their field annotations
(:mod:`hapdata.config`), and a bad, unknown or ill-typed field is a
:class:`~hapdata.errors.ConfigError` naming the field.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from hapdata import __version__
from hapdata.config import (
    NonNegativeInt,
    Positive,
    PositiveInt,
    check_fields,
    from_mapping,
    in_range,
    to_mapping,
)
from hapdata.errors import ConfigError, ConfigFieldError, FileError
from hapdata.files import write_json
from hapdata.manifest import require_manifest
from hapdata.model.config import COST_HEADS, ModelConfig
from hapdata.references import relative_reference, resolve_entry
from hapdata.train.medirl.config import MedirlConfig
from hapdata.train.selection import SelectionConfig

Loss = Literal["mse", "bce", "dice"]
DeviceChoice = Literal["auto", "cpu", "cuda"]
Precision = Literal["auto", "fp32", "bf16", "fp16"]
Objective = Literal["fcn", "medirl"]
Sampling = Literal["global", "shard"]

LOSSES: tuple[str, ...] = get_args(Loss)
DEVICES: tuple[str, ...] = get_args(DeviceChoice)
PRECISIONS: tuple[str, ...] = get_args(Precision)
OBJECTIVES: tuple[str, ...] = get_args(Objective)
SAMPLINGS: tuple[str, ...] = get_args(Sampling)


@dataclass(frozen=True)
class TrainConfig:
    """One training run (``hapdata train``); saved as ``RUN_DIR/config.json``."""

    dataset_dir: str
    """Folder of episode MCAPs with ``index.parquet`` and ``splits/``."""
    split: str
    """Name of the split (``splits/<split>.json``)."""
    run_dir: str
    """Output folder of the run (weights, metrics, plot, this config)."""
    train_part: str = ""
    """Part of the split to learn from; '' picks ``train`` or ``learning``."""
    val_part: str = ""
    """Part to validate on each epoch; '' picks ``val`` or ``validation``, and when the split
    has neither, a deterministic share of the learning part is carved out (``val_fraction``)."""
    val_fraction: Annotated[float, in_range(0, 1, low_open=True, high_open=True)] = 0.1
    """Share of the learning part held out for validation when the split has no validation
    part: the episodes whose SHA-256 of the id sorts first (at least one)."""
    test_part: str = ""
    """Part evaluated with the best weights after training ('' picks ``test`` if present,
    ``-`` for none); its MSE is printed and saved as ``test.json``."""
    encoding: str = "five"
    """Input encoding of the uint8 grid: ``five``, ``six`` (the authors' category values) or
    ``multi`` (one binary channel per category)."""
    model: ModelConfig = dataclasses.field(default_factory=ModelConfig)
    """The network; ``in_channels`` must match the encoding."""
    loss: Loss = "mse"
    """Training loss: ``mse`` (paper), ``bce`` or ``dice`` (both with a sigmoid head)."""
    epochs: PositiveInt = 80
    """Number of epochs (paper 80)."""
    batch_size: PositiveInt = 10
    """Episodes per optimiser step (paper 10)."""
    lr: Positive = 1e-3
    """Adam learning rate (paper 1e-3; Adam's other parameters at their defaults)."""
    patience: NonNegativeInt = 0
    """Stop after this many epochs without a better selection score (validation loss, or μ
    with ``selection.by = 'mu'``; 0: never stop early)."""
    threshold: Annotated[float, in_range(0, 1, low_open=True)] = 0.5
    """Prediction value at or above which a cell counts as path, for precision/recall."""
    seed: int = 0
    """Seed of the weights' initialisation, dropout and the epoch shuffles."""
    device: DeviceChoice = "auto"
    """``auto`` (CUDA when available), ``cpu`` or ``cuda``."""
    precision: Precision = "auto"
    """``auto`` (on CPU: bf16 autocast where the CPU has bf16 units, AMX-BF16 or
    AVX512-BF16, else fp32; on a GPU: bf16 autocast where it has it, else fp16 with a
    gradient scaler), or one of ``fp32``, ``bf16``, ``fp16`` explicitly
    (:mod:`hapdata.model.runtime`)."""
    channels_last: bool = True
    """Keep activations in NHWC memory format (faster convolutions on CPU and GPU)."""
    threads: NonNegativeInt = 0
    """CPU threads for torch and the fused dropout (0: leave the default, one per core; 1 is
    faster on a machine whose cores are busy with other work)."""
    cache_dir: str = ""
    """Folder of the grid store ('' : ``DATASET_DIR/.cache/train``)."""
    rerun: str = ""
    """A ``.rrd`` file to log loss curves and sample predictions to ('' : no Rerun)."""
    augment: str = "none"
    """Training-time symmetries of the square window (:mod:`hapdata.train.augment`):
    ``none`` (paper), ``rot90`` (a random quarter turn per sample and epoch, which keeps a
    scene's meaning) or ``dihedral`` (turns and mirror images)."""
    objective: Objective = "fcn"
    """What the network learns: ``fcn`` (the paper: the path grid, by regression on the label)
    or ``medirl`` (a cost map, by maximum-entropy deep IRL through RRT*, docs/medirl.md; needs
    the ``cost`` head)."""
    medirl: MedirlConfig = dataclasses.field(default_factory=MedirlConfig)
    """The planner in the loop of the ``medirl`` objective (unused by ``fcn``)."""
    selection: SelectionConfig = dataclasses.field(default_factory=SelectionConfig)
    """Which epoch's weights are ``best``: the lowest validation loss (default, the paper) or
    the lowest validation μ through the planner (:mod:`hapdata.train.selection`)."""
    init_from: str = ""
    """A run folder whose best weights start this run (fine-tuning, e.g. a model trained on
    synthetic episodes refined on real ones; '' : fresh weights). Its network must be the
    same; the optimiser starts fresh."""
    nproc: PositiveInt = 1
    """Data-parallel ranks to start on this machine (``--nproc``), over which ``batch_size``
    (the global batch) is split; 1: this process alone, or the ranks ``torchrun`` started
    (docs/distributed-training.md)."""
    shards: PositiveInt = 1
    """Shard files of the grid store (1: one file; :mod:`hapdata.train.store`)."""
    sampling: Sampling = "global"
    """Data order of a distributed run: ``global`` (the single-process order, each global
    batch split over the ranks) or ``shard`` (each rank reads only its shards of the store;
    :mod:`hapdata.train.sampling`)."""

    def __post_init__(self) -> None:
        check_fields(self)
        from hapdata.train.augment import group_size

        group_size(self.augment)  # refuses an unknown name
        if (self.objective == "medirl") != (self.model.head in COST_HEADS):
            raise ConfigFieldError("objective", f"{self.objective!r} with model.head = "
                                   f"{self.model.head!r}: the medirl objective learns a cost "
                                   f"map with a cost head ({' or '.join(COST_HEADS)}), and "
                                   f"only it", "TrainConfig")
        if self.selection.by == "mu" and self.objective != "fcn":
            raise ConfigFieldError("selection", "by 'mu' selects a path predictor's "
                                   "checkpoint; the medirl objective always validates by μ",
                                   "TrainConfig")
        if self.loss in ("bce", "dice") and self.model.head != "sigmoid":
            raise ConfigFieldError("loss", f"{self.loss!r} needs the sigmoid head "
                                   f"(model.head = 'sigmoid'), got model.head = "
                                   f"{self.model.head!r}", "TrainConfig")

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: object, *, name: str | None = None) -> TrainConfig:
        """A config from its record; ``name`` is what errors call the record (default
        ``TrainConfig``)."""
        return from_mapping(cls, data, name=name)


RUN_KINDS = ("fcn-run", "medirl-run")
"""The folder kinds of a training run (:mod:`hapdata.manifest`)."""
CONFIG_FILE = "config.json"
"""The run's :class:`TrainConfig`, next to its weights."""
CONFIG_FORMAT = "hapdata.train-config"
CONFIG_VERSION = 2
"""2: the path fields are relative to the run folder (:mod:`hapdata.references`); 1 (read
still): as they were given, absolute or relative to the working folder of the day."""
PATH_FIELDS = ("dataset_dir", "cache_dir", "rerun", "init_from")
"""The :class:`TrainConfig` fields that name files or folders."""


def config_record(config: TrainConfig) -> dict[str, Any]:
    """``config.to_dict()`` as a run records it (``config.json``, and the checkpoints): the
    path fields relative to the run folder, the run folder itself ``.``, so that a run moved
    with its dataset still finds it."""
    data = config.to_dict()
    for name in PATH_FIELDS:
        data[name] = relative_reference(data[name], config.run_dir)
    data["run_dir"] = "."
    return data


def save_config(config: TrainConfig, run_dir: str | Path) -> Path:
    """Write ``RUN_DIR/config.json`` atomically (paths by :func:`config_record`); return its
    path."""
    path = Path(run_dir) / CONFIG_FILE
    record = config_record(dataclasses.replace(config, run_dir=str(run_dir)))
    data = {"format": CONFIG_FORMAT, "version": CONFIG_VERSION, "hapdata_version": __version__,
            "config": record}
    return write_json(path, data, what="the run config")


def load_config(run_dir: str | Path) -> TrainConfig:
    """The :class:`TrainConfig` of a run directory (``FileError`` naming the file if it is
    missing, corrupt or not a hapdata run config).

    Its ``run_dir`` is ``run_dir``, whatever the file records: a run directory is where its
    files are (a copied or moved run is read, resumed and evaluated where it is now). Its
    path fields are where the record says, relative to ``run_dir`` (version 2), or as
    written (version 1: absolute, or relative to the working folder).
    """
    manifest = require_manifest(run_dir, wanted="a training run (hapdata train)")
    if manifest.kind not in RUN_KINDS:
        raise FileError(Path(run_dir), f"is {manifest.words}, not a training run of hapdata "
                                       f"train")
    path = Path(run_dir) / CONFIG_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileError(path, "no run config here: the run has not started") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileError(path, f"cannot read the run config: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != CONFIG_FORMAT:
        raise FileError(path, f"not a hapdata run config (no format {CONFIG_FORMAT!r})")
    try:
        config = TrainConfig.from_dict(data.get("config"), name="config")
    except ConfigError as exc:
        raise FileError(path, str(exc)) from exc
    relative = data.get("version") != 1
    paths: dict[str, Any] = {name: resolve_entry(getattr(config, name), run_dir,
                                                 relative_to_record=relative)
                             for name in PATH_FIELDS}
    return dataclasses.replace(config, run_dir=str(run_dir), **paths)
