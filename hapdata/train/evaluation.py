"""Scores of a trained run on a part of a split: the test MSE of the closing note.

:func:`evaluate` loads a run's checkpoint (``best`` by default), reads the part's episodes
through the grid store, and computes loss, MSE, MAE and path-pixel precision/recall
(:mod:`hapdata.train.scores`) in eval mode; it writes them to
``RUN_DIR/eval-<split>-<part>.json`` and returns them. The dataset, split and encoding
default to the run's own.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import torch

from hapdata.errors import ConfigError
from hapdata.files import write_json
from hapdata.manifest import claim_folder
from hapdata.model.checkpoint import Checkpoint, load_checkpoint
from hapdata.model.encoding import GridEncoder
from hapdata.model.loading import load_weights
from hapdata.model.network import MSFCN8, build_model, set_memory_format
from hapdata.model.reference import ModelRef, resolve_model
from hapdata.model.runtime import Runtime, resolve_runtime
from hapdata.progress import Progress, ProgressMode
from hapdata.train.config import TrainConfig, load_config
from hapdata.train.data.dataset import GridDataset, batch_order, episode_files
from hapdata.train.data.store import open_store
from hapdata.train.losses import LossFn, loss_function
from hapdata.train.results import EvalResult
from hapdata.train.scores import Scores


def score_dataset(model: MSFCN8, dataset: GridDataset, runtime: Runtime, loss_fn: LossFn, *,
                  batch_size: int, threshold: float, progress: ProgressMode = "never",
                  desc: str = "eval") -> Scores:
    """Scores of ``model`` (put in eval mode) over ``dataset``, in order."""
    model.eval()
    scores = Scores(threshold)
    n = len(dataset)
    with torch.inference_mode(), Progress(-(-n // batch_size), desc=desc, mode=progress,
                                          unit="batch") as bar:
        for idx in batch_order(n, batch_size, None):
            x, y = dataset.batch(idx)
            x = x.to(runtime.device, non_blocking=True)
            y = y.to(runtime.device, non_blocking=True)
            with runtime.autocast():
                out = model(x)
            scores.add(loss_fn(out, y), model.activate(out.float()), y)
            bar.update()
    return scores


def write_eval(result: EvalResult, path: Path) -> Path:
    return write_json(path, result.to_dict(), what="the evaluation")


def _model_config(model: ModelRef, ckpt: Checkpoint,
                  dataset_dir: str | os.PathLike[str] | None, split: str | None,
                  out_dir: Path) -> TrainConfig:
    """The scoring settings for a model that is not ``out_dir``'s own run: its run's
    config (a run folder), or (shipped weights, a published model) the paper's defaults with
    the model's encoding."""
    if model.source == "run":
        return load_config(model.path)
    if dataset_dir is None or split is None:
        raise ConfigError(f"{model.spec}: scoring a model that is not a run needs the dataset "
                          f"and --split")
    record = ckpt.train_config
    encoding = str(record.get("encoding", "five"))
    optim = record.get("optim")
    loss = str((optim if isinstance(optim, dict) else record).get("loss", "mse"))
    return TrainConfig.build(dataset_dir=str(dataset_dir), split=split, run_dir=str(out_dir),
                             model=ckpt.model_config, encoding=encoding, loss=loss)


def evaluate(run_dir: str | os.PathLike[str], part: str = "test", *,
             dataset_dir: str | os.PathLike[str] | None = None, split: str | None = None,
             checkpoint: str = "best", batch_size: int | None = None, device: str = "auto",
             precision: str | None = None, cache_dir: str | os.PathLike[str] | None = None,
             progress: ProgressMode = "auto", write: bool = True,
             model_path: str | os.PathLike[str] | None = None) -> EvalResult:
    """Score a run's checkpoint on ``part`` of a split (see the module docstring);
    ``precision`` None: the run's (e.g. ``fp32`` scores a bf16-trained run at full
    precision).

    ``model_path`` scores another model instead — a run folder or one of the authors' published
    ``.h5`` files (:mod:`hapdata.model.published`) — and writes its scores into ``run_dir``
    (created if needed); a published model is scored with the paper's batch size and
    threshold, so ``dataset_dir`` and ``split`` must be given.
    """
    from hapdata.dataset import load_index, load_split

    root = Path(run_dir)
    if model_path is None:
        config = load_config(root)
        ckpt = load_checkpoint(root, checkpoint)
    else:
        ref = resolve_model(model_path, checkpoint=checkpoint, kinds=("path-prediction",),
                            what="the model to score")
        ckpt = load_weights(ref)
        config = _model_config(ref, ckpt, dataset_dir, split, root)
    data_dir = Path(dataset_dir) if dataset_dir is not None else Path(config.data.dataset_dir)
    split_name = split if split is not None else config.data.split
    parts = load_split(data_dir, split_name)
    if part not in parts:
        raise ConfigError(f"split {split_name!r} has no part {part!r} "
                          f"(parts: {', '.join(sorted(parts))})")
    ids = parts[part]
    if not ids:
        raise ConfigError(f"part {part!r} of split {split_name!r} is empty")
    rt, optim = config.runtime, config.optim
    runtime = resolve_runtime(device, precision or rt.precision, rt.channels_last)
    model = build_model(ckpt.model_config)
    model.load_state_dict(ckpt.model_state)
    model.to(runtime.device)
    set_memory_format(model, runtime.channels_last)
    index = dict(zip(*(load_index(data_dir)[c].astype(str) for c in ("episode_id", "file")),
                     strict=True))
    cache = cache_dir if cache_dir is not None else (config.data.cache_dir or None)
    with open_store(data_dir, episode_files(index, ids, data_dir), cache_dir=cache,
                    progress=progress) as store:
        dataset = GridDataset(store, ids, GridEncoder(config.encoding))
        scores = score_dataset(model, dataset, runtime, loss_function(optim.loss, model),
                               batch_size=batch_size or optim.batch_size,
                               threshold=optim.threshold, progress=progress,
                               desc=f"eval {part}")
    result = EvalResult(root, split_name, part, checkpoint, ckpt.epoch, len(ids),
                        scores.summary(), None, runtime.precision)
    if write:  # a precision other than the run's gets its own file
        own = resolve_runtime(device, rt.precision, rt.channels_last,
                              warn=False).precision  # only its name
        suffix = f"-{runtime.precision}" if runtime.precision != own else ""
        if model_path is not None:  # scores of another model: a folder of evaluations
            claim_folder(root, "eval", command="hapdata train --evaluate-only")
        result = dataclasses.replace(
            result, path=write_eval(result, root / f"eval-{split_name}-{part}{suffix}.json"))
    return result
