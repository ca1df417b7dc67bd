"""The training loop of the ``medirl`` objective: :func:`train_medirl`.

Maximum-entropy deep IRL through RRT* (after Mier, Pérez-Higueras, Caballero, Merino, IROS
2018; docs/medirl.md). The network (MSFCN8 with the ``cost`` head) maps an input grid to
a cost map ``c > 0`` over the 200 x 200 cells. Each step, for every sample of the batch, a
:class:`VisitationPlanner` plans ``K`` RRT* paths on the current cost map and rasterises
them as the labels are drawn; ``v_plan`` is their mean, ``v_demo`` the label. (Or, with
``--visitations exact``, ``v_plan`` is the expected visitation of the maximum-entropy path
distribution itself and ``v_demo`` the demonstration's length in each cell, both in metres:
the planner's :meth:`VisitationPlanner.demonstrations`.) The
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
folder is a ``hapdata train`` run (``config.json``, ``best``/``last`` checkpoints, exact
resume, the folder lock) with ``history.csv`` / ``history.png`` (:mod:`.history`) in place of
``metrics.csv`` / ``loss.png``; ``hapdata.train.load_model`` loads it, and its
``predict`` returns the cost map.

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
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt
import torch

from hapdata.errors import ConfigError, TrainingDivergedError
from hapdata.progress import Progress, ProgressMode
from hapdata.train import augment
from hapdata.train.checkpoint import load_resume_point, save_checkpoint
from hapdata.train.config import TrainConfig, config_record, load_config
from hapdata.train.cpu import configure_process
from hapdata.train.data import GridDataset, Parts, batch_order, episode_files, resolve_parts
from hapdata.train.encoding import GridEncoder, encoding_channels
from hapdata.train.medirl.config import Mass
from hapdata.train.medirl.history import (
    HISTORY_FILE,
    PLOT_FILE,
    Row,
    plot_history,
    read_history,
    write_history,
)
from hapdata.train.medirl.init import initial_cost_weights
from hapdata.train.model import MSFCN8, build_model, set_memory_format
from hapdata.train.planned_validation import predictions
from hapdata.train.runtime import resolve_runtime, set_threads
from hapdata.train.store import open_store
from hapdata.train.trainer import (
    EpochRecord,
    TrainResult,
    _holds_checkpoints,
    _index_files,
    epoch_seed,
    prepare_run_dir,
    run_folder_lock,
)

Float32Array = npt.NDArray[np.float32]


class VisitationPlanner(Protocol):
    """Plans on cost maps and returns the visitations (``hapdata.irl.medirl`` has one)."""

    def visitations(self, files: Sequence[str], costs: Float32Array,
                    seeds: Sequence[Sequence[int]], iterations: int, *, measure: bool,
                    bias: float = 0.0,
                    ) -> tuple[Float32Array, npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        """For each episode file ``files[i]`` and its cost map ``costs[i]`` (per metre, ``(H,
        W)``), one RRT* plan per seed of ``seeds[i]`` with ``iterations`` iterations (a share
        ``bias`` of the samples drawn from the map's cheap cells): the mean
        rasterised visitation of the solved plans ``(N, H, W)`` (0 where none was solved),
        the number solved ``(N,)`` and, with ``measure``, their mean μ to the demonstration
        ``(N,)`` (NaN otherwise)."""
        ...

    def demonstrations(self, files: Sequence[str]) -> Float32Array | None:
        """The demonstrations' own visitations ``(N, H, W)`` in the unit of
        :meth:`visitations`' learning ones, in the episodes' frame; None: the labels are (a
        planner that rasterises its plans as the labels are drawn)."""
        ...


def plan_seed(seed: int, epoch: int, episode_id: str, repetition: int) -> int:
    """Seed of learning plan ``repetition`` on ``episode_id`` in epoch ``epoch`` (0-based)."""
    return _seed(seed, "plan", epoch, episode_id, repetition)


def validation_seed(seed: int, episode_id: str) -> int:
    """Seed of the validation plan on ``episode_id`` (the same every epoch)."""
    return _seed(seed, "validate", episode_id)


def make_optimizer(model: torch.nn.Module, config: TrainConfig) -> torch.optim.Optimizer:
    """Adam at ``config.lr``, or AdamW with ``config.medirl.weight_decay`` when it is set."""
    decay = config.medirl.weight_decay
    if decay > 0:
        return torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=decay)
    return torch.optim.Adam(model.parameters(), lr=config.lr)


def epoch_lr(config: TrainConfig, epoch: int) -> float:
    """The learning rate of epoch ``epoch`` (0-based): a half cosine from ``config.lr`` at the
    first epoch to ``config.lr · config.medirl.lr_final`` at the last."""
    final = config.medirl.lr_final
    if final == 1.0 or config.epochs < 2:
        return config.lr
    t = epoch / (config.epochs - 1)
    return config.lr * (final + (1.0 - final) * 0.5 * (1.0 + math.cos(math.pi * t)))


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
    runtime = resolve_runtime(config.device, config.precision, config.channels_last)
    if runtime.device.type != "cpu" or runtime.precision != "fp32":
        # (the cost map goes to the planner every step; a GPU run would pay the copies for
        # a network that is not the bottleneck: kept to the tested path)
        raise ConfigError("--objective medirl trains on the CPU in fp32 (--device cpu "
                          "--precision fp32)")
    if config.nproc > 1:
        raise ConfigError("--objective medirl trains in one process (its planning workers are "
                          "the parallel part): --nproc 1")
    channels = encoding_channels(config.encoding)
    if config.model.in_channels != channels:
        raise ConfigError(f"--encoding {config.encoding} has {channels} channel(s), the model "
                          f"takes {config.model.in_channels}")
    if config.threads:
        set_threads(config.threads)
    configure_process(runtime.device)

    from hapdata.dataset import load_split

    dataset_dir = Path(config.dataset_dir)
    parts = resolve_parts(load_split(dataset_dir, config.split), train_part=config.train_part,
                          val_part=config.val_part, test_part="-",
                          val_fraction=config.val_fraction)
    files = episode_files(_index_files(dataset_dir), parts.all_ids(), dataset_dir)
    fresh = not (resume and _holds_checkpoints(Path(config.run_dir)))
    # (checked before the run folder is made: a bad --init-from leaves nothing behind)
    initial = (initial_cost_weights(config.init_from, config.model)
               if config.init_from and fresh else None)
    if resume:
        load_config(config.run_dir)
    with run_folder_lock(config.run_dir):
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
    resume_from, note = (load_resume_point(run_dir) if resume and _holds_checkpoints(run_dir)
                         else (None, None))
    torch.manual_seed(config.seed)
    model = build_model(config.model)
    if initial is not None and resume_from is None:
        model.load_state_dict(initial)
    start, history = 0, []
    state: dict[str, Any] = {"best_val_loss": math.inf, "best_epoch": 0, "bad_epochs": 0,
                             "stopped_early": False}
    optimizer_state = None
    if resume_from is not None:
        model.load_state_dict(resume_from.model_state)
        optimizer_state = resume_from.optimizer_state
        start = resume_from.epoch
        state.update(resume_from.progress)
        if state.get("best_val_loss") is None:
            state["best_val_loss"] = math.inf
        state["stopped_early"] = bool(config.patience
                                      and state["bad_epochs"] >= config.patience)
        if (run_dir / HISTORY_FILE).exists():
            history = [r for r in read_history(run_dir / HISTORY_FILE) if r["epoch"] <= start]
    set_memory_format(model, config.channels_last)
    optimizer = make_optimizer(model, config)
    if optimizer_state is not None:
        optimizer.load_state_dict(optimizer_state)
    train_dict = config_record(config)
    with open_store(Path(config.dataset_dir), files, cache_dir=config.cache_dir or None,
                    progress=progress) as store:
        encoder = GridEncoder(config.encoding)
        augment.check_shape(config.augment, store.rows, store.cols)
        train_set = GridDataset(store, parts.train, encoder)
        val_set = GridDataset(store, parts.val, encoder)
        epoch = start
        while epoch < config.epochs and not state["stopped_early"]:
            t0 = time.perf_counter()
            lr = epoch_lr(config, epoch)
            for group in optimizer.param_groups:
                group["lr"] = lr
            row = _epoch(model, train_set, paths, planner, optimizer, config=config,
                         epoch=epoch, progress=progress)
            row.update(_validate(model, val_set, paths, planner, config))
            epoch += 1
            row.update(epoch=float(epoch), lr=lr, seconds=time.perf_counter() - t0)
            history.append(row)
            best = row["val_loss"] < state["best_val_loss"]
            if best:
                state.update(best_val_loss=row["val_loss"], best_epoch=epoch, bad_epochs=0)
            else:
                state["bad_epochs"] += 1
            if config.patience and state["bad_epochs"] >= config.patience:
                state["stopped_early"] = True
            common: dict[str, Any] = {
                "model": model, "model_config": config.model, "epoch": epoch,
                "train_config": train_dict, "optimizer": optimizer, "scaler_state": None,
                "progress": state, "metrics": row}
            if best:
                save_checkpoint(run_dir, "best", **common)
            save_checkpoint(run_dir, "last", **common)
            write_history(run_dir / HISTORY_FILE, history)
            plot_history(run_dir / PLOT_FILE, history, f"medirl {config.split}: {run_dir.name}")
            if on_epoch is not None:
                on_epoch(EpochRecord(row, config.epochs, best))
    return TrainResult(run_dir, int(history[-1]["epoch"]) if history else start,
                       int(state["best_epoch"]), float(state["best_val_loss"]),
                       bool(state["stopped_early"]), tuple(history), parts,
                       "cpu, fp32 (medirl)", None, () if note is None else (note,))


def _epoch(model: MSFCN8, dataset: GridDataset, files: dict[str, str],
           planner: VisitationPlanner, optimizer: torch.optim.Optimizer, *,
           config: TrainConfig, epoch: int, progress: ProgressMode) -> Row:
    settings = config.medirl
    model.train()
    order_seed = epoch_seed(config.seed, epoch)
    torch.manual_seed(order_seed)
    sums = _Sums()
    plan_s = net_s = 0.0
    n_batches = -(-len(dataset) // config.batch_size)
    # The symmetries of the epoch (``--augment``), one per item, from a stream of their own
    # so the shuffle and dropout stay those of a run without augmentation.
    codes = augment.draw(config.augment, len(dataset),
                         np.random.default_rng([order_seed, 1]))
    with Progress(n_batches, desc=f"epoch {epoch + 1}/{config.epochs}", mode=progress,
                  unit="batch") as bar:
        for idx in batch_order(len(dataset), config.batch_size, order_seed):
            ids = [dataset.episode_ids[i] for i in idx]
            t0 = time.perf_counter()
            symmetries = codes[idx] if config.augment != "none" else None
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
            seeds = [[plan_seed(config.seed, epoch, e, k) for k in range(settings.repetitions)]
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
    for start in range(0, len(dataset), config.batch_size):
        idx = list(range(start, min(start + config.batch_size, len(dataset))))
        ids = [dataset.episode_ids[i] for i in idx]
        costs = cost_maps(model, dataset, idx)
        visits, solved, mu = planner.visitations(
            [files[e] for e in ids], costs, [[validation_seed(config.seed, e)] for e in ids],
            config.medirl.val_iterations, measure=True, bias=config.medirl.bias)
        _, y = dataset.batch(np.asarray(idx, np.int64))
        sums.add_visits(visits, y[:, 0].numpy(), solved, 1)
        mus.extend(float(m) for m, s in zip(mu, solved, strict=True) if s > 0)
    arr = np.asarray(mus)
    return {"val_loss": float(arr.mean()) if len(arr) else math.inf,
            "val_mu_median_m": float(np.median(arr)) if len(arr) else math.nan,
            "val_mse": sums.mse(), "val_solved": sums.solved_share()}
