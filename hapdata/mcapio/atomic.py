"""Atomic file output: a hidden temporary file in the target's folder, fsync, rename.

The target either keeps its previous state or gets the complete new file, never a part of
it. A killed process may leave its hidden ``.NAME.tmp-XXXXXXXX`` file behind (nothing can
remove it); a Python-level failure removes it.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import struct
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from mcap.exceptions import McapError
from rosbags.serde import SerdeError

from hapdata.errors import EpisodeWriteError, FileError

WRAPPED_ERRORS = (OSError, ValueError, OverflowError, struct.error, SerdeError, McapError)
"""Failures while writing that become :class:`EpisodeWriteError` (others propagate as they are,
after the temporary file is removed)."""


def temporary_path(target: Path) -> Path:
    """A fresh hidden name next to ``target``: ``.NAME.tmp-XXXXXXXX``."""
    return target.with_name(f".{target.name}.tmp-{secrets.token_hex(4)}")


def _fsync_directory(folder: Path) -> None:
    """Make the rename durable (POSIX); a no-op where folders cannot be opened."""
    if not hasattr(os, "O_DIRECTORY"):
        return
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_output(target: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """Yield a binary file that becomes ``target`` when the block ends without an error.

    Errors in :data:`WRAPPED_ERRORS` are re-raised as :class:`EpisodeWriteError` naming
    ``target``; on any error the temporary file is removed and ``target`` is untouched.
    """
    path = Path(target)
    tmp = temporary_path(path)
    try:
        # O_EXCL: never follow or reuse an existing name; 0o666 lets the umask decide.
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0),
                     0o666)
    except OSError as exc:
        raise EpisodeWriteError(path, f"cannot create a file in {path.parent}: "
                                      f"{exc.strerror or exc}") from exc
    try:
        with os.fdopen(fd, "wb") as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        tmp.replace(path)
    except WRAPPED_ERRORS as exc:
        tmp.unlink(missing_ok=True)
        raise EpisodeWriteError(path, _reason(exc)) from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    # The file is complete and in place; some file systems refuse to fsync a folder.
    with contextlib.suppress(OSError):
        _fsync_directory(path.parent)


def write_atomic(target: str | os.PathLike[str], data: bytes, *, what: str = "",
                 error: type[FileError] = FileError) -> Path:
    """Write ``data`` to ``target`` through :func:`atomic_output`; on failure raise
    ``error(target, "cannot write[ what]: reason")``. Returns the path."""
    path = Path(target)
    try:
        with atomic_output(path) as stream:
            stream.write(data)
    except EpisodeWriteError as exc:
        raise error(path, f"cannot write{' ' + what if what else ''}: {exc.reason}") from exc
    return path


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.strerror} ({type(exc).__name__})"
    return f"{exc} ({type(exc).__name__})"
