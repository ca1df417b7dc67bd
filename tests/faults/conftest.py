"""Fixtures of the fault corpus: a tiny dataset and a trained run (train's own fixtures)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.train.conftest import _one_thread, tiny_dataset, trained_run

__all__ = ["_one_thread", "tiny_dataset", "trained_run"]


@pytest.fixture
def trained_run_copy(trained_run: Path, tmp_path: Path) -> Path:
    """A copy of the trained run that a test may damage."""
    return Path(shutil.copytree(trained_run, tmp_path / "run"))
