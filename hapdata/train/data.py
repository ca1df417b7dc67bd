"""What a run learns from: the parts of a split, and a torch Dataset over the grid store.

:func:`resolve_parts` picks the learning, validation and test parts of a split
(``hapdata.dataset.load_split``). Part names: ``train`` or ``learning`` to learn from,
``val`` or ``validation`` to validate on, ``test`` to test on, unless named explicitly. When
the split has no validation part (the paper's real-data sets: 250 learning / 50 test), a
deterministic share of the learning part is carved out (:func:`carve_validation`): the
episodes whose SHA-256 of the id sorts first, ``ceil(fraction * n)`` of them (at least one,
and at least one left to learn from). The carve depends only on the ids, not on their order
or the seed, so every run of a split validates on the same episodes.

:class:`GridDataset` serves ``(input, label)`` float32 pairs of a part from the store,
encoded on the fly; :meth:`GridDataset.batch` fetches and encodes a whole batch at once
(what the training loop uses: no DataLoader workers, whose processes would only compete
for the two cores with the convolutions).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import torch
from torch.utils.data import Dataset

from hapdata.errors import ConfigError
from hapdata.train import augment
from hapdata.train.encoding import GridEncoder
from hapdata.train.store import GridStore

TRAIN_NAMES = ("train", "learning")
VAL_NAMES = ("val", "validation")
TEST_NAMES = ("test",)
Indices = Sequence[int] | npt.NDArray[np.integer[Any]]
"""Item indices: a sequence or an integer array."""
NO_PART = "-"
"""Part name meaning "none" (``--test-split-part -``)."""


@dataclass(frozen=True)
class Parts:
    """The episode ids a run learns from, validates on and tests on."""

    train: tuple[str, ...]
    val: tuple[str, ...]
    test: tuple[str, ...]
    train_part: str
    """Name of the split part learned from."""
    val_part: str
    """Name of the validation part, or ``"<train_part>[carved]"`` when carved from it."""
    test_part: str
    """Name of the test part, '' when none."""

    def all_ids(self) -> list[str]:
        """Every episode the run touches, each once, in a stable order."""
        return sorted(set(self.train) | set(self.val) | set(self.test))


def _id_rank(episode_id: str) -> str:
    return hashlib.sha256(episode_id.encode()).hexdigest()


def carve_validation(ids: Sequence[str], fraction: float
                     ) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(learning, validation)``: the ids whose SHA-256 sorts first go to validation."""
    if len(ids) < 2:
        raise ConfigError(f"cannot carve a validation share out of {len(ids)} episode(s); "
                          f"the split needs a validation part or more learning episodes")
    k = min(max(1, math.ceil(fraction * len(ids))), len(ids) - 1)
    ranked = sorted(set(ids), key=lambda e: (_id_rank(e), e))
    val = set(ranked[:k])
    return tuple(sorted(set(ids) - val)), tuple(sorted(val))


def _pick(parts: Mapping[str, Sequence[str]], asked: str, names: tuple[str, ...],
          option: str) -> str:
    if asked:
        if asked not in parts:
            raise ConfigError(f"{option} {asked!r}: the split has parts "
                              f"{', '.join(sorted(parts))}")
        return asked
    return next((n for n in names if n in parts), "")


def resolve_parts(parts: Mapping[str, Sequence[str]], *, train_part: str = "",
                  val_part: str = "", test_part: str = "", val_fraction: float = 0.1) -> Parts:
    """The learning/validation/test ids of a split's parts (see the module docstring)."""
    train_name = _pick(parts, train_part, TRAIN_NAMES, "--train-part")
    if not train_name:
        raise ConfigError(f"the split has no learning part ({' or '.join(TRAIN_NAMES)}; "
                          f"it has {', '.join(sorted(parts)) or 'none'}): pass --train-part")
    test_name = ("" if test_part == NO_PART
                 else _pick(parts, test_part, TEST_NAMES, "--test-split-part"))
    val_name = "" if val_part == NO_PART else _pick(parts, val_part, VAL_NAMES, "--val-part")
    train = tuple(parts[train_name])
    if val_name:
        val = tuple(parts[val_name])
    else:
        train, val = carve_validation(train, val_fraction)
        val_name = f"{train_name}[carved]"
    test = tuple(parts[test_name]) if test_name else ()
    if not train or not val:
        raise ConfigError(f"the split's {train_name!r} or {val_name!r} part is empty")
    return Parts(train, val, test, train_name, val_name, test_name)


def episode_files(index: Mapping[str, str], ids: Sequence[str], dataset_dir: Path
                  ) -> dict[str, str]:
    """Episode id -> file (relative to the dataset) for ``ids``, from the index."""
    missing = [e for e in ids if e not in index]
    if missing:
        raise ConfigError(f"{dataset_dir}: the split names {len(missing)} episode(s) the "
                          f"index does not have, e.g. {missing[0]!r}; re-run "
                          f"'hapdata index {dataset_dir}'")
    return {e: index[e] for e in ids}


class GridDataset(Dataset[tuple[torch.Tensor, torch.Tensor]]):
    """``(input (C, H, W), label (1, H, W))`` float32 of the given episodes of a store."""

    def __init__(self, store: GridStore, episode_ids: Sequence[str],
                 encoder: GridEncoder) -> None:
        self.store = store
        self.episode_ids = tuple(episode_ids)
        self.positions = np.array([store.position(e) for e in self.episode_ids], np.int64)
        self.encoder = encoder
        if len(self.positions):
            encoder.check(store.read(self.positions[:1])[0, 0])

    def __len__(self) -> int:
        return len(self.episode_ids)

    def __getitem__(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
        x, y = self.batch([i])
        return x[0], y[0]

    def raw(self, indices: Indices) -> npt.NDArray[np.uint8]:
        """The uint8 ``(B, 2, H, W)`` records (input, label) of dataset items ``indices``."""
        return self.store.read(self.positions[np.asarray(indices, np.int64)])

    def batch(self, indices: Indices, symmetries: npt.NDArray[np.int64] | None = None,
              ) -> tuple[torch.Tensor, torch.Tensor]:
        """Items ``indices`` as ``(B, C, H, W)`` channels-last inputs, ``(B, 1, H, W)`` labels;
        ``symmetries`` turns each item's grids first (:func:`hapdata.train.augment.apply`)."""
        raw = self.raw(indices)
        if symmetries is not None:
            raw = augment.apply(raw, symmetries)
        grids = torch.from_numpy(raw)
        return self.encoder.inputs(grids[:, 0]), self.encoder.labels(grids[:, 1])


def batch_order(n: int, batch_size: int, seed: int | None
                ) -> Iterator[npt.NDArray[np.int64]]:
    """Index batches over ``range(n)``: shuffled with ``seed`` (numpy PCG64), or in order
    when ``seed`` is None. The last batch may be smaller."""
    order = np.arange(n) if seed is None else np.random.default_rng(seed).permutation(n)
    order = order.astype(np.int64)
    for start in range(0, n, batch_size):
        yield order[start:start + batch_size]
