"""The training cache: the episodes' uint8 input and label grids in one memory-mapped file.

Reading an episode MCAP costs milliseconds; an epoch over 10,000 of them would spend more
time decoding than training. :func:`open_store` therefore reads each episode once
(``read_episode(frames=False)``) into ``CACHE/<key>.grids`` and memory-maps that file in
every later epoch and run. The raw uint8 grids are stored, not an encoding, so one store
serves every encoding (they are applied per batch, :mod:`hapdata.train.encoding`).

Layout: ``count`` records of ``record_bytes`` each, record ``i`` holding episode
``episode_ids[i]``'s input grid then its label grid (``rows * cols`` bytes each, row-major),
zero-padded to a multiple of 4096 bytes. ``CACHE/<key>.json`` (written last, so its presence
means the data is complete) names the format, the grid shape, the episodes with the
identity of their files, and the CRC-32 of the data file.

Integrity: opening a store reads its data file through once and checks its size and CRC-32
(~0.6 GB/s here, about a second for the 10,500 episodes of the paper's synthetic set), so a
damaged cache (flipped bytes, a truncated copy) is never trained on: :func:`open_store`
says so on stderr, deletes it and builds it again from the episodes.

The key is the SHA-256 of the episodes' identity — each episode's id, file path relative to
the dataset, size and mtime (ns) — and the grid shape: touching, replacing or adding an
episode makes a new store (delete old ones by hand; the cache is disposable).
10,500 episodes of 200 x 200 take 0.86 GB.

Memory: a batch is copied out of the map and the pages it came from are released from the
process again (``madvise(MADV_DONTNEED)``; they stay in the page cache), so the resident set
holds about one batch of the store, not the whole file.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import mmap
import os
import sys
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError, FileError
from hapdata.files import atomic_output, make_folder, write_json
from hapdata.mcapio import read_episode
from hapdata.progress import Progress, ProgressMode

STORE_FORMAT = "hapdata.gridstore"
STORE_VERSION = 2
"""2: the manifest holds the data file's CRC-32 (a version-1 store gets a new key: rebuilt)."""
PAGE_BYTES = 4096
CHECK_CHUNK_BYTES = 16 << 20
CACHE_SUBDIR = Path(".cache") / "train"
"""Default cache folder, relative to the dataset folder (hidden: the index skips it)."""


@dataclass(frozen=True)
class EpisodeFile:
    """The identity of one episode's file, as the store key sees it."""

    episode_id: str
    file: str
    """Path relative to the dataset folder (posix)."""
    size: int
    """Bytes."""
    mtime_ns: int
    """Modification time, nanoseconds."""

    def to_list(self) -> list[Any]:
        return [self.episode_id, self.file, self.size, self.mtime_ns]


def record_bytes(rows: int, cols: int) -> int:
    """Bytes of one record (input + label), padded to whole pages."""
    raw = 2 * rows * cols
    return -(-raw // PAGE_BYTES) * PAGE_BYTES


def identify(dataset_dir: Path, episodes: Mapping[str, str]) -> list[EpisodeFile]:
    """The identity of each episode file (id -> relative path), in the given order."""
    out = []
    for eid, rel in episodes.items():
        path = dataset_dir / rel
        try:
            st = path.stat()
        except OSError as exc:
            raise FileError(path, f"episode {eid!r} of the index: {exc.strerror or exc}") from exc
        out.append(EpisodeFile(eid, rel, st.st_size, st.st_mtime_ns))
    return out


def store_key(files: Sequence[EpisodeFile], rows: int, cols: int) -> str:
    """Hex digest naming the store of these files and this grid shape."""
    payload = json.dumps({"version": STORE_VERSION, "rows": rows, "cols": cols,
                          "files": [f.to_list() for f in files]}, separators=(",", ":"))
    return hashlib.sha256(payload.encode()).hexdigest()[:32]


class DamagedStoreError(FileError):
    """A grid store whose files do not check out (truncated, flipped bytes, an unreadable
    manifest); the message says how to get a good one (it is a cache: delete it)."""

    def __init__(self, path: str | Path, why: str) -> None:
        self.why = why
        super().__init__(path, f"{why}: the training cache is damaged; delete "
                               f"{Path(path).with_suffix('.*')} and it is built again")

    def __reduce__(self) -> tuple[type[FileError], tuple[Path, str]]:
        return (type(self), (self.path, self.why))


def file_crc32(stream: Any) -> int:
    """CRC-32 of a binary stream from its current position to its end."""
    crc = 0
    while chunk := stream.read(CHECK_CHUNK_BYTES):
        crc = zlib.crc32(chunk, crc)
    return crc


class GridStore:
    """A built store, memory-mapped read-only. Use as a context manager (or :meth:`close`).

    Opening checks the data file against its manifest (size and CRC-32) and raises
    :class:`DamagedStoreError` when they disagree.
    """

    def __init__(self, manifest_path: str | os.PathLike[str]) -> None:
        self.manifest_path = Path(manifest_path)
        try:
            meta = json.loads(self.manifest_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise DamagedStoreError(self.manifest_path,
                                    f"cannot read the grid store ({exc})") from exc
        if not isinstance(meta, dict) or meta.get("format") != STORE_FORMAT \
                or meta.get("version") != STORE_VERSION:
            raise DamagedStoreError(self.manifest_path,
                                    "not a grid store manifest of this hapdata version")
        try:
            self.rows = int(meta["rows"])
            self.cols = int(meta["cols"])
            self.record_bytes = int(meta["record_bytes"])
            self.episode_ids: tuple[str, ...] = tuple(str(e) for e in meta["episode_ids"])
            crc = int(meta["crc32"])
        except (KeyError, TypeError, ValueError) as exc:
            raise DamagedStoreError(self.manifest_path,
                                    f"malformed manifest ({exc!r})") from exc
        self._position = {eid: i for i, eid in enumerate(self.episode_ids)}
        self.data_path = self.manifest_path.with_suffix(".grids")
        size = len(self.episode_ids) * self.record_bytes
        try:
            with self.data_path.open("rb") as f:
                have = os.fstat(f.fileno()).st_size
                if have != size:
                    raise DamagedStoreError(self.data_path,
                                            f"{have} bytes, expected {size} "
                                            f"({len(self.episode_ids)} records)")
                if file_crc32(f) != crc:
                    raise DamagedStoreError(self.data_path, "its CRC-32 is not the one "
                                                            "recorded when it was built")
                self._map = mmap.mmap(f.fileno(), size, access=mmap.ACCESS_READ) if size \
                    else None
        except FileNotFoundError as exc:
            raise DamagedStoreError(self.data_path, "missing next to its manifest") from exc
        except OSError as exc:
            raise FileError(self.data_path, f"cannot map the grid store: {exc}") from exc

    def __len__(self) -> int:
        return len(self.episode_ids)

    def position(self, episode_id: str) -> int:
        """Record index of an episode (``ConfigError`` if the store does not hold it)."""
        try:
            return self._position[episode_id]
        except KeyError:
            raise ConfigError(f"{self.manifest_path}: no episode {episode_id!r}") from None

    def read(self, positions: Sequence[int] | npt.NDArray[np.int64],
             out: npt.NDArray[np.uint8] | None = None) -> npt.NDArray[np.uint8]:
        """Records ``positions`` as ``(B, 2, rows, cols)`` uint8 (input, label), copied."""
        if self._map is None:
            raise ConfigError(f"{self.manifest_path}: the grid store is closed or empty")
        n = self.rows * self.cols
        if out is None:
            out = np.empty((len(positions), 2, self.rows, self.cols), np.uint8)
        flat = out.reshape(len(positions), 2 * n)
        for j, pos in enumerate(positions):
            start = int(pos) * self.record_bytes
            flat[j] = np.frombuffer(self._map, np.uint8, 2 * n, start)
            self._map.madvise(mmap.MADV_DONTNEED, start, self.record_bytes)
        return out

    def close(self) -> None:
        if self._map is not None:
            self._map.close()
            self._map = None

    def __enter__(self) -> GridStore:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def _grid_shape(dataset_dir: Path, first: EpisodeFile) -> tuple[int, int]:
    ep = read_episode(dataset_dir / first.file, frames=False)
    return ep.grid.rows, ep.grid.cols


def build_store(dataset_dir: Path, files: Sequence[EpisodeFile], manifest_path: Path,
                rows: int, cols: int, *, progress: ProgressMode = "auto") -> Path:
    """Read every episode into a new store at ``manifest_path`` (atomically); return it."""
    data_path = manifest_path.with_suffix(".grids")
    rec = record_bytes(rows, cols)
    n = rows * cols
    crc = 0
    make_folder(manifest_path.parent, what="the training cache folder")
    try:
        with atomic_output(data_path, what="the grid store") as out, \
                Progress(len(files), desc="cache", mode=progress, unit="episode") as bar:
            pad = bytes(rec - 2 * n)
            for f in files:
                ep = read_episode(dataset_dir / f.file, frames=False)
                if ep.episode_id != f.episode_id:
                    raise ConfigError(f"{dataset_dir / f.file}: holds episode "
                                      f"{ep.episode_id!r}, the index says {f.episode_id!r}; "
                                      f"re-run 'hapdata index {dataset_dir}'")
                if ep.grid.shape != (rows, cols):
                    raise ConfigError(f"{dataset_dir / f.file}: grid {ep.grid.shape}, other "
                                      f"episodes of the split have {(rows, cols)}")
                for chunk in (ep.input_grid.tobytes(), ep.label_grid.tobytes(), pad):
                    out.write(chunk)
                    crc = zlib.crc32(chunk, crc)
                bar.update()
    except OSError as exc:  # the folder
        raise FileError(data_path, f"cannot write the grid store: {exc.strerror or exc}"
                        ) from exc
    meta = {"format": STORE_FORMAT, "version": STORE_VERSION, "rows": rows, "cols": cols,
            "record_bytes": rec, "episode_ids": [f.episode_id for f in files],
            "files": [f.to_list() for f in files], "crc32": crc}
    return write_json(manifest_path, meta, what="the grid store")


def open_store(dataset_dir: str | os.PathLike[str], episodes: Mapping[str, str], *,
               cache_dir: str | os.PathLike[str] | None = None,
               progress: ProgressMode = "auto") -> GridStore:
    """The store of ``episodes`` (id -> file relative to ``dataset_dir``), built if needed.

    ``cache_dir`` defaults to ``dataset_dir/.cache/train``.
    """
    root = Path(dataset_dir)
    if not episodes:
        raise ConfigError(f"{root}: no episodes to train on")
    files = identify(root, episodes)
    rows, cols = _grid_shape(root, files[0])
    cache = Path(cache_dir) if cache_dir else root / CACHE_SUBDIR
    manifest = cache / f"{store_key(files, rows, cols)}.json"
    if manifest.is_file():
        try:
            return GridStore(manifest)
        except DamagedStoreError as exc:  # a cache: say so, and build it again
            print(f"hapdata: note: {exc.path}: {exc.why}; building the training cache "
                  f"again", file=sys.stderr)
            for path in (manifest, manifest.with_suffix(".grids")):
                with contextlib.suppress(FileNotFoundError):
                    path.unlink()
    build_store(root, files, manifest, rows, cols, progress=progress)
    return GridStore(manifest)
