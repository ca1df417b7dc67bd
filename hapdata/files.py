"""Files, the one way every stage writes and finds them.

- **Atomic writes.** :func:`atomic_output` / :func:`write_atomic`: a hidden temporary file in
  the target's folder (``.NAME.tmp-XXXXXXXX``, created with ``O_EXCL``), flushed and fsynced,
  then renamed onto the target and the folder fsynced. The target either keeps its previous
  state or gets the complete new file, never a part of it. A killed process may leave its
  hidden temporary file behind (nothing can remove it); a Python-level failure removes it.
- **JSON.** :func:`write_json` (and :func:`json_text`): one indent (1), UTF-8, a final
  newline; NaN and infinities become ``null``, so that every file loads with a strict JSON
  parser (JavaScript, ``jq``, serde), not only with Python's.
- **Episode files.** :func:`find_mcap_files` / :func:`walk_mcap`: the rule by which every
  command turns the files and folders it is given into MCAP files (episodes or planning
  results); see :func:`find_mcap_files`.

This module sits on the ground floor: it depends on the standard library, numpy and
:mod:`hapdata.errors` only, so any stage may use it.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
import struct
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from hapdata.errors import FileError, HapdataError

MCAP_SUFFIX = ".mcap"
"""The suffix of hapdata's episode and results files."""

JSON_INDENT = 1
"""The indent of every JSON file hapdata writes."""

WRITE_ERRORS: tuple[type[BaseException], ...] = (OSError, ValueError, OverflowError,
                                                 struct.error)
"""Failures inside an :func:`atomic_output` block that become the caller's file error naming
the target (callers add their format's own errors, e.g. the MCAP and CDR writers')."""


# --- atomic writes ---------------------------------------------------------------------------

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


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.strerror} ({type(exc).__name__})"
    return f"{exc} ({type(exc).__name__})"


@contextlib.contextmanager
def atomic_output(target: str | os.PathLike[str], *, what: str | None = None,
                  error: type[FileError] = FileError,
                  wrap: tuple[type[BaseException], ...] = WRITE_ERRORS) -> Iterator[BinaryIO]:
    """Yield a binary file that becomes ``target`` when the block ends without an error.

    An error of a type in ``wrap`` (raised by the block or by the writing itself) is re-raised
    as ``error(target, reason)``, the reason being ``"cannot write WHAT: why"`` (``"cannot
    write: why"`` for ``what=""``, just ``"why"`` for ``what=None``). hapdata's own errors
    propagate unchanged (they already name their file, which may be another one: an input
    the block was reading), and so does anything else. On any error the temporary file is
    removed and ``target`` is untouched.
    """
    path = Path(target)
    prefix = "" if what is None else f"cannot write{' ' + what if what else ''}: "
    tmp = temporary_path(path)
    try:
        # O_EXCL: never follow or reuse an existing name; 0o666 lets the umask decide.
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0),
                     0o666)
    except OSError as exc:
        raise error(path, f"{prefix}cannot create a file in {path.parent}: "
                          f"{exc.strerror or exc}") from exc
    try:
        with os.fdopen(fd, "wb") as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        tmp.replace(path)
    except HapdataError:
        tmp.unlink(missing_ok=True)
        raise
    except wrap as exc:
        tmp.unlink(missing_ok=True)
        raise error(path, prefix + _reason(exc)) from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    # The file is complete and in place; some file systems refuse to fsync a folder.
    with contextlib.suppress(OSError):
        _fsync_directory(path.parent)


def write_atomic(target: str | os.PathLike[str], data: bytes, *, what: str = "",
                 error: type[FileError] = FileError) -> Path:
    """Write ``data`` to ``target`` atomically; on failure raise ``error(target, "cannot
    write[ WHAT]: reason")``. Returns the path."""
    path = Path(target)
    with atomic_output(path, what=what, error=error) as stream:
        stream.write(data)
    return path


def write_text(target: str | os.PathLike[str], text: str, *, what: str = "",
               error: type[FileError] = FileError) -> Path:
    """:func:`write_atomic` of ``text`` in UTF-8."""
    return write_atomic(target, text.encode("utf-8"), what=what, error=error)


# --- JSON ----------------------------------------------------------------------------------

def plain(value: Any) -> Any:
    """``value`` as plain JSON data: NaN and infinities as None, paths as strings, tuples as
    lists, numpy scalars and arrays as Python numbers and lists, keys as strings."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return plain(value.item())
    return value


def json_text(value: Any, *, sort_keys: bool = False) -> str:
    """The text :func:`write_json` writes: see the module docstring."""
    return json.dumps(plain(value), indent=JSON_INDENT, sort_keys=sort_keys,
                      ensure_ascii=False, allow_nan=False) + "\n"


def write_json(target: str | os.PathLike[str], value: Any, *, what: str = "",
               error: type[FileError] = FileError, sort_keys: bool = False) -> Path:
    """Write ``value`` as JSON (:func:`json_text`), atomically; return the path.

    A value JSON cannot hold (an object that is not a dict, list, string, number, bool or
    None once :func:`plain`) is a bug of the caller: the ``TypeError`` propagates.
    """
    return write_text(target, json_text(value, sort_keys=sort_keys), what=what, error=error)


# --- finding episode files -----------------------------------------------------------------

def is_hidden(name: str) -> bool:
    """Whether a file or folder name is hidden (starts with '.'): temporary files of
    :func:`atomic_output`, caches (``.cache/``), version control (``.git/``)."""
    return name.startswith(".")


def walk_mcap(folder: str | os.PathLike[str], *,
              claim: Callable[[Path], bool] | None = None) -> list[Path]:
    """The MCAP files under ``folder`` by the rule of :func:`find_mcap_files`, sorted.

    ``claim``: a sub-folder for which it returns True is listed itself, in its sorted place,
    instead of being searched (inspect's training-run directories).
    """
    root = Path(folder)
    found: list[Path] = []
    for here, dirs, files in os.walk(root):
        at = Path(here)
        keep = []
        for d in dirs:
            if is_hidden(d):
                continue
            # os.walk lists a symbolic link to a folder among the folders and does not
            # descend into it (followlinks=False): no cycles, no dataset counted twice.
            if claim is not None and claim(at / d):
                found.append(at / d)
            else:
                keep.append(d)
        dirs[:] = keep
        found += [at / f for f in files if f.endswith(MCAP_SUFFIX) and not is_hidden(f)]
    return sorted(found)


def find_mcap_files(paths: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """The MCAP files (episodes, or planning results) that ``paths`` name. The one rule:

    - A **file** given is taken as it is, whatever its name: naming it is asking for it.
    - A **folder** given is searched **recursively** for files whose name ends in ``.mcap``
      (case-sensitive). Below it, **hidden** names (starting with '.') are skipped, files
      and folders alike, with everything inside them: atomic writes' temporary files
      (``.NAME.mcap.tmp-XXXXXXXX``), caches, ``.git``. The given folder itself may be hidden
      or inside a hidden one. Symbolic links to files are taken; symbolic links to folders
      below it are not followed (a folder given as a link is searched).
    - The order is the order of ``paths``, a folder's files sorted by path; a file reached
      twice (named, and found in a folder; or through two folders) is kept once, first.
    - A path that does not exist is a :class:`~hapdata.errors.FileError` ("no such file or
      folder"); a folder without MCAP files adds nothing.
    """
    out: list[Path] = []
    seen: set[Path] = set()
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            found = walk_mcap(p)
        elif p.exists():
            found = [p]
        else:
            raise FileError(p, "no such file or folder")
        for f in found:
            key = f.resolve()
            if key not in seen:
                seen.add(key)
                out.append(f)
    return out
