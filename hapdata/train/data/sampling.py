"""Which samples each rank of a data-parallel run trains on, step by step.

A run of ``N`` ranks (:mod:`hapdata.train.parallel.distributed`) with global batch ``B`` takes
``B / N`` samples per rank and step; the gradients are averaged over the ranks, weighted by
their share of the step's samples, so that a step follows the gradient of the mean loss of
all its samples, as one process with batch ``B`` would. Two orders (``TrainConfig.sampling``):

``global`` (the default)
    Every epoch draws the permutation of the whole training part that a single-process
    run draws (:func:`hapdata.train.data.dataset.batch_order`, seeded by the epoch), cut into
    global batches of ``B``; rank ``r`` takes positions ``r, r + N, ...`` of each global
    batch, i.e. ``perm[r::N]`` of the epoch. Each step's global batch is therefore the same
    set of samples as the single-process step's: the design behind the equivalence check
    (``docs/distributed-training.md``). Every rank may be handed any episode, so every
    rank maps the whole store (all its shards).

``shard``
    Rank ``r`` owns the store's shards ``s`` with ``s % N == r``
    (:mod:`hapdata.train.data.store`) and reads nothing else: it shuffles its own episodes each
    epoch (a stream of its own) and takes ``B / N`` of them per step. The ranks hold about
    the same number of episodes (shards differ by at most one episode); an epoch has as many
    steps as the fullest rank needs, and a rank that has run out takes part in the last
    steps with a weight of 0. Each rank reads (and keeps in its page cache) ``1 / N`` of
    the data, at the price of an order that depends on ``N`` and is no single-process
    order.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hapdata.train.data.dataset import batch_order


@dataclass(frozen=True)
class Step:
    """One optimiser step as one rank sees it."""

    indices: npt.NDArray[np.int64]
    """The rank's samples: indices into its training dataset (empty when it has none left)."""
    global_size: int
    """Samples of the step over all ranks (the global batch; the last may be smaller)."""
    draws: int
    """Random symmetries drawn for the step (:mod:`hapdata.train.data.augment`): the global
    batch's in ``global`` order, so that each sample gets the single-process draw."""
    pick: slice
    """This rank's part of those draws."""

    def loss_scale(self, world_size: int) -> float:
        """The factor of the rank's mean loss, ``n_r * N / global``, such that the average of
        the ranks' gradients (what DistributedDataParallel computes) is the gradient of the
        mean loss over the step's samples; 1 for a single process."""
        return len(self.indices) * world_size / self.global_size


def rank_seed(seed: int, rank: int) -> int:
    """Rank ``rank``'s own 63-bit seed derived from ``seed`` (rank 0 keeps ``seed``, so that a
    single process draws what it always drew)."""
    if rank == 0:
        return seed
    digest = hashlib.sha256(f"hapdata-rank:{seed}:{rank}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


def global_steps(n: int, batch_size: int, seed: int, rank: int = 0, world: int = 1
                 ) -> Iterator[Step]:
    """The ``global`` order of an epoch over ``n`` samples (see the module docstring)."""
    for batch in batch_order(n, batch_size, seed):
        m = len(batch)
        yield Step(batch[rank::world], m, m, slice(rank, None, world))


def shard_steps(counts: Sequence[int], local_batch: int, seed: int, rank: int
                ) -> Iterator[Step]:
    """The ``shard`` order of an epoch: rank ``rank`` shuffles its ``counts[rank]`` samples
    with ``seed`` (its own) and takes ``local_batch`` per step, for as many steps as the
    rank with the most samples needs (``counts``: every rank's count)."""
    order = np.random.default_rng(seed).permutation(counts[rank]).astype(np.int64)
    steps = max(-(-c // local_batch) for c in counts)
    for k in range(steps):
        start = k * local_batch
        mine = order[start:start + local_batch]
        total = sum(min(max(c - start, 0), local_batch) for c in counts)
        yield Step(mine, total, len(mine), slice(None))
