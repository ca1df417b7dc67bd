"""The data order of a distributed run: each global step is the single-process step's
samples (global order), the shard order covers each rank's samples once, and the loss
weights make the ranks' average the mean over the step."""

from __future__ import annotations

import numpy as np
import pytest

from hapdata.train.data.dataset import batch_order
from hapdata.train.data.sampling import global_steps, rank_seed, shard_steps


@pytest.mark.parametrize(("n", "batch", "world"), [(24, 8, 2), (25, 8, 2), (30, 6, 3),
                                                   (5, 4, 4), (17, 4, 1)])
def test_global_steps_split_the_single_process_batches(n: int, batch: int,
                                                       world: int) -> None:
    single = list(batch_order(n, batch, 11))
    ranks = [list(global_steps(n, batch, 11, r, world)) for r in range(world)]
    assert all(len(steps) == len(single) for steps in ranks)  # same number of steps
    for k, expected in enumerate(single):
        parts = [ranks[r][k] for r in range(world)]
        assert all(p.global_size == len(expected) for p in parts)
        got = np.concatenate([p.indices for p in parts])
        assert sorted(got.tolist()) == sorted(expected.tolist())  # the same set
        for r, p in enumerate(parts):  # rank r: positions r, r + N, ... of the batch
            assert p.indices.tolist() == expected[r::world].tolist()
            draws = np.arange(p.draws)
            assert draws[p.pick].tolist() == list(range(r, len(expected), world))
        # the ranks' weights average to one: the mean over the step's samples
        assert sum(p.loss_scale(world) for p in parts) / world == pytest.approx(1.0)
    # over the epoch, rank r has perm[r::N] of each batch, and every sample once
    epoch = np.concatenate([s.indices for steps in ranks for s in steps])
    assert sorted(epoch.tolist()) == list(range(n))


def test_one_rank_is_the_single_process_order() -> None:
    for step, batch in zip(global_steps(23, 5, 3), batch_order(23, 5, 3), strict=True):
        assert np.array_equal(step.indices, batch)
        assert step.loss_scale(1) == 1.0


def test_shard_steps_cover_each_rank_once_and_weigh_by_share() -> None:
    counts = [7, 5, 6]
    ranks = [list(shard_steps(counts, 2, rank_seed(9, r), r)) for r in range(3)]
    assert {len(steps) for steps in ranks} == {4}  # the fullest rank's ceil(7 / 2)
    for r, steps in enumerate(ranks):
        mine = np.concatenate([s.indices for s in steps])
        assert sorted(mine.tolist()) == list(range(counts[r]))
    for k in range(4):
        parts = [ranks[r][k] for r in range(3)]
        assert {p.global_size for p in parts} == {sum(len(p.indices) for p in parts)}
        assert sum(p.loss_scale(3) for p in parts) / 3 == pytest.approx(1.0)
    assert len(ranks[1][3].indices) == 0  # rank 1 ran out: it joins with weight 0
    assert ranks[1][3].loss_scale(3) == 0.0
    # the ranks' streams are their own, and rank 0 keeps the seed
    assert rank_seed(9, 0) == 9
    assert len({rank_seed(9, r) for r in range(4)}) == 4
