"""Plan on episode files and write one results MCAP each (what ``hapdata plan`` runs).

Per episode: read its grids and scene, run the model on the input grid (when a model is
given), build the cost grid (``prediction``, ``social`` or ``length``), plan, and write
``OUT_DIR/<episode file stem>.mcap`` with :func:`hapdata.mcapio.write_result`: stamped at the
episode's first stamp (one timeline with its episode), naming the episode by id, SHA-256
and path relative to the result, and the model relative to the result
(:mod:`hapdata.references`), so that moving the folders together keeps them found. A run that
finds no path in its budget is a result (``success = false``); an unreadable episode or a
cost that cannot be built is a per-file failure of the batch.

A model is whatever :func:`hapdata.model.reference.resolve_model` resolves (a run folder,
an ensemble, ``pretrained:NAME``, a published ``.h5``), and its kind says how it plans: a
path prediction (an FCN: its prediction is the cost and the sampling bias), learned
social-cost weights (``hapdata irl fit``, :mod:`hapdata.model.social`: its weights make the
``social`` cost and the samples stay uniform, as in the authors' planner), or a learned cost
map (``hapdata train --objective medirl``, or an ensemble of them: the network's output is
the cost per metre, in the ``social`` slot of an externally computed cost grid; with
``bias`` > 0 (default: the bias the run learned with) the samples come from ``(max c − c) /
(max c − min c)``, 1 on the cheapest cells; the result records the cost map as its
prediction, so that inspect shows it beside the plan). The model is resolved before the
output folder is touched: a model that is not one leaves nothing behind. Loading a network
imports the model layer only (:mod:`hapdata.model.loading`), never the trainer.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from hapdata import __version__
from hapdata.config import NonNegativeInt, check_fields
from hapdata.errors import ConfigError, HapdataError, PlanError
from hapdata.executor import BatchReport, ExecutorKind, run_batch
from hapdata.files import find_mcap_files, write_json
from hapdata.grid import GridSpec
from hapdata.manifest import claim_folder
from hapdata.mcapio import read_episode, write_result
from hapdata.model.reference import ModelRef, resolve_model
from hapdata.model.social import SocialModel, load_social_model
from hapdata.plan.config import RRTStarConfig
from hapdata.plan.cost import MIN_CELL_COST
from hapdata.plan.planner import plan
from hapdata.plan.problem import problem_from_episode
from hapdata.progress import ProgressMode
from hapdata.references import relative_reference, sha256_file
from hapdata.results import PredictionGrid
from hapdata.social import DEFAULT_SHAPE, DEFAULT_WEIGHTS, social_cost_grid

log = logging.getLogger(__name__)

PAPER_BIAS = 0.7
"""Share of samples drawn from the prediction in the paper."""


class Predictor(Protocol):
    """What plan needs of a model (``hapdata.model.loading.load_predictor`` returns one)."""

    def predict(self, grid_u8: Any, grid: GridSpec | None = None) -> PredictionGrid: ...


@dataclass(frozen=True)
class PlanOptions:
    """What ``hapdata plan`` does to every episode; saved as ``OUT_DIR/plan.json``."""

    out_dir: Path
    """Folder of the results MCAPs."""
    config: RRTStarConfig = field(default_factory=RRTStarConfig)
    """The planner's settings, including ``cost`` and ``bias``."""
    model: ModelRef | None = None
    """The model (:func:`~hapdata.model.reference.resolve_model`): a path prediction (the
    cost and the sampling bias), a cost map, or social-cost weights (``social`` holds
    them)."""
    seed: NonNegativeInt = 0
    """Seed of every episode's run (each run is reproducible on its own)."""
    device: str = "cpu"
    """Device of the model (``cpu`` or ``cuda``)."""
    description: str = ""
    """What the approach is, in words, for the evaluation report ('' : its settings say it;
    ``plan.json``'s ``description``)."""
    social: SocialModel | None = None
    """The learned social cost (an IRL run's weights and shapes) of ``model`` or
    ``cost_model``, when one is social-cost weights (None: the authors' fixed weights)."""
    cost_model: ModelRef | None = None
    """Both learned signals in one planner: with a path-predicting ``model`` (the sampling
    density), the model whose output is the cost instead of the prediction's: a learned
    cost map (medirl) or learned social-cost weights (IRL); ``cost='social'``."""

    @property
    def cost_map(self) -> bool:
        """Whether ``model`` is a learned cost map: its output is the cost
        (``cost='social'``), and with ``bias`` > 0 the sampling density is
        :func:`cost_map_problem_inputs`'s."""
        return self.model is not None and self.model.kind == "cost-map"

    @property
    def cost_source(self) -> ModelRef | None:
        """The model whose output (or weights) make the cost: ``cost_model``, else
        ``model`` when it is a cost map or social-cost weights."""
        if self.cost_model is not None:
            return self.cost_model
        return self.model if self.model is not None and \
            self.model.kind != "path-prediction" else None

    @property
    def network(self) -> bool:
        """Whether planning runs a network (a path prediction or a cost map)."""
        return self.model is not None and self.model.is_network

    def __post_init__(self) -> None:
        check_fields(self)
        model = self.model
        if self.cost_model is not None:
            self._check_two_models()
            return
        if (model is not None and model.kind == "social-cost") != (self.social is not None):
            raise ConfigError("PlanOptions: social holds the weights of a social-cost model, "
                              "and only of one")
        if model is not None and model.kind != "path-prediction" and \
                self.config.cost != "social":
            raise ConfigError(f"{model.spec}: {model.describe()} plans with --cost social "
                              f"(its own cost), not {self.config.cost}")
        if self.config.cost == "prediction" and (model is None or
                                                 model.kind != "path-prediction"):
            raise ConfigError("--cost prediction needs a path-predicting network (--model RUN "
                              "of hapdata train, pretrained:NAME, a published .h5); without "
                              "one use --cost social|length")
        if self.config.bias > 0 and not self.network:
            raise ConfigError("--bias > 0 samples from a network's output (a path prediction "
                              "or a cost map); without one (or with learned social-cost "
                              "weights) use --bias 0")

    def _check_two_models(self) -> None:
        model, cost_model = self.model, self.cost_model
        assert cost_model is not None
        if model is None or model.kind != "path-prediction":
            raise ConfigError(f"--cost-model {cost_model.spec}: needs a path-predicting "
                              f"--model (its prediction is the sampling density)")
        if cost_model.kind == "path-prediction":
            raise ConfigError(f"--cost-model {cost_model.spec}: is {cost_model.describe()}; "
                              f"the cost comes from a learned cost map or learned social-cost "
                              f"weights")
        if (cost_model.kind == "social-cost") != (self.social is not None):
            raise ConfigError("PlanOptions: social holds the weights of the social-cost "
                              "model, and only of one")
        if self.config.cost != "social":
            raise ConfigError(f"--cost-model {cost_model.spec}: plans with --cost social (its "
                              f"own cost), not {self.config.cost}")

    def to_dict(self) -> dict[str, Any]:
        """The planning record: paths relative to ``out_dir`` (the record's folder), so that
        it stays true when the folders move together (:mod:`hapdata.references`)."""
        model = None if self.model is None else relative_reference(self.model.spec,
                                                                   self.out_dir)
        out = {"out_dir": ".", "config": self.config.to_dict(), "model": model,
               "model_ref": None if self.model is None
               else self.model.to_dict(relative_to=self.out_dir),
               "cost_model_ref": None if self.cost_model is None
               else self.cost_model.to_dict(relative_to=self.out_dir),
               "seed": self.seed, "device": self.device,
               "social_cost": None if self.social is None else self.social.to_dict(),
               "cost_map": self.cost_map, "hapdata_version": __version__}
        if self.description:
            out["description"] = self.description
        return out


def make_options(out_dir: str | os.PathLike[str], *, model: str | os.PathLike[str] | None = None,
                 cost_model: str | os.PathLike[str] | None = None,
                 cost: str | None = None, bias: float | None = None,
                 iterations: int = 0, time_s: float | None = None, seed: int = 0,
                 device: str = "cpu", description: str = "", **config: Any) -> PlanOptions:
    """Options with the CLI's defaults, by the model's kind (resolved here, torch-free): with
    a path prediction, the paper's FCN+RRT* (prediction cost, bias 0.7); with a cost map,
    RRT* on it, sampling with the bias it learned with; with social-cost weights, uniform
    RRT* on them; without a model, uniform RRT* on ``cost`` (default ``length``). With a
    ``cost_model`` too (a cost map or social-cost weights), the path prediction is the
    sampling density (bias 0.7) and the cost model's output the cost."""
    ref = None if model is None else resolve_model(model, what="--model")
    kind = None if ref is None else ref.kind
    social = load_social_model(ref.path) if ref is not None and kind == "social-cost" \
        else None
    costs = None
    if cost_model is not None:
        costs = resolve_model(cost_model, kinds=("cost-map", "social-cost"),
                              what="--cost-model")
        social = load_social_model(costs.path) if costs.kind == "social-cost" else None
        cost = "social" if cost is None else cost
        bias = PAPER_BIAS if bias is None else bias
    if cost is None:
        cost = {None: "length", "path-prediction": "prediction"}.get(kind, "social")
    if bias is None:
        bias = PAPER_BIAS if kind == "path-prediction" else \
            (ref.sampling_bias or 0.0) if ref is not None and kind == "cost-map" else 0.0
    if time_s is None:
        time_s = 0.0 if iterations > 0 else 1.0
    cfg = RRTStarConfig(cost=cost, bias=bias, max_iterations=iterations, max_time_s=time_s,
                        **config)
    if not description and kind == "cost-map":
        description = "learned cost map (medirl)"
    if not description and costs is not None:
        what = "learned cost map" if costs.kind == "cost-map" else "learned social cost"
        description = f"FCN prediction as sampling density, {what} as cost"
    return PlanOptions(out_dir=Path(out_dir), config=cfg, model=ref, seed=seed, device=device,
                       description=description, social=social, cost_model=costs)


def cost_map_problem_inputs(cost: PredictionGrid, bias: float
                            ) -> tuple[PredictionGrid | None, npt.NDArray[np.float64]]:
    """A learned cost map's sampling density (``(max c − c) / (max c − min c)``, 1 on the
    cheapest cells, 0 on the dearest, when ``bias`` > 0; else None) and its cost grid
    (float64, at least :data:`~hapdata.plan.cost.MIN_CELL_COST`)."""
    c = np.maximum(cost.values.astype(np.float64), MIN_CELL_COST)
    density = None
    if bias > 0:
        span = float(c.max() - c.min())
        p = (c.max() - c) / span if span > 0 else np.ones_like(c)
        density = PredictionGrid(p.astype(np.float32), cost.grid)
    return density, c


@functools.lru_cache(maxsize=2)
def predictor(model: ModelRef, device: str) -> Predictor:
    """The network of a model, loaded once per process (workers plan many episodes); the
    model layer only (torch is imported here, the trainer never)."""
    from hapdata.model.loading import load_predictor

    loaded: Predictor = load_predictor(model, device=device)
    return loaded


def result_path(episode_file: Path, out_dir: Path) -> Path:
    """``OUT_DIR/<episode file name>``: results keep their episode's name."""
    return out_dir / episode_file.name


@dataclass(frozen=True)
class PlannedFile:
    """What one episode's planning wrote (returned to the batch)."""

    episode_file: Path
    result_file: Path
    success: bool
    final_cost: float
    iterations: int


def plan_episode(episode_file: str | os.PathLike[str], options: PlanOptions) -> PlannedFile:
    """Plan on one episode file and write its results MCAP."""
    path = Path(episode_file)
    episode = read_episode(path, frames=False)
    prediction: PredictionGrid | None = None
    if options.model is not None and options.network:
        prediction = predictor(options.model, options.device).predict(
            episode.input_grid, episode.grid)
    social: npt.NDArray[np.floating[Any]] | None = None
    density = prediction
    costs = options.cost_model
    if costs is not None and costs.kind == "cost-map":  # the FCN samples, the map costs
        cost_map = predictor(costs, options.device).predict(episode.input_grid, episode.grid)
        _, social = cost_map_problem_inputs(cost_map, 0.0)
    elif options.cost_map and prediction is not None:
        density, social = cost_map_problem_inputs(prediction, options.config.bias)
    elif options.config.cost == "social":
        if episode.scene is None:
            raise PlanError(path, "--cost social needs the episode's scene (people, goal, "
                                  "obstacles); this is a grid-only episode")
        learned = options.social
        social = social_cost_grid(episode.scene, episode.grid,
                                  DEFAULT_WEIGHTS if learned is None else learned.weights,
                                  DEFAULT_SHAPE if learned is None else learned.shape)
    try:
        problem = problem_from_episode(episode, density, social_cost=social)
    except (ConfigError, ValueError) as exc:
        raise PlanError(path, f"cannot build the planning problem: {exc}") from exc
    outcome = plan(problem, options.config, seed=options.seed)
    target = result_path(path, options.out_dir)
    options.out_dir.mkdir(parents=True, exist_ok=True)  # (plan_episodes checked it)
    try:
        digest = sha256_file(path)
    except OSError as exc:
        raise PlanError(path, f"cannot read: {exc.strerror or exc}") from exc
    result = outcome.to_result(
        episode_id=episode.episode_id, episode_file=relative_reference(path, target.parent),
        episode_sha256=digest, stamp_ns=episode.first_stamp_ns,
        model="" if options.model is None else relative_reference(options.model.spec,
                                                                 target.parent),
        prediction=prediction,
    )
    if options.cost_map:  # eval: the prediction is a cost map, not a path grid (no grid MSE)
        result = dataclasses.replace(result, metadata=dataclasses.replace(
            result.metadata, params={**result.metadata.params, "cost_map": True}))
    if costs is not None:
        result = dataclasses.replace(result, metadata=dataclasses.replace(
            result.metadata, params={**result.metadata.params,
                                     "cost_model": relative_reference(costs.spec,
                                                                      target.parent)}))
    written = write_result(result, target)
    return PlannedFile(path, written, outcome.stats.success, outcome.stats.final_cost,
                       outcome.stats.iterations)


def check_outputs(files: list[Path], paths: list[str | os.PathLike[str]], out_dir: Path) -> None:
    """Refuse a batch whose results would land among its inputs or on each other: an
    ``out_dir`` inside a folder searched for episodes (the next run would find the results
    there) or holding a named episode, and two episodes of one name (one result each)."""
    out = out_dir.resolve()
    for raw in paths:
        p = Path(raw).resolve()
        if p.is_dir() and out.is_relative_to(p):
            raise ConfigError(f"{raw}: the output folder {out_dir} is inside this folder of "
                              f"episodes (folders are searched recursively); choose an -o "
                              f"outside it")
    names: dict[str, Path] = {}
    for f in files:
        if f.resolve().parent == out:
            raise ConfigError(f"{f}: the output folder holds the episodes; choose another -o")
        other = names.setdefault(f.name, f)
        if other != f:
            raise ConfigError(f"{f}: same file name as {other}; both results would be "
                              f"{result_path(f, out_dir)}")


def plan_episodes(paths: list[str | os.PathLike[str]], options: PlanOptions, *,
                  workers: int | None = None, executor: ExecutorKind = "local",
                  address: str | None = None,
                  progress: ProgressMode = "auto") -> BatchReport[Path, PlannedFile]:
    """Plan on every episode ``paths`` name (files, and folders searched by the rule of
    :func:`hapdata.files.find_mcap_files`); one episode's failure never stops the others."""
    files = find_mcap_files(paths)
    check_outputs(files, paths, options.out_dir)
    for network in (options.model, options.cost_model):
        if network is None or not network.is_network:
            continue
        try:  # fail once, before the batch (and the output folder), on a bad model
            predictor(network, options.device)
        except HapdataError:
            predictor.cache_clear()
            raise
    claim_folder(options.out_dir, "plan", command="hapdata plan")
    write_json(options.out_dir / "plan.json", options.to_dict(), what="the planning record")
    log.debug("planning %d episode file(s) into %s: %s cost, bias %s, %s", len(files),
              options.out_dir, options.config.cost, options.config.bias,
              options.model.describe() if options.model is not None else "no model")
    fn = functools.partial(plan_episode, options=options)
    return run_batch(fn, files, workers=workers, executor=executor, address=address,
                     desc="plan", progress=progress, shared_dir=options.out_dir)

