"""Fixtures of the model tests: the shared tiny dataset and run (``tests/runs.py``), one
thread."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _one_thread(one_thread: None) -> None:
    """Every model test runs torch and numba on one thread (``tests.runs.one_thread``)."""
