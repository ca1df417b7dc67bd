"""Finding bags, hashing sources."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from hapdata.errors import IngestError
from hapdata.ingest.hashing import sha256_source
from hapdata.ingest.sources import find_sources


def test_find_sources_files_folders_and_ros2_dirs(tmp_path: Path) -> None:
    (tmp_path / "a" / "r2").mkdir(parents=True)
    (tmp_path / "a" / "r2" / "metadata.yaml").write_text("x")
    (tmp_path / "a" / "r2" / "r2_0.mcap").write_bytes(b"")
    (tmp_path / "a" / "sc1-2017-08-11_10:36:59.bag").write_bytes(b"")
    (tmp_path / "a" / "notes.txt").write_text("x")
    (tmp_path / "a" / ".hidden.bag").write_bytes(b"")
    (tmp_path / "a" / "deep").mkdir()
    (tmp_path / "a" / "deep" / "x.db3").write_bytes(b"")
    out = tmp_path / "a" / "episodes"
    out.mkdir()
    (out / "old.mcap").write_bytes(b"")
    found = find_sources([tmp_path / "a", tmp_path / "a" / "deep" / "x.db3"], exclude=out)
    assert [(s.name, s.kind, s.stem) for s in found] == [
        ("x.db3", "rosbag2", "x"),
        ("r2", "rosbag2", "r2"),
        ("sc1-2017-08-11_10:36:59.bag", "rosbag1", "sc1-2017-08-11_10:36:59"),
    ]


def test_find_sources_errors(tmp_path: Path) -> None:
    with pytest.raises(IngestError, match="no such file"):
        find_sources([tmp_path / "missing.bag"])
    (tmp_path / "x.txt").write_text("")
    with pytest.raises(IngestError, match="not a bag"):
        find_sources([tmp_path / "x.txt"])


def test_sha256_source_file_and_folder(tmp_path: Path) -> None:
    f = tmp_path / "x.bag"
    f.write_bytes(b"abc" * 1_000_000)
    assert sha256_source(f) == hashlib.sha256(b"abc" * 1_000_000).hexdigest()
    d = tmp_path / "bag2"
    d.mkdir()
    (d / "metadata.yaml").write_bytes(b"m")
    (d / "b_0.db3").write_bytes(b"d")
    expected = hashlib.sha256(b"b_0.db3\0d" + b"metadata.yaml\0m").hexdigest()
    assert sha256_source(d) == expected
