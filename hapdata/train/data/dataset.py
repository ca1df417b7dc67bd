"""What a run learns from: the parts of a split, and a torch Dataset over the grid store.

:func:`resolve_parts` (:mod:`hapdata.dataset.parts`, torch-free, shared with the IRL
learners) picks the learning, validation and test parts of a split.

:class:`GridDataset` serves ``(input, label)`` float32 pairs of a part from the store,
encoded on the fly; :meth:`GridDataset.batch` fetches and encodes a whole batch at once
(what the training loop uses: no DataLoader workers, whose processes would only compete
for the two cores with the convolutions).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import torch
from torch.utils.data import Dataset

from hapdata.dataset.parts import (
    NO_PART,
    TEST_NAMES,
    TRAIN_NAMES,
    VAL_NAMES,
    Parts,
    carve_validation,
    resolve_parts,
)
from hapdata.errors import ConfigError
from hapdata.model.encoding import GridEncoder
from hapdata.train.data import augment
from hapdata.train.data.store import GridRecords

__all__ = [  # the part names and resolution moved to hapdata.dataset.parts; still here too
    "NO_PART",
    "TEST_NAMES",
    "TRAIN_NAMES",
    "VAL_NAMES",
    "GridDataset",
    "Indices",
    "Parts",
    "batch_order",
    "carve_validation",
    "episode_files",
    "resolve_parts",
]

Indices = Sequence[int] | npt.NDArray[np.integer[Any]]
"""Item indices: a sequence or an integer array."""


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

    def __init__(self, store: GridRecords, episode_ids: Sequence[str],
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
        ``symmetries`` turns each item's grids first (:func:`hapdata.train.data.augment.apply`)."""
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
