"""Fixtures of the eval tests: episodes and two approaches' results, planned once."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.eval.results import plan_results, write_episodes

# the IRL tests' synthetic episodes with a split (test_validation.py trains on them)
from tests.irl.conftest import compiled, dataset  # noqa: F401 (fixtures)


@pytest.fixture(scope="session")
def planned(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[Path], list[Path]]:
    """``(episode files, results directories)``: 3 episodes, 2 approaches in set ``setA``."""
    root = tmp_path_factory.mktemp("eval")
    episodes = write_episodes(root / "episodes")
    return episodes, plan_results(episodes, root / "results")
