"""The training cache: the episodes' uint8 input and label grids in one fixed-record file.

Reading an episode MCAP costs milliseconds; an epoch over 10,000 of them would spend more
time decoding than training. :func:`open_store` therefore reads each episode once
(``read_episode(frames=False)``) into ``CACHE/<key>.grids`` and memory-maps that file in
every later epoch and run. The raw uint8 grids are stored, not an encoding, so one store
serves every encoding (they are applied per batch, :mod:`hapdata.model.encoding`).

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

Memory: a batch is read with ``preadv`` straight into its array; the store's pages stay in
the page cache, never in the process, so the resident set holds one batch of the store, not
the whole file, however large it is. (A memory map did the same only on average: a page
fault maps the cached pages around it too, neighbour records' pages that stayed mapped until
those records were read: peak RSS 1.6 GB against 0.5 GB over a 100,000-record benchmark,
BENCHMARKS.md; ``preadv`` is also faster here, 28 against 50 µs a record.)

Building in parallel: the episodes are read (MCAP decoding, the cost of a build) by the
executor's local pool (``workers``, :func:`hapdata.executor.iter_batch`), in chunks of
``BUILD_CHUNK`` episodes; the workers run the MCAP reader alone (importing torch would cost
each of them seconds); this process receives the episodes in order, checks them and writes
their records, so the file and its CRC are the same whatever the number of workers.

Shards (``shards=S > 1``, for datasets that do not sit comfortably in one file or that
several training processes read): ``CACHE/<key>.json`` is then a top manifest (format
``hapdata.gridstore-shards``) naming ``S`` shard stores ``CACHE/<key>.<s>.json`` +
``.grids``, each a complete store of the layout above with its own manifest and CRC-32.
Episode ``i`` of the store's order goes to shard ``i % S``, so every shard holds an even
cut of every part of the split. :class:`ShardedStore` opens all shards or a selection
(``select``: a training rank maps, and checks, only the shards it reads); it reads records
by store position like :class:`GridStore`. One shard (the default) is the single-file store
of before, with the same key: existing caches stay valid.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import sys
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO, Literal, Protocol, overload

import numpy as np
import numpy.typing as npt

from hapdata.episode import Episode
from hapdata.errors import ConfigError, FileError
from hapdata.executor import Failed, iter_batch
from hapdata.files import atomic_output, make_folder, write_json
from hapdata.mcapio import read_episode
from hapdata.progress import ProgressMode

STORE_FORMAT = "hapdata.gridstore"
STORE_VERSION = 2
"""2: the manifest holds the data file's CRC-32 (a version-1 store gets a new key: rebuilt)."""
PAGE_BYTES = 4096
CHECK_CHUNK_BYTES = 16 << 20
CACHE_SUBDIR = Path(".cache") / "train"
"""Default cache folder, relative to the dataset folder (hidden: the index skips it)."""
SHARDS_FORMAT = "hapdata.gridstore-shards"
SHARDS_VERSION = 1
BUILD_CHUNK = 32
"""Episodes a build worker reads per task: ~2.6 MB of records at 200 x 200, enough to
amortise the pool's per-task cost, few enough that a small store builds in one process."""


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


def store_key(files: Sequence[EpisodeFile], rows: int, cols: int, shards: int = 1) -> str:
    """Hex digest naming the store of these files, this grid shape and shard count (one
    shard: the key of a single-file store, as before shards existed)."""
    record: dict[str, Any] = {"version": STORE_VERSION, "rows": rows, "cols": cols,
                              "files": [f.to_list() for f in files]}
    if shards > 1:
        record["shards"] = shards
    payload = json.dumps(record, separators=(",", ":"))
    return hashlib.sha256(payload.encode()).hexdigest()[:32]


def shard_manifest(manifest_path: Path, shard: int) -> Path:
    """The manifest of shard ``shard`` of the sharded store ``manifest_path``."""
    return manifest_path.with_name(f"{manifest_path.stem}.{shard:04d}.json")


def shard_of(position: int, shards: int) -> int:
    """The shard that holds record ``position`` of a store of ``shards`` shards."""
    return position % shards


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
    """A built store, open read-only. Use as a context manager (or :meth:`close`).

    Opening checks the data file against its manifest (size and CRC-32; ``check=False``:
    the size only, for a store checked a moment ago by another process) and raises
    :class:`DamagedStoreError` when they disagree.
    """

    def __init__(self, manifest_path: str | os.PathLike[str], *, check: bool = True) -> None:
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
                if check and file_crc32(f) != crc:
                    raise DamagedStoreError(self.data_path, "its CRC-32 is not the one "
                                                            "recorded when it was built")
            self._fd: int | None = os.open(self.data_path, os.O_RDONLY) if size else None
        except FileNotFoundError as exc:
            raise DamagedStoreError(self.data_path, "missing next to its manifest") from exc
        except OSError as exc:
            raise FileError(self.data_path, f"cannot open the grid store: {exc}") from exc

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
        if self._fd is None:
            raise ConfigError(f"{self.manifest_path}: the grid store is closed or empty")
        if out is None:
            out = np.empty((len(positions), 2, self.rows, self.cols), np.uint8)
        flat = out.reshape(len(positions), 2 * self.rows * self.cols)
        for j, pos in enumerate(positions):
            self.copy_record(int(pos), flat[j])
        return out

    def copy_record(self, position: int, dst: npt.NDArray[np.uint8]) -> None:
        """Copy record ``position`` into the flat ``dst`` (input then label)."""
        if self._fd is None:
            raise ConfigError(f"{self.manifest_path}: the grid store is closed or empty")
        if not 0 <= position < len(self.episode_ids):
            raise ConfigError(f"{self.manifest_path}: no record {position} (it holds "
                              f"{len(self.episode_ids)})")
        n = 2 * self.rows * self.cols
        view = memoryview(dst.data)[:n]
        start = position * self.record_bytes
        try:
            while view:  # (a regular file reads whole; loop all the same)
                got = os.preadv(self._fd, [view], start)
                if got <= 0:
                    raise FileError(self.data_path, f"record {position} ends early: the "
                                                    f"store was truncated while open")
                view, start = view[got:], start + got
        except OSError as exc:
            raise FileError(self.data_path, f"cannot read the grid store: {exc}") from exc

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> GridStore:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


class GridRecords(Protocol):
    """What a training dataset reads: a :class:`GridStore` or a :class:`ShardedStore`."""

    rows: int
    cols: int
    episode_ids: tuple[str, ...]

    def __len__(self) -> int: ...

    def position(self, episode_id: str) -> int: ...

    def read(self, positions: Sequence[int] | npt.NDArray[np.int64],
             out: npt.NDArray[np.uint8] | None = None) -> npt.NDArray[np.uint8]: ...

    def close(self) -> None: ...


class ShardedStore:
    """A sharded store (see the module docstring), open read-only: all its shards,
    or only ``select``. Positions (:meth:`position`, :meth:`read`) number the episodes of
    the opened shards, in shard order. Use as a context manager (or :meth:`close`).

    Opening checks each opened shard's size and CRC-32 (:class:`GridStore`; ``check``) and
    raises
    :class:`DamagedStoreError` when one disagrees with its manifest.
    """

    def __init__(self, manifest_path: str | os.PathLike[str],
                 select: Sequence[int] | None = None, *, check: bool = True) -> None:
        self.manifest_path = Path(manifest_path)
        try:
            meta = json.loads(self.manifest_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise DamagedStoreError(self.manifest_path,
                                    f"cannot read the grid store ({exc})") from exc
        if not isinstance(meta, dict) or meta.get("format") != SHARDS_FORMAT \
                or meta.get("version") != SHARDS_VERSION:
            raise DamagedStoreError(self.manifest_path,
                                    "not a sharded grid store manifest of this hapdata version")
        try:
            self.shard_count = int(meta["shards"])
            self.rows = int(meta["rows"])
            self.cols = int(meta["cols"])
        except (KeyError, TypeError, ValueError) as exc:
            raise DamagedStoreError(self.manifest_path,
                                    f"malformed manifest ({exc!r})") from exc
        chosen = tuple(range(self.shard_count)) if select is None else tuple(select)
        bad = [s for s in chosen if not 0 <= s < self.shard_count]
        if bad or len(set(chosen)) != len(chosen):
            raise ConfigError(f"{self.manifest_path}: shards {list(chosen)} are not distinct "
                              f"shards of its {self.shard_count}")
        self.selected = chosen
        self.shards: list[GridStore] = []
        try:
            for shard in chosen:
                self.shards.append(GridStore(shard_manifest(self.manifest_path, shard),
                                             check=check))
        except BaseException:
            self.close()
            raise
        self.episode_ids = tuple(e for st in self.shards for e in st.episode_ids)
        self._position = {eid: i for i, eid in enumerate(self.episode_ids)}
        # position -> (opened shard, record in it)
        self._shard = np.concatenate([np.full(len(st), k, np.int64)
                                      for k, st in enumerate(self.shards)] or
                                     [np.zeros(0, np.int64)])
        self._record = np.concatenate([np.arange(len(st), dtype=np.int64)
                                       for st in self.shards] or [np.zeros(0, np.int64)])

    def __len__(self) -> int:
        return len(self.episode_ids)

    def position(self, episode_id: str) -> int:
        """Position of an episode among the opened shards (``ConfigError`` if none holds
        it)."""
        try:
            return self._position[episode_id]
        except KeyError:
            raise ConfigError(f"{self.manifest_path}: no episode {episode_id!r} in shards "
                              f"{list(self.selected)}") from None

    def read(self, positions: Sequence[int] | npt.NDArray[np.int64],
             out: npt.NDArray[np.uint8] | None = None) -> npt.NDArray[np.uint8]:
        """Records ``positions`` as ``(B, 2, rows, cols)`` uint8 (input, label), copied."""
        if out is None:
            out = np.empty((len(positions), 2, self.rows, self.cols), np.uint8)
        flat = out.reshape(len(positions), 2 * self.rows * self.cols)
        for j, pos in enumerate(positions):
            self.shards[self._shard[pos]].copy_record(int(self._record[pos]), flat[j])
        return out

    def close(self) -> None:
        for st in self.shards:
            st.close()

    def __enter__(self) -> ShardedStore:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def _grid_shape(dataset_dir: Path, first: EpisodeFile) -> tuple[int, int]:
    ep = read_episode(dataset_dir / first.file, frames=False)
    return ep.grid.rows, ep.grid.cols


def episode_record(episode: Episode, path: str | Path, episode_id: str, rows: int,
                   cols: int) -> bytes:
    """The record bytes (input grid, label grid) of ``episode``, read from ``path``,
    checked against the index's ``episode_id`` and the store's grid shape."""
    if episode.episode_id != episode_id:
        raise ConfigError(f"{path}: holds episode {episode.episode_id!r}, the index says "
                          f"{episode_id!r}; re-run 'hapdata index {Path(path).parent}'")
    if episode.grid.shape != (rows, cols):
        raise ConfigError(f"{path}: grid {episode.grid.shape}, other episodes of the split "
                          f"have {(rows, cols)}")
    return episode.input_grid.tobytes() + episode.label_grid.tobytes()


def _raise_failed(failed: Failed[str]) -> None:
    """Raise a build worker's failure again, as the file error the worker raised where it
    can, else as a file error of the episode."""
    if failed.path is not None and failed.message.startswith(f"{failed.path}: "):
        raise FileError(failed.path, failed.message[len(failed.path) + 2:])
    raise FileError(failed.item, f"{failed.message} ({failed.error_type})")


class _ShardWriter:
    """One data file being written: its stream, running CRC-32 and episodes."""

    def __init__(self, stream: BinaryIO) -> None:
        self.stream = stream
        self.crc = 0
        self.files: list[EpisodeFile] = []

    def write(self, chunk: bytes) -> None:
        self.stream.write(chunk)
        self.crc = zlib.crc32(chunk, self.crc)


def _store_record(files: Sequence[EpisodeFile], rows: int, cols: int, crc: int
                  ) -> dict[str, Any]:
    return {"format": STORE_FORMAT, "version": STORE_VERSION, "rows": rows, "cols": cols,
            "record_bytes": record_bytes(rows, cols),
            "episode_ids": [f.episode_id for f in files],
            "files": [f.to_list() for f in files], "crc32": crc}


def build_store(dataset_dir: Path, files: Sequence[EpisodeFile], manifest_path: Path,
                rows: int, cols: int, *, progress: ProgressMode = "auto", shards: int = 1,
                workers: int = 1) -> Path:
    """Read every episode into a new store at ``manifest_path`` (atomically; ``shards`` > 1:
    a sharded store), the episodes decoded by ``workers`` processes; return the manifest."""
    if shards < 1:
        raise ConfigError(f"shards: expected an integer ≥ 1, got {shards}")
    if shards > max(1, len(files)):
        raise ConfigError(f"{manifest_path.parent}: {shards} shards for {len(files)} "
                          f"episode(s); use at most one shard per episode")
    manifests = [manifest_path] if shards == 1 else [shard_manifest(manifest_path, s)
                                                     for s in range(shards)]
    pad = bytes(record_bytes(rows, cols) - 2 * rows * cols)
    make_folder(manifest_path.parent, what="the training cache folder")
    paths = [str(dataset_dir / f.file) for f in files]
    workers = max(1, min(workers, -(-len(paths) // BUILD_CHUNK)))  # no pool for one chunk
    # The workers run mcapio's reader alone: they import neither torch nor this package.
    read = functools.partial(read_episode, frames=False)
    try:
        with contextlib.ExitStack() as stack:
            writers = [_ShardWriter(stack.enter_context(
                atomic_output(m.with_suffix(".grids"), what="the grid store")))
                for m in manifests]
            outcomes = stack.enter_context(contextlib.closing(iter_batch(
                read, paths, workers=workers, chunksize=BUILD_CHUNK, desc="cache",
                progress=progress)))
            for i, outcome in enumerate(outcomes):
                if isinstance(outcome, Failed):
                    _raise_failed(outcome)
                    continue  # (not reached)
                writer = writers[shard_of(i, shards)]
                writer.write(episode_record(outcome.value, paths[i], files[i].episode_id,
                                            rows, cols))
                writer.write(pad)
                writer.files.append(files[i])
    except OSError as exc:  # the folder
        raise FileError(manifest_path.with_suffix(".grids"),
                        f"cannot write the grid store: {exc.strerror or exc}") from exc
    for m, w in zip(manifests, writers, strict=True):
        write_json(m, _store_record(w.files, rows, cols, w.crc), what="the grid store")
    if shards == 1:
        return manifest_path
    top = {"format": SHARDS_FORMAT, "version": SHARDS_VERSION, "rows": rows, "cols": cols,
           "shards": shards, "episodes": len(files),
           "manifests": [m.name for m in manifests]}
    return write_json(manifest_path, top, what="the grid store")  # last: the store is whole


def _store_files(manifest: Path) -> list[Path]:
    """Every file of the store ``manifest`` (top manifest, shard manifests, data)."""
    return [manifest, manifest.with_suffix(".grids"),
            *manifest.parent.glob(f"{manifest.stem}.[0-9][0-9][0-9][0-9].*")]


def _open(manifest: Path, shards: int, select: Sequence[int] | None, check: bool
          ) -> GridStore | ShardedStore:
    if shards == 1:
        if select is not None and tuple(select) != (0,):
            raise ConfigError(f"{manifest}: a single-file store has only shard 0")
        return GridStore(manifest, check=check)
    return ShardedStore(manifest, select, check=check)


@overload
def open_store(dataset_dir: str | os.PathLike[str], episodes: Mapping[str, str], *,
               cache_dir: str | os.PathLike[str] | None = None,
               progress: ProgressMode = "auto", shards: Literal[1] = 1,
               select: Sequence[int] | None = None, workers: int = 1,
               build: bool = True, check: bool = True) -> GridStore: ...


@overload
def open_store(dataset_dir: str | os.PathLike[str], episodes: Mapping[str, str], *,
               cache_dir: str | os.PathLike[str] | None = None,
               progress: ProgressMode = "auto", shards: int = 1,
               select: Sequence[int] | None = None, workers: int = 1,
               build: bool = True, check: bool = True) -> GridStore | ShardedStore: ...


def open_store(dataset_dir: str | os.PathLike[str], episodes: Mapping[str, str], *,
               cache_dir: str | os.PathLike[str] | None = None,
               progress: ProgressMode = "auto", shards: int = 1,
               select: Sequence[int] | None = None, workers: int = 1,
               build: bool = True, check: bool = True) -> GridStore | ShardedStore:
    """The store of ``episodes`` (id -> file relative to ``dataset_dir``), built if needed
    (by ``workers`` processes) unless ``build`` is false (then a missing or damaged store is
    a :class:`DamagedStoreError`: a training rank opens what its launcher built and
    checked, with ``check=False``: sizes only, no second CRC pass).

    ``cache_dir`` defaults to ``dataset_dir/.cache/train``. ``shards`` > 1 makes (or finds)
    a sharded store, of which ``select`` (default: all) are opened.
    """
    root = Path(dataset_dir)
    if not episodes:
        raise ConfigError(f"{root}: no episodes to train on")
    files = identify(root, episodes)
    rows, cols = _grid_shape(root, files[0])
    cache = Path(cache_dir) if cache_dir else root / CACHE_SUBDIR
    manifest = cache / f"{store_key(files, rows, cols, shards)}.json"
    if manifest.is_file():
        try:
            return _open(manifest, shards, select, check)
        except DamagedStoreError as exc:  # a cache: say so, and build it again
            if not build:
                raise
            print(f"hapdata: note: {exc.path}: {exc.why}; building the training cache "
                  f"again", file=sys.stderr)
            for path in _store_files(manifest):
                with contextlib.suppress(FileNotFoundError):
                    path.unlink()
    elif not build:
        raise DamagedStoreError(manifest, "missing (it should have been built first)")
    build_store(root, files, manifest, rows, cols, progress=progress, shards=shards,
                workers=workers)
    return _open(manifest, shards, select, check)
