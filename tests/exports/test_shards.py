"""hapdata.exports.shards: parquet files of bounded size, blocks never split."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from hapdata.exports.shards import ShardWriter


def _block(start: int, n: int) -> pa.Table:
    return pa.table({"i": pa.array(range(start, start + n), pa.int64()),
                     "pad": pa.array([b"x" * 100] * n, pa.binary())})


def test_files_are_bounded_and_blocks_stay_whole(tmp_path: Path) -> None:
    block = _block(0, 10)
    w = ShardWriter(tmp_path, block.schema, lambda i: f"f{i}.parquet",
                    max_bytes=int(block.nbytes * 2.5))
    assert [w.write(_block(10 * k, 10)) for k in range(5)] == [0, 0, 1, 1, 2]
    files = w.close()
    assert [f.path.name for f in files] == ["f0.parquet", "f1.parquet", "f2.parquet"]
    assert [f.rows for f in files] == [20, 20, 10]
    read = [pq.read_table(f.path) for f in files]
    assert [t.column("i").to_pylist() for t in read] == [list(range(0, 20)),
                                                          list(range(20, 40)),
                                                          list(range(40, 50))]
    assert [pq.ParquetFile(f.path).metadata.num_row_groups for f in files] == [2, 2, 1]


def test_a_row_bound_and_an_oversized_block(tmp_path: Path) -> None:
    w = ShardWriter(tmp_path, None, lambda i: f"sub/f{i}.parquet", max_bytes=10, max_rows=3)
    assert [w.write(_block(0, 5)), w.write(_block(5, 1))] == [0, 1]
    files = w.close()
    assert [f.rows for f in files] == [5, 1]
    assert files[0].path == tmp_path / "sub" / "f0.parquet"


def test_columns_are_written_in_the_schema_order(tmp_path: Path) -> None:
    schema = pa.schema([("b", pa.int64()), ("a", pa.string())])
    w = ShardWriter(tmp_path, schema, lambda i: "f.parquet", max_bytes=1 << 20)
    w.write(pa.table({"a": ["x"], "b": [1]}))
    (f,) = w.close()
    assert pq.read_table(f.path).column_names == ["b", "a"]
