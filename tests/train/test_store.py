"""The grid store: built once, reused while the files are unchanged, exact bytes back."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from hapdata.dataset import load_index
from hapdata.errors import ConfigError, HapdataError
from hapdata.mcapio import read_episode
from hapdata.train.data.store import (
    BUILD_CHUNK,
    CACHE_SUBDIR,
    SHARDS_FORMAT,
    GridRecords,
    GridStore,
    ShardedStore,
    open_store,
    record_bytes,
    shard_manifest,
)
from tests.train.episodes import make_dataset


def files_of(folder: Path) -> dict[str, str]:
    t = load_index(folder)
    return dict(zip(t["episode_id"], t["file"], strict=True))


def test_build_reuse_and_rebuild(tmp_path: Path) -> None:
    folder = make_dataset(tmp_path / "ds", 6)
    files = files_of(folder)
    with open_store(folder, files, progress="never") as store:
        assert len(store) == 6
        data = store.data_path
        assert data.stat().st_size == 6 * record_bytes(48, 48)
        got = store.read([store.position("ep003"), store.position("ep000")])
    ep = read_episode(folder / "ep003.mcap", frames=False)
    assert np.array_equal(got[0, 0], ep.input_grid)
    assert np.array_equal(got[0, 1], ep.label_grid)
    stamp = data.stat().st_mtime_ns
    with open_store(folder, files, progress="never") as again:  # reused, not rebuilt
        assert again.data_path == data
    assert data.stat().st_mtime_ns == stamp
    st = (folder / "ep001.mcap").stat()
    os.utime(folder / "ep001.mcap", ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    with open_store(folder, files, progress="never") as changed:
        assert changed.data_path != data
    assert len(list((folder / CACHE_SUBDIR).glob("*.json"))) == 2


def test_stale_index_is_named(tmp_path: Path) -> None:
    folder = make_dataset(tmp_path / "ds", 2)
    files = {"ep000": "ep001.mcap", "ep001": "ep000.mcap"}  # swapped
    with pytest.raises(ConfigError, match="the index says"):
        open_store(folder, files, cache_dir=tmp_path / "cache", progress="never")
    assert not list((tmp_path / "cache").glob("*.grids"))  # nothing half-built left


def _all_records(store: GridRecords) -> dict[str, bytes]:
    return {e: store.read([store.position(e)]).tobytes() for e in store.episode_ids}


def test_parallel_build_writes_the_same_file(tmp_path: Path) -> None:
    folder = make_dataset(tmp_path / "ds", 2 * BUILD_CHUNK + 5)  # three chunks
    files = files_of(folder)
    with open_store(folder, files, cache_dir=tmp_path / "one", progress="never") as one, \
            open_store(folder, files, cache_dir=tmp_path / "two", progress="never",
                       workers=2) as two:
        assert isinstance(one, GridStore)
        assert isinstance(two, GridStore)
        assert one.data_path.read_bytes() == two.data_path.read_bytes()
        assert one.manifest_path.read_text() == two.manifest_path.read_text()


def test_sharded_store_round_trips_and_opens_a_selection(tmp_path: Path) -> None:
    folder = make_dataset(tmp_path / "ds", 10)
    files = files_of(folder)
    cache = tmp_path / "cache"
    with open_store(folder, files, cache_dir=cache, progress="never") as whole:
        expected = _all_records(whole)
    with open_store(folder, files, cache_dir=cache, progress="never", shards=3,
                    workers=2) as sharded:
        assert isinstance(sharded, ShardedStore)
        assert sorted(sharded.episode_ids) == sorted(files)
        assert _all_records(sharded) == expected
        top = sharded.manifest_path
    meta = json.loads(top.read_text())
    assert meta["format"] == SHARDS_FORMAT
    assert meta["shards"] == 3
    order = list(files)
    for s in range(3):  # each shard a whole store of its own: manifest, CRC, data
        with GridStore(shard_manifest(top, s)) as shard:
            assert list(shard.episode_ids) == order[s::3]
    # a rank that owns shards 0 and 2 maps those only: shard 1 may even be gone
    shard_manifest(top, 1).with_suffix(".grids").unlink()
    with open_store(folder, files, cache_dir=cache, progress="never", shards=3,
                    select=[0, 2], build=False) as mine:
        assert set(mine.episode_ids) == set(order[0::3]) | set(order[2::3])
        assert _all_records(mine) == {e: expected[e] for e in mine.episode_ids}
        with pytest.raises(ConfigError, match="no episode 'ep001'"):
            mine.position("ep001")
    # opening all of it finds the missing shard, says so and builds it again
    with pytest.raises(HapdataError, match="missing next to its manifest"):
        ShardedStore(top)
    with open_store(folder, files, cache_dir=cache, progress="never", shards=3) as again:
        assert _all_records(again) == expected


def test_shard_count_is_part_of_the_key_and_checked(tmp_path: Path) -> None:
    folder = make_dataset(tmp_path / "ds", 4)
    files = files_of(folder)
    cache = tmp_path / "cache"
    with open_store(folder, files, cache_dir=cache, progress="never") as one, \
            open_store(folder, files, cache_dir=cache, progress="never", shards=2) as two:
        assert one.manifest_path != two.manifest_path
    with pytest.raises(ConfigError, match="at most one shard per episode"):
        open_store(folder, files, cache_dir=cache, progress="never", shards=5)
    with pytest.raises(HapdataError, match="should have been built first"):
        open_store(folder, files, cache_dir=tmp_path / "empty", progress="never",
                   build=False)
