"""Session fixtures shared by the model, train and fault tests: a tiny dataset and a run
trained on it once (registered for every test package by ``tests/conftest.py``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.train.episodes import make_dataset


@pytest.fixture(scope="session")
def one_thread() -> None:
    """Tiny grids gain nothing from a second thread, and on a shared 2-core machine two
    threads that wait for each other make every step slow; determinism is per thread count.
    (Requested by the autouse fixtures of the packages that train.)"""
    import numba
    import torch

    torch.set_num_threads(1)
    numba.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """20 episodes of 48 x 48: split ``tiny`` = 16 train / 2 val / 2 test, and split
    ``novalid`` = 18 train / 2 test (no validation part)."""
    folder = make_dataset(tmp_path_factory.mktemp("tiny"), 20)
    from hapdata.dataset import write_split
    from hapdata.dataset.split import Split

    ids = [f"ep{i:03d}" for i in range(20)]
    write_split(folder, Split("novalid", {"train": tuple(ids[:18]), "test": tuple(ids[18:])}))
    return folder


@pytest.fixture(scope="session")
def trained_run(tiny_dataset: Path, tmp_path_factory: pytest.TempPathFactory,
                one_thread: None) -> Path:
    """A run folder trained for 2 epochs on ``tiny`` (best, last, metrics, test eval)."""
    from hapdata.train import TrainConfig, train

    run = tmp_path_factory.mktemp("runs") / "run"
    # fp32 named: "auto" is bf16 on a CPU with bf16 units, and the tests read fp32 scores.
    train(TrainConfig.build(dataset_dir=str(tiny_dataset), split="tiny", run_dir=str(run),
                      epochs=2, batch_size=4, seed=1, precision="fp32"), progress="never")
    return run
