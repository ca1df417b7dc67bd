"""The check that the medirl objective can fail: learn a known social cost's map from its own
RRT* expert.

:func:`medirl_check` makes the synthetic demonstrations of the linear learners' recovery
check (:func:`hapdata.irl.weights_check.make_demonstrations`: synth's scenes, each relabelled by
the plan stage's RRT* on the known weights ``w*`` on the episode's own planning problem),
trains a cost map on the learning part (:func:`~hapdata.irl.planned_training.fit_medirl`)
and measures on held-out demonstrations of the same expert:

- **imitation**: the mean μ of RRT* on the learned cost map to the held-out demonstrations,
  against the mean μ of the same RRT* on the true cost (``w*``'s social cost, the expert's
  own); the ratio should stay within 15 %;
- **ranking**: Spearman's rank correlation between the learned cost map and the true cost
  over the free cells (those the robot's centre may enter), averaged over the held-out
  episodes: a cost map that ranks cells as the true cost does, up to any monotone change of
  scale (the planner's optimum is unchanged by scaling; the learned map is normalised).

The network never sees the true cost or the features: only the input raster and the
demonstrations. The benchmark (``benchmarks/medirl.py``) runs it at full size; a test runs a
small version.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError, HapdataError
from hapdata.executor import WorkerPool, run_batch
from hapdata.irl.demos import load_demonstration
from hapdata.irl.medirl import VisitTask, plan_visits
from hapdata.irl.planned_training import fit_medirl
from hapdata.irl.plans import PlanSettings, cost_grid
from hapdata.irl.weights_check import SPLIT, TRUE_WEIGHTS, RecoveryOptions, make_demonstrations
from hapdata.plan import blocked_cells
from hapdata.progress import ProgressMode
from hapdata.social import SocialWeights

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class MedirlCheckOptions:
    """The check's size and settings."""

    true_weights: SocialWeights = TRUE_WEIGHTS
    learning: int = 60
    """Learning demonstrations (a tenth of them carved out for validation)."""
    test: int = 30
    """Held-out demonstrations."""
    seed: int = 0
    """Seed of the synthetic scenes, the run and the test plans."""
    expert_iterations: int = 10000
    """The expert's RRT* iterations (synth's expert budget)."""
    test_iterations: int = 10000
    """RRT* iterations of every test plan, on the learned and on the true cost alike."""
    test_repetitions: int = 2
    """Plans per held-out demonstration and cost."""
    robot_radius_m: float = 0.20
    head: Literal["cost", "logcost"] = "cost"
    """The network's cost head (``cost`` or ``logcost``,
    :class:`~hapdata.model.config.ModelConfig`)."""
    train: dict[str, Any] = field(default_factory=dict)
    """Overrides of :class:`~hapdata.train.TrainConfig` fields (epochs, batch_size, lr, ...)."""
    medirl: dict[str, Any] = field(default_factory=dict)
    """Overrides of :class:`~hapdata.train.MedirlConfig` fields (repetitions, iterations...)."""


@dataclass(frozen=True)
class MedirlCheckResult:
    """What the check measured."""

    mu_learned_m: float
    """Mean μ of RRT* on the learned cost map to the held-out demonstrations."""
    mu_true_m: float
    """Mean μ of RRT* on the true cost to the same demonstrations."""
    mu_uniform_m: float
    """Mean μ of RRT* on a uniform cost (length: where a network starts, its normalised
    cost map nearly flat)."""
    spearman: float
    """Mean over the held-out episodes of the rank correlation over free cells."""
    mu_learned_fit_m: float
    """Mean μ of RRT* on the learned cost map to learning demonstrations (as many as held out,
    the first): how well the map fits what it learned from, beside how it generalises."""
    mu_uniform_fit_m: float
    """Mean μ of RRT* on a uniform cost to the same learning demonstrations."""
    learn_seconds: float
    epochs: int
    best_epoch: int

    @property
    def mu_ratio(self) -> float:
        return self.mu_learned_m / self.mu_true_m

    def passed(self, mu_tolerance: float = 0.15, min_spearman: float = 0.5) -> bool:
        """μ within ``mu_tolerance`` of the true cost's and the rank correlation at least
        ``min_spearman``."""
        return self.mu_ratio <= 1.0 + mu_tolerance and self.spearman >= min_spearman


def ranks(values: npt.ArrayLike) -> FloatArray:
    """Ranks from 1, ties sharing their mean rank (as Spearman's correlation needs)."""
    v = np.asarray(values, dtype=np.float64).ravel()
    _, inverse, counts = np.unique(v, return_inverse=True, return_counts=True)
    ends = np.cumsum(counts)
    mean_rank = ends - (counts - 1) / 2.0
    out: FloatArray = mean_rank[inverse]
    return out


def spearman(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    """Spearman's rank correlation of two equally long samples (NaN when one is constant)."""
    ra, rb = ranks(a), ranks(b)
    ra -= ra.mean()
    rb -= rb.mean()
    den = math.sqrt(float(ra @ ra) * float(rb @ rb))
    return float(ra @ rb / den) if den > 0 else math.nan


def _test_plans(files: list[Path], costs: list[FloatArray], options: MedirlCheckOptions,
                pool: WorkerPool, progress: ProgressMode, *, bias: float = 0.0) -> float:
    tasks = [VisitTask(str(f), c.astype(np.float32),
                       tuple(options.seed * 1000 + 7919 * i + k
                             for k in range(options.test_repetitions)),
                       options.test_iterations, options.robot_radius_m, measure=True,
                       bias=bias)
             for i, (f, c) in enumerate(zip(files, costs, strict=True))]
    report = run_batch(plan_visits, tasks, pool=pool, desc="test plans", progress=progress)
    if not report.ok:
        raise HapdataError(f"medirl check: {report.failures[0]}")
    mus = [v.mu_m for v in report.done if math.isfinite(v.mu_m)]
    if not mus:
        raise HapdataError("medirl check: no test plan reached its goal")
    return float(np.mean(mus))


def medirl_check(root: str | Path, options: MedirlCheckOptions = MedirlCheckOptions(), *,
                 workers: int | None = None, progress: ProgressMode = "auto",
                 resume: bool = False) -> MedirlCheckResult:
    """Run the check in ``root`` (``root/episodes``, ``root/run``); see the module doc. With
    ``resume``, a run already in ``root/run`` is continued (an interrupted check) or, when it
    is complete, only measured again."""
    from hapdata.mcapio import read_episode
    from hapdata.model.config import ModelConfig
    from hapdata.model.encoding import encoding_channels
    from hapdata.model.loading import load_model
    from hapdata.train import MedirlConfig, TrainConfig

    root = Path(root)
    if options.learning < 3 or options.test < 1:
        raise ConfigError("medirl check: needs ≥ 3 learning and ≥ 1 test demonstrations")
    dataset = make_demonstrations(
        root / "episodes",
        RecoveryOptions(true_weights=options.true_weights, learning=options.learning,
                        test=options.test, seed=options.seed,
                        expert_iterations=options.expert_iterations,
                        robot_radius_m=options.robot_radius_m),
        workers=workers, progress=progress)
    config = TrainConfig.build(dataset_dir=str(dataset), split=SPLIT, run_dir=str(root / "run"),
                         objective="medirl",
                         model=ModelConfig(head=options.head, in_channels=encoding_channels(
                             str(options.train.get("encoding", "five")))),
                         device="cpu", precision="fp32", seed=options.seed,
                         **{"epochs": 20, "batch_size": 6, **options.train},
                         medirl=MedirlConfig(robot_radius_m=options.robot_radius_m,
                                             **options.medirl))
    t0 = time.perf_counter()
    run = fit_medirl(config, resume=resume and (root / "run" / "config.json").is_file(),
                     workers=workers, progress=progress)
    learn_s = time.perf_counter() - t0

    from hapdata.dataset import load_index, load_split

    index = load_index(dataset)
    by_id = dict(zip(index["episode_id"].astype(str), index["file"].astype(str), strict=True))
    split = load_split(dataset, SPLIT)
    test_files = [dataset / by_id[e] for e in sorted(split["test"])]
    fit_files = [dataset / by_id[e] for e in sorted(split["train"])[:len(test_files)]]
    learned = load_model(root / "run")
    settings = PlanSettings(iterations=options.test_iterations,
                            robot_radius_m=options.robot_radius_m)
    true_costs, learned_costs, uniform = [], [], []
    rho = []
    for f in test_files:
        demo = load_demonstration(f)
        true_c = cost_grid(demo, options.true_weights, settings)
        grid = read_episode(f, frames=False).input_grid
        c = learned.predict(grid).values.astype(np.float64)
        free = ~blocked_cells(demo.problem, options.robot_radius_m, True)
        rho.append(spearman(c[free], true_c[free]))
        true_costs.append(true_c)
        learned_costs.append(c)
        uniform.append(np.ones_like(c))
    fit_costs = [learned.predict(read_episode(f, frames=False).input_grid).values
                 .astype(np.float64) for f in fit_files]
    with WorkerPool(workers) as pool:
        # (the learned map is planned on as `hapdata plan --model RUN` plans on it: a share
        # of the samples from its cheap cells, the run's bias; the true cost as the expert
        # planned, uniformly)
        bias = config.medirl.bias
        mu_learned = _test_plans(test_files, learned_costs, options, pool, progress, bias=bias)
        mu_true = _test_plans(test_files, true_costs, options, pool, progress)
        mu_uniform = _test_plans(test_files, uniform, options, pool, progress)
        mu_fit = _test_plans(fit_files, fit_costs, options, pool, progress, bias=bias)
        mu_fit_uniform = _test_plans(fit_files, [np.ones_like(c) for c in fit_costs], options,
                                     pool, progress)
    return MedirlCheckResult(
        mu_learned_m=mu_learned, mu_true_m=mu_true, mu_uniform_m=mu_uniform,
        spearman=float(np.nanmean(rho)), mu_learned_fit_m=mu_fit, mu_uniform_fit_m=mu_fit_uniform,
        learn_seconds=learn_s, epochs=run.epochs_done, best_epoch=run.best_epoch)

