"""The training loop behind ``hapdata train``: one library call, :func:`train`.

A run directory ends up holding ``config.json`` (the :class:`TrainConfig`),
``metrics.csv`` (:mod:`hapdata.train.history`), ``loss.png``, the checkpoints ``best`` and
``last`` (:mod:`hapdata.model.checkpoint`; best = lowest validation loss, or lowest
validation μ through the planner with ``selection.by = 'mu'`` (:mod:`hapdata.train.selection`),
ties keep the earlier epoch) and, when the split has a test part, ``eval-<split>-test.json``.

Determinism: the weights are initialised after ``torch.manual_seed(seed)``, and every epoch
starts by seeding torch (dropout) and numpy (the shuffle) from ``(seed, epoch)``, so an
epoch's randomness depends on nothing but the seed and its number. On CPU the same seed
therefore gives bit-identical weights, and ``resume`` continues exactly where an
uninterrupted run would be (weights and Adam state are restored bit for bit). On CUDA,
cuDNN's algorithm choice makes runs close but not bit-identical.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import math
import os
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from hapdata.errors import ConfigError, TrainingDivergedError
from hapdata.executor import default_workers
from hapdata.files import folder_lock
from hapdata.manifest import FolderKind, claim_folder
from hapdata.model.checkpoint import load_checkpoint, load_resume_point, save_checkpoint
from hapdata.model.cpu import configure_process
from hapdata.model.encoding import GridEncoder, encoding_channels
from hapdata.model.loading import load_weights
from hapdata.model.network import MSFCN8, build_model, set_memory_format
from hapdata.model.record import checkpoint_paths
from hapdata.model.reference import resolve_model
from hapdata.model.runtime import Runtime, resolve_runtime, set_threads
from hapdata.progress import Progress, ProgressMode
from hapdata.train import augment
from hapdata.train.config import (
    PATH_FIELDS,
    TrainConfig,
    config_record,
    load_config,
    save_config,
)
from hapdata.train.data import GridDataset, Parts, episode_files, resolve_parts
from hapdata.train.distributed import (
    SINGLE,
    World,
    backend_for,
    barrier,
    gather_counts,
    process_group,
    reduce_scores,
    world_from_env,
)
from hapdata.train.evaluation import EvalResult, score_dataset, write_eval
from hapdata.train.history import METRICS_FILE, Row, read_history, write_history
from hapdata.train.losses import loss_function
from hapdata.train.planned_validation import validation_mu
from hapdata.train.plot import PLOT_FILE, plot_history
from hapdata.train.sampling import Step, global_steps, rank_seed, shard_steps
from hapdata.train.scores import Scores
from hapdata.train.selection import PathPlanner
from hapdata.train.store import GridRecords, GridStore, ShardedStore, open_store

RESUMABLE_FIELDS = ("epochs", "patience", "device", "precision", "threads", "rerun",
                    "cache_dir", "test_part", "dataset_dir", "nproc", "shards", "sampling")
"""Config fields a resumed run may change (the others must match the saved run)."""


@dataclass(frozen=True)
class EpochRecord:
    """What :func:`train` reports after each epoch (to its ``on_epoch`` callback)."""

    row: Row
    """The epoch's ``metrics.csv`` row."""
    epochs: int
    """Total epochs of the run."""
    best: bool
    """Whether this epoch is the new best (lowest selection score)."""


@dataclass(frozen=True)
class TrainResult:
    """What a run did."""

    run_dir: Path
    epochs_done: int
    """Epochs completed (all of them, with those of earlier sessions of a resumed run)."""
    best_epoch: int
    """Epoch (1-based) of the best checkpoint."""
    best_val_loss: float
    """The best epoch's selection score: its validation loss, or its validation μ (metres)
    with ``selection.by = 'mu'``."""
    stopped_early: bool
    history: tuple[Row, ...]
    parts: Parts
    runtime: str
    """Device and precision, in words."""
    test: EvalResult | None
    """Scores of the best checkpoint on the test part, if the split has one."""
    notes: tuple[str, ...] = ()
    """What the user should know of the run (resumed from another checkpoint than
    ``last``...), one line each."""
    rank: int = 0
    """The rank that returned it: 0, but for the other ranks of a ``torchrun`` run (each
    returns its own, rank 0's is the one that writes)."""


def epoch_seed(seed: int, epoch: int) -> int:
    """A 63-bit seed for epoch ``epoch`` (0-based) of a run seeded with ``seed``."""
    digest = hashlib.sha256(f"hapdata-train:{seed}:{epoch}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def _index_files(dataset_dir: Path) -> dict[str, str]:
    from hapdata.dataset import load_index

    table = load_index(dataset_dir)
    return dict(zip(table["episode_id"].astype(str), table["file"].astype(str), strict=True))


def _check_resume(saved: TrainConfig, asked: TrainConfig) -> TrainConfig:
    """The config to continue with: the saved one, with the fields a resume may change.

    The run directory is the folder being resumed (``asked.run_dir``), always: a run that
    was copied or moved continues where its files are, whatever its ``config.json`` says.
    """
    for f in dataclasses.fields(TrainConfig):
        if f.name in RESUMABLE_FIELDS or f.name == "run_dir":
            continue
        before, now = getattr(saved, f.name), getattr(asked, f.name)
        if f.name in PATH_FIELDS and _same_place(before, now):
            continue  # (the saved one is spelt from the run folder, the asked one as typed)
        if before != now:
            raise ConfigError(f"--resume: {f.name} was {getattr(saved, f.name)!r} in the "
                              f"saved run, now {getattr(asked, f.name)!r}")
    return asked


def _same_place(a: str, b: str) -> bool:
    return a == b or bool(a and b and os.path.realpath(a) == os.path.realpath(b))


def _initial_weights(config: TrainConfig) -> dict[str, torch.Tensor]:
    """The best weights of ``config.init_from`` (a path-predicting network, the same one)."""
    ckpt = load_weights(resolve_model(config.init_from, kinds=("path-prediction",),
                                      what="--init-from"))
    if ckpt.model_config != config.model:
        raise ConfigError(f"--init-from {config.init_from}: its network "
                          f"{dataclasses.asdict(ckpt.model_config)} is not this run's "
                          f"{dataclasses.asdict(config.model)}")
    return ckpt.model_state


def _holds_checkpoints(run_dir: Path) -> bool:
    return any(checkpoint_paths(run_dir, name)[0].exists() for name in ("last", "best"))


def prepare_run_dir(config: TrainConfig, resume: bool) -> TrainConfig:
    """Check the run directory (an existing run without ``resume``, or a resumed run's
    saved config) and write ``config.json``; call it with the folder locked
    (:func:`run_folder_lock`)."""
    run_dir = Path(config.run_dir)
    if resume:
        saved = load_config(run_dir)
        config = _check_resume(saved, config)
    elif _holds_checkpoints(run_dir):
        # (a config.json alone is a run that failed before its first epoch: start afresh)
        raise ConfigError(f"{run_dir}: already holds a run; pass --resume to continue it "
                          f"or choose another -o folder")
    save_config(config, run_dir)
    return config


def run_kind(config: TrainConfig) -> FolderKind:
    """The folder kind of ``config``'s run: ``medirl-run`` or ``fcn-run``."""
    return "medirl-run" if config.objective == "medirl" else "fcn-run"


@contextlib.contextmanager
def run_folder_lock(run_dir: str | os.PathLike[str], kind: FolderKind = "fcn-run"
                    ) -> Iterator[Path]:
    """Create the run folder if needed, declared ``kind`` (:func:`hapdata.manifest.
    claim_folder`: a folder of another kind, or of files hapdata did not write, is refused
    before anything is written), and hold its lock while the block runs: a second process
    that trains, resumes or evaluates into the same folder is refused at once
    (:func:`hapdata.files.folder_lock`), rather than mixing its files with this one's."""
    folder = Path(run_dir)
    claim_folder(folder, kind, command="hapdata train")
    with folder_lock(folder, doing="training"):
        yield folder


def _epoch_steps(config: TrainConfig, n: int, order_seed: int, world: World,
                 counts: list[int]) -> list[Step]:
    """This rank's steps of an epoch (:mod:`hapdata.train.sampling`; one process: the
    shuffled batches of the whole part)."""
    if config.sampling == "shard" and world.distributed:
        return list(shard_steps(counts, config.batch_size // world.size,
                                rank_seed(order_seed, world.rank), world.rank))
    return list(global_steps(n, config.batch_size, order_seed, world.rank, world.size))


def _train_epoch(net: nn.Module, model: MSFCN8, dataset: GridDataset, runtime: Runtime, *,
                 optimizer: torch.optim.Optimizer, scaler: torch.amp.GradScaler | None,
                 config: TrainConfig, epoch: int, progress: ProgressMode,
                 world: World = SINGLE, counts: list[int] | None = None) -> Scores:
    """One epoch of ``net`` (``model``, or its DistributedDataParallel wrapper); the scores
    of all ranks' samples."""
    loss_fn = loss_function(config.loss, model)
    net.train()
    scores = Scores(config.threshold)
    order_seed = epoch_seed(config.seed, epoch)
    # Dropout (and any other torch randomness) of this epoch, a stream per rank (rank 0's
    # is the single process's).
    torch.manual_seed(rank_seed(order_seed, world.rank))
    # The symmetries of the epoch come from a stream of their own, so the shuffle (and a
    # run without augmentation) stays what it was; in the global order every rank draws
    # the whole global batch's and takes its own (a sample gets the single-process draw).
    shard_local = config.sampling == "shard" and world.distributed
    turns = np.random.default_rng([rank_seed(order_seed, world.rank) if shard_local
                                   else order_seed, 1])
    steps = _epoch_steps(config, len(dataset), order_seed, world, counts or [len(dataset)])
    with Progress(len(steps), desc=f"epoch {epoch + 1}/{config.epochs}", mode=progress,
                  unit="batch") as bar:
        for step in steps:
            # A rank with no sample left in this step (the last global batch is smaller
            # than the ranks, or a shard-local rank has run out) still joins the gradient
            # all-reduce: it runs one stand-in sample with a weight of 0.
            stand_in = len(step.indices) == 0
            idx = np.zeros(1, np.int64) if stand_in else step.indices
            symmetries = None
            if config.augment != "none" and step.draws:
                drawn = augment.draw(config.augment, step.draws, turns)[step.pick]
                symmetries = None if stand_in else drawn
            x, y = dataset.batch(idx, symmetries)
            x = x.to(runtime.device, non_blocking=True)
            y = y.to(runtime.device, non_blocking=True)
            optimizer.zero_grad(set_to_none=True)
            with runtime.autocast():
                out = net(x)
            loss = loss_fn(out, y)
            if not torch.isfinite(loss):
                raise TrainingDivergedError(f"the loss became {float(loss)} in epoch {epoch + 1}; "
                                       f"try a lower --lr")
            # DistributedDataParallel averages the ranks' gradients; weighting each rank's
            # mean loss by its share of the step's samples makes that average the gradient
            # of the mean loss over all of them (exactly 1 for a single process).
            weight = 0.0 if stand_in else step.loss_scale(world.size)
            objective = loss if weight == 1.0 else loss * weight
            if scaler is not None:
                scaler.scale(objective).backward()  # type: ignore[no-untyped-call]
                scaler.step(optimizer)
                scaler.update()
            else:
                objective.backward()  # type: ignore[no-untyped-call]
                optimizer.step()
            if not stand_in:
                scores.add(loss, model.activate(out.detach().float()), y)
            bar.update()
    return reduce_scores(scores, world, runtime.device)


class _Sample:
    """The first validation episode, for the Rerun log."""

    def __init__(self, dataset: GridDataset) -> None:
        raw = dataset.raw([0])
        self.grid = raw[0, 0]
        self.label = raw[0, 1]
        self.x = dataset.batch([0])[0]

    def predict(self, model: MSFCN8, runtime: Runtime) -> np.ndarray[Any, np.dtype[np.float32]]:
        model.eval()
        with torch.inference_mode(), runtime.autocast():
            out = model.predict_tensor(self.x.to(runtime.device))
        return out.float()[0, 0].cpu().numpy()


def _check_world(config: TrainConfig, size: int, runtime: Runtime) -> None:
    """Refuse a distributed setting that cannot work, before anything starts."""
    if config.batch_size % size:
        raise ConfigError(f"--batch-size {config.batch_size} is the global batch; it must "
                          f"split evenly over the {size} ranks")
    if config.sampling == "shard" and size > 1 and config.shards < size:
        raise ConfigError(f"--sampling shard: {size} ranks need at least {size} shards of "
                          f"the grid store (--shards), got {config.shards}")
    if runtime.device.type == "cuda" and config.nproc > torch.cuda.device_count():
        raise ConfigError(f"--nproc {config.nproc}: one GPU per rank, torch sees "
                          f"{torch.cuda.device_count()}")


def train(config: TrainConfig, *, resume: bool = False, progress: ProgressMode = "auto",
          on_epoch: Callable[[EpochRecord], None] | None = None,
          planner: PathPlanner | None = None) -> TrainResult:
    """Train (or, with ``resume``, continue) the run ``config`` describes.

    With ``config.selection.by = 'mu'``, ``planner`` plans the validation episodes on every
    epoch's predictions (:mod:`hapdata.train.selection`; ``hapdata.eval.validation.fit``
    passes one in); it runs in one process only.

    ``config.nproc`` > 1 runs it data-parallel on that many local ranks
    (:mod:`hapdata.train.launch`); under ``torchrun`` (its environment is set), this
    process is one rank of the run torchrun started (``config.nproc`` must then be 1).
    The run folder's files are rank 0's: its checkpoints, metrics and plot; ``on_epoch``
    is called with rank 0's records.

    Raises :class:`~hapdata.errors.ConfigError` for impossible options (a missing split
    part, an encoding that does not match the model's input channels, an existing run
    without ``resume``, a global batch that does not split over the ranks) and
    :class:`~hapdata.errors.CheckpointError` for a damaged checkpoint to resume from.
    """
    env_world = world_from_env()
    torchrun = env_world is not None and env_world.distributed
    if torchrun and config.nproc > 1:
        raise ConfigError("--nproc: torchrun already started the ranks (WORLD_SIZE is set); "
                          "leave --nproc out")
    runtime = resolve_runtime(config.device, config.precision, config.channels_last,
                              warn=env_world is None or env_world.main)
    channels = encoding_channels(config.encoding)
    if config.model.in_channels != channels:
        raise ConfigError(f"--encoding {config.encoding} has {channels} channel(s), the model "
                          f"takes {config.model.in_channels}")
    _check_world(config, env_world.size if env_world is not None and torchrun
                 else config.nproc, runtime)
    if config.selection.by == "mu":
        if planner is None:
            raise ConfigError("selection by mu plans the validation episodes: pass a planner "
                              "(hapdata.eval.validation.fit does)")
        if torchrun or config.nproc > 1:
            raise ConfigError("selection by mu runs in one process (its validation plans "
                              "use the machine's cores); train with --nproc 1")
    if config.threads and config.nproc == 1 and not torchrun:
        set_threads(config.threads)
    configure_process(runtime.device)
    if runtime.device.type == "cuda":
        torch.backends.cudnn.benchmark = True

    from hapdata.dataset import load_split

    dataset_dir = Path(config.dataset_dir)
    parts = resolve_parts(load_split(dataset_dir, config.split), train_part=config.train_part,
                          val_part=config.val_part, test_part=config.test_part,
                          val_fraction=config.val_fraction)
    files = episode_files(_index_files(dataset_dir), parts.all_ids(), dataset_dir)
    fresh = not (resume and _holds_checkpoints(Path(config.run_dir)))
    # Checked before the run folder is made, so that a bad --init-from, or a resume of a
    # folder that holds no run, leaves nothing behind.
    initial = _initial_weights(config) if config.init_from and fresh else None
    if resume:
        load_config(config.run_dir)
    job = _RankJob(config, parts, files, resume, progress, initial is not None)
    if env_world is not None and torchrun:
        return _torchrun_rank(job, env_world, on_epoch)
    with run_folder_lock(config.run_dir, run_kind(config)):
        config = prepare_run_dir(config, resume)
        if config.nproc == 1:
            return _train(config, parts, files, runtime, initial=initial, resume=resume,
                          progress=progress, on_epoch=on_epoch, planner=planner)
        from hapdata.train.launch import run_ranks

        _build_store(config, files, progress)  # once, here, before the ranks start
        return run_ranks(_rank_main, dataclasses.replace(job, config=config), config.nproc,
                         on_message=on_epoch)


@dataclass(frozen=True)
class _RankJob:
    """What a rank needs to run its part of a run (sent to spawned ranks: picklable)."""

    config: TrainConfig
    parts: Parts
    files: dict[str, str]
    resume: bool
    progress: ProgressMode
    init: bool
    """Whether the weights start from ``config.init_from``."""


def _build_store(config: TrainConfig, files: dict[str, str], progress: ProgressMode) -> None:
    """Build (or check) the run's grid store with every core, so the ranks only open it."""
    with open_store(config.dataset_dir, files, cache_dir=config.cache_dir or None,
                    progress=progress, shards=config.shards, workers=default_workers()):
        pass


def _rank_runtime(config: TrainConfig, world: World) -> Runtime:
    """This rank's runtime: its GPU (local rank), and its share of the machine's CPU threads
    (``--threads``, else the cores split evenly between the ranks of this machine)."""
    runtime = resolve_runtime(config.device, config.precision, config.channels_last,
                              warn=False)  # (train() has said it, once)
    configure_process(runtime.device)
    set_threads(config.threads or max(1, default_workers() // world.local_size))
    if runtime.device.type == "cuda":
        torch.cuda.set_device(world.local_rank)
        torch.backends.cudnn.benchmark = True
        runtime = dataclasses.replace(runtime, device=torch.device("cuda", world.local_rank))
    return runtime


def _rank_main(world: World, init_method: str, job: _RankJob,
               send: Callable[[object], None]) -> TrainResult:
    """One rank of ``hapdata train --nproc N`` (in a process of :mod:`hapdata.train.launch`;
    the launcher holds the run folder, prepared, and built the store)."""
    runtime = _rank_runtime(job.config, world)
    with process_group(world, backend_for(runtime.device), init_method):
        return _train(job.config, job.parts, job.files, runtime, world=world,
                      initial=_initial_weights(job.config) if job.init else None,
                      resume=job.resume, progress=job.progress if world.main else "never",
                      on_epoch=send if world.main else None)


def _torchrun_rank(job: _RankJob, world: World,
                   on_epoch: Callable[[EpochRecord], None] | None) -> TrainResult:
    """This process's rank of a run that torchrun started: rank 0 locks and prepares the
    run folder and builds the store while the others wait."""
    runtime = _rank_runtime(job.config, world)
    initial = _initial_weights(job.config) if job.init else None
    with process_group(world, backend_for(runtime.device)):
        if not world.main:
            barrier(world)
            return _train(job.config, job.parts, job.files, runtime, world=world,
                          initial=initial, resume=job.resume, progress="never",
                          on_epoch=None)
        with run_folder_lock(job.config.run_dir, run_kind(job.config)):
            config = prepare_run_dir(job.config, job.resume)
            _build_store(config, job.files, job.progress)
            barrier(world)
            return _train(config, job.parts, job.files, runtime, world=world,
                          initial=initial, resume=job.resume, progress=job.progress,
                          on_epoch=on_epoch)


def _parallel(model: MSFCN8, runtime: Runtime, world: World) -> nn.Module:
    """``model`` wrapped for data-parallel training (itself in a single process).

    MSFCN8 has no BatchNorm; a variant with some would get SyncBatchNorm on GPUs (torch's
    SyncBatchNorm runs on CUDA only; on CPUs each rank would normalise its own B/N)."""
    if not world.distributed:
        return model
    from torch.nn.parallel import DistributedDataParallel

    net: nn.Module = model
    if runtime.device.type == "cuda":
        net = nn.SyncBatchNorm.convert_sync_batchnorm(model)  # type: ignore[no-untyped-call]
    ids = [runtime.device.index] if runtime.device.type == "cuda" else None
    # The CPU training path hands the last conv's (1, 32, 1, 1) kernel its gradient in
    # NCHW strides where the channels-last parameter has NHWC ones: the same 32 floats in
    # the same order, which DDP reports as a layout mismatch on every backward pass.
    warnings.filterwarnings("ignore", message="Grad strides do not match bucket view")
    return DistributedDataParallel(net, device_ids=ids)


def _open_rank_store(config: TrainConfig, files: dict[str, str], world: World,
                     progress: ProgressMode) -> GridStore | ShardedStore:
    """The store as this rank reads it: all of it, or (``shard`` order) its shards only.
    A rank of a distributed run opens what its launcher (or rank 0) built and checked."""
    select = None
    if config.sampling == "shard" and world.distributed:
        select = [s for s in range(config.shards) if s % world.size == world.rank]
    return open_store(config.dataset_dir, files, cache_dir=config.cache_dir or None,
                      progress=progress, shards=config.shards, select=select,
                      workers=default_workers(), build=not world.distributed,
                      check=not world.distributed)


def _rank_ids(ids: tuple[str, ...], store: GridRecords, config: TrainConfig,
              world: World, *, training: bool = False) -> tuple[str, ...]:
    """The episodes of a part this rank handles: all of them (one process; the training
    part in the global order, whose steps pick from it), an interleaved share (validation
    and test in the global order), or those in its shards (shard order)."""
    if not world.distributed:
        return ids
    if config.sampling == "shard":
        held = set(store.episode_ids)
        return tuple(e for e in ids if e in held)
    return ids if training else ids[world.rank::world.size]


def _train(config: TrainConfig, parts: Parts, files: dict[str, str], runtime: Runtime, *,
           initial: dict[str, torch.Tensor] | None, resume: bool, progress: ProgressMode,
           on_epoch: Callable[[EpochRecord], None] | None, world: World = SINGLE,
           planner: PathPlanner | None = None) -> TrainResult:
    """The run itself, in its locked and prepared folder (on every rank of a distributed
    run; rank 0 alone writes)."""
    run_dir = Path(config.run_dir)
    resume_from, note = (load_resume_point(run_dir) if resume and _holds_checkpoints(run_dir)
                         else (None, None))

    torch.manual_seed(config.seed)
    model = build_model(config.model)
    optimizer_state: dict[str, Any] | None = None
    start, history = 0, []
    state: dict[str, Any] = {"best_val_loss": math.inf, "best_epoch": 0, "bad_epochs": 0,
                             "stopped_early": False}
    scaler_state = None
    if initial is not None:
        model.load_state_dict(initial)
    if resume_from is not None:
        ckpt = resume_from
        model.load_state_dict(ckpt.model_state)
        optimizer_state = ckpt.optimizer_state
        scaler_state = ckpt.scaler_state
        start = ckpt.epoch
        state.update(ckpt.progress)
        if state.get("best_val_loss") is None:
            state["best_val_loss"] = math.inf
        # --patience may change on resume: stop only if the new patience says so
        state["stopped_early"] = bool(config.patience
                                      and state["bad_epochs"] >= config.patience)
        if (run_dir / METRICS_FILE).exists():
            history = [r for r in read_history(run_dir / METRICS_FILE) if r["epoch"] <= start]
    model.to(runtime.device)
    set_memory_format(model, runtime.channels_last)
    net = _parallel(model, runtime, world)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    if optimizer_state is not None:
        optimizer.load_state_dict(optimizer_state)
    scaler = torch.amp.GradScaler("cuda") if runtime.grad_scaler else None
    if scaler is not None and scaler_state is not None:
        scaler.load_state_dict(scaler_state)

    rerun = None
    if config.rerun and world.main:
        from hapdata.inspect.training_log import RerunLog  # rerun lives in inspect

        rerun = RerunLog(config.rerun, run_dir.name)
    train_dict = config_record(config)
    eval_batch = config.batch_size // world.size
    try:
        with _open_rank_store(config, files, world, progress) as store:
            encoder = GridEncoder(config.encoding)
            train_set = GridDataset(store, _rank_ids(parts.train, store, config, world,
                                                     training=True), encoder)
            augment.check_shape(config.augment, store.rows, store.cols)
            val_set = GridDataset(store, _rank_ids(parts.val, store, config, world), encoder)
            counts = gather_counts(len(train_set), world, runtime.device)
            if config.sampling == "shard" and world.distributed and min(counts) == 0:
                raise ConfigError(f"--sampling shard: rank {counts.index(0)} holds no "
                                  f"training episode in its shards; use fewer ranks or "
                                  f"more episodes")
            sample = _Sample(val_set) if rerun is not None and len(val_set) else None
            val_loss_fn = loss_function(config.loss, model)
            # (the store reads the files relative to the dataset, the planner opens them)
            paths = {e: str(Path(config.dataset_dir) / f) for e, f in files.items()}
            epoch = start
            while epoch < config.epochs and not state["stopped_early"]:
                t0 = time.perf_counter()
                tr = _train_epoch(net, model, train_set, runtime, optimizer=optimizer,
                                  scaler=scaler, config=config, epoch=epoch,
                                  progress=progress, world=world, counts=counts).summary()
                va = reduce_scores(score_dataset(model, val_set, runtime, val_loss_fn,
                                                 batch_size=eval_batch,
                                                 threshold=config.threshold),
                                   world, runtime.device).summary()
                planned = {} if planner is None else validation_mu(
                    model, val_set, paths, planner, config.selection, seed=config.seed,
                    batch_size=eval_batch)
                epoch += 1
                row: Row = {"epoch": float(epoch), **{f"train_{k}": v for k, v in tr.items()},
                            **{f"val_{k}": v for k, v in va.items()}, **planned,
                            "lr": config.lr, "seconds": time.perf_counter() - t0}
                history.append(row)
                score = planned["val_mu_m"] if planned else va["loss"]
                best = score < state["best_val_loss"]
                if best:
                    state.update(best_val_loss=score, best_epoch=epoch, bad_epochs=0)
                else:
                    state["bad_epochs"] += 1
                if config.patience and state["bad_epochs"] >= config.patience:
                    state["stopped_early"] = True
                if not world.main:
                    continue
                scaler_dict = scaler.state_dict() if scaler is not None else None
                common: dict[str, Any] = {
                    "model": model, "model_config": config.model, "epoch": epoch,
                    "train_config": train_dict, "optimizer": optimizer,
                    "scaler_state": scaler_dict, "progress": state, "metrics": row}
                if best:
                    save_checkpoint(run_dir, "best", **common)
                save_checkpoint(run_dir, "last", **common)
                write_history(run_dir / METRICS_FILE, history)
                plot_history(run_dir / PLOT_FILE, history, f"{config.split}: {run_dir.name}")
                if rerun is not None and sample is not None:
                    rerun.epoch(epoch, row, sample.grid, sample.label,
                                sample.predict(model, runtime))
                if on_epoch is not None:
                    on_epoch(EpochRecord(row, config.epochs, best))
            test = None
            if parts.test:
                barrier(world)  # rank 0 has written the best checkpoint
                test = _test(model, store, parts, encoder=encoder, runtime=runtime,
                             config=config, progress=progress, world=world)
    finally:
        if rerun is not None:
            rerun.close()
    described = runtime.describe()
    if world.distributed:
        described += f", {world.size} ranks ({backend_for(runtime.device)})"
    return TrainResult(run_dir, int(history[-1]["epoch"]) if history else start,
                       int(state["best_epoch"]), float(state["best_val_loss"]),
                       bool(state["stopped_early"]), tuple(history), parts,
                       described, test, () if note is None else (note,), world.rank)


def _test(model: MSFCN8, store: GridRecords, parts: Parts, *, encoder: GridEncoder,
          runtime: Runtime, config: TrainConfig, progress: ProgressMode,
          world: World = SINGLE) -> EvalResult:
    """Scores of the best checkpoint on the test part (all ranks' shares reduced), written
    next to it by rank 0."""
    run_dir = Path(config.run_dir)
    ckpt = load_checkpoint(run_dir, "best")
    model.load_state_dict(ckpt.model_state)
    test_set = GridDataset(store, _rank_ids(parts.test, store, config, world), encoder)
    scores = score_dataset(model, test_set, runtime, loss_function(config.loss, model),
                           batch_size=config.batch_size // world.size,
                           threshold=config.threshold, progress=progress,
                           desc=f"test {parts.test_part}")
    scores = reduce_scores(scores, world, runtime.device)
    result = EvalResult(run_dir, config.split, parts.test_part, "best", ckpt.epoch,
                        len(parts.test), scores.summary(), None, runtime.precision)
    if not world.main:
        return result
    path = write_eval(result, run_dir / f"eval-{config.split}-{parts.test_part}.json")
    return dataclasses.replace(result, path=path)
