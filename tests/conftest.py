"""Shared fixtures: the real data in ../shared/data (skipped cleanly when absent)."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest_plugins = ["tests.runs"]
"""The tiny dataset and trained run of the model, train and fault tests (``tests/runs.py``)."""

SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
SLOW_TIMEOUT_FACTOR = 3
"""Tests marked ``slow`` may take this many times pyproject's ``timeout``."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Give the tests marked ``slow`` a longer timeout (when pytest-timeout is there)."""
    timeout = config.getini("timeout") if config.pluginmanager.hasplugin("timeout") else None
    if not timeout:
        return
    for item in items:
        if item.get_closest_marker("slow") and not item.get_closest_marker("timeout"):
            item.add_marker(pytest.mark.timeout(SLOW_TIMEOUT_FACTOR * float(timeout)))


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` next to the checkout; skips the test when it is not there."""
    if not SHARED_DATA.is_dir():
        pytest.skip("../shared/data is absent (a fresh clone has no shared data)")
    return SHARED_DATA
