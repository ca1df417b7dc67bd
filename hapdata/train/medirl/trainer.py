"""The medirl objective (``train_medirl``): a cost map learned through RRT* plans in its loop.

Maximum-entropy deep IRL through RRT* (after Mier, Pérez-Higueras, Caballero, Merino, IROS
2018; docs/medirl.md). The network (MSFCN8 with the ``cost`` head) maps an input grid to
a cost map ``c > 0`` over the 200 x 200 cells. Each step, for every sample of the batch, a
:class:`VisitationPlanner` plans ``K`` RRT* paths on the current cost map and rasterises
them as the labels are drawn; ``v_plan`` is their mean, ``v_demo`` the label. (Or, with
``--visitations exact``, ``v_plan`` is the expected visitation of the maximum-entropy path
distribution itself and ``v_demo`` the demonstration's length in each cell, both in metres:
the planner's :meth:`hapdata.train.planners.VisitationPlanner.demonstrations`.) The
maximum-entropy gradient of the demonstration's negative log-likelihood with respect to the
cost map is ``v_demo − v_plan``; it flows into the network through the surrogate

    ``L = mean over samples of  Σ_cells c · (v_demo / Σ v_demo − v_plan / Σ v_plan)``

whose gradient in ``c`` is that, each visitation scaled to unit mass (the visitations are
constants of the step; :func:`surrogate_loss` says why the masses are equalised). A
sample none of whose plans reached the goal adds nothing. After every epoch one plan per
validation sample on the eval-mode cost map (``val_iterations``, the same seed every epoch)
measures μ to the demonstration: ``val_loss`` is its mean and picks the best checkpoint.

The planner is passed in (:class:`VisitationPlanner`): planning is the plan stage's, which
sits above train in the layers, so the caller (``hapdata.irl.medirl``) wires it in. The run
folder is a training run declared ``medirl-run`` (``config.json``, ``best``/``last``
checkpoints, exact resume, the folder lock: the scaffold of :mod:`hapdata.train.loop`) with
``history.csv`` / ``history.png`` (:data:`hapdata.train.history.MEDIRL`) in place of
``metrics.csv`` / ``loss.png``; the model layer loads it as a cost map
(:mod:`hapdata.model.reference`), and its ``predict`` returns the cost map.

Determinism: as ``hapdata train`` (the weights from the seed; each epoch's dropout and
shuffle from the seed and the epoch) and every plan's seed from the seed, the epoch, the
episode id and the repetition; plans stop at an iteration limit, so a resumed run ends with
the weights of an uninterrupted one.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import torch

from hapdata.errors import ConfigError, TrainingDivergedError
from hapdata.history import Row
from hapdata.model.checkpoint import save_checkpoint
from hapdata.model.cpu import configure_process
from hapdata.model.encoding import GridEncoder, encoding_channels
from hapdata.model.network import MSFCN8, build_model, set_memory_format
from hapdata.model.runtime import resolve_runtime, set_threads
from hapdata.progress import Progress, ProgressMode
from hapdata.train.config import (
    Mass,
    MedirlConfig,
    OptimConfig,
    TrainConfig,
    config_record,
    load_config,
)
from hapdata.train.data import augment
from hapdata.train.data.dataset import (
    GridDataset,
    Parts,
    batch_order,
    episode_files,
    resolve_parts,
)
from hapdata.train.data.store import open_store
from hapdata.train.history import MEDIRL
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
from hapdata.train.medirl.init import initial_cost_weights
from hapdata.train.planned_validation import predictions
from hapdata.train.planners import VisitationPlanner
from hapdata.train.results import EpochRecord, TrainResult

Float32Array = npt.NDArray[np.float32]


def plan_seed(seed: int, epoch: int, episode_id: str, repetition: int) -> int:
    """Seed of learning plan ``repetition`` on ``episode_id`` in epoch ``epoch`` (0-based)."""
    return _seed(seed, "plan", epoch, episode_id, repetition)


def validation_seed(seed: int, episode_id: str) -> int:
    """Seed of the validation plan on ``episode_id`` (the same every epoch)."""
    return _seed(seed, "validate", episode_id)


def make_optimizer(model: torch.nn.Module, optim: OptimConfig,
                   medirl: MedirlConfig) -> torch.optim.Optimizer:
    """Adam at ``optim.lr``, or AdamW with ``medirl.weight_decay`` when it is set."""
    decay, lr = medirl.weight_decay, optim.lr
    if decay > 0:
        return torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=decay)
    return torch.optim.Adam(model.parameters(), lr=lr)


def epoch_lr(optim: OptimConfig, medirl: MedirlConfig, epoch: int) -> float:
    """The learning rate of epoch ``epoch`` (0-based): a half cosine from ``optim.lr`` at the
    first epoch to ``optim.lr · medirl.lr_final`` at the last."""
    final, lr, epochs = medirl.lr_final, optim.lr, optim.epochs
    if final == 1.0 or epochs < 2:
        return lr
    t = epoch / (epochs - 1)
    return lr * (final + (1.0 - final) * 0.5 * (1.0 + math.cos(math.pi * t)))


def _seed(*parts: object) -> int:
    digest = hashlib.sha256(":".join(map(str, ("hapdata-medirl", *parts))).encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def surrogate_loss(cost: torch.Tensor, demo: torch.Tensor, visits: torch.Tensor,
                   solved: torch.Tensor, mass: Mass = "unit") -> torch.Tensor:
    """The maximum-entropy surrogate (module docstring) of cost maps ``(B, H, W)``, label
    visitations ``(B, H, W)`` and planned ones, for the samples with ``solved > 0``: the mean
    cost per visited cell of the demonstration minus that of the plans. Its gradient in
    ``cost`` is ``(v_demo / Σ v_demo − v_plan / Σ v_plan) / B`` on those samples: each
    visitation has unit mass, so a path longer or shorter than the demonstration does not
    push the whole map's level up or down (measured: with unnormalised visitations the
    shorter plans drove every cell to the floor within an epoch on set1, the plans then
    those on length).

    With ``mass = "raw"`` the visitations enter as rasterised: the gradient is ``(v_demo −
    v_plan) / B``, the maximum-entropy one cell for cell. Unit masses give the cells every
    path crosses (the start, at the window's centre) a push up whenever the plans are
    shorter than the demonstration (each of their cells then carries a larger share of the
    mass): measured on the check, the learned maps grew a dear blob around the start. Raw
    visitations cancel there; their excess mass (the demonstration is longer) falls on the
    cells only the demonstration visits, and a head centred per map (``cost``, ``logcost``)
    does not let it lower the whole map's level."""
    used = (solved > 0).to(cost.dtype)
    if mass == "raw":
        grad = (demo - visits) * used[:, None, None]
        return (cost * grad).sum(dim=(1, 2)).mean()
    # (a label's mass is a whole number of cells; an exact estimator's demonstration is its
    # length in metres, which may be below 1)
    demo_unit = demo / demo.sum(dim=(1, 2), keepdim=True).clamp(min=1e-6)
    plan_unit = visits / visits.sum(dim=(1, 2), keepdim=True).clamp(min=1e-6)
    grad = (demo_unit - plan_unit) * used[:, None, None]
    return (cost * grad).sum(dim=(1, 2)).mean()


@dataclass
class _Sums:
    """Running sums of an epoch (learning or validation)."""

    loss: float = 0.0
    sq_err: float = 0.0
    cells: int = 0
    samples: int = 0
    solved: int = 0
    plans: int = 0
    mus: list[float] | None = None

    def add_visits(self, visits: Float32Array, demo: Float32Array, solved: npt.NDArray[np.int64],
                   repetitions: int) -> None:
        self.sq_err += float(((visits - demo) ** 2).sum())
        self.cells += int(visits.size)
        self.samples += len(visits)
        self.solved += int(solved.sum())
        self.plans += len(visits) * repetitions

    def mse(self) -> float:
        return self.sq_err / self.cells if self.cells else math.nan

    def solved_share(self) -> float:
        return self.solved / self.plans if self.plans else math.nan


def train_medirl(config: TrainConfig, planner: VisitationPlanner, *, resume: bool = False,
                 progress: ProgressMode = "auto",
                 on_epoch: Callable[[EpochRecord], None] | None = None) -> TrainResult:
    """Train (or, with ``resume``, continue) the medirl run ``config`` describes, planning
    through ``planner``. Errors as :func:`hapdata.train.train`."""
    if config.objective != "medirl":
        raise ConfigError(f"train_medirl: the run's objective is {config.objective!r}")
    rt = config.runtime
    runtime = resolve_runtime(rt.device, rt.precision, rt.channels_last)
    if runtime.device.type != "cpu" or runtime.precision != "fp32":
        # (the cost map goes to the planner every step; a GPU run would pay the copies for
        # a network that is not the bottleneck: kept to the tested path)
        raise ConfigError("--objective medirl trains on the CPU in fp32 (--device cpu "
                          "--precision fp32)")
    if config.parallel.nproc > 1:
        raise ConfigError("--objective medirl trains in one process (its planning workers are "
                          "the parallel part): --nproc 1")
    if config.logging.rerun:
        raise ConfigError("--rerun logs FCN runs; a medirl run's epochs are in its history")
    channels = encoding_channels(config.encoding)
    if config.model.in_channels != channels:
        raise ConfigError(f"--encoding {config.encoding} has {channels} channel(s), the model "
                          f"takes {config.model.in_channels}")
    if rt.threads:
        set_threads(rt.threads)
    configure_process(runtime.device)

    from hapdata.dataset import load_split

    data = config.data
    dataset_dir = Path(data.dataset_dir)
    parts = resolve_parts(load_split(dataset_dir, data.split), train_part=data.train_part,
                          val_part=data.val_part, test_part="-",
                          val_fraction=data.val_fraction)
    files = episode_files(index_files(dataset_dir), parts.all_ids(), dataset_dir)
    fresh = not (resume and holds_checkpoints(Path(config.run_dir)))
    # (checked before the run folder is made: a bad --init-from leaves nothing behind)
    initial = (initial_cost_weights(config.init_from, config.model)
               if config.init_from and fresh else None)
    if resume:
        load_config(config.run_dir)
    with run_folder_lock(config.run_dir, run_kind(config)):
        config = prepare_run_dir(config, resume)
        # (the store reads the files relative to the dataset, the planners open them by path)
        return _train(config, parts, files, {e: str(dataset_dir / f) for e, f in files.items()},
                      planner, initial=initial, resume=resume, progress=progress,
                      on_epoch=on_epoch)


def _train(config: TrainConfig, parts: Parts, files: dict[str, str], paths: dict[str, str],
           planner: VisitationPlanner, *, initial: dict[str, torch.Tensor] | None,
           resume: bool, progress: ProgressMode,
           on_epoch: Callable[[EpochRecord], None] | None) -> TrainResult:
    run_dir = Path(config.run_dir)
    optim, data = config.optim, config.data
    resume_from, state = start(run_dir, resume=resume, patience=optim.patience,
                               history=MEDIRL)
    torch.manual_seed(optim.seed)
    model = build_model(config.model)
    if initial is not None and resume_from is None:
        model.load_state_dict(initial)
    if resume_from is not None:
        model.load_state_dict(resume_from.model_state)
    set_memory_format(model, config.runtime.channels_last)
    optimizer = make_optimizer(model, config.optim, config.medirl)
    if resume_from is not None and resume_from.optimizer_state is not None:
        optimizer.load_state_dict(resume_from.optimizer_state)
    train_dict = config_record(config)
    with open_store(Path(data.dataset_dir), files, cache_dir=data.cache_dir or None,
                    progress=progress) as store:
        encoder = GridEncoder(config.encoding)
        augment.check_shape(data.augment, store.rows, store.cols)
        train_set = GridDataset(store, parts.train, encoder)
        val_set = GridDataset(store, parts.val, encoder)

        def epoch(e: int) -> Row:
            lr = epoch_lr(config.optim, config.medirl, e)
            for group in optimizer.param_groups:
                group["lr"] = lr
            row = _epoch(model, train_set, paths, planner, optimizer, config=config,
                         epoch=e, progress=progress)
            row.update(_validate(model, val_set, paths, planner, config))
            row["lr"] = lr
            return row

        def save(name: str, done: int, row: Row) -> None:
            save_checkpoint(run_dir, name, model=model, model_config=config.model, epoch=done,
                            train_config=train_dict, optimizer=optimizer, scaler_state=None,
                            progress=state.progress, metrics=row)

        run_epochs(state, epochs=optim.epochs, patience=optim.patience, epoch=epoch,
                   score=lambda row: row["val_loss"], save=save, run_dir=run_dir,
                   history=MEDIRL, title=f"medirl {data.split}: {run_dir.name}",
                   on_epoch=on_epoch)
    progress_state = state.progress
    return TrainResult(run_dir, state.epochs_done, int(progress_state["best_epoch"]),
                       float(progress_state["best_val_loss"]),
                       bool(progress_state["stopped_early"]), tuple(state.history), parts,
                       "cpu, fp32 (medirl)", None, state.notes)


def _epoch(model: MSFCN8, dataset: GridDataset, files: dict[str, str],
           planner: VisitationPlanner, optimizer: torch.optim.Optimizer, *,
           config: TrainConfig, epoch: int, progress: ProgressMode) -> Row:
    settings, optim, augment_name = config.medirl, config.optim, config.data.augment
    model.train()
    order_seed = epoch_seed(optim.seed, epoch)
    torch.manual_seed(order_seed)
    sums = _Sums()
    plan_s = net_s = 0.0
    n_batches = -(-len(dataset) // optim.batch_size)
    # The symmetries of the epoch (``--augment``), one per item, from a stream of their own
    # so the shuffle and dropout stay those of a run without augmentation.
    codes = augment.draw(augment_name, len(dataset), np.random.default_rng([order_seed, 1]))
    with Progress(n_batches, desc=f"epoch {epoch + 1}/{optim.epochs}", mode=progress,
                  unit="batch") as bar:
        for idx in batch_order(len(dataset), optim.batch_size, order_seed):
            ids = [dataset.episode_ids[i] for i in idx]
            t0 = time.perf_counter()
            symmetries = codes[idx] if augment_name != "none" else None
            # (with a symmetry the network sees the turned scene and the turned label; its
            # map is turned back for the planner, which plans the episode's own problem, and
            # the plans' visitation turned like the label: the gradient is the turned one)
            x, y = dataset.batch(idx, symmetries)
            optimizer.zero_grad(set_to_none=True)
            cost = model.activate(model(x))[:, 0]
            costs = cost.detach().float().contiguous().numpy()
            if symmetries is not None:
                costs = _turned(costs, symmetries, augment.inverse)
            t1 = time.perf_counter()
            seeds = [[plan_seed(optim.seed, epoch, e, k) for k in range(settings.repetitions)]
                     for e in ids]
            visits, solved, _ = planner.visitations([files[e] for e in ids], costs, seeds,
                                                    settings.iterations, measure=False,
                                                    bias=settings.bias)
            t2 = time.perf_counter()
            own = planner.demonstrations([files[e] for e in ids])
            if symmetries is not None:
                visits = _turned(visits, symmetries, augment.transform)
                if own is not None:
                    own = _turned(own, symmetries, augment.transform)
            demo = y[:, 0].float() if own is None else torch.from_numpy(own)
            loss = surrogate_loss(cost, demo, torch.from_numpy(visits),
                                  torch.from_numpy(solved), settings.mass)
            if not torch.isfinite(loss):
                raise TrainingDivergedError(f"the loss became {float(loss)} in epoch "
                                            f"{epoch + 1}; try a lower --lr")
            loss.backward()  # type: ignore[no-untyped-call]
            optimizer.step()
            net_s += (t1 - t0) + (time.perf_counter() - t2)
            plan_s += t2 - t1
            sums.loss += float(loss.detach()) * len(idx)
            sums.add_visits(visits, demo.numpy(), solved, settings.repetitions)
            bar.update()
    return {"train_loss": sums.loss / max(sums.samples, 1), "train_mse": sums.mse(),
            "train_solved": sums.solved_share(), "plan_s": plan_s, "net_s": net_s}


def _turned(maps: Float32Array, codes: npt.NDArray[np.int64],
            how: Callable[[npt.NDArray[np.generic], int], npt.NDArray[np.generic]],
            ) -> Float32Array:
    """Each map ``maps[i]`` (``(N, H, W)``) through ``how`` (a symmetry or its inverse) with
    ``codes[i]``; a new contiguous array."""
    out = np.empty_like(maps)
    for i, code in enumerate(codes.tolist()):
        out[i] = how(maps[i], code)
    return out


def cost_maps(model: MSFCN8, dataset: GridDataset, indices: Sequence[int]) -> Float32Array:
    """The eval-mode cost maps ``(N, H, W)`` of dataset items ``indices``."""
    return predictions(model, dataset, indices)


def _validate(model: MSFCN8, dataset: GridDataset, files: dict[str, str],
              planner: VisitationPlanner, config: TrainConfig) -> Row:
    sums = _Sums()
    mus: list[float] = []
    batch = config.optim.batch_size
    for first in range(0, len(dataset), batch):
        idx = list(range(first, min(first + batch, len(dataset))))
        ids = [dataset.episode_ids[i] for i in idx]
        costs = cost_maps(model, dataset, idx)
        visits, solved, mu = planner.visitations(
            [files[e] for e in ids], costs,
            [[validation_seed(config.optim.seed, e)] for e in ids],
            config.medirl.val_iterations, measure=True, bias=config.medirl.bias)
        _, y = dataset.batch(np.asarray(idx, np.int64))
        sums.add_visits(visits, y[:, 0].numpy(), solved, 1)
        mus.extend(float(m) for m, s in zip(mu, solved, strict=True) if s > 0)
    arr = np.asarray(mus)
    return {"val_loss": float(arr.mean()) if len(arr) else math.inf,
            "val_mu_median_m": float(np.median(arr)) if len(arr) else math.nan,
            "val_mse": sums.mse(), "val_solved": sums.solved_share()}
