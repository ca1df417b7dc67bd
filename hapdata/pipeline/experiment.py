"""One test set of an experiment, as the paper runs it: train the FCN on the set's learning
part, then plan on its test part with the three approaches, each a step of its own.

The approaches (:data:`PAPER_APPROACHES`): the paper's FCN + RRT* (the prediction as cost,
70 % of the samples drawn from it), and uniform RRT* on the hand-designed social cost and on
path length. Layout under the experiment's root (:class:`Layout`)::

    episodes/                 the dataset (episodes, index.parquet, splits/)
    models/<set>/             the training run of the set (hapdata train's run directory)
    results/<set>/<approach>/ one results MCAP per test episode (hapdata plan's output)
    report/                   hapdata eval's report over every set
    steps/<step>.json         the done-markers (hapdata.pipeline.steps)

so ``hapdata eval root/results/*/* -o REPORT`` rebuilds the report (the test-set label is
the parent folder's name).
"""

from __future__ import annotations

from collections.abc import Sequence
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
from hapdata.pipeline.steps import StepRecord, Steps
from hapdata.plan import DEFAULT_PREDICTION_ALPHA, PREDICTION_SCALES
from hapdata.plan.batch import PAPER_BIAS
from hapdata.progress import ProgressMode
from hapdata.references import sha256_file

REAL_PLANNER: dict[str, Any] = {"prediction_scale": "max", "alpha": 30.0}
"""How FCN+RRT* plans on the real demonstrations by default (``reproduce upo-real``): the
prediction divided by its maximum, α = 30. Chosen on validation folds carved from set1's
learning bags (docs/results.md); the paper's planner is ``raw``, α = 3."""
REAL_TRAINING: dict[str, Any] = {"init_from": "pretrained:synthetic-paper-10k", "patience": 8,
                                 "select_by": "mu",
                                 "medirl_init_from": "pretrained:synthetic-paper-10k"}
"""How the FCN trains on the real demonstrations by default (``reproduce upo-real``): from
hapdata's shipped synthetic pretraining, keeping the epoch whose predictions plan closest to
the validation demonstrations (``select_by = 'mu'``), stopped 8 epochs after it. Chosen on
the validation bags carved from set1's and set2's learning parts (docs/results.md); the
paper trains from random weights for 80 epochs and keeps the lowest validation loss
(``--init-from none --patience 0 --select-by loss``). The medirl cost network starts from the same
pretraining's features (validation μ set1 0.44 → 0.28 m, set2 0.31 → 0.18, docs/medirl.md;
``--medirl-init-from none``: random)."""


SELECT_ITERATIONS = 30000
"""RRT* iterations of a validation plan when the run's plans have a time budget (about what
a 1 s plan reaches on these grids; an iteration budget keeps validation reproducible)."""


@dataclass(frozen=True)
class SelectionSettings:
    """The planner-side settings of the FCN's checkpoint selection, as plain data (the
    training step builds :class:`hapdata.train.SelectionConfig` from them, lazily: torch)."""

    by: str
    iterations: int
    bias: float
    prediction_scale: str
    alpha: float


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
    iterations; :mod:`hapdata.train.selection`)."""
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
        return {"select_plan": asdict(self.selection())}

    def selection(self) -> SelectionSettings:
        """The FCN's checkpoint selection (:attr:`select_by`) with this run's planner."""
        return SelectionSettings(self.select_by, self.iterations or SELECT_ITERATIONS,
                                 self.bias, self.prediction_scale, self.alpha)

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


def init_digest(spec: str) -> str:
    """The identity of the weights a training starts from: its weights' SHA-256, as the
    model reference gives it (a run's checkpoint tensors, a published file)."""
    from hapdata.model.reference import resolve_model

    return resolve_model(spec, what="--init-from").weights_sha256


def train_step(steps: Steps, layout: Layout, test_set: str, *, split: str,
               options: RunOptions, upstream: str) -> StepRecord:
    """Train the FCN of ``test_set`` on the learning part of ``split`` (resuming a run
    interrupted before; its test part scored with the best weights at the end)."""
    run_dir = layout.model(test_set)

    def work() -> dict[str, Any]:
        from hapdata.dataset import load_split
        from hapdata.eval.validation import fit
        from hapdata.train import SelectionConfig, TrainConfig
        from hapdata.train.data import NO_PART, VAL_NAMES

        # A validation part shrunk to nothing (a small --n of a recipe): carve one instead.
        parts = load_split(layout.episodes, split)
        empty_val = any(name in parts and not parts[name] for name in VAL_NAMES)
        config = TrainConfig(dataset_dir=str(layout.episodes), split=split,
                             run_dir=str(run_dir), epochs=options.epochs,
                             batch_size=options.batch_size, seed=options.seed,
                             device=options.device,  # type: ignore[arg-type]
                             threads=options.threads, val_fraction=options.val_fraction,
                             val_part=NO_PART if empty_val else "",
                             init_from=options.init_from, patience=options.patience,
                             selection=(SelectionConfig(**asdict(options.selection()))
                                        if options.select_by == "mu"
                                        else SelectionConfig()))
        resume = (run_dir / "config.json").is_file()
        result = fit(config, resume=resume, progress=options.progress,
                     workers=options.workers, on_epoch=lambda e: steps.say(
                         f"       epoch {int(e.row['epoch'])}/{e.epochs}: train loss "
                         f"{e.row['train_loss']:.5f}, val loss {e.row['val_loss']:.5f}"
                         + (f", val μ {e.row['val_mu_m']:.3f} m" if "val_mu_m" in e.row
                            else "")
                         + f" ({e.row['seconds']:.0f} s){' *best' if e.best else ''}"))
        test = result.test.scores if result.test is not None else {}
        return {"run_dir": str(run_dir), "epochs": result.epochs_done,
                "best_epoch": result.best_epoch, "selected_by": options.select_by,
                "best_val_loss" if options.select_by == "loss" else "best_val_mu_m":
                    result.best_val_loss,
                "train_episodes": len(result.parts.train),
                "val_episodes": len(result.parts.val),
                "test_episodes": len(result.parts.test), "test_mse": test.get("mse"),
                "runtime": result.runtime, "weights_sha256": init_digest(str(run_dir))}

    params: dict[str, Any] = {"split": split, "upstream": upstream, **options.train_params()}
    if options.init_from:  # new starting weights under the same name re-run the training
        params["init_sha256"] = init_digest(options.init_from)
    return steps.run(f"train-{test_set}", params, work,
                     expect=[run_dir / "best.json", run_dir / "best.safetensors"])


def plan_step(steps: Steps, layout: Layout, test_set: str, approach: Approach, *,
              episodes: Sequence[Path], options: RunOptions, model: StepRecord | None,
              upstream: str, published: Path | None = None) -> StepRecord:
    """Plan every test episode of ``test_set`` with ``approach`` (a published approach on
    the model file ``published``)."""
    out = layout.results(test_set, approach.name)
    run_dir: str | None = None
    digest: str | None = None
    if approach.uses_model and approach.published:
        if published is None:
            raise ConfigError(f"{approach.name} needs the published model of {test_set}")
        run_dir, digest = str(published), sha256_file(published)
    elif approach.uses_model or approach.irl:
        if model is None:
            raise ConfigError(f"{approach.name} needs a trained model")
        run_dir, digest = model.outputs["run_dir"], model.digest

    def work() -> dict[str, Any]:
        from hapdata.plan.batch import make_options, plan_episodes

        plan_options = make_options(out, model=run_dir, cost=approach.cost, bias=bias,
                                    iterations=options.iterations, time_s=options.time_s,
                                    seed=options.seed, device="cpu",
                                    description=approach.description,
                                    **(prediction if approach.uses_model else {}))
        report = plan_episodes(list(episodes), plan_options, workers=options.workers,
                               progress=options.progress)
        solved = sum(p.success for p in report.done)
        steps.say(f"       {approach.name}: {len(report)} planned, {solved} solved, "
                  f"{report.n_failed} failed ({report.wall_s:.1f} s)")
        return {"results_dir": str(out), "planned": len(report), "solved": solved,
                "failed": [f.error for f in report.failures], "incomplete": not report.ok}

    bias = options.bias if approach.uses_model else 0.0
    prediction = {"prediction_scale": options.prediction_scale,
                  "prediction_alpha": options.alpha}
    params = {"approach": approach.record(), "episodes": [str(p) for p in episodes],
              "model": digest, "upstream": upstream, **options.plan_params(), "bias": bias}
    return steps.run(f"plan-{test_set}-{approach.name}", params, work,
                     expect=[out / p.name for p in episodes])


def run_set(steps: Steps, layout: Layout, test_set: str, *, split: str, options: RunOptions,
            upstream: str, approaches: Sequence[Approach] = PAPER_APPROACHES,
            test_part: str = "test", published: Path | None = None) -> list[StepRecord]:
    """Train on ``split`` (the FCN, and the IRL learners its approaches name) and plan on
    its ``test_part`` with every approach (the published ones on the model file
    ``published``)."""
    model = (train_step(steps, layout, test_set, split=split, options=options,
                        upstream=upstream)
             if any(a.uses_model and not a.published for a in approaches) else None)
    learned: dict[str, StepRecord] = {}
    for method in dict.fromkeys(a.irl for a in approaches if a.irl):
        from hapdata.pipeline.irl import irl_step

        learned[method] = irl_step(steps, layout, test_set, method, split=split,
                                   options=options, upstream=upstream)
    episodes = part_files(layout.episodes, split, test_part)
    if not episodes:
        raise ConfigError(f"split {split!r} has no {test_part!r} episodes to plan on")
    return [*([model] if model is not None else []), *learned.values(),
            *(plan_step(steps, layout, test_set, a, episodes=episodes, options=options,
                        model=learned[a.irl] if a.irl else model, upstream=upstream,
                        published=published)
              for a in approaches)]
