"""The check that the learners can fail: recover known weights from their own expert's paths.

:func:`recovery_check` makes synthetic demonstrations with known weights ``w*``, learns
from the learning part with RTIRL or RLT (:func:`hapdata.irl.fit`), and measures on held-out
demonstrations of the same expert:

- **recovery**: the cosine similarity of the learned weights to ``w*`` (both sum to 1, so
  the cosine compares their directions; the random initial weights' cosine is reported
  next to it);
- **imitation**: the mean μ of RRT* on the learned weights to the held-out demonstrations,
  against the mean μ of the same RRT* on ``w*`` (the best any weights can do with this
  planner: the expert's own cost); the ratio should stay within 10 %.

The demonstrations: synth's scenes (:mod:`hapdata.synth`: rooms, corridors and clutter,
people near the robot-goal line, obstacles as laser points), each relabelled by the plan
stage's RRT* on ``w*`` on the episode's own planning problem (the one the learner plans on:
the input raster's obstacles and people, ``hapdata plan``'s settings), its raw RRT* path
kept. Synth's own expert plans on the true map instead (walls the laser never saw, people
as 0.3 m discs), so its paths are optimal for a problem the learner does not see: measured,
RRT* on ``w*`` on the episode's problem is *not* the best imitator of those labels (it
takes ways behind unseen walls that synth's expert could not), which would test the
planning problem's mismatch rather than the learner. ``expert="synth"`` runs the check on
synth's own labels all the same (the benchmark reports both).

The benchmark (``benchmarks/irl.py``) runs it at full size; a test runs a small version.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hapdata.dataset import index_dataset, write_split
from hapdata.dataset.split import Split
from hapdata.errors import ConfigError, HapdataError
from hapdata.executor import ExecutorKind, WorkerPool, run_batch
from hapdata.files import make_folder
from hapdata.irl.config import IRLConfig
from hapdata.irl.demos import load_demonstration
from hapdata.irl.learn import IRLResult, fit, initial_weights
from hapdata.irl.plans import PlanSettings, PlanTask, cost_grid, plan_demonstration
from hapdata.plan import plan
from hapdata.progress import ProgressMode
from hapdata.social import SocialWeights

TRUE_WEIGHTS = SocialWeights(goal=0.15, obstacle=0.05, front=0.50, back=0.05, side=0.25)
"""The check's ``w*``: unlike the authors' weights and far from uniform (cosine 0.77)."""
SPLIT = "recovery"


@dataclass(frozen=True)
class RecoveryOptions:
    """The check's size and settings."""

    true_weights: SocialWeights = TRUE_WEIGHTS
    learning: int = 60
    """Learning demonstrations (a tenth of them carved out for validation)."""
    test: int = 30
    """Held-out demonstrations."""
    method: str = "rtirl"
    seed: int = 0
    """Seed of the synthetic scenes, the learner and the test plans."""
    expert_iterations: int = 0
    """The expert's RRT* iterations (0: the learner's, so that the expert is the very RRT*
    the learner and the test plans run, on w*)."""
    robot_radius_m: float = 0.20
    """Robot radius of the expert, the learner and the test plans (``hapdata plan``'s)."""
    test_repetitions: int = 2
    """Plans per held-out demonstration and weights."""
    expert: str = "plan"
    """``plan``: RRT* on the episode's planning problem (module docstring); ``synth``:
    synth's own RRT* expert on the true map."""
    irl: dict[str, Any] = field(default_factory=dict)
    """Overrides of :class:`IRLConfig` fields (epochs, batch_size, repetitions, iterations,
    ...); the rest are the authors' settings."""


@dataclass(frozen=True)
class RecoveryResult:
    """What the check measured."""

    true_weights: tuple[float, ...]
    learned_weights: tuple[float, ...]
    initial_weights: tuple[float, ...]
    cosine: float
    """Cosine similarity of the learned weights to ``w*``."""
    initial_cosine: float
    """The same for the initial weights."""
    mu_learned_m: float
    """Mean μ of RRT* on the learned weights to the held-out demonstrations."""
    mu_true_m: float
    """Mean μ of RRT* on ``w*`` to the same demonstrations."""
    learn_seconds: float
    run: IRLResult

    @property
    def mu_ratio(self) -> float:
        return self.mu_learned_m / self.mu_true_m

    def passed(self, min_cosine: float = 0.95, mu_tolerance: float = 0.10) -> bool:
        """Both criteria: cosine ≥ ``min_cosine`` and μ within ``mu_tolerance`` of w*'s."""
        return self.cosine >= min_cosine and self.mu_ratio <= 1.0 + mu_tolerance


def cosine(a: Any, b: Any) -> float:
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return float(x @ y / (np.linalg.norm(x) * np.linalg.norm(y)))


def relabel(task: tuple[str, str, tuple[float, ...], int, float, int]) -> str | None:
    """Replace an episode's demonstration by RRT* on ``weights`` on its planning problem;
    the new episode's file, or None when RRT* found no path (the episode is left out)."""
    from hapdata.mcapio import read_episode, write_episode
    from hapdata.raster import clip_path_to_window, rasterize_path
    from hapdata.scene import Path2D

    src, out_dir, weights, iterations, robot_radius_m, seed = task
    episode = read_episode(src, frames=False)
    demo = load_demonstration(src)
    settings = PlanSettings(iterations=iterations, robot_radius_m=robot_radius_m)
    problem = dataclasses.replace(demo.problem,
                                  social_cost=cost_grid(demo, SocialWeights(*weights), settings))
    outcome = plan(problem, settings.rrtstar(), seed=seed)
    if outcome.path is None:
        return None
    xy = outcome.path.xy_m
    label = rasterize_path(clip_path_to_window(xy, episode.grid), episode.grid, episode.style)
    relabelled = dataclasses.replace(episode, path=Path2D(xy), label_grid=label)
    return str(write_episode(relabelled, Path(out_dir) / Path(src).name))


def make_demonstrations(out_dir: Path, options: RecoveryOptions, *, workers: int | None,
                        progress: ProgressMode) -> Path:
    """Synthetic episodes with demonstrations on ``w*`` (module docstring), indexed, with
    the split ``recovery`` (``train``: the first ``learning`` episodes, ``test``: the next
    ``test``)."""
    from hapdata.synth import SynthConfig, generate_dataset

    config = SynthConfig(weights=options.true_weights, expert="rrtstar",
                         rrt_iterations=options.expert_iterations, smooth=False,
                         round_corners_m=0.0, robot_radius_m=options.robot_radius_m)
    # A few spare scenes: RRT* on the episode's problem may find no path in a few of them.
    n = options.learning + options.test
    relabelled = options.expert == "plan"
    n_scenes = n + max(2, n // 10) if relabelled else n
    scenes = out_dir.parent / "scenes" if relabelled else out_dir
    report = generate_dataset(scenes, n_scenes, seed=options.seed, config=config,
                              workers=workers, progress=progress)
    if not report.ok:
        raise HapdataError(f"recovery check: {report.batch.n_failed} synthetic episodes "
                           f"failed: {report.failures[0]}")
    if relabelled:
        make_folder(out_dir)
        w = tuple(map(float, options.true_weights.as_array()))
        tasks = [(str(scenes / e.file), str(out_dir), w,
                  options.expert_iterations, options.robot_radius_m, options.seed * 100_003 + i)
                 for i, e in enumerate(report.episodes)]
        done = run_batch(relabel, tasks, workers=workers, desc="relabel", progress=progress)
        if not done.ok:
            raise HapdataError(f"recovery check: relabelling failed: {done.failures[0]}")
        found = sum(f is not None for f in done.done)
        if found < n:
            raise HapdataError(f"recovery check: RRT* found a path in only {found} of "
                               f"{n_scenes} scenes")
    table = index_dataset(out_dir, workers=workers, progress=progress).table
    ids = sorted(table["episode_id"].astype(str))[:n]
    write_split(out_dir, Split(SPLIT, {"train": tuple(ids[:options.learning]),
                                       "test": tuple(ids[options.learning:])},
                               params={"recovery": True, "seed": options.seed,
                                       "expert": options.expert}))
    return out_dir


def mean_mu(files: list[Path], weights: SocialWeights, settings: PlanSettings, *, seeds: int,
            seed: int, pool: WorkerPool, progress: ProgressMode) -> float:
    """Mean over ``files`` of the mean μ of ``seeds`` plans on ``weights``."""
    tasks = [PlanTask(str(f), tuple(weights.as_array()),
                      tuple(seed * 1000 + 7919 * i + k for k in range(seeds)), settings,
                      measure=True) for i, f in enumerate(files)]
    report = run_batch(plan_demonstration, tasks, pool=pool, desc="test plans",
                       progress=progress)
    if not report.ok:
        raise HapdataError(f"recovery check: {report.failures[0]}")
    mus = [c.mu_m for c in report.done if math.isfinite(c.mu_m)]
    if not mus:
        raise HapdataError("recovery check: no test plan reached its goal")
    return float(np.mean(mus))


def recovery_check(root: str | Path, options: RecoveryOptions = RecoveryOptions(), *,
                   workers: int | None = None, executor: ExecutorKind = "local",
                   progress: ProgressMode = "auto") -> RecoveryResult:
    """Run the check in ``root`` (``root/episodes``, ``root/run``); see the module doc."""
    root = Path(root)
    if options.learning < 3 or options.test < 1:
        raise ConfigError("recovery check: needs ≥ 3 learning and ≥ 1 test demonstrations")
    config = IRLConfig(dataset_dir=str(root / "episodes"), split=SPLIT,
                       run_dir=str(root / "run"), method=options.method,  # type: ignore[arg-type]
                       seed=options.seed, robot_radius_m=options.robot_radius_m, **options.irl)
    if not options.expert_iterations:
        options = dataclasses.replace(options, expert_iterations=config.iterations)
    dataset = make_demonstrations(root / "episodes", options, workers=workers,
                                  progress=progress)
    t0 = time.perf_counter()
    run = fit(config, workers=workers, executor=executor, progress=progress)
    learn_s = time.perf_counter() - t0
    from hapdata.dataset import load_index, load_split

    index = load_index(dataset)
    by_id = dict(zip(index["episode_id"].astype(str), index["file"].astype(str), strict=True))
    test_files = [dataset / by_id[e] for e in sorted(load_split(dataset, SPLIT)["test"])]
    settings = PlanSettings(iterations=config.iterations, robot_radius_m=config.robot_radius_m)
    with WorkerPool(workers, executor=executor) as pool:
        repeat: dict[str, Any] = {"seeds": options.test_repetitions, "seed": options.seed,
                                  "pool": pool, "progress": progress}
        mu_learned = mean_mu(test_files, run.weights, settings, **repeat)
        mu_true = mean_mu(test_files, options.true_weights, settings, **repeat)
    w_true = options.true_weights.as_array()
    w_init = initial_weights(dataclasses.replace(config))
    return RecoveryResult(
        true_weights=tuple(map(float, w_true)),
        learned_weights=tuple(map(float, run.weights.as_array())),
        initial_weights=tuple(map(float, w_init)),
        cosine=cosine(run.weights.as_array(), w_true), initial_cosine=cosine(w_init, w_true),
        mu_learned_m=mu_learned, mu_true_m=mu_true, learn_seconds=learn_s, run=run)
