"""The process group of a data-parallel run: which rank this process is, and the few
collectives the trainer needs (torch.distributed).

A run is ``N`` processes, the ranks, each with a replica of the model in
``DistributedDataParallel``: gloo on CPUs, NCCL on GPUs (one GPU per local rank). They come
from ``hapdata train --nproc N`` (:mod:`hapdata.train.parallel.launch`, ranks on this machine) or
from ``torchrun``, whose environment (``RANK``, ``WORLD_SIZE``, ``LOCAL_RANK``,
``LOCAL_WORLD_SIZE``, ``MASTER_ADDR``/``MASTER_PORT``) :func:`world_from_env` reads.

Scores are sums (:class:`~hapdata.train.scores.Scores`), so the ranks' sums all-reduced are
the scores of all the samples, exactly as one process would count them (up to the order of
float additions); rank 0's result is then broadcast, so that every rank takes the same
decisions (best epoch, early stop) from the very same numbers.
"""

from __future__ import annotations

import contextlib
import datetime
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import torch
import torch.distributed as dist

from hapdata.errors import ConfigError
from hapdata.train.scores import Scores

TIMEOUT = datetime.timedelta(hours=2)
"""How long a rank waits for the others in a collective. Long, because under ``torchrun``
the other ranks wait at a barrier while rank 0 builds the grid store (an hour for a million
episodes on a few cores); a rank that fails is noticed sooner by the launcher, which then
stops the others (``--nproc``: :mod:`hapdata.train.parallel.launch`; torchrun does the same)."""

_ENV = ("RANK", "WORLD_SIZE", "LOCAL_RANK", "LOCAL_WORLD_SIZE")


@dataclass(frozen=True)
class World:
    """Who this process is in the run (a single process: rank 0 of 1)."""

    rank: int = 0
    """Global rank, 0 to ``size - 1``; rank 0 alone writes the run folder."""
    size: int = 1
    """Number of ranks."""
    local_rank: int = 0
    """Rank among the ranks of this machine (its GPU index on a GPU run)."""
    local_size: int = 1
    """Ranks on this machine (they share its CPU cores)."""

    @property
    def distributed(self) -> bool:
        return self.size > 1

    @property
    def main(self) -> bool:
        """Whether this rank writes the run's files (rank 0)."""
        return self.rank == 0


SINGLE = World()


def world_from_env(environ: Mapping[str, str] | None = None) -> World | None:
    """The world ``torchrun`` describes in the environment, or None outside torchrun."""
    env = os.environ if environ is None else environ
    if "WORLD_SIZE" not in env:
        return None
    try:
        values = [int(env.get(name, default)) for name, default in
                  zip(_ENV, ("0", "1", "0", env.get("WORLD_SIZE", "1")), strict=True)]
    except ValueError:
        raise ConfigError(f"the torchrun environment is malformed: "
                          f"{ {n: env.get(n) for n in _ENV} }") from None
    world = World(*values)
    if not (0 <= world.rank < world.size and 0 <= world.local_rank < world.local_size):
        raise ConfigError(f"the torchrun environment is inconsistent: {world}")
    return world


def backend_for(device: torch.device) -> str:
    """``nccl`` for a GPU run, ``gloo`` on CPUs."""
    return "nccl" if device.type == "cuda" else "gloo"


@contextlib.contextmanager
def process_group(world: World, backend: str, init_method: str | None = None
                  ) -> Iterator[None]:
    """Join the run's process group for the block (``init_method`` None: ``env://``, as
    torchrun sets it up); a single-process world joins nothing."""
    if not world.distributed:
        yield
        return
    dist.init_process_group(backend, init_method=init_method or "env://", rank=world.rank,
                            world_size=world.size, timeout=TIMEOUT)
    try:
        yield
    finally:
        dist.destroy_process_group()


def barrier(world: World) -> None:
    """Wait until every rank is here (nothing to wait for in a single process)."""
    if world.distributed:
        dist.barrier()


_SUMS = ("samples", "cells", "loss_sum", "sq_sum", "abs_sum", "tp", "fp", "fn")
_COUNTS = frozenset(("samples", "cells", "tp", "fp", "fn"))


def reduce_scores(scores: Scores, world: World, device: torch.device) -> Scores:
    """The scores of all ranks' samples: every sum all-reduced (float64; the counts stay
    exact up to 2**53), then rank 0's result broadcast. The same object in a single
    process."""
    if not world.distributed:
        return scores
    t = torch.tensor([float(getattr(scores, name)) for name in _SUMS], dtype=torch.float64,
                     device=device)
    dist.all_reduce(t, op=dist.ReduceOp.SUM)
    dist.broadcast(t, src=0)
    values = t.cpu().tolist()
    out = Scores(scores.threshold)
    for name, value in zip(_SUMS, values, strict=True):
        setattr(out, name, round(value) if name in _COUNTS else float(value))
    return out


def gather_counts(n: int, world: World, device: torch.device) -> list[int]:
    """Every rank's ``n``, in rank order (``[n]`` in a single process)."""
    if not world.distributed:
        return [n]
    mine = torch.tensor([n], dtype=torch.int64, device=device)
    everyone = [torch.zeros_like(mine) for _ in range(world.size)]
    dist.all_gather(everyone, mine)
    return [int(t.item()) for t in everyone]
