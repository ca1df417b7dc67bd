"""Training on several processes: data-parallel ranks on this machine, or under torchrun.

- :mod:`~hapdata.train.parallel.distributed`: the world a rank lives in (its rank, size and
  backend), the process group, and the reductions of scores and counts over the ranks;
- :mod:`~hapdata.train.parallel.launch`: ``hapdata train --nproc N``: spawning the ranks,
  relaying rank 0's epochs, and ending every rank (no orphans) when one fails or the
  command is stopped. docs/distributed-training.md.
"""
