"""Parquet files of bounded size, written block by block.

Both exports stream: a block (a few dataset rows, or one LeRobot episode) is written as one
parquet row group as soon as it is ready, and a new file starts when the next block would
take the current one past its bounds. A block is never split between files, so a LeRobot
episode lies in one file, as LeRobot requires. Memory holds one block at a time.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.fs as pafs
import pyarrow.parquet as pq

from hapdata.errors import ConfigError, FileError

PARQUET_COMPRESSION = "snappy"
"""What ``datasets`` and LeRobot write: fast, and PNG bytes do not compress further."""

MIB = 1024 * 1024

IMAGE_TYPE = pa.struct([("bytes", pa.binary()), ("path", pa.string())])
"""How ``datasets`` stores an ``Image`` feature in Arrow and parquet (PNG bytes, no path)."""


def hf_schema_metadata(features: dict[str, Any]) -> dict[bytes, bytes]:
    """The parquet schema metadata by which ``datasets`` knows a file's features (as
    ``Features.to_dict`` writes them): without it, image columns read back as plain
    structs."""
    return {b"huggingface": json.dumps({"info": {"features": features}}).encode()}


@dataclass(frozen=True)
class ShardFile:
    """One parquet file written."""

    path: Path
    rows: int
    bytes: int
    """The Arrow size of its rows (what the bound applies to), bytes."""


class ShardWriter:
    """Writes blocks of rows into ``folder/name(i)``, ``i`` = 0, 1, ...; see the module doc.

    ``max_bytes`` bounds a file's rows by their Arrow size (``Table.nbytes``; parquet files
    are about as large for image bytes, smaller for numbers); ``max_rows``, if given, by
    their count. A single block larger than the bound gets a file of its own. ``schema``
    None: the first block's.
    """

    def __init__(self, folder: Path, schema: pa.Schema | None, name: Callable[[int], str], *,
                 max_bytes: int, max_rows: int | None = None) -> None:
        if max_bytes < 1 or (max_rows is not None and max_rows < 1):
            raise ConfigError(f"shard bounds must be positive: {max_bytes} bytes, "
                              f"{max_rows} rows")
        self.folder, self.schema, self.name = folder, schema, name
        self.max_bytes, self.max_rows = max_bytes, max_rows
        self.files: list[ShardFile] = []
        self._writer: pq.ParquetWriter | None = None
        self._path: Path | None = None
        self._rows = 0
        self._bytes = 0

    def _fits(self, rows: int, nbytes: int) -> bool:
        if self._writer is None or self._rows == 0:
            return True
        if self._bytes + nbytes > self.max_bytes:
            return False
        return self.max_rows is None or self._rows + rows <= self.max_rows

    def place(self, rows: int, nbytes: int) -> int:
        """The index of the file a block of ``rows`` rows and ``nbytes`` bytes goes to
        (finishing the current file if the block does not fit); :meth:`append` it next."""
        if not self._fits(rows, nbytes):
            self._finish()
        return len(self.files)

    def append(self, block: pa.Table) -> int:
        """Write ``block`` as one row group to the file :meth:`place` chose (or the current
        one); return that file's index."""
        if self.schema is None:
            self.schema = block.schema
        if block.schema != self.schema:
            block = block.select(self.schema.names).cast(self.schema)
        if self._writer is None:
            self._path = self.folder / self.name(len(self.files))
            try:
                self._path.parent.mkdir(parents=True, exist_ok=True)
                # The local file system named and the path absolute: a path with a colon
                # (".ds:1.tmp-...") is never taken for a URI (a relative one still is).
                self._writer = pq.ParquetWriter(str(self._path.resolve()), self.schema,
                                                compression=PARQUET_COMPRESSION,
                                                filesystem=pafs.LocalFileSystem())
            except OSError as exc:
                raise FileError(self._path, f"cannot write: {exc}") from exc
        try:
            self._writer.write_table(block, row_group_size=max(block.num_rows, 1))
        except OSError as exc:
            raise FileError(self._path or self.folder, f"cannot write: {exc}") from exc
        self._rows += block.num_rows
        self._bytes += block.nbytes
        return len(self.files)

    def write(self, block: pa.Table) -> int:
        """:meth:`place` and :meth:`append` ``block``; return the index of its file."""
        self.place(block.num_rows, block.nbytes)
        return self.append(block)

    def _finish(self) -> None:
        if self._writer is None or self._path is None:
            return
        try:
            self._writer.close()
        except OSError as exc:
            raise FileError(self._path, f"cannot write: {exc}") from exc
        self.files.append(ShardFile(self._path, self._rows, self._bytes))
        self._writer, self._path, self._rows, self._bytes = None, None, 0, 0

    def close(self) -> list[ShardFile]:
        """Finish the last file; return every file written, in order."""
        self._finish()
        return list(self.files)
