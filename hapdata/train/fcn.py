"""The FCN objective behind ``hapdata train``: :func:`train`, the paper's regression on the path.

A run directory ends up holding its manifest and ``config.json`` (the :class:`TrainConfig`),
``metrics.csv`` and ``loss.png`` (:mod:`hapdata.train.history`), the checkpoints ``best`` and
``last`` (:mod:`hapdata.model.checkpoint`; best = lowest validation loss, or lowest
validation μ through the planner with ``selection.by = 'mu'`` (:mod:`hapdata.train.planners`),
ties keep the earlier epoch) and, when the split has a test part, ``eval-<split>-test.json``.
The folder, resume and the epochs are the scaffold's (:mod:`hapdata.train.loop`); this module
is what an FCN epoch is, on one process or on data-parallel ranks.

Determinism: the weights are initialised after ``torch.manual_seed(seed)``, and every epoch
starts by seeding torch (dropout) and numpy (the shuffle) from ``(seed, epoch)``, so an
epoch's randomness depends on nothing but the seed and its number. On CPU the same seed
therefore gives bit-identical weights, and ``resume`` continues exactly where an
uninterrupted run would be (weights and Adam state are restored bit for bit). On CUDA,
cuDNN's algorithm choice makes runs close but not bit-identical.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from hapdata.errors import ConfigError, TrainingDivergedError
from hapdata.executor import default_workers
from hapdata.model.checkpoint import load_checkpoint, load_resume_point, save_checkpoint
from hapdata.model.cpu import configure_process
from hapdata.model.encoding import GridEncoder, encoding_channels
from hapdata.model.loading import load_weights
from hapdata.model.network import MSFCN8, build_model, grow_state, set_memory_format
from hapdata.model.reference import resolve_model
from hapdata.model.runtime import Runtime, resolve_runtime, set_threads
from hapdata.progress import Progress, ProgressMode
from hapdata.train.config import (
    DataConfig,
    RuntimeConfig,
    TrainConfig,
    config_record,
    load_config,
)
from hapdata.train.data import augment
from hapdata.train.data.dataset import GridDataset, Parts, episode_files, resolve_parts
from hapdata.train.data.sampling import Step, global_steps, rank_seed, shard_steps
from hapdata.train.data.store import GridRecords, GridStore, ShardedStore, open_store
from hapdata.train.evaluation import score_dataset, write_eval
from hapdata.train.history import FCN, FCN_SMOOTH
from hapdata.train.loop import (
    epoch_seed,
    holds_checkpoints,
    index_files,
    prepare_run_dir,
    run_epochs,
    run_folder_lock,
    run_kind,
    start,
)
from hapdata.train.losses import loss_function
from hapdata.train.parallel.distributed import (
    SINGLE,
    World,
    backend_for,
    barrier,
    gather_counts,
    process_group,
    reduce_scores,
    world_from_env,
)
from hapdata.train.planned_validation import smoothed_mu, validation_mu
from hapdata.train.planners import EpochLog, PathPlanner
from hapdata.train.results import EpochRecord, EvalResult, TrainResult
from hapdata.train.scores import Scores


def _initial_weights(config: TrainConfig) -> dict[str, torch.Tensor]:
    """The weights of ``config.init_from`` (a path-predicting network, the same one; or an
    MSFCN8 for a ``ladder`` of the same widths, grown into it by
    :func:`~hapdata.model.network.grow_state`)."""
    ckpt = load_weights(resolve_model(config.init_from, kinds=("path-prediction",),
                                      what="--init-from"))
    theirs = ckpt.model_config
    grows = (theirs.architecture, config.model.architecture) == ("msfcn8", "ladder")
    if grows and dataclasses.replace(theirs, architecture="ladder") == config.model:
        return grow_state(ckpt.model_state, config.model)
    if theirs != config.model:
        raise ConfigError(f"--init-from {config.init_from}: its network "
                          f"{dataclasses.asdict(theirs)} is not this run's "
                          f"{dataclasses.asdict(config.model)}")
    return ckpt.model_state


def _epoch_steps(config: TrainConfig, n: int, order_seed: int, world: World,
                 counts: list[int]) -> list[Step]:
    """This rank's steps of an epoch (:mod:`hapdata.train.data.sampling`; one process: the
    shuffled batches of the whole part)."""
    batch = config.optim.batch_size
    if config.parallel.sampling == "shard" and world.distributed:
        return list(shard_steps(counts, batch // world.size,
                                rank_seed(order_seed, world.rank), world.rank))
    return list(global_steps(n, batch, order_seed, world.rank, world.size))


def _train_epoch(net: nn.Module, model: MSFCN8, dataset: GridDataset, runtime: Runtime, *,
                 optimizer: torch.optim.Optimizer, scaler: torch.amp.GradScaler | None,
                 config: TrainConfig, epoch: int, progress: ProgressMode,
                 world: World = SINGLE, counts: list[int] | None = None) -> Scores:
    """One epoch of ``net`` (``model``, or its DistributedDataParallel wrapper); the scores
    of all ranks' samples."""
    optim, augment_name = config.optim, config.data.augment
    loss_fn = loss_function(optim.loss, model)
    net.train()
    scores = Scores(optim.threshold)
    order_seed = epoch_seed(optim.seed, epoch)
    # Dropout (and any other torch randomness) of this epoch, a stream per rank (rank 0's
    # is the single process's).
    torch.manual_seed(rank_seed(order_seed, world.rank))
    # The symmetries of the epoch come from a stream of their own, so the shuffle (and a
    # run without augmentation) stays what it was; in the global order every rank draws
    # the whole global batch's and takes its own (a sample gets the single-process draw).
    shard_local = config.parallel.sampling == "shard" and world.distributed
    turns = np.random.default_rng([rank_seed(order_seed, world.rank) if shard_local
                                   else order_seed, 1])
    steps = _epoch_steps(config, len(dataset), order_seed, world, counts or [len(dataset)])
    with Progress(len(steps), desc=f"epoch {epoch + 1}/{optim.epochs}", mode=progress,
                  unit="batch") as bar:
        for step in steps:
            # A rank with no sample left in this step (the last global batch is smaller
            # than the ranks, or a shard-local rank has run out) still joins the gradient
            # all-reduce: it runs one stand-in sample with a weight of 0.
            stand_in = len(step.indices) == 0
            idx = np.zeros(1, np.int64) if stand_in else step.indices
            symmetries = None
            if augment_name != "none" and step.draws:
                drawn = augment.draw(augment_name, step.draws, turns)[step.pick]
                symmetries = None if stand_in else drawn
            x, y = dataset.batch(idx, symmetries)
            x = x.to(runtime.device, non_blocking=True)
            y = y.to(runtime.device, non_blocking=True)
            optimizer.zero_grad(set_to_none=True)
            with runtime.autocast():
                out = net(x)
            loss = loss_fn(out, y)
            if not torch.isfinite(loss):
                raise TrainingDivergedError(f"the loss became {float(loss)} in epoch "
                                            f"{epoch + 1}; try a lower --lr")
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
    """The first validation episode, for the epoch log."""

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
    batch, parallel = config.optim.batch_size, config.parallel
    if batch % size:
        raise ConfigError(f"--batch-size {batch} is the global batch; it must "
                          f"split evenly over the {size} ranks")
    if parallel.sampling == "shard" and size > 1 and config.data.shards < size:
        raise ConfigError(f"--sampling shard: {size} ranks need at least {size} shards of "
                          f"the grid store (--shards), got {config.data.shards}")
    if runtime.device.type == "cuda" and parallel.nproc > torch.cuda.device_count():
        raise ConfigError(f"--nproc {parallel.nproc}: one GPU per rank, torch sees "
                          f"{torch.cuda.device_count()}")


def train(config: TrainConfig, *, resume: bool = False, progress: ProgressMode = "auto",
          on_epoch: Callable[[EpochRecord], None] | None = None,
          planner: PathPlanner | None = None, epoch_log: Callable[[], EpochLog] | None = None
          ) -> TrainResult:
    """Train (or, with ``resume``, continue) the run ``config`` describes.

    With ``config.selection.by = 'mu'``, ``planner`` plans the validation episodes on every
    epoch's predictions (:mod:`hapdata.train.planners`; ``hapdata.eval.validation.fit``
    passes one in); it runs in one process only. ``epoch_log`` (with
    ``config.logging.rerun``) makes the log of every epoch's scores and a sample prediction,
    once the run folder is prepared.

    ``config.parallel.nproc`` > 1 runs it data-parallel on that many local ranks
    (:mod:`hapdata.train.parallel.launch`); under ``torchrun`` (its environment is set),
    this process is one rank of the run torchrun started (``nproc`` must then be 1). The
    run folder's files are rank 0's: its checkpoints, metrics and plot; ``on_epoch`` is
    called with rank 0's records.

    Raises :class:`~hapdata.errors.ConfigError` for impossible options (a missing split
    part, an encoding that does not match the model's input channels, an existing run
    without ``resume``, a global batch that does not split over the ranks), a
    :class:`~hapdata.errors.FileError` for a folder of another kind, and
    :class:`~hapdata.errors.CheckpointError` for a damaged checkpoint to resume from.
    """
    if config.objective != "fcn":
        raise ConfigError(f"train: the run's objective is {config.objective!r} (train_medirl "
                          f"trains a cost map)")
    env_world = world_from_env()
    torchrun = env_world is not None and env_world.distributed
    nproc = config.parallel.nproc
    if torchrun and nproc > 1:
        raise ConfigError("--nproc: torchrun already started the ranks (WORLD_SIZE is set); "
                          "leave --nproc out")
    rt = config.runtime
    runtime = resolve_runtime(rt.device, rt.precision, rt.channels_last,
                              warn=env_world is None or env_world.main)
    channels = encoding_channels(config.encoding)
    if config.model.in_channels != channels:
        raise ConfigError(f"--encoding {config.encoding} has {channels} channel(s), the model "
                          f"takes {config.model.in_channels}")
    _check_world(config, env_world.size if env_world is not None and torchrun else nproc,
                 runtime)
    if config.selection.by == "mu":
        if planner is None:
            raise ConfigError("selection by mu plans the validation episodes: pass a planner "
                              "(hapdata.eval.validation.fit does)")
        if torchrun or nproc > 1:
            raise ConfigError("selection by mu runs in one process (its validation plans "
                              "use the machine's cores); train with --nproc 1")
    if config.logging.rerun and epoch_log is None:
        raise ConfigError("logging.rerun: pass the epoch log that writes it (hapdata train "
                          "--rerun hands in hapdata.inspect.training_log.RerunLog)")
    if rt.threads and nproc == 1 and not torchrun:
        set_threads(rt.threads)
    configure_process(runtime.device)
    if runtime.device.type == "cuda":
        torch.backends.cudnn.benchmark = True

    from hapdata.dataset import load_split

    data = config.data
    dataset_dir = Path(data.dataset_dir)
    parts = resolve_parts(load_split(dataset_dir, data.split), train_part=data.train_part,
                          val_part=data.val_part, test_part=data.test_part,
                          val_fraction=data.val_fraction)
    files = episode_files(index_files(dataset_dir), parts.all_ids(), dataset_dir)
    fresh = not (resume and holds_checkpoints(Path(config.run_dir)))
    # Checked before the run folder is made, so that a bad --init-from, or a resume of a
    # folder that holds no run, leaves nothing behind.
    initial = _initial_weights(config) if config.init_from and fresh else None
    if resume:
        load_config(config.run_dir)
        if holds_checkpoints(Path(config.run_dir)):
            # (here, once, before ranks start: a damaged run is one line, not one per rank)
            load_resume_point(config.run_dir)
    job = _RankJob(config, parts, files, resume, progress, initial is not None)
    if env_world is not None and torchrun:
        return _torchrun_rank(job, env_world, on_epoch)
    with run_folder_lock(config.run_dir, run_kind(config)):
        config = prepare_run_dir(config, resume)
        if nproc == 1:
            return _train(config, parts, files, runtime, initial=initial, resume=resume,
                          progress=progress, on_epoch=on_epoch, planner=planner,
                          epoch_log=epoch_log)
        from hapdata.train.parallel.launch import run_ranks

        _build_store(config.data, files, progress)  # once, here, before the ranks start
        return run_ranks(_rank_main, dataclasses.replace(job, config=config), nproc,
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


def _build_store(data: DataConfig, files: dict[str, str], progress: ProgressMode) -> None:
    """Build (or check) the run's grid store with every core, so the ranks only open it."""
    with open_store(data.dataset_dir, files, cache_dir=data.cache_dir or None,
                    progress=progress, shards=data.shards, workers=default_workers()):
        pass


def _rank_runtime(rt: RuntimeConfig, world: World) -> Runtime:
    """This rank's runtime: its GPU (local rank), and its share of the machine's CPU threads
    (``--threads``, else the cores split evenly between the ranks of this machine)."""
    runtime = resolve_runtime(rt.device, rt.precision, rt.channels_last,
                              warn=False)  # (train() has said it, once)
    configure_process(runtime.device)
    set_threads(rt.threads or max(1, default_workers() // world.local_size))
    if runtime.device.type == "cuda":
        torch.cuda.set_device(world.local_rank)
        torch.backends.cudnn.benchmark = True
        runtime = dataclasses.replace(runtime, device=torch.device("cuda", world.local_rank))
    return runtime


def _rank_main(world: World, init_method: str, job: _RankJob,
               send: Callable[[object], None]) -> TrainResult:
    """One rank of ``hapdata train --nproc N`` (in a process of
    :mod:`hapdata.train.parallel.launch`; the launcher holds the run folder, prepared, and
    built the store)."""
    runtime = _rank_runtime(job.config.runtime, world)
    with process_group(world, backend_for(runtime.device), init_method):
        return _train(job.config, job.parts, job.files, runtime, world=world,
                      initial=_initial_weights(job.config) if job.init else None,
                      resume=job.resume, progress=job.progress if world.main else "never",
                      on_epoch=send if world.main else None)


def _torchrun_rank(job: _RankJob, world: World,
                   on_epoch: Callable[[EpochRecord], None] | None) -> TrainResult:
    """This process's rank of a run that torchrun started: rank 0 locks and prepares the
    run folder and builds the store while the others wait."""
    runtime = _rank_runtime(job.config.runtime, world)
    initial = _initial_weights(job.config) if job.init else None
    with process_group(world, backend_for(runtime.device)):
        if not world.main:
            barrier(world)
            return _train(job.config, job.parts, job.files, runtime, world=world,
                          initial=initial, resume=job.resume, progress="never",
                          on_epoch=None)
        with run_folder_lock(job.config.run_dir, run_kind(job.config)):
            config = prepare_run_dir(job.config, job.resume)
            _build_store(config.data, job.files, job.progress)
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
    data = config.data
    select = None
    if config.parallel.sampling == "shard" and world.distributed:
        select = [s for s in range(data.shards) if s % world.size == world.rank]
    return open_store(data.dataset_dir, files, cache_dir=data.cache_dir or None,
                      progress=progress, shards=data.shards, select=select,
                      workers=default_workers(), build=not world.distributed,
                      check=not world.distributed)


def _rank_ids(ids: tuple[str, ...], store: GridRecords, config: TrainConfig,
              world: World, *, training: bool = False) -> tuple[str, ...]:
    """The episodes of a part this rank handles: all of them (one process; the training
    part in the global order, whose steps pick from it), an interleaved share (validation
    and test in the global order), or those in its shards (shard order)."""
    if not world.distributed:
        return ids
    if config.parallel.sampling == "shard":
        held = set(store.episode_ids)
        return tuple(e for e in ids if e in held)
    return ids if training else ids[world.rank::world.size]


def _train(config: TrainConfig, parts: Parts, files: dict[str, str], runtime: Runtime, *,
           initial: dict[str, torch.Tensor] | None, resume: bool, progress: ProgressMode,
           on_epoch: Callable[[EpochRecord], None] | None, world: World = SINGLE,
           planner: PathPlanner | None = None, epoch_log: Callable[[], EpochLog] | None = None
           ) -> TrainResult:
    """The run itself, in its locked and prepared folder (on every rank of a distributed
    run; rank 0 alone writes)."""
    run_dir = Path(config.run_dir)
    optim, data = config.optim, config.data
    resume_from, state = start(run_dir, resume=resume, patience=optim.patience, history=FCN)
    torch.manual_seed(optim.seed)
    model = build_model(config.model)
    if initial is not None:
        model.load_state_dict(initial)
    if resume_from is not None:
        model.load_state_dict(resume_from.model_state)
    model.to(runtime.device)
    set_memory_format(model, runtime.channels_last)
    net = _parallel(model, runtime, world)
    optimizer = torch.optim.Adam(model.parameters(), lr=optim.lr)
    if resume_from is not None and resume_from.optimizer_state is not None:
        optimizer.load_state_dict(resume_from.optimizer_state)
    scaler = torch.amp.GradScaler("cuda") if runtime.grad_scaler else None
    if scaler is not None and resume_from is not None and resume_from.scaler_state is not None:
        scaler.load_state_dict(resume_from.scaler_state)
    log = epoch_log() if epoch_log is not None and world.main else None
    train_dict = config_record(config)
    eval_batch = optim.batch_size // world.size
    try:
        with _open_rank_store(config, files, world, progress) as store:
            encoder = GridEncoder(config.encoding)
            train_set = GridDataset(store, _rank_ids(parts.train, store, config, world,
                                                     training=True), encoder)
            augment.check_shape(data.augment, store.rows, store.cols)
            val_set = GridDataset(store, _rank_ids(parts.val, store, config, world), encoder)
            counts = gather_counts(len(train_set), world, runtime.device)
            if config.parallel.sampling == "shard" and world.distributed and min(counts) == 0:
                raise ConfigError(f"--sampling shard: rank {counts.index(0)} holds no "
                                  f"training episode in its shards; use fewer ranks or "
                                  f"more episodes")
            sample = _Sample(val_set) if log is not None and len(val_set) else None
            val_loss_fn = loss_function(optim.loss, model)
            # (the store reads the files relative to the dataset, the planner opens them)
            paths = {e: str(Path(data.dataset_dir) / f) for e, f in files.items()}

            def epoch(e: int) -> dict[str, float]:
                tr = _train_epoch(net, model, train_set, runtime, optimizer=optimizer,
                                  scaler=scaler, config=config, epoch=e,
                                  progress=progress, world=world, counts=counts).summary()
                va = reduce_scores(score_dataset(model, val_set, runtime, val_loss_fn,
                                                 batch_size=eval_batch,
                                                 threshold=optim.threshold),
                                   world, runtime.device).summary()
                planned = {} if planner is None else validation_mu(
                    model, val_set, paths, planner, config.selection, seed=optim.seed,
                    batch_size=eval_batch)
                return {**{f"train_{k}": v for k, v in tr.items()},
                        **{f"val_{k}": v for k, v in va.items()}, **planned, "lr": optim.lr}

            def save(name: str, done: int, row: dict[str, float]) -> None:
                save_checkpoint(run_dir, name, model=model, model_config=config.model,
                                epoch=done, train_config=train_dict, optimizer=optimizer,
                                scaler_state=scaler.state_dict() if scaler is not None
                                else None, progress=state.progress, metrics=row)

            def after(done: int, row: dict[str, float]) -> None:
                if log is not None and sample is not None:
                    log.epoch(done, row, sample.grid, sample.label,
                              sample.predict(model, runtime))

            def score(row: dict[str, float]) -> float:
                if planner is None:
                    return row["val_loss"]
                if config.selection.smooth == 1:
                    return row["val_mu_m"]
                # (run_epochs has appended the row: the window ends at this epoch)
                row["val_mu_smooth_m"] = smoothed_mu(state.history, config.selection.smooth)
                return row["val_mu_smooth_m"]

            run_epochs(state, epochs=optim.epochs, patience=optim.patience, epoch=epoch,
                       score=score, save=save if world.main else None, run_dir=run_dir,
                       history=FCN_SMOOTH if config.selection.smooth > 1 else FCN,
                       title=f"{data.split}: {run_dir.name}", on_epoch=on_epoch,
                       after=after)
            test = None
            if parts.test:
                barrier(world)  # rank 0 has written the best checkpoint
                test = _test(model, store, parts, encoder=encoder, runtime=runtime,
                             config=config, progress=progress, world=world)
    finally:
        if log is not None:
            log.close()
    described = runtime.describe()
    if world.distributed:
        described += f", {world.size} ranks ({backend_for(runtime.device)})"
    progress_state = state.progress
    return TrainResult(run_dir, state.epochs_done, int(progress_state["best_epoch"]),
                       float(progress_state["best_val_loss"]),
                       bool(progress_state["stopped_early"]), tuple(state.history), parts,
                       described, test, state.notes, world.rank)


def _test(model: MSFCN8, store: GridRecords, parts: Parts, *, encoder: GridEncoder,
          runtime: Runtime, config: TrainConfig, progress: ProgressMode,
          world: World = SINGLE) -> EvalResult:
    """Scores of the best checkpoint on the test part (all ranks' shares reduced), written
    next to it by rank 0."""
    run_dir = Path(config.run_dir)
    ckpt = load_checkpoint(run_dir, "best")
    model.load_state_dict(ckpt.model_state)
    test_set = GridDataset(store, _rank_ids(parts.test, store, config, world), encoder)
    scores = score_dataset(model, test_set, runtime, loss_function(config.optim.loss, model),
                           batch_size=config.optim.batch_size // world.size,
                           threshold=config.optim.threshold, progress=progress,
                           desc=f"test {parts.test_part}")
    scores = reduce_scores(scores, world, runtime.device)
    result = EvalResult(run_dir, config.data.split, parts.test_part, "best", ckpt.epoch,
                        len(parts.test), scores.summary(), None, runtime.precision)
    if not world.main:
        return result
    path = write_eval(result, run_dir / f"eval-{config.data.split}-{parts.test_part}.json")
    return dataclasses.replace(result, path=path)
