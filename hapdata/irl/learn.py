"""The learning loop behind ``hapdata irl fit``: :func:`fit`, RTIRL and RLT as the authors ran
them (robotics-upo/upo_nav_irl, ``src/Learning.cpp``, ``src/Algorithms/RTIRL.cpp``,
``RLT.cpp``).

Per epoch, over the learning demonstrations in consecutive batches (id order, no shuffle, as
the authors): for each demonstration of the batch, ``F_demo`` minus the mean ``F`` of
``repetitions`` RRT* plans on the current weights (RLT: on the loss-augmented cost,
:mod:`hapdata.irl.plans`); averaged over the batch, that is ``g``. Then

- RTIRL: ``w <- max(0, w - (alpha / s) g)``,
- RLT: ``w <- max(0, w - (alpha / s) (w + g))``,

and ``w`` is normalised to sum 1; the stabiliser ``s`` starts at 1 and grows by
``stab_incr`` after every epoch (the authors' ``updateParamsIter``, called once per epoch).
An update that would zero every weight keeps the previous weights (the authors' code divides
by zero there). After each update, one plan per validation demonstration on the new weights
measures μ (row of ``history.csv``).

The run folder (``RUN_DIR``): ``config.json`` (:class:`~hapdata.irl.config.IRLConfig`),
``demos.csv`` (every demonstration, its part and ``F_demo``), ``history.csv``
(:mod:`hapdata.irl.history`), ``history.png``, ``state.json`` (the weights after the last
finished update: the resume point, written after the history, atomically) and, once the
last epoch is done, ``social_cost.json`` (:mod:`hapdata.model.social`): the learned weights,
which ``hapdata plan --model RUN_DIR`` plans with.

Determinism: the initial weights come from the seed; every plan's seed from the seed, the
update, the demonstration's id and the repetition (a validation plan's from the seed and the
id only, so validation μ compares weights, not luck). Plans stop at an iteration limit, so a
run gives the same weights in this process, a local pool or on Ray, and a resumed run the
same as an uninterrupted one.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.dataset.parts import NO_PART, Parts, resolve_parts
from hapdata.errors import ConfigError, FileError, HapdataError
from hapdata.executor import ExecutorKind, WorkerPool, run_batch
from hapdata.files import folder_lock, make_folder, write_json, write_text
from hapdata.history import Row, plot_panels
from hapdata.irl.config import IRLConfig, check_resume, load_config, save_config
from hapdata.irl.demos import load_demonstration
from hapdata.irl.history import (
    COLUMNS,
    HISTORY_FILE,
    IRL_TABLE,
    PANELS,
    PLOT_FILE,
    WEIGHT_NAMES,
)
from hapdata.irl.plans import PlanCounts, PlanSettings, PlanTask, plan_demonstration
from hapdata.manifest import check_claim, claim_folder
from hapdata.model.social import (
    SocialModel,
    social_model_path,
    write_social_model,
)
from hapdata.progress import ProgressMode
from hapdata.social import DEFAULT_SHAPE, DEFAULT_WEIGHTS, N_FEATURES, SocialWeights

FloatArray = npt.NDArray[np.float64]

STATE_FILE = "state.json"
STATE_FORMAT = "hapdata.irl-state"
DEMOS_FILE = "demos.csv"


@dataclass(frozen=True)
class UpdateRecord:
    """What :func:`fit` reports after each update (to its ``on_update`` callback)."""

    row: Row
    """The update's ``history.csv`` row."""
    updates: int
    """Updates of the whole run."""


@dataclass(frozen=True)
class IRLResult:
    """What a run did."""

    run_dir: Path
    weights: SocialWeights
    """The learned weights (after the last update)."""
    updates_done: int
    history: tuple[Row, ...]
    parts: Parts
    """The learning and validation episode ids."""
    seconds: float
    """Wall time of this session (a resumed run: since the resume)."""

    @property
    def cpu_s(self) -> float:
        """CPU time of every plan of the run (all sessions), in the workers, seconds."""
        return float(sum(r["cpu_s"] for r in self.history if math.isfinite(r["cpu_s"])))


# --- the algorithm's pieces -----------------------------------------------------------------


def _seed(*parts: object) -> int:
    digest = hashlib.sha256(":".join(map(str, ("hapdata-irl", *parts))).encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def plan_seed(seed: int, update: int, episode_id: str, repetition: int) -> int:
    """Seed of plan ``repetition`` on ``episode_id`` in update ``update`` (1-based)."""
    return _seed(seed, "plan", update, episode_id, repetition)


def validation_seed(seed: int, episode_id: str) -> int:
    """Seed of the validation plan on ``episode_id`` (the same after every update)."""
    return _seed(seed, "validate", episode_id)


def initial_weights(config: IRLConfig) -> FloatArray:
    """The starting weights, summing to 1 (``random``: uniform draws, normalised)."""
    if config.init == "uniform":
        w = np.ones(N_FEATURES)
    elif config.init == "authors":
        w = DEFAULT_WEIGHTS.as_array()
    else:
        w = np.random.default_rng(_seed(config.seed, "init")).random(N_FEATURES) + 1e-12
    out: FloatArray = w / w.sum()
    return out


def batches(ids: Sequence[str], batch_size: int) -> list[list[str]]:
    """Consecutive near-equal batches of ``ids``: ``max(1, round(n / batch_size))`` of them."""
    n_batches = max(1, round(len(ids) / batch_size))
    return [list(part) for part in np.array_split(np.asarray(ids, dtype=object), n_batches)
            if len(part)]


def stabilizer(config: IRLConfig, epoch: int) -> float:
    """``s`` during epoch ``epoch`` (0-based): 1, then ``stab_incr`` more after each epoch."""
    return 1.0 + config.stab_incr * epoch


def step(method: str, weights: FloatArray, gradient: FloatArray, alpha: float,
         s: float) -> FloatArray:
    """One update of the weights (module docstring); the weights summing to 1 in and out."""
    g = gradient + weights if method == "rlt" else gradient
    new = np.maximum(0.0, weights - (alpha / s) * g)
    total = float(new.sum())
    if not math.isfinite(total) or total <= 0.0:
        return weights.copy()
    out: FloatArray = new / total
    return out


# --- the run folder ---------------------------------------------------------------------------


def _index_files(dataset_dir: Path) -> dict[str, str]:
    from hapdata.dataset import load_index

    table = load_index(dataset_dir)
    return dict(zip(table["episode_id"].astype(str), table["file"].astype(str), strict=True))


def resolve_demonstrations(config: IRLConfig) -> tuple[Parts, dict[str, Path]]:
    """The learning and validation ids of the run's split, and their episode files."""
    from hapdata.dataset import load_split

    dataset_dir = Path(config.dataset_dir)
    parts = resolve_parts(load_split(dataset_dir, config.split), train_part=config.train_part,
                          val_part=config.val_part, test_part=NO_PART,
                          val_fraction=config.val_fraction)
    index = _index_files(dataset_dir)
    missing = [e for e in (*parts.train, *parts.val) if e not in index]
    if missing:
        raise ConfigError(f"{dataset_dir}: the split names {len(missing)} episode(s) the index "
                          f"does not have, e.g. {missing[0]!r}; re-run 'hapdata index "
                          f"{dataset_dir}'")
    return parts, {e: dataset_dir / index[e] for e in (*parts.train, *parts.val)}


def _save_state(run_dir: Path, update: int, weights: FloatArray, done: bool) -> None:
    write_json(run_dir / STATE_FILE,
               {"format": STATE_FORMAT, "version": 1, "update": update,
                "weights": [float(w) for w in weights], "done": done},
               what="the run state")


def _load_state(run_dir: Path) -> tuple[int, FloatArray] | None:
    path = run_dir / STATE_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        fmt = data.get("format")
        weights = np.array([float(w) for w in data["weights"]])
        update = int(data["update"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise FileError(path, f"not a hapdata irl run state: {exc}") from exc
    if fmt != STATE_FORMAT:
        raise FileError(path, f"not a hapdata irl run state (format {fmt!r})")
    if weights.shape != (N_FEATURES,) or not np.isfinite(weights).all() or update < 0:
        raise FileError(path, "not a hapdata irl run state: bad weights or update")
    return update, weights


def _prepare(config: IRLConfig, resume: bool) -> IRLConfig:
    """Check the run folder (locked) and write ``config.json``."""
    run_dir = Path(config.run_dir)
    if resume:
        config = check_resume(load_config(run_dir), config)
    elif (run_dir / STATE_FILE).exists():
        raise ConfigError(f"{run_dir}: already holds an irl run; pass --resume to continue it "
                          f"or choose another -o folder")
    save_config(config, run_dir)
    return config


def _write_demos(run_dir: Path, parts: Parts, counts: dict[str, tuple[float, ...]],
                 files: dict[str, Path]) -> None:
    lines = ["episode_id,part," + ",".join(f"F_{n}" for n in WEIGHT_NAMES) + ",file"]
    for part, ids in (("learning", parts.train), ("validation", parts.val)):
        for e in ids:
            values = ",".join(repr(v) for v in counts[e])
            lines.append(f"{_csv_field(e)},{part},{values},{_csv_field(str(files[e]))}")
    write_text(run_dir / DEMOS_FILE, "\n".join(lines) + "\n", what="the demonstrations")


def _csv_field(text: str) -> str:
    return '"' + text.replace('"', '""') + '"' if any(c in text for c in ',"\n') else text


# --- one update ---------------------------------------------------------------------------------


def demonstration_count(episode_file: str) -> tuple[str, tuple[float, ...]]:
    """``(episode id, F_demo)`` of an episode file (checks it can be learned from)."""
    demo = load_demonstration(episode_file)
    return demo.episode_id, tuple(map(float, demo.feature_count))


def _run(tasks: list[PlanTask], pool: WorkerPool, desc: str,
         progress: ProgressMode) -> list[PlanCounts]:
    report = run_batch(plan_demonstration, tasks, pool=pool, desc=desc, progress=progress)
    if not report.ok:
        first = report.failed[0]
        raise HapdataError(f"{desc}: {report.n_failed} of {len(report)} demonstrations could "
                           f"not be planned on; first: {first.describe()}")
    return report.done


def _validation_row(counts: list[PlanCounts]) -> Row:
    mus = np.array([c.mu_m for c in counts if c.solved])
    diffs = [float(np.abs(-c.difference).sum()) for c in counts if c.solved]
    return {"val_mu_m": float(mus.mean()) if len(mus) else math.nan,
            "val_mu_median_m": float(np.median(mus)) if len(mus) else math.nan,
            "val_dF_l1": float(np.mean(diffs)) if diffs else math.nan,
            "val_solved": float(len(mus)), "cpu_s": sum(c.cpu_s for c in counts)}


def fit(config: IRLConfig, *, resume: bool = False, workers: int | None = None,
        executor: ExecutorKind = "local", address: str | None = None,
        progress: ProgressMode = "auto",
        on_update: Callable[[UpdateRecord], None] | None = None) -> IRLResult:
    """Learn (or, with ``resume``, continue learning) the weights ``config`` describes.

    Raises :class:`ConfigError` for impossible options (a missing split part, an existing run
    without ``resume``, a resumed run with other settings) and an :class:`IRLError` naming the
    file for a demonstration that cannot be learned from (a grid-only episode), before any
    update.
    """
    parts, files = resolve_demonstrations(config)
    if resume:
        load_config(config.run_dir)  # a folder that holds no run is refused before it is made
    check_claim(config.run_dir, "irl-run", command="hapdata irl fit")
    run_dir = make_folder(config.run_dir, what="the run folder")
    with folder_lock(run_dir, doing="learning"):
        claim_folder(run_dir, "irl-run", command="hapdata irl fit")
        config = _prepare(config, resume)
        with WorkerPool(workers, executor=executor, address=address) as pool:
            return _fit(config, parts, files, run_dir, pool, resume=resume, progress=progress,
                        on_update=on_update)


def _fit(config: IRLConfig, parts: Parts, files: dict[str, Path], run_dir: Path,
         pool: WorkerPool, *, resume: bool, progress: ProgressMode,
         on_update: Callable[[UpdateRecord], None] | None) -> IRLResult:
    t_start = time.perf_counter()
    ids = [*parts.train, *parts.val]
    check = run_batch(demonstration_count, [str(files[e]) for e in ids], pool=pool,
                      desc="demonstrations", progress=progress)
    if not check.ok:  # one line naming the (first) file: a grid-only episode, no path...
        first = check.failed[0]
        more = (f" (and {check.n_failed - 1} more of the {len(check)} demonstrations)"
                if check.n_failed > 1 else "")
        raise HapdataError(first.message + more if first.expected else first.describe())
    _write_demos(run_dir, parts, dict(check.done), files)

    plan_settings = PlanSettings(iterations=config.iterations,
                                 robot_radius_m=config.robot_radius_m, shape=DEFAULT_SHAPE)
    learn_settings = (dataclasses.replace(plan_settings, loss_weight=config.loss_weight,
                                          loss_sigma_m=config.loss_sigma_m)
                      if config.method == "rlt" else plan_settings)
    schedule = batches(parts.train, config.batch_size)
    total = config.epochs * len(schedule)

    def validate(weights: FloatArray, desc: str) -> Row:
        tasks = [PlanTask(str(files[e]), tuple(map(float, weights)),
                          (validation_seed(config.seed, e),), plan_settings, measure=True)
                 for e in parts.val]
        return _validation_row(_run(tasks, pool, desc, progress))

    saved = _load_state(run_dir) if resume else None
    history: list[Row] = []
    if saved is not None:
        done, weights = saved
        if (run_dir / HISTORY_FILE).exists():
            history = [r for r in IRL_TABLE.read(run_dir / HISTORY_FILE) if r["update"] <= done]
        if len(history) != done + 1:
            raise FileError(run_dir / HISTORY_FILE, f"holds {len(history)} rows up to update "
                                                    f"{done}; the run cannot be resumed")
    else:
        done, weights = 0, initial_weights(config)
        t0 = time.perf_counter()
        row: Row = {**dict.fromkeys(COLUMNS, math.nan), "update": 0, "epoch": 0, "batch": 0,
                    **{f"w_{n}": float(w) for n, w in zip(WEIGHT_NAMES, weights, strict=True)},
                    **validate(weights, "validate initial weights")}
        row["seconds"] = time.perf_counter() - t0
        history = [row]
        _commit(run_dir, config, history, weights, done=0, finished=total == 0)
        if on_update is not None:
            on_update(UpdateRecord(row, total))

    if done < total and social_model_path(run_dir).is_file():  # more epochs: not finished any more
        social_model_path(run_dir).unlink()
    for update in range(done + 1, total + 1):
        t0 = time.perf_counter()
        epoch, batch = divmod(update - 1, len(schedule))
        s = stabilizer(config, epoch)
        tasks = [PlanTask(str(files[e]), tuple(map(float, weights)),
                          tuple(plan_seed(config.seed, update, e, k)
                                for k in range(config.repetitions)), learn_settings)
                 for e in schedule[batch]]
        counts = _run(tasks, pool, f"update {update}/{total}", progress)
        used = [c.difference for c in counts if c.solved]
        gradient = np.mean(used, axis=0) if used else np.zeros(N_FEATURES)
        weights = step(config.method, weights, gradient, config.alpha, s)
        row = {**dict.fromkeys(COLUMNS, math.nan), "update": update, "epoch": epoch + 1,
               "batch": batch + 1, "stabilizer": s,
               **{f"w_{n}": float(w) for n, w in zip(WEIGHT_NAMES, weights, strict=True)},
               **{f"dF_{n}": float(g) for n, g in zip(WEIGHT_NAMES, gradient, strict=True)},
               "dF_l1": float(np.abs(gradient).sum()) if used else math.nan,
               "demos": float(len(used)), "solved": float(sum(c.solved for c in counts)),
               "plans": float(len(tasks) * config.repetitions)}
        cpu = sum(c.cpu_s for c in counts)
        if update % config.val_every == 0 or update == total:
            row.update(validate(weights, f"validate update {update}/{total}"))
            cpu += row["cpu_s"]
        row["cpu_s"] = cpu
        row["seconds"] = time.perf_counter() - t0
        history.append(row)
        _commit(run_dir, config, history, weights, done=update, finished=update == total)
        if on_update is not None:
            on_update(UpdateRecord(row, total))
    if not social_model_path(run_dir).is_file():  # finished before, its last file lost
        _commit(run_dir, config, history, weights, done=total, finished=True)
    return IRLResult(run_dir, SocialWeights(*map(float, weights)), total, tuple(history),
                     parts, time.perf_counter() - t_start)


def _commit(run_dir: Path, config: IRLConfig, history: list[Row], weights: FloatArray, *,
            done: int, finished: bool) -> None:
    """Write the history, its plot, then the state (the resume point); at the end the
    learned social cost."""
    IRL_TABLE.write(run_dir / HISTORY_FILE, history)
    plot_panels(run_dir / PLOT_FILE, history, "update", PANELS,
                title=f"{config.method.upper()} on {Path(config.dataset_dir).name} / "
                      f"{config.split}")
    _save_state(run_dir, done, weights, finished)
    if finished:
        source: dict[str, Any] = {"method": config.method, "run_dir": str(run_dir),
                                  "updates": done, "config": config.to_dict()}
        write_social_model(run_dir, SocialModel(SocialWeights(*map(float, weights)),
                                                DEFAULT_SHAPE, source))
