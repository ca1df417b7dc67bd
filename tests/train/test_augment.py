"""Symmetries for augmentation (hapdata.train.data.augment) and their use in training."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from hapdata.errors import ConfigError
from hapdata.grid import PAPER_GRID
from hapdata.model.checkpoint import load_checkpoint
from hapdata.train import TrainConfig, train
from hapdata.train.data import augment


@pytest.mark.parametrize("code", range(8))
def test_inverse_undoes_transform(code: int) -> None:
    g = np.arange(2 * 6 * 6, dtype=np.uint8).reshape(2, 6, 6)
    np.testing.assert_array_equal(augment.inverse(augment.transform(g, code), code), g)


def test_a_quarter_turn_turns_the_world_about_the_robot() -> None:
    """Code 1 maps the cell of a world point (x, y) onto the cell of (-y, x): a turn by
    +90° about the robot, exactly, for the paper's 200 x 200 window."""
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-4.9, 4.9, (50, 2)):
        grid = np.zeros(PAPER_GRID.shape, np.uint8)
        (r,), (c,) = PAPER_GRID.cells(np.array([[x, y]]))
        grid[r, c] = 1
        turned = augment.transform(grid, 1)
        (r2,), (c2,) = PAPER_GRID.cells(np.array([[-y, x]]))
        assert turned[r2, c2] == 1


def test_codes_and_their_group() -> None:
    rng = np.random.default_rng(1)
    assert set(augment.draw("rot90", 400, rng).tolist()) == {0, 1, 2, 3}
    assert set(augment.draw("dihedral", 800, rng).tolist()) == set(range(8))
    assert not augment.draw("none", 5, rng).any()
    with pytest.raises(ConfigError, match="--augment"):
        augment.group_size("flip")
    with pytest.raises(ConfigError, match="square"):
        augment.check_shape("rot90", 48, 56)
    augment.check_shape("none", 48, 56)


def test_apply_turns_each_sample_by_its_own_code() -> None:
    raw = np.arange(3 * 2 * 4 * 4, dtype=np.uint8).reshape(3, 2, 4, 4)
    out = augment.apply(raw, np.array([0, 1, 5]))
    for i, code in enumerate((0, 1, 5)):
        np.testing.assert_array_equal(out[i], augment.transform(raw[i], code))


def test_augmented_training_is_deterministic_and_differs(tiny_dataset: Path,
                                                          tmp_path: Path) -> None:
    def run(name: str, kind: str) -> dict[str, torch.Tensor]:
        config = TrainConfig.build(dataset_dir=str(tiny_dataset), split="tiny",
                             run_dir=str(tmp_path / name), epochs=1, batch_size=4, seed=2,
                             augment=kind, test_part="-")
        train(config, progress="never")
        return load_checkpoint(tmp_path / name, "last").model_state

    a, b, plain = run("a", "rot90"), run("b", "rot90"), run("plain", "none")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], plain[k]) for k in a)


def test_config_refuses_an_unknown_augmentation(tiny_dataset: Path) -> None:
    with pytest.raises(ConfigError, match="--augment"):
        TrainConfig.build(dataset_dir=str(tiny_dataset), split="tiny", run_dir="x",
                          augment="jitter")
