"""The configuration of a training run, one frozen dataclass per concern, saved as JSON.

:class:`TrainConfig` is everything ``hapdata train`` was asked to do, grouped by what each
part is for, so that each helper takes only its part:

- ``data`` (:class:`DataConfig`): the episodes, the split and its parts, the grid store,
  the training-time symmetries;
- ``optim`` (:class:`OptimConfig`): epochs, batches, learning rate, loss, patience, the seed;
- ``runtime`` (:class:`RuntimeConfig`): the device, precision, memory format, threads;
- ``parallel`` (:class:`ParallelConfig`): data-parallel ranks and their data order;
- ``selection`` (:class:`SelectionConfig`): which epoch is ``best`` (loss, or μ through the
  planner);
- ``logging`` (:class:`LogConfig`): a Rerun recording of the run;
- ``medirl`` (:class:`MedirlConfig`): the planner in the loop of the medirl objective;

and, at the top, what the run is: its folder, its ``objective``, the network (``model``, a
:class:`~hapdata.model.config.ModelConfig`) and its input ``encoding``, the weights it starts
from (``init_from``). Every class round-trips through ``to_dict`` / ``from_dict`` exactly,
checked by its field annotations (:mod:`hapdata.config`): a bad, unknown or ill-typed field
is a :class:`~hapdata.errors.ConfigError` naming it (``optim.epochs``).

``RUN_DIR/config.json`` holds the record (version 3: grouped, paths relative to the run
folder); runs of earlier versions (flat fields) read as they were written, through
:data:`FIELD_GROUPS`, which is also how :meth:`TrainConfig.build` takes flat keyword
arguments (the CLI's options, a script's shorthand).

Torch-free: the pipeline and the CLI build configurations without importing the trainer.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from hapdata import __version__
from hapdata.config import (
    Checked,
    Fraction,
    NonNegative,
    NonNegativeInt,
    Positive,
    PositiveInt,
    check_fields,
    from_mapping,
    in_range,
    one_of,
    to_mapping,
)
from hapdata.errors import ConfigError, ConfigFieldError, FileError
from hapdata.files import write_json
from hapdata.manifest import require_manifest
from hapdata.model.config import COST_HEADS, ModelConfig
from hapdata.references import relative_reference, resolve_entry

Loss = Literal["mse", "bce", "dice"]
DeviceChoice = Literal["auto", "cpu", "cuda"]
Precision = Literal["auto", "fp32", "bf16", "fp16"]
Objective = Literal["fcn", "medirl"]
Sampling = Literal["global", "shard"]
SelectBy = Literal["loss", "mu"]
Mass = Literal["unit", "raw"]
"""How the visitations are scaled in the medirl gradient (:attr:`MedirlConfig.mass`)."""

Visitations = Literal["rrtstar", "exact"]
"""How the expected visitation of the medirl gradient is estimated
(:attr:`MedirlConfig.visitations`)."""

LOSSES: tuple[str, ...] = get_args(Loss)
DEVICES: tuple[str, ...] = get_args(DeviceChoice)
PRECISIONS: tuple[str, ...] = get_args(Precision)
OBJECTIVES: tuple[str, ...] = get_args(Objective)
SAMPLINGS: tuple[str, ...] = get_args(Sampling)
SELECT_BY: tuple[str, ...] = get_args(SelectBy)
SCALES = ("raw", "max")
"""``hapdata.plan.PREDICTION_SCALES`` (the plan stage is above train: named again here)."""


@dataclass(frozen=True)
class DataConfig(Checked):
    """What the run learns from, and how the grids reach the network."""

    dataset_dir: str
    """Folder of episode MCAPs with ``index.parquet`` and ``splits/``."""
    split: str
    """Name of the split (``splits/<split>.json``)."""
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
    cache_dir: str = ""
    """Folder of the grid store ('' : ``DATASET_DIR/.cache/train``)."""
    shards: PositiveInt = 1
    """Shard files of the grid store (1: one file; :mod:`hapdata.train.data.store`)."""
    augment: str = "none"
    """Training-time symmetries of the square window (:mod:`hapdata.train.data.augment`):
    ``none`` (paper), ``rot90`` (a random quarter turn per sample and epoch, which keeps a
    scene's meaning) or ``dihedral`` (turns and mirror images)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        from hapdata.train.data.augment import group_size

        group_size(self.augment)  # refuses an unknown name


@dataclass(frozen=True)
class OptimConfig(Checked):
    """How the weights are fitted."""

    epochs: PositiveInt = 80
    """Number of epochs (paper 80)."""
    batch_size: PositiveInt = 10
    """Episodes per optimiser step (paper 10; the global batch of a distributed run)."""
    lr: Positive = 1e-3
    """Adam learning rate (paper 1e-3; Adam's other parameters at their defaults)."""
    loss: Loss = "mse"
    """Training loss: ``mse`` (paper), ``bce`` or ``dice`` (both with a sigmoid head)."""
    patience: NonNegativeInt = 0
    """Stop after this many epochs without a better selection score (validation loss, or μ
    with ``selection.by = 'mu'``; 0: never stop early)."""
    threshold: Annotated[float, in_range(0, 1, low_open=True)] = 0.5
    """Prediction value at or above which a cell counts as path, for precision/recall."""
    seed: int = 0
    """Seed of the weights' initialisation, dropout and the epoch shuffles."""


@dataclass(frozen=True)
class RuntimeConfig(Checked):
    """Where and how the run computes (:mod:`hapdata.model.runtime`)."""

    device: DeviceChoice = "auto"
    """``auto`` (CUDA when available), ``cpu`` or ``cuda``."""
    precision: Precision = "auto"
    """``auto`` (on CPU: bf16 autocast where the CPU has bf16 units, AMX-BF16 or
    AVX512-BF16, else fp32; on a GPU: bf16 autocast where it has it, else fp16 with a
    gradient scaler), or one of ``fp32``, ``bf16``, ``fp16`` explicitly."""
    channels_last: bool = True
    """Keep activations in NHWC memory format (faster convolutions on CPU and GPU)."""
    threads: NonNegativeInt = 0
    """CPU threads for torch and the fused dropout (0: leave the default, one per core; 1 is
    faster on a machine whose cores are busy with other work)."""


@dataclass(frozen=True)
class ParallelConfig(Checked):
    """Data-parallel training on this machine (docs/distributed-training.md)."""

    nproc: PositiveInt = 1
    """Ranks to start (``--nproc``), over which ``optim.batch_size`` (the global batch) is
    split; 1: this process alone, or the ranks ``torchrun`` started."""
    sampling: Sampling = "global"
    """Data order of a distributed run: ``global`` (the single-process order, each global
    batch split over the ranks) or ``shard`` (each rank reads only its shards of the store;
    :mod:`hapdata.train.data.sampling`)."""


@dataclass(frozen=True)
class SelectionConfig(Checked):
    """How a run picks its ``best`` checkpoint. The planner settings matter only with ``by =
    'mu'``; they should be those the model will be planned with (defaults: ``hapdata
    plan``'s, but an iteration budget, so that validation is reproducible;
    :mod:`hapdata.train.planned_validation`)."""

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
    seeds: PositiveInt = 1
    """Plans per validation episode and epoch, each with its own seed (the same every
    epoch); an episode's μ is the mean of its solved plans' (1: one plan, seeded as before).
    A score less noisy in the planner's luck, at that many times the planning."""
    smooth: PositiveInt = 1
    """The score that picks ``best`` and that patience counts: the mean validation μ of the
    last ``smooth`` epochs, this one included (fewer at the start; 1: this epoch's alone).
    Less noise from epoch to epoch, for a choice that lags by about ``(smooth - 1) / 2``
    epochs."""


@dataclass(frozen=True)
class LogConfig(Checked):
    """What the run logs besides its own files."""

    rerun: str = ""
    """A ``.rrd`` file to log loss curves and sample predictions to ('' : no Rerun; the
    recording is written through :mod:`hapdata.inspect.training_log`, which the caller hands
    in)."""


@dataclass(frozen=True)
class MedirlConfig(Checked):
    """How the planner in the loop of the medirl objective plans (the network is
    ``TrainConfig.model``, with a cost head; docs/medirl.md says why the defaults are what
    they are)."""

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
    """The learning rate of the last epoch as a share of ``optim.lr``: each epoch's rate
    follows a half cosine from ``lr`` down to ``lr · lr_final`` (1: constant, the default).
    A function of the epoch alone, so a resumed run keeps its schedule."""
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


GROUPS: dict[str, type[Checked]] = {
    "data": DataConfig, "optim": OptimConfig, "runtime": RuntimeConfig,
    "parallel": ParallelConfig, "selection": SelectionConfig, "logging": LogConfig,
    "medirl": MedirlConfig,
}
"""The concern groups of :class:`TrainConfig`, by field name."""
FLAT_GROUPS = ("data", "optim", "runtime", "parallel", "logging")
"""The groups whose fields records of version 1 and 2 held at the top level."""
FIELD_GROUPS: dict[str, str] = {f.name: group for group in FLAT_GROUPS
                                for f in dataclasses.fields(GROUPS[group])  # type: ignore[arg-type]
                                }
"""Where each flat field of a version-1/2 record (and of :meth:`TrainConfig.build`) goes."""


@dataclass(frozen=True)
class TrainConfig:
    """One training run (``hapdata train``); saved as ``RUN_DIR/config.json``."""

    run_dir: str
    """Output folder of the run (weights, metrics, plot, this config)."""
    data: DataConfig
    """The episodes and the split (:class:`DataConfig`)."""
    objective: Objective = "fcn"
    """What the network learns: ``fcn`` (the paper: the path grid, by regression on the label)
    or ``medirl`` (a cost map, by maximum-entropy deep IRL through RRT*, docs/medirl.md; needs
    a cost head)."""
    model: ModelConfig = dataclasses.field(default_factory=ModelConfig)
    """The network; ``in_channels`` must match the encoding."""
    encoding: str = "five"
    """Input encoding of the uint8 grid: ``five``, ``six`` (the authors' category values) or
    ``multi`` (one binary channel per category)."""
    init_from: str = ""
    """A model whose weights start this run (a run folder, shipped weights
    ``pretrained:NAME``, a published ``.h5``; fine-tuning, e.g. a model trained on synthetic
    episodes refined on real ones; '' : fresh weights). Its network must be the same; the
    optimiser starts fresh."""
    optim: OptimConfig = dataclasses.field(default_factory=OptimConfig)
    """The optimisation (:class:`OptimConfig`)."""
    runtime: RuntimeConfig = dataclasses.field(default_factory=RuntimeConfig)
    """Device and precision (:class:`RuntimeConfig`)."""
    parallel: ParallelConfig = dataclasses.field(default_factory=ParallelConfig)
    """Data-parallel ranks (:class:`ParallelConfig`)."""
    selection: SelectionConfig = dataclasses.field(default_factory=SelectionConfig)
    """Which epoch's weights are ``best`` (:class:`SelectionConfig`)."""
    logging: LogConfig = dataclasses.field(default_factory=LogConfig)
    """Logging besides the run's own files (:class:`LogConfig`)."""
    medirl: MedirlConfig = dataclasses.field(default_factory=MedirlConfig)
    """The planner in the loop of the ``medirl`` objective (unused by ``fcn``)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if (self.objective == "medirl") != (self.model.head in COST_HEADS):
            raise ConfigFieldError("objective", f"{self.objective!r} with model.head = "
                                   f"{self.model.head!r}: the medirl objective learns a cost "
                                   f"map with a cost head ({' or '.join(COST_HEADS)}), and "
                                   f"only it", "TrainConfig")
        if self.selection.by == "mu" and self.objective != "fcn":
            raise ConfigFieldError("selection", "by 'mu' selects a path predictor's "
                                   "checkpoint; the medirl objective always validates by μ",
                                   "TrainConfig")
        if self.selection.by != "mu" and (self.selection.seeds > 1
                                          or self.selection.smooth > 1):
            raise ConfigFieldError("selection", "seeds and smooth shape the validation μ "
                                   "score: they need by = 'mu'", "TrainConfig")
        if self.optim.loss in ("bce", "dice") and self.model.head != "sigmoid":
            raise ConfigFieldError("optim.loss", f"{self.optim.loss!r} needs the sigmoid head "
                                   f"(model.head = 'sigmoid'), got model.head = "
                                   f"{self.model.head!r}", "TrainConfig")

    @classmethod
    def build(cls, *, run_dir: str, dataset_dir: str, split: str,
              model: ModelConfig | None = None, selection: SelectionConfig | None = None,
              medirl: MedirlConfig | None = None, **fields: Any) -> TrainConfig:
        """A config from flat keyword arguments (``epochs=2, device="cpu"``...): each goes to
        its group by :data:`FIELD_GROUPS`; ``objective``, ``encoding`` and ``init_from`` are
        the config's own. An unknown name is a :class:`ConfigError` naming it."""
        top = {k: fields.pop(k) for k in ("objective", "encoding", "init_from") if k in fields}
        grouped: dict[str, dict[str, Any]] = {g: {} for g in FLAT_GROUPS}
        grouped["data"].update(dataset_dir=dataset_dir, split=split)
        for name, value in fields.items():
            group = FIELD_GROUPS.get(name)
            if group is None:
                raise ConfigFieldError(name, "no such training setting", "TrainConfig")
            grouped[group][name] = value
        parts: dict[str, Any] = {g: GROUPS[g](**v) for g, v in grouped.items()}
        return cls(run_dir=run_dir, model=model or ModelConfig(),
                   selection=selection or SelectionConfig(), medirl=medirl or MedirlConfig(),
                   **top, **parts)

    def with_fields(self, **fields: Any) -> TrainConfig:
        """A copy with flat fields replaced in their groups (as :meth:`build` takes them)."""
        top = {k: fields.pop(k) for k in ("run_dir", "objective", "encoding", "init_from",
                                          "model", "selection", "medirl") if k in fields}
        changes: dict[str, dict[str, Any]] = {}
        for name, value in fields.items():
            group = FIELD_GROUPS.get(name)
            if group is None:
                raise ConfigFieldError(name, "no such training setting", "TrainConfig")
            changes.setdefault(group, {})[name] = value
        parts = {g: dataclasses.replace(getattr(self, g), **v) for g, v in changes.items()}
        return dataclasses.replace(self, **top, **parts)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_mapping(self)
        return out

    @classmethod
    def from_dict(cls, data: object, *, name: str | None = None) -> TrainConfig:
        """A config from its record (grouped, or the flat record of version 1 and 2);
        ``name`` is what errors call the record (default ``TrainConfig``)."""
        if isinstance(data, Mapping) and "data" not in data:
            data = regroup(data)
        return from_mapping(cls, data, name=name)


def regroup(flat: Mapping[str, Any]) -> dict[str, Any]:
    """A flat record (versions 1 and 2: every field at the top) as a grouped one."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        group = FIELD_GROUPS.get(key)
        if group is None:
            out[key] = value  # (an unknown key stays, and from_mapping names it)
        else:
            out.setdefault(group, {})[key] = value
    return out


RUN_KINDS = ("fcn-run", "medirl-run")
"""The folder kinds of a training run (:mod:`hapdata.manifest`)."""
CONFIG_FILE = "config.json"
"""The run's :class:`TrainConfig`, next to its weights."""
CONFIG_FORMAT = "hapdata.train-config"
CONFIG_VERSION = 3
"""3: grouped by concern; 2 (read still): flat, the path fields relative to the run folder
(:mod:`hapdata.references`); 1 (read still): flat, paths as they were given, absolute or
relative to the working folder of the day."""
PATH_FIELDS = (("data", "dataset_dir"), ("data", "cache_dir"), ("logging", "rerun"),
               (None, "init_from"))
"""The :class:`TrainConfig` fields that name files or folders: ``(group, field)``."""
RESUMABLE_FIELDS = ("optim.epochs", "optim.patience", "runtime.device", "runtime.precision",
                    "runtime.threads", "logging.rerun", "data.cache_dir", "data.test_part",
                    "data.dataset_dir", "parallel.nproc", "data.shards", "parallel.sampling")
"""Fields (dotted) a resumed run may change (the others must match the saved run)."""


def _get(record: dict[str, Any], group: str | None, name: str) -> Any:
    return record[name] if group is None else record[group][name]


def _set(record: dict[str, Any], group: str | None, name: str, value: Any) -> None:
    if group is None:
        record[name] = value
    else:
        record[group][name] = value


def config_record(config: TrainConfig) -> dict[str, Any]:
    """``config.to_dict()`` as a run records it (``config.json``, and the checkpoints): the
    path fields relative to the run folder, the run folder itself ``.``, so that a run moved
    with its dataset still finds it."""
    data = config.to_dict()
    for group, name in PATH_FIELDS:
        _set(data, group, name, relative_reference(_get(data, group, name), config.run_dir))
    data["run_dir"] = "."
    return data


def with_paths(config: TrainConfig, paths: Mapping[tuple[str | None, str], str]
               ) -> TrainConfig:
    """``config`` with the path fields ``(group, field) -> value`` replaced."""
    top: dict[str, Any] = {name: v for (group, name), v in paths.items() if group is None}
    groups: dict[str, dict[str, str]] = {}
    for (group, name), v in paths.items():
        if group is not None:
            groups.setdefault(group, {})[name] = v
    parts: dict[str, Any] = {g: dataclasses.replace(getattr(config, g), **v)
                             for g, v in groups.items()}
    return dataclasses.replace(config, **top, **parts)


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
    missing, corrupt or not a hapdata run config, or naming the folder when its manifest says
    it is not a training run).

    Its ``run_dir`` is ``run_dir``, whatever the file records: a run directory is where its
    files are (a copied or moved run is read, resumed and evaluated where it is now). Its
    path fields are where the record says, relative to ``run_dir`` (versions 2 and 3), or as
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
    if not isinstance(data.get("version"), int) or data["version"] > CONFIG_VERSION:
        raise FileError(path, f"run config version {data.get('version')!r}; this hapdata "
                              f"reads versions up to {CONFIG_VERSION}")
    try:
        config = TrainConfig.from_dict(data.get("config"), name="config")
    except ConfigError as exc:
        raise FileError(path, str(exc)) from exc
    relative = data.get("version") != 1
    record = config.to_dict()
    paths = {(group, name): resolve_entry(_get(record, group, name), run_dir,
                                          relative_to_record=relative)
             for group, name in PATH_FIELDS}
    return with_paths(dataclasses.replace(config, run_dir=str(run_dir)), paths)


def changed_fields(saved: TrainConfig, asked: TrainConfig) -> list[tuple[str, Any, Any]]:
    """The fields (dotted names) whose values differ: ``(name, saved value, asked value)``,
    ``run_dir`` aside."""
    a, b = _flatten(saved.to_dict()), _flatten(asked.to_dict())
    return [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b))
            if k != "run_dir" and a.get(k) != b.get(k)]


def _flatten(record: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in record.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and key in (*GROUPS, "model") and not prefix:
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out
