"""Shipped weights by name (hapdata.train.pretrained)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.errors import ConfigError
from hapdata.train.checkpoint import load_checkpoint
from hapdata.train.pretrained import is_pretrained, pretrained_names, resolve_model_path


def test_an_unknown_name_lists_the_shipped_ones() -> None:
    with pytest.raises(ConfigError, match=r"pretrained:nope: no such pretrained model "
                                          r"\(shipped: "):
        resolve_model_path("pretrained:nope")
    with pytest.raises(ConfigError, match="no such pretrained model"):
        load_checkpoint("pretrained:nope")


def test_paths_pass_through(tmp_path: Path) -> None:
    assert resolve_model_path(tmp_path) == tmp_path
    assert not is_pretrained(tmp_path)
    assert is_pretrained("pretrained:x")


def test_names_are_folders_with_a_checkpoint() -> None:
    for name in pretrained_names():
        assert (resolve_model_path(f"pretrained:{name}") / "best.json").is_file()
