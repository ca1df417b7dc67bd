"""Loading a model through its reference: weights, predictors, ensembles (torch).

Given a :class:`~hapdata.model.reference.ModelRef` (what a model is, resolved without
torch), :func:`load_weights` reads a network's weights as a
:class:`~hapdata.model.checkpoint.Checkpoint` (a run's or shipped checkpoint, or one of the
authors' published Keras files), and :func:`load_predictor` gives what the planner predicts
with: one network's :class:`~hapdata.model.predictor.Predictor`, or an ensemble's mean of its
members. Social-cost weights are not networks: :func:`hapdata.model.social.load_social_model`
reads them, without torch.

``load_model(spec)`` and ``load_predictor(spec)`` also take what a user names (a path,
``pretrained:NAME``) and resolve it first.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch

from hapdata.errors import ConfigError
from hapdata.model.checkpoint import Checkpoint, load_checkpoint
from hapdata.model.network import build_model
from hapdata.model.predictor import Ensemble, Predictor
from hapdata.model.reference import ModelRef, resolve_model
from hapdata.model.runtime import resolve_runtime, set_threads


def _ref(model: ModelRef | str | os.PathLike[str], checkpoint: str) -> ModelRef:
    return model if isinstance(model, ModelRef) else resolve_model(model, checkpoint=checkpoint)


def load_weights(model: ModelRef | str | os.PathLike[str], *, checkpoint: str = "best"
                 ) -> Checkpoint:
    """One network's weights (no optimizer state): a run's (or shipped) checkpoint, or a
    published Keras network converted (:mod:`hapdata.model.published`). An ensemble or
    social-cost weights are refused with one line (they are not one network)."""
    ref = _ref(model, checkpoint)
    if ref.source == "ensemble":
        raise ConfigError(f"{ref.spec}: {ref.describe()} is several networks, not one "
                          f"(use one of its members)")
    if not ref.is_network:
        raise ConfigError(f"{ref.spec}: {ref.describe()} holds no network")
    if ref.source == "published":
        from hapdata.model.published import read_published

        net = read_published(ref.path, encoding=ref.encoding)
        state = {k: torch.from_numpy(v) for k, v in net.weights.items()}
        return Checkpoint(path=ref.path, epoch=0, model_config=net.model_config,
                          train_config={"encoding": net.encoding, "loss": net.loss},
                          model_state=state, optimizer_state=None, scaler_state=None,
                          progress={}, metrics={})
    return load_checkpoint(ref.path, ref.checkpoint)


def load_model(model: ModelRef | str | os.PathLike[str], *, checkpoint: str = "best",
               device: str = "cpu", threads: int | None = None) -> Predictor:
    """The predictor of one network (a run's ``best`` or ``last`` checkpoint, shipped
    weights, a published ``.h5``).

    ``threads`` sets torch's CPU thread count (process-wide; default: leave it). On a
    machine whose cores are busy with other work, 1 thread is much faster than 2 fighting
    for a core (BENCHMARKS.md, training and inference).

    Raises :class:`~hapdata.errors.CheckpointError` (naming the file) for a missing, corrupt
    or foreign checkpoint; nothing is unpickled.
    """
    if threads is not None:
        if threads < 1:
            raise ConfigError(f"load_model: threads must be >= 1, got {threads}")
        set_threads(threads)
    ref = _ref(model, checkpoint)
    ckpt = load_weights(ref)
    net = build_model(ckpt.model_config)
    net.load_state_dict(ckpt.model_state)
    encoding = str(ckpt.train_config.get("encoding", ref.encoding or "five"))
    runtime = resolve_runtime(device, "fp32", True)
    return Predictor(net, encoding, device=runtime.device, run_dir=Path(ref.path),
                     checkpoint=ref.checkpoint, epoch=ckpt.epoch)


def load_predictor(model: ModelRef | str | os.PathLike[str], *, checkpoint: str = "best",
                   device: str = "cpu") -> Predictor | Ensemble:
    """What the planner predicts with: :func:`load_model` of one network, or of each member
    of an ensemble and their mean (path grids with path grids, cost maps with cost maps)."""
    ref = _ref(model, checkpoint)
    if not ref.is_network:
        raise ConfigError(f"{ref.spec}: {ref.describe()} is not a network to predict with")
    if ref.source == "ensemble":
        return Ensemble([load_model(m, device=device) for m in ref.members], kind=ref.kind,
                        run_dir=ref.path)
    return load_model(ref, device=device)
