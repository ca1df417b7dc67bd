"""What an experiment is: its approaches, how it trains and plans, where its files go.

The approaches (:data:`PAPER_APPROACHES`): the paper's FCN + RRT* (the prediction as cost,
70 % of the samples drawn from it), and uniform RRT* on the hand-designed social cost and on
path length; the IRL baselines (:mod:`hapdata.pipeline.irl`) and medirl
(:mod:`hapdata.pipeline.medirl`) add theirs. :class:`RunOptions` is how every step trains and
plans; :class:`Layout` is where it writes, under the experiment's root::

    episodes/                 the dataset (episodes, index.parquet, splits/)
    models/<set>/             the training run of the set (hapdata train's run directory)
    results/<set>/<approach>/ one results MCAP per test episode (hapdata plan's output)
    report/                   hapdata eval's report over every set
    steps/<step>.json         the done-markers (hapdata.pipeline.steps)

so ``hapdata eval root/results/*/* -o REPORT`` rebuilds the report (the test-set label is
the parent folder's name). The steps themselves are in :mod:`hapdata.pipeline.experiment`;
this module imports none of them, so every step module can use it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Annotated, Any

from hapdata.config import (
    Fraction,
    NonNegative,
    NonNegativeInt,
    PositiveInt,
    check_fields,
    one_of,
)
from hapdata.errors import ConfigError, ConfigFieldError
from hapdata.plan import DEFAULT_PREDICTION_ALPHA, PREDICTION_SCALES
from hapdata.plan.batch import PAPER_BIAS
from hapdata.progress import ProgressMode

REAL_PLANNER: dict[str, Any] = {"prediction_scale": "max", "alpha": 30.0}
"""How FCN+RRT* plans on the real demonstrations by default (``reproduce upo-real``): the
prediction divided by its maximum, α = 30. Chosen on validation folds carved from set1's
learning bags (docs/results.md); the paper's planner is ``raw``, α = 3."""
REAL_TRAINING: dict[str, Any] = {"init_from": "pretrained:synthetic-paper-10k-ladder",
                                 "patience": 8,
                                 "select_by": "mu",
                                 "medirl_init_from": "pretrained:synthetic-paper-10k"}
"""How the FCN trains on the real demonstrations by default (``reproduce upo-real``): from
hapdata's shipped synthetic pretraining of the ladder architecture
(``synthetic-paper-10k-ladder``: lower held-out μ than MSFCN8's on both sets' learning bags by
3-fold cross-validation; docs/results.md, "An architecture beside MSFCN8"), keeping the epoch
whose predictions plan closest to the validation demonstrations (``select_by = 'mu'``),
stopped 8 epochs after it. Chosen on the validation bags carved from set1's and set2's
learning parts (docs/results.md); the paper trains from random weights for 80 epochs and
keeps the lowest validation loss (``--init-from none --patience 0 --select-by loss``). The
medirl cost network starts from MSFCN8's pretraining's features (``synthetic-paper-10k``;
validation μ set1 0.44 → 0.28 m, set2 0.31 → 0.18, docs/medirl.md; ``--medirl-init-from
none``: random)."""


SELECT_ITERATIONS = 30000
"""RRT* iterations of a validation plan when the run's plans have a time budget (about what
a 1 s plan reaches on these grids; an iteration budget keeps validation reproducible)."""


@dataclass(frozen=True)
class Approach:
    """One way to plan: a results directory of its own."""

    name: str
    """Folder name of its results (the approach's name in the report)."""
    cost: str
    """The planner's edge cost: ``prediction``, ``social`` or ``length``."""
    uses_model: bool
    """Whether the FCN's prediction is the cost and the sampling bias."""
    published: bool = False
    """With ``uses_model``: the authors' published model of the set, not the one trained."""
    description: str = ""
    """What it is, in words, for the report (``plan.json``'s description; '' : none)."""
    irl: str = ""
    """The IRL method whose learned weights make the social cost, or ``medirl`` whose learned
    cost map is the cost ('' : none; :mod:`hapdata.pipeline.irl`)."""

    def record(self) -> dict[str, Any]:
        """The approach as its plan step's parameters hold it (no empty description or IRL
        method, so the paper's approaches keep the digests of their finished steps)."""
        return {k: v for k, v in asdict(self).items()
                if k not in ("description", "irl") or v}


PAPER_APPROACHES = (
    Approach("fcn-rrtstar", "prediction", True),
    Approach("rrtstar-social", "social", False),
    Approach("rrtstar-length", "length", False),
)
"""The paper's method and the two uniform RRT* baselines."""
PUBLISHED_APPROACH = Approach("published-rrtstar", "prediction", True, published=True)
"""The authors' published network of the set, through the same planner as hapdata's."""
BASELINE = "rrtstar-social"
"""The approach the report compares the others with, episode by episode."""


@dataclass(frozen=True)
class RunOptions:
    """How an experiment trains and plans (defaults: the paper's, a 1 s budget per plan)."""

    epochs: PositiveInt = 80
    """Training epochs (paper 80)."""
    batch_size: PositiveInt = 10
    """Training batch size (paper 10)."""
    val_fraction: float = 0.1
    """Share of the learning part held out for validation when a split has no validation
    part (the paper's real sets)."""
    time_s: NonNegative = 1.0
    """Wall-clock budget of each plan, seconds (0: none, then ``iterations`` must be set)."""
    iterations: NonNegativeInt = 0
    """Iteration budget of each plan (0: none; reproducible bit for bit when set)."""
    bias: Fraction = PAPER_BIAS
    """Share of the FCN+RRT* samples drawn from the prediction (paper 0.7)."""
    prediction_scale: Annotated[str, one_of(PREDICTION_SCALES)] = "raw"
    """How the prediction becomes a cost and a sampling density: ``raw`` (the paper's) or
    ``max`` (divided by its maximum; :data:`REAL_PLANNER`); see :mod:`hapdata.plan.cost`."""
    alpha: NonNegative = DEFAULT_PREDICTION_ALPHA
    """α of the prediction cost ``1 + α (1 − p)`` (the paper's planner: 3)."""
    seed: int = 0
    """Seed of training and of every plan."""
    device: str = "auto"
    """Training device (``auto``: CUDA when available); plans run on the CPU."""
    threads: NonNegativeInt = 0
    """Torch CPU threads for training (0: torch's default)."""
    workers: PositiveInt | None = None
    """Parallel workers of ingest, synth, plan and eval (None: every CPU)."""
    progress: ProgressMode = "auto"
    """Progress bars."""
    irl_epochs: PositiveInt = 30
    """Epochs of the IRL learners (the authors: 30)."""
    irl_iterations: PositiveInt = 10000
    """RRT* iterations per plan while the IRL learners learn (docs/irl.md)."""
    medirl_epochs: PositiveInt = 30
    """Epochs of the medirl objective (docs/medirl.md)."""
    medirl_iterations: PositiveInt = 5000
    """RRT* iterations per learning plan of the medirl objective (docs/medirl.md)."""
    patience: NonNegativeInt = 0
    """Stop training this many epochs after the best validation loss (0: never, as the
    paper)."""
    select_by: Annotated[str, one_of(("loss", "mu"))] = "loss"
    """Which epoch of the FCN's training is kept: ``loss`` (the lowest validation loss, the
    paper) or ``mu`` (the lowest mean μ of RRT* plans on the validation predictions, planned
    with this run's bias, prediction scale and α, and ``iterations`` or else 30,000
    iterations; :mod:`hapdata.train.planners`)."""
    init_from: str = ""
    """Weights the FCN starts from: a run folder, a published ``.h5`` or shipped weights
    (``pretrained:<name>``); '' : random, as the paper."""
    medirl_init_from: str = ""
    """Weights the medirl cost network starts from (``hapdata.train.medirl.init``: a path
    predictor's features under a flat cost head, or a medirl run's map); '' : random."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.time_s == 0 and self.iterations == 0:
            raise ConfigFieldError("time_s", "no budget: the time and the iterations of a "
                                   "plan are both 0", "RunOptions")

    def train_params(self) -> dict[str, Any]:
        """The training step's parameters (no empty ``init_from`` nor zero ``patience``, so
        the paper's runs keep the digests of their finished steps)."""
        return {k: v for k, v in asdict(self).items()
                if k in ("epochs", "batch_size", "val_fraction", "seed", "device")
                or (k in ("init_from", "patience") and v)
                or (k == "select_by" and v != "loss")} | self._selection_params()

    def _selection_params(self) -> dict[str, Any]:
        """What the validation plans of ``select_by = 'mu'`` depend on (none otherwise)."""
        if self.select_by == "loss":
            return {}
        return {"select_plan": self.selection()}

    def selection(self) -> dict[str, Any]:
        """The FCN's checkpoint selection (:attr:`select_by`) with this run's planner: the
        fields of :class:`hapdata.train.SelectionConfig` it sets."""
        return {"by": self.select_by, "iterations": self.iterations or SELECT_ITERATIONS,
                "bias": self.bias, "prediction_scale": self.prediction_scale,
                "alpha": self.alpha}

    def irl_params(self) -> dict[str, Any]:
        return {k: v for k, v in asdict(self).items()
                if k in ("irl_epochs", "irl_iterations", "val_fraction", "seed")}

    def medirl_params(self) -> dict[str, Any]:
        """The medirl step's parameters (no empty ``medirl_init_from``: the runs made before
        it existed keep their digests)."""
        return {k: v for k, v in asdict(self).items()
                if k in ("medirl_epochs", "medirl_iterations", "batch_size", "val_fraction",
                         "seed") or (k == "medirl_init_from" and v)}

    def plan_params(self) -> dict[str, Any]:
        return {k: v for k, v in asdict(self).items()
                if k in ("time_s", "iterations", "bias", "seed", "prediction_scale", "alpha")}


@dataclass(frozen=True)
class Layout:
    """Where an experiment's files go (see the module docstring)."""

    root: Path

    @property
    def episodes(self) -> Path:
        return self.root / "episodes"

    @property
    def report(self) -> Path:
        return self.root / "report"

    @property
    def steps(self) -> Path:
        return self.root / "steps"

    def model(self, test_set: str) -> Path:
        return self.root / "models" / test_set

    def irl_model(self, test_set: str, method: str) -> Path:
        return self.root / "models" / f"{test_set}-{method}"

    def results(self, test_set: str, approach: str) -> Path:
        return self.root / "results" / test_set / approach


def part_files(dataset_dir: Path, split: str, part: str) -> list[Path]:
    """The episode files of one part of a split, from the index (sorted by id)."""
    from hapdata.dataset import load_index, load_split

    ids = load_split(dataset_dir, split).get(part, [])
    files = dict(zip(*(load_index(dataset_dir)[c].astype(str) for c in ("episode_id", "file")),
                     strict=True))
    missing = [e for e in ids if e not in files]
    if missing:
        raise ConfigError(f"{dataset_dir}: split {split!r} names {len(missing)} episode(s) the "
                          f"index lacks, e.g. {missing[0]!r}")
    return [dataset_dir / files[e] for e in sorted(ids)]


def check_models(options: RunOptions) -> None:
    """Refuse, before the first step, a model option that does not name a model of the kind
    it needs: the FCN's ``init_from`` (a path prediction) and medirl's ``medirl_init_from``
    (a path prediction or a cost map). Torch-free (:mod:`hapdata.model.reference`)."""
    from hapdata.model.reference import resolve_model

    if options.init_from:
        resolve_model(options.init_from, kinds=("path-prediction",), what="--init-from")
    if options.medirl_init_from:
        resolve_model(options.medirl_init_from, kinds=("path-prediction", "cost-map"),
                      what="--medirl-init-from")


def init_digest(spec: str) -> str:
    """The identity of the weights a training starts from: its weights' SHA-256, as the
    model reference gives it (a run's checkpoint tensors, a published file)."""
    from hapdata.model.reference import resolve_model

    return resolve_model(spec, what="--init-from").weights_sha256
