"""Split parts, the carved validation share, and the Dataset's encoded batches."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from hapdata.dataset import load_index
from hapdata.dataset.parts import carve_validation, resolve_parts
from hapdata.errors import ConfigError
from hapdata.model.encoding import GridEncoder
from hapdata.raster import encode, encode_label
from hapdata.train.data.dataset import GridDataset
from hapdata.train.data.store import open_store


def test_carve_is_deterministic_and_order_free() -> None:
    ids = [f"sc{i}-bag" for i in range(250)]
    learn, val = carve_validation(ids, 0.1)
    assert len(val) == 25
    assert len(learn) == 225
    assert set(learn) | set(val) == set(ids)
    assert not set(learn) & set(val)
    assert carve_validation(list(reversed(ids)), 0.1) == (learn, val)
    assert len(carve_validation(ids[:3], 0.01)[1]) == 1
    with pytest.raises(ConfigError):
        carve_validation(ids[:1], 0.1)


def test_resolve_parts_names() -> None:
    parts = {"learning": ["a", "b", "c"], "validation": ["d"], "test": ["e"]}
    p = resolve_parts(parts)
    assert (p.train, p.val, p.test) == (("a", "b", "c"), ("d",), ("e",))
    carved = resolve_parts({"train": ["a", "b", "c", "d"], "test": ["e"]})
    assert carved.val_part == "train[carved]"
    assert len(carved.val) == 1
    assert resolve_parts(parts, test_part="-").test == ()
    with pytest.raises(ConfigError, match="--val-part 'x'"):
        resolve_parts(parts, val_part="x")
    with pytest.raises(ConfigError, match="no learning part"):
        resolve_parts({"test": ["e"]})


@pytest.mark.parametrize("name", ["five", "six", "multi", "multi_dist"])
def test_batches_match_raster_encoder(tiny_dataset: Path, name: str) -> None:
    table = load_index(tiny_dataset)
    files = dict(zip(table["episode_id"], table["file"], strict=True))
    with open_store(tiny_dataset, files, progress="never") as store:
        ds = GridDataset(store, ["ep001", "ep004", "ep007"], GridEncoder(name))
        x, y = ds.batch([2, 0])
        raw = ds.raw([2, 0])
        assert x.dtype == torch.float32
        assert x.is_contiguous(memory_format=torch.channels_last)
        assert np.array_equal(x.numpy(), encode(raw[:, 0], name))
        assert np.array_equal(y.numpy(), encode_label(raw[:, 1]))
        x1, y1 = ds[1]
        assert x1.shape == (x.shape[1], 48, 48)
        assert y1.shape == (1, 48, 48)
        assert ds.encoder.pixelwise == (name != "multi_dist")
