"""Files, the one way every stage writes and finds them.

- **Atomic writes.** :func:`atomic_output` / :func:`write_atomic`: a hidden temporary file in
  the target's folder (``.NAME.tmp-PID-XXXXXXXX``, created with ``O_EXCL``), flushed and
  fsynced, then renamed onto the target and the folder fsynced. The target either keeps its
  previous state or gets the complete new file, never a part of it. A Python-level failure
  removes the temporary file; a killed process leaves it behind, and the next command that
  opens the folder for output (:func:`make_folder`) removes it (:func:`stale_temporaries`).
- **Outputs.** :func:`make_folder` (an output folder) and :func:`check_output_file` (an
  output file) are the one check of an output path every command makes before it writes:
  a folder where a file is expected and the reverse, a missing parent folder, an output
  that is one of the command's inputs, an existing file of another kind without
  ``--overwrite`` are refused with one line naming the path.
- **Inputs.** :func:`require_regular_file`: only regular files are read (a FIFO or a device
  named like an episode or a bag would block or never end).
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
import re
import secrets
import shutil
import stat
import struct
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from hapdata import shutdown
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

_IN_FLIGHT: set[Path] = set()
"""The temporary paths this process handed out and has not released: what a forced end
removes (:func:`remove_temporaries_in_flight`)."""


def temporary_path(target: Path) -> Path:
    """A fresh hidden name next to ``target``: ``.NAME.tmp-PID-XXXXXXXX`` (the writer's
    process id, so that :func:`stale_temporaries` can tell a live writer's file from a
    killed one's). Until :func:`release_temporary`, a forced end of the process (a second
    SIGTERM, or one that no check point took: :mod:`hapdata.shutdown`) removes what is
    there, file or folder."""
    path = target.with_name(f".{target.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}")
    _IN_FLIGHT.add(path)
    return path


def release_temporary(path: Path) -> None:
    """``path`` (of :func:`temporary_path`) is renamed onto its target or removed: a forced
    end has nothing to remove there."""
    _IN_FLIGHT.discard(path)


def remove_temporaries_in_flight() -> None:
    """Remove every temporary file and folder this process has not released (a forced end;
    runs in the watchdog thread while the main thread is anywhere). A temporary already
    renamed onto its target no longer exists under its name and is left alone."""
    for path in _IN_FLIGHT.copy():  # (a copy is one C call: safe while another thread adds)
        try:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink()
        except OSError:
            pass


shutdown.on_forced_exit(remove_temporaries_in_flight)


_TEMPORARY_NAME = re.compile(r"^\..+\.tmp-(?:(\d+)-)?[0-9a-f]{8}$")

STARTED_NS = time.time_ns()
"""About when the running command started (when hapdata's ground floor was imported)."""


def process_alive(pid: int) -> bool:
    """Whether a process ``pid`` runs on this machine (a temporary file's writer)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, under another user
        return True
    return True


def stale_temporaries(folder: str | os.PathLike[str], *, folders: bool = False
                      ) -> list[Path]:
    """The temporary files of :func:`atomic_output` in ``folder`` (not below it) that no
    writer will finish: last modified before the running command started, by a process
    that no longer runs (a name without a process id, from an older hapdata: by age alone).
    ``folders``: the temporary folders instead (an export's staging folder), by the same
    rule.

    A temporary file of a writer that is still running, in this process or another one on
    this machine, is never listed. (Several machines writing one shared folder at once
    cannot see each other's processes: run them into different folders.)
    """
    out = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return []
    wanted = stat.S_ISDIR if folders else stat.S_ISREG
    for entry in entries:
        match = _TEMPORARY_NAME.match(entry.name)
        if match is None:
            continue
        try:
            info = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        if not wanted(info.st_mode) or info.st_mtime_ns >= STARTED_NS:
            continue
        if match.group(1) is not None and process_alive(int(match.group(1))):
            continue
        out.append(Path(entry.path))
    return sorted(out)


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Delete :func:`stale_temporaries` of ``folder``; return those removed."""
    removed = []
    for path in stale_temporaries(folder):
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
            removed.append(path)
    return removed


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
    finally:
        release_temporary(tmp)
    # The file is complete and in place; some file systems refuse to fsync a folder.
    with contextlib.suppress(OSError):
        _fsync_directory(path.parent)


def write_problem(folder: str | os.PathLike[str], nbytes: int = 1 << 16) -> str | None:
    """Why a file of ``nbytes`` cannot be written in ``folder`` now ("No space left on
    device", "File too large" under a file size limit, a read-only file system...), found by
    writing one (a hidden temporary file, removed at once); None when it can. For a writer
    that failed without saying why (a library's background thread)."""
    probe = temporary_path(Path(folder) / "write-probe")
    try:
        try:
            fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except OSError as exc:
            return exc.strerror or str(exc)
        try:
            with os.fdopen(fd, "wb") as stream:
                stream.write(b"\0" * nbytes)
                stream.flush()
                os.fsync(stream.fileno())
        except OSError as exc:
            return exc.strerror or str(exc)
        return None
    finally:
        probe.unlink(missing_ok=True)
        release_temporary(probe)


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


# --- output and input paths -----------------------------------------------------------------

def make_folder(folder: str | os.PathLike[str], *, what: str = "the output folder",
                error: type[FileError] = FileError) -> Path:
    """Create the output folder ``folder`` (and its parents) if missing, and remove the
    stale temporary files of killed writers from it (:func:`stale_temporaries`).

    A path that exists and is not a folder, or a folder that cannot be made, is an
    ``error(folder, reason)`` on one line.
    """
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise error(path, f"exists and is not a folder; choose another path for {what}")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise error(path, f"cannot create {what}: {exc.strerror or exc}") from exc
    remove_stale_temporaries(path)
    return path


LOCK_FILE = ".hapdata.lock"
"""The lock file of a folder that one process at a time may write (:func:`folder_lock`)."""


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike[str], *, doing: str = "writing",
                error: type[FileError] = FileError) -> Iterator[Path]:
    """Hold ``folder``'s lock while the block runs; refuse at once if another process holds
    it: ``error(folder, "is in use: another hapdata process (pid N) is DOING into it...")``.

    The lock is an advisory ``flock`` on ``FOLDER/.hapdata.lock`` (hidden: no command lists
    it), taken without waiting. The operating system releases it when the process ends,
    however it ends (a crash, SIGKILL), so a killed run never leaves its folder locked; the
    file itself stays (removing it would let a third process lock a file that a second one
    still holds open). Where ``flock`` does not exist (Windows) there is no lock.
    """
    root = Path(folder)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield root
        return
    path = root / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise error(root, f"cannot lock the folder: {exc.strerror or exc}") from exc
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            who = f" (pid {holder})" if holder.isdigit() else ""
            raise error(root, f"is in use: another hapdata process{who} is {doing} into it; "
                              f"wait for it to end, or choose another folder") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield root
    finally:
        os.close(fd)  # releases the lock


@dataclass(frozen=True)
class OutputKind:
    """What kind of file a command writes, to tell its own earlier output (replaced without
    asking, as any re-run does) from another file (refused without ``--overwrite``)."""

    name: str
    """In words, for the error: ``"Rerun recording (.rrd)"``."""
    suffix: str
    """The file name's suffix: ``".rrd"``."""
    magic: bytes = b""
    """The first bytes of such a file (b"" : the suffix alone decides)."""

    def matches(self, path: Path) -> bool:
        """Whether the existing file ``path`` is of this kind."""
        if path.suffix.lower() != self.suffix:
            return False
        if not self.magic:
            return True
        try:
            with path.open("rb") as stream:
                return stream.read(len(self.magic)) == self.magic
        except OSError:
            return False


RERUN_RECORDING = OutputKind("Rerun recording (.rrd)", ".rrd", b"RRF")
"""``inspect --save`` and ``train --rerun``."""
ONNX_MODEL = OutputKind("ONNX model (.onnx)", ".onnx")
"""``export onnx``."""


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.samefile(b)
    except OSError:
        return a.resolve() == b.resolve()


def check_output_file(target: str | os.PathLike[str], *,
                      inputs: Sequence[str | os.PathLike[str]] = (),
                      kind: OutputKind | None = None, overwrite: bool = False,
                      error: type[FileError] = FileError) -> Path:
    """Check the output file ``target`` before anything is written; return it.

    Refused, with ``error(target, reason)`` on one line: one of ``inputs`` (whatever
    ``overwrite`` says: a command never writes over what it reads); a folder; a path whose
    folder does not exist; an existing file that is not a regular file; an existing file
    that is not of ``kind`` (its suffix, and its first bytes where the kind has a magic),
    unless ``overwrite``.
    """
    path = Path(target)
    if path.exists():
        for source in inputs:
            if Path(source).exists() and _same_file(path, Path(source)):
                raise error(path, "is one of this command's inputs; it would be destroyed: "
                                  "choose another output path")
        if path.is_dir():
            example = f"{path}/out{kind.suffix}" if kind is not None else f"{path}/NAME"
            raise error(path, f"is a folder; expected a file name (e.g. {example})")
        if not path.is_file():
            raise error(path, "exists and is not a regular file; choose another output path")
        if kind is not None and not overwrite and not kind.matches(path):
            raise error(path, f"exists and is not a {kind.name}; pass --overwrite to "
                              f"replace it, or choose another output path")
        return path
    parent = path.parent
    if not parent.is_dir():
        reason = "does not exist" if not parent.exists() else "is not a folder"
        raise error(path, f"cannot write here: the folder {parent} {reason} (create it "
                          f"first)")
    return path


def read_text(path: str | os.PathLike[str], *, what: str = "the file",
              error: type[FileError] = FileError) -> str:
    """The text of a UTF-8 file a user gives (a profile, a recipe, a list of names), or
    ``error(path, reason)`` on one line: missing, unreadable, not a regular file, not
    UTF-8."""
    p = require_regular_file(path, error=error)
    try:
        return p.read_text(encoding="utf-8")
    except OSError as exc:
        raise error(p, f"cannot read {what}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise error(p, f"{what} is not UTF-8 text (byte {exc.start}: {exc.reason})") from exc


_FILE_KINDS = ((stat.S_ISFIFO, "a named pipe (FIFO)"), (stat.S_ISCHR, "a character device"),
               (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"),
               (stat.S_ISDIR, "a folder"))


def require_regular_file(path: str | os.PathLike[str], *,
                         error: type[FileError] = FileError) -> Path:
    """``path`` if it names a regular file (a symbolic link to one is fine), else
    ``error(path, reason)``: reading a FIFO blocks until something writes to it, and a
    device such as ``/dev/zero`` never ends, so only regular files are read."""
    p = Path(path)
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise error(p, "no such file") from None
    except OSError as exc:
        raise error(p, f"cannot read: {exc.strerror or exc}") from exc
    if not stat.S_ISREG(mode):
        what = next((name for test, name in _FILE_KINDS if test(mode)), "an unusual file")
        raise error(p, f"is {what}, not a regular file; only regular files are read")
    return p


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

    - A **file** given is taken as it is, whatever its name: naming it is asking for it;
      but only a regular file (:func:`require_regular_file`).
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
            found = [require_regular_file(p)]
        else:
            raise FileError(p, "no such file or folder")
        for f in found:
            key = f.resolve()
            if key not in seen:
                seen.add(key)
                out.append(f)
    return out
