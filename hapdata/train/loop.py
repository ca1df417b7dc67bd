"""The training-loop scaffold every objective runs in: the run folder, resume, the epochs.

An objective (the FCN's :mod:`hapdata.train.fcn`, medirl's :mod:`hapdata.train.medirl.trainer`)
supplies what one epoch does — train, validate, return its row — and this module does the
rest, the same way for both:

- **the folder** (:func:`run_folder_lock`, :func:`prepare_run_dir`): declared a training run
  of the objective's kind (:mod:`hapdata.manifest`), locked while the run writes, its
  ``config.json`` written; an existing run without ``resume`` is refused, a resumed one must
  keep every setting but :data:`~hapdata.train.config.RESUMABLE_FIELDS`;
- **resume** (:func:`start`): the checkpoint to continue from (``last``, or ``best`` when
  ``last`` is broken: :func:`hapdata.model.checkpoint.load_resume_point`), the loop's state
  (best score and epoch, epochs without improvement) and the history up to it;
- **the epochs** (:func:`run_epochs`): an epoch's row, its score, ``best`` (ties keep the
  earlier epoch), ``patience``; then the ``best`` and ``last`` checkpoints (best first, so
  that a process killed between the two leaves a whole pair), the history table and its
  plot (:mod:`hapdata.train.history`), the caller's callback.

Determinism: every epoch's randomness comes from :func:`epoch_seed` (the run's seed and the
epoch's number), so a resumed run continues exactly where an uninterrupted one would be.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hapdata.errors import CheckpointError, ConfigError
from hapdata.files import folder_lock, make_folder
from hapdata.history import Row, plot_panels
from hapdata.manifest import FolderKind, check_claim, claim_folder
from hapdata.model.checkpoint import Checkpoint, load_checkpoint, load_resume_point
from hapdata.model.record import checkpoint_paths
from hapdata.train.config import (
    PATH_FIELDS,
    RESUMABLE_FIELDS,
    TrainConfig,
    changed_fields,
    load_config,
    save_config,
)
from hapdata.train.history import RunHistory
from hapdata.train.results import EpochRecord


def epoch_seed(seed: int, epoch: int) -> int:
    """A 63-bit seed for epoch ``epoch`` (0-based) of a run seeded with ``seed``."""
    digest = hashlib.sha256(f"hapdata-train:{seed}:{epoch}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def index_files(dataset_dir: Path) -> dict[str, str]:
    """Episode id -> file (relative to ``dataset_dir``) of the dataset's index."""
    from hapdata.dataset import load_index

    table = load_index(dataset_dir)
    return dict(zip(table["episode_id"].astype(str), table["file"].astype(str), strict=True))


def holds_checkpoints(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds a checkpoint record (``last`` or ``best``)."""
    return any(checkpoint_paths(run_dir, name)[0].exists() for name in ("last", "best"))


def run_kind(config: TrainConfig) -> FolderKind:
    """The folder kind of ``config``'s run: ``medirl-run`` or ``fcn-run``."""
    return "medirl-run" if config.objective == "medirl" else "fcn-run"


def _same_place(a: Any, b: Any) -> bool:
    return a == b or bool(a and b and isinstance(a, str) and isinstance(b, str)
                          and os.path.realpath(a) == os.path.realpath(b))


def check_resume(saved: TrainConfig, asked: TrainConfig) -> TrainConfig:
    """The config to continue with: the asked one, once every field but the resumable ones
    is what the saved run had (``ConfigError`` naming the first that is not).

    The run directory is the folder being resumed (``asked.run_dir``), always: a run that
    was copied or moved continues where its files are, whatever its ``config.json`` says.
    """
    paths = {name if group is None else f"{group}.{name}" for group, name in PATH_FIELDS}
    for name, before, now in changed_fields(saved, asked):
        if name in RESUMABLE_FIELDS:
            continue
        if name in paths and _same_place(before, now):
            continue  # (the saved one is spelt from the run folder, the asked one as typed)
        raise ConfigError(f"--resume: {name} was {before!r} in the saved run, now {now!r}")
    return asked


@contextlib.contextmanager
def run_folder_lock(run_dir: str | os.PathLike[str], kind: FolderKind = "fcn-run"
                    ) -> Iterator[Path]:
    """Create the run folder if needed, declared ``kind``
    (:func:`hapdata.manifest.claim_folder`: a folder of another kind, or of files hapdata did
    not write, is refused before anything is written), and hold its lock while the block
    runs: a second process that trains, resumes or evaluates into the same folder is refused
    at once
    (:func:`hapdata.files.folder_lock`), rather than mixing its files with this one's."""
    check_claim(run_dir, kind, command="hapdata train")  # (refused before anything is made)
    folder = make_folder(run_dir, what="the run folder")
    with folder_lock(folder, doing="training"):
        claim_folder(folder, kind, command="hapdata train")
        yield folder


def prepare_run_dir(config: TrainConfig, resume: bool) -> TrainConfig:
    """Check the run directory (an existing run without ``resume``, or a resumed run's
    saved config) and write ``config.json``; call it with the folder locked
    (:func:`run_folder_lock`)."""
    run_dir = Path(config.run_dir)
    if resume:
        config = check_resume(load_config(run_dir), config)
    elif holds_checkpoints(run_dir):
        # (a config.json alone is a run that failed before its first epoch: start afresh)
        raise ConfigError(f"{run_dir}: already holds a run; pass --resume to continue it "
                          f"or choose another -o folder")
    save_config(config, run_dir)
    return config


@dataclass
class LoopState:
    """Where a run's loop stands."""

    start: int = 0
    """Epochs done before this session (those of the checkpoint resumed from)."""
    history: list[Row] = field(default_factory=list)
    """The rows up to now."""
    progress: dict[str, Any] = field(default_factory=lambda: {
        "best_val_loss": math.inf, "best_epoch": 0, "bad_epochs": 0, "stopped_early": False})
    """The loop's own state, saved in every checkpoint: the best score (``best_val_loss``:
    the selection score, a loss or a μ) and its epoch, epochs without improvement, whether
    patience stopped the run."""
    notes: tuple[str, ...] = ()
    """What the user should know (resumed from ``best`` because ``last`` was broken...)."""

    @property
    def epochs_done(self) -> int:
        return int(self.history[-1]["epoch"]) if self.history else self.start


def start(run_dir: Path, *, resume: bool, patience: int, history: RunHistory
          ) -> tuple[Checkpoint | None, LoopState]:
    """The checkpoint to continue from (None: a fresh run) and the loop's state."""
    state = LoopState()
    if not (resume and holds_checkpoints(run_dir)):
        return None, state
    ckpt, note = load_resume_point(run_dir)
    if note is None:  # (resuming from last: the best checkpoint must be whole too)
        try:
            load_checkpoint(run_dir, "best")
        except CheckpointError as exc:
            # Without its best checkpoint a run cannot be finished from here (a finished
            # one would train nothing more and never write it again): it starts over, and
            # the same seed trains the same weights (module docstring).
            state.notes = (f"{exc}; the run starts again from its first epoch (the same "
                           f"seed gives the same weights)",)
            return None, state
    state.start = ckpt.epoch
    state.progress.update(ckpt.progress)
    if state.progress.get("best_val_loss") is None:
        state.progress["best_val_loss"] = math.inf
    # --patience may change on resume: stop only if the new patience says so
    state.progress["stopped_early"] = bool(patience
                                           and state.progress["bad_epochs"] >= patience)
    table = run_dir / history.file
    if table.exists():
        state.history = [r for r in history.table.read(table) if r["epoch"] <= state.start]
    state.notes = () if note is None else (note,)
    return ckpt, state


def run_epochs(state: LoopState, *, epochs: int, patience: int,
               epoch: Callable[[int], Row], score: Callable[[Row], float],
               save: Callable[[str, int, Row], None] | None, run_dir: Path,
               history: RunHistory, title: str,
               on_epoch: Callable[[EpochRecord], None] | None = None,
               after: Callable[[int, Row], None] | None = None) -> None:
    """Run the epochs from ``state.start`` to ``epochs`` (or until ``patience`` stops them).

    ``epoch(e)`` trains and validates epoch ``e`` (0-based) and returns its row (``seconds``
    is added here); ``score(row)`` is the selection score (lower is better). ``save(name,
    epochs_done, row)`` writes checkpoint ``name`` with ``state.progress``; None on a rank
    that does not write (then nor do the history, the plot, ``after`` and ``on_epoch``).
    """
    progress = state.progress
    done = state.start
    while done < epochs and not progress["stopped_early"]:
        t0 = time.perf_counter()
        row = epoch(done)
        done += 1
        row = {"epoch": float(done), **row}
        row.setdefault("seconds", time.perf_counter() - t0)
        state.history.append(row)
        value = score(row)
        best = value < progress["best_val_loss"]
        if best:
            progress.update(best_val_loss=value, best_epoch=done, bad_epochs=0)
        else:
            progress["bad_epochs"] += 1
        if patience and progress["bad_epochs"] >= patience:
            progress["stopped_early"] = True
        if save is None:
            continue
        if best:
            save("best", done, row)
        save("last", done, row)
        history.table.write(run_dir / history.file, state.history)
        plot_panels(run_dir / history.plot_file, state.history, "epoch", history.panels,
                    title=title)
        if after is not None:
            after(done, row)
        if on_epoch is not None:
            on_epoch(EpochRecord(row, epochs, best))
