"""The configuration of an IRL run: one frozen dataclass, saved as ``RUN_DIR/config.json``.

Defaults are the authors' (robotics-upo/upo_nav_irl, ``launch/upo_nav_irl-RTIRL.launch`` and
``-RLT.launch``): 30 epochs, batch 250 (RTIRL) or 125 (RLT), 3 RRT* plans per demonstration,
step ``alpha`` 0.2, stabiliser increment 0.1 per epoch, random initial weights normalised
to sum 1. What hapdata adds is said per field (the RRT* budget, RLT's loss term, the
validation share); docs/irl.md explains each choice.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args

from hapdata import __version__
from hapdata.errors import ConfigError, FileError
from hapdata.files import write_json
from hapdata.manifest import require_manifest

Method = Literal["rtirl", "rlt"]
METHODS: tuple[str, ...] = get_args(Method)
"""RTIRL (maximum-entropy IRL with RRT*, Pérez-Higueras et al. 2016) and RLT (maximum-margin
planning with RRT*, Shiarlis et al. 2017)."""

PAPER_BATCH = {"rtirl": 250, "rlt": 125}
"""The authors' batch sizes: one update per epoch on 250 demonstrations (RTIRL), two (RLT)."""

Init = Literal["random", "uniform", "authors"]
INITS: tuple[str, ...] = get_args(Init)

DEFAULT_ITERATIONS = 10000
"""RRT* iterations per plan while learning: synth's expert budget (within 0.1 % of the
optimal cost, median); below ~4000 the first path found is nearly all RRT* returns, whatever
the weights. docs/irl.md and BENCHMARKS.md compare it with a 4x larger budget."""


@dataclass(frozen=True)
class IRLConfig:
    """One learning run (``hapdata irl fit``); saved as ``RUN_DIR/config.json``."""

    dataset_dir: str
    """Folder of episode MCAPs with ``index.parquet`` and ``splits/``."""
    split: str
    """Name of the split (``splits/<split>.json``)."""
    run_dir: str
    """Output folder of the run."""
    method: Method = "rtirl"
    """``rtirl`` or ``rlt``."""
    train_part: str = ""
    """Part of the split to learn from ('' : ``train`` or ``learning``)."""
    val_part: str = ""
    """Part to measure μ on after each update ('' : ``val``/``validation``, else a share
    of the learning part carved out as ``hapdata train`` carves it; ``-`` : carve always)."""
    val_fraction: float = 0.1
    """Share of the learning part carved out for validation when the split has no
    validation part (the same episodes ``hapdata train`` validates on)."""
    val_every: int = 1
    """Measure the validation μ after every this many updates (and after the last; the
    initial weights always): one plan per validation demonstration each time."""
    epochs: int = 30
    """Passes over the learning demonstrations (authors: 30)."""
    batch_size: int = 0
    """Demonstrations per weight update (0 : the authors' value for the method, 250 RTIRL,
    125 RLT). An epoch has ``max(1, round(n / batch_size))`` updates over consecutive,
    near-equal batches of the ``n`` demonstrations in id order, so that none is left out
    (the authors dropped the remainder, with 197 bags and batch 250 that would be all)."""
    repetitions: int = 3
    """RRT* plans per demonstration and update, their feature counts averaged (authors: 3)."""
    alpha: float = 0.2
    """Step size: ``w <- max(0, w - (alpha / s) * gradient)`` (authors: 0.2)."""
    stab_incr: float = 0.1
    """Increment of the stabiliser ``s`` (from 1) after every epoch (authors: 0.1)."""
    init: Init = "random"
    """Initial weights: ``random`` (uniform, normalised: the authors), ``uniform`` (all 1/5)
    or ``authors`` (the hand-set social weights)."""
    seed: int = 0
    """Seed of the initial weights and of every plan (plans are seeded per update,
    demonstration and repetition, so a run is the same whatever the workers)."""
    iterations: int = DEFAULT_ITERATIONS
    """RRT* iterations per plan (an iteration limit keeps every plan reproducible)."""
    robot_radius_m: float = 0.2
    """Robot radius of the planner's collision check (``hapdata plan``'s default)."""
    loss_weight: float = 0.1
    """RLT's loss term: the planner's cost is ``max(c(x) - loss_weight * l(x), floor)``,
    ``l(x) = 1 - exp(-d(x)² / (2 loss_sigma_m²))``, ``d`` the distance to the
    demonstration (a margin: paths away from the demonstration look cheaper)."""
    loss_sigma_m: float = 0.5
    """Width of RLT's loss term, metres."""

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"--method: expected one of {', '.join(METHODS)}, "
                              f"got {self.method!r}")
        if self.init not in INITS:
            raise ConfigError(f"--init: expected one of {', '.join(INITS)}, got {self.init!r}")
        for name, low in (("epochs", 1), ("batch_size", 0), ("repetitions", 1), ("seed", 0),
                          ("iterations", 1), ("val_every", 1)):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise ConfigError(f"--{name.replace('_', '-')}: expected an integer ≥ {low}, "
                                  f"got {value!r}")
        for name in ("alpha", "stab_incr", "robot_radius_m", "loss_weight", "loss_sigma_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) \
                    or not math.isfinite(value) or value < 0:
                raise ConfigError(f"--{name.replace('_', '-')}: expected a finite number ≥ 0, "
                                  f"got {value!r}")
            object.__setattr__(self, name, float(value))
        if not self.alpha > 0 or not self.loss_sigma_m > 0:
            raise ConfigError("--alpha and --loss-sigma must be > 0")
        if not 0.0 < self.val_fraction < 1.0:
            raise ConfigError(f"--val-fraction: expected 0 < f < 1, got {self.val_fraction!r}")
        if self.batch_size == 0:
            object.__setattr__(self, "batch_size", PAPER_BATCH[self.method])

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: object) -> IRLConfig:
        if not isinstance(data, dict):
            raise ConfigError(f"irl config: expected a JSON object, got {type(data).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"irl config: unknown field {unknown[0]!r}")
        try:
            return cls(**data)
        except TypeError as exc:  # a required field is missing
            raise ConfigError(f"irl config: {exc}") from exc


RESUMABLE_FIELDS = ("epochs", "dataset_dir", "run_dir", "val_every")
"""Fields a resumed run may change (more epochs continue the stabiliser's schedule)."""

CONFIG_FILE = "config.json"
CONFIG_FORMAT = "hapdata.irl-config"


def save_config(config: IRLConfig, run_dir: str | Path) -> Path:
    """Write ``RUN_DIR/config.json`` atomically."""
    data = {"format": CONFIG_FORMAT, "version": 1, "hapdata_version": __version__,
            "config": config.to_dict()}
    return write_json(Path(run_dir) / CONFIG_FILE, data, what="the run config")


def load_config(run_dir: str | Path) -> IRLConfig:
    """The :class:`IRLConfig` of a run folder (its ``run_dir`` is where the folder is now);
    a folder of another kind (its manifest) is refused naming it."""
    manifest = require_manifest(run_dir, wanted="an IRL run (hapdata irl fit)")
    if manifest.kind != "irl-run":
        raise FileError(Path(run_dir), f"is {manifest.words}, not an IRL run of hapdata irl "
                                       f"fit")
    path = Path(run_dir) / CONFIG_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileError(path, "no run config here: the run has not started") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileError(path, f"cannot read the run config: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != CONFIG_FORMAT:
        raise FileError(path, f"not a hapdata irl run config (no format {CONFIG_FORMAT!r})")
    try:
        config = IRLConfig.from_dict(data.get("config"))
    except ConfigError as exc:
        raise FileError(path, str(exc)) from exc
    return dataclasses.replace(config, run_dir=str(run_dir))


def check_resume(saved: IRLConfig, asked: IRLConfig) -> IRLConfig:
    """The config a resumed run continues with: the saved one, with the fields a resume
    may change taken from ``asked``; any other difference is a :class:`ConfigError`."""
    for f in dataclasses.fields(IRLConfig):
        if f.name in RESUMABLE_FIELDS:
            continue
        if getattr(saved, f.name) != getattr(asked, f.name):
            raise ConfigError(f"{asked.run_dir}: the run was started with {f.name}="
                              f"{getattr(saved, f.name)!r}, not {getattr(asked, f.name)!r}; "
                              f"resume with the same settings or choose another folder")
    return dataclasses.replace(saved, **{n: getattr(asked, n) for n in RESUMABLE_FIELDS})
