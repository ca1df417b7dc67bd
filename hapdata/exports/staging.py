"""An export folder that appears whole or not at all, and replaces nothing but an export.

:func:`staged_folder` yields a hidden temporary folder next to the target
(``.NAME.tmp-PID-XXXXXXXX``) holding the export's manifest (``hapdata.json``: kind
``export-hf`` or ``export-lerobot``, :mod:`hapdata.manifest`); the export writes everything
into it, and only when the block ends without an error is it moved onto the target. The
files inside need no atomic writes of their own: nobody sees them before the move.

What the target may be, checked at the start and again at the move:

- **absent or empty**: the export is renamed onto it. The rename itself refuses a folder
  that is not empty, so a folder that another export (or a user) filled in the meantime is
  never replaced: the export fails with one line and is not kept.
- **an earlier export of the same kind** (``--overwrite``,
  :func:`~hapdata.manifest.check_replaceable`): replaced, only if it is exactly as it was
  when the export started (every file's name, size and time, hidden ones too). It is first
  moved aside (``.NAME.old-PID-XXXXXXXX``), checked there once more (a file written into it
  between the check and the move shows now), then the new export takes its name and the
  old one is deleted.
- **anything else** (a folder of user files, another kind of export, a file, the dataset
  itself) is refused before anything is written.

A failed or interrupted export leaves the target as it was and removes its staging folder.
A killed one may leave its hidden staging folder, or the earlier export moved aside; the
next export into the same parent folder sweeps them (:func:`sweep_killed_exports`): a dead
writer's staging folder is deleted, an earlier export moved aside is put back where the new
one never arrived, and deleted where it did.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
import stat
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from hapdata.errors import ConfigError, FileError
from hapdata.files import (
    process_alive,
    release_temporary,
    stale_temporaries,
    temporary_path,
)
from hapdata.manifest import (
    MANIFEST_FILE,
    FolderKind,
    Manifest,
    check_replaceable,
    read_manifest,
    write_manifest,
)

EXPORT_KINDS: tuple[FolderKind, ...] = ("export-hf", "export-lerobot")
"""The kinds of the staged exports."""

_ASIDE_NAME = re.compile(r"^\.(.+)\.old-(\d+)-[0-9a-f]{8}$")


@dataclass(frozen=True)
class FolderState:
    """What a target folder is at one moment, to tell whether it changed: absent, or the
    folder (its identity) and everything below it (name, type, size, modification time)."""

    exists: bool
    identity: tuple[int, int] | None = None
    entries: tuple[tuple[str, int, int, int], ...] = ()

    @property
    def empty(self) -> bool:
        return self.exists and not self.entries


def folder_state(folder: Path) -> FolderState:
    """The :class:`FolderState` of ``folder`` now (not following symbolic links)."""
    try:
        info = folder.lstat()
    except FileNotFoundError:
        return FolderState(False)
    entries = []
    for here, dirs, files in os.walk(folder):
        for name in (*dirs, *files):
            path = Path(here, name)
            try:
                st = path.lstat()
            except OSError:  # removed while walking: a change too
                entries.append((str(path.relative_to(folder)), -1, -1, -1))
                continue
            entries.append((str(path.relative_to(folder)), stat.S_IFMT(st.st_mode),
                            st.st_size, st.st_mtime_ns))
    return FolderState(True, (info.st_dev, info.st_ino), tuple(sorted(entries)))


def _difference(before: FolderState, now: FolderState) -> str:
    if not before.exists:
        return "it appeared while this export ran"
    if not now.exists:
        return "it was removed while this export ran"
    if before.identity != now.identity:
        return "it was replaced by another folder while this export ran"
    old = {e[0]: e for e in before.entries}
    new = {e[0]: e for e in now.entries}
    added = sorted(set(new) - set(old))
    if added:
        return f"{added[0]} appeared in it while this export ran"
    removed = sorted(set(old) - set(new))
    if removed:
        return f"{removed[0]} was removed from it while this export ran"
    changed = sorted(k for k in old if old[k] != new[k])
    return f"{changed[0] if changed else 'something'} changed in it while this export ran"


def check_target(out: Path, *, source: Path, kind: FolderKind, overwrite: bool,
                 command: str = "this export") -> FolderState:
    """Refuse an export target that would clobber data (module docstring); return its state
    now, which the move into place compares against."""
    out_r, src_r = out.resolve(), source.resolve()
    if out_r == src_r or out_r in src_r.parents:
        raise ConfigError(f"{out}: the output folder would replace the dataset folder "
                          f"{source}; choose another one")
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise FileError(out, "exists and is not a folder")
    state = folder_state(out)
    if state.exists and not state.empty:
        if not overwrite:
            raise FileError(out, "exists and is not empty (use --overwrite to replace an "
                                 "earlier export of this kind; nothing else is replaced)")
        if check_replaceable(out, kind, command=command) is None:  # only hidden files
            raise FileError(out, f"holds hidden files and no {MANIFEST_FILE}: it is not an "
                                 f"export hapdata wrote, and --overwrite replaces only "
                                 f"those; choose another folder")
    return state


def _aside_path(target: Path) -> Path:
    return target.with_name(f".{target.name}.old-{os.getpid()}-{secrets.token_hex(4)}")


def _fsync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _is_export_staging(folder: Path) -> bool:
    """A staging folder of an export: empty (killed before its manifest), or holding an
    export's manifest."""
    try:
        if not any(folder.iterdir()):
            return True
        manifest = read_manifest(folder)
    except (OSError, FileError):
        return False
    return manifest is not None and manifest.kind in EXPORT_KINDS


def sweep_killed_exports(parent: Path) -> list[Path]:
    """Clean up after exports into ``parent`` that were killed (module docstring): delete a
    dead writer's staging folders, and put back (or delete, where the new export arrived)
    an earlier export it had moved aside. Returns the paths removed or put back."""
    done: list[Path] = []
    for folder in stale_temporaries(parent, folders=True):
        if _is_export_staging(folder):
            shutil.rmtree(folder, ignore_errors=True)
            done.append(folder)
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return done
    for entry in entries:
        match = _ASIDE_NAME.match(entry.name)
        if match is None or not entry.is_dir(follow_symlinks=False):
            continue
        if process_alive(int(match.group(2))):
            continue
        aside, target = Path(entry.path), Path(parent, match.group(1))
        if target.exists() or target.is_symlink():
            shutil.rmtree(aside, ignore_errors=True)  # the new export took its place
        else:
            with contextlib.suppress(OSError):
                aside.rename(target)  # killed between the two moves: the old one comes back
        done.append(aside)
    return done


def _move_into_place(tmp: Path, target: Path, before: FolderState) -> None:
    now = folder_state(target)
    if now != before:
        raise FileError(target, f"{_difference(before, now)}: nothing was replaced, and "
                                f"this export was not kept")
    if not before.exists or before.empty:
        try:
            tmp.rename(target)  # onto a missing or empty folder only: never a full one
        except OSError as exc:
            if exc.errno in (errno.ENOTEMPTY, errno.EEXIST):
                raise FileError(target, "it was filled while this export ran: nothing was "
                                        "replaced, and this export was not kept") from exc
            raise FileError(target, f"cannot move the export into place: "
                                    f"{exc.strerror or exc}") from exc
        _fsync_folder(target.parent)
        return
    # Replace an earlier export: aside first (a rename onto a full folder fails), so that
    # `target` is at every instant the old export or the new one (or, killed between the
    # two renames, neither: the next export puts the old one back).
    aside = _aside_path(target)
    try:
        target.rename(aside)
    except OSError as exc:
        raise FileError(target, f"cannot move the earlier export aside: "
                                f"{exc.strerror or exc}") from exc
    moved = folder_state(aside)
    if moved.entries != before.entries or moved.identity != before.identity:
        _put_back(aside, target)
        raise FileError(target, f"{_difference(before, moved)}: nothing was replaced, and "
                                f"this export was not kept")
    try:
        tmp.rename(target)
    except OSError as exc:
        _put_back(aside, target)
        raise FileError(target, f"cannot move the export into place: "
                                f"{exc.strerror or exc}") from exc
    _fsync_folder(target.parent)
    shutil.rmtree(aside, ignore_errors=True)


def _put_back(aside: Path, target: Path) -> None:
    try:
        aside.rename(target)
    except OSError as exc:
        raise FileError(target, f"the earlier export could not be put back (it is in "
                                f"{aside}): {exc.strerror or exc}") from exc


@contextlib.contextmanager
def staged_folder(out: str | os.PathLike[str], *, source: str | os.PathLike[str],
                  kind: FolderKind, overwrite: bool = False,
                  command: str = "this export") -> Iterator[Path]:
    """Yield an empty hidden folder (but its manifest, of ``kind``) that becomes ``out``
    when the block succeeds (module docstring).

    ``out`` is checked first (:func:`check_target`); with ``overwrite`` an earlier export of
    the same kind is replaced, only after the new folder is complete and only if nothing
    changed in it meanwhile.
    """
    if kind not in EXPORT_KINDS:
        raise ConfigError(f"staged_folder: not an export kind: {kind!r}")
    target, src = Path(out), Path(source)
    sweep_killed_exports(target.parent)  # (first: it may put an earlier export back)
    before = check_target(target, source=src, kind=kind, overwrite=overwrite,
                          command=command)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FileError(target, f"cannot create the folder {target.parent}: "
                                f"{exc.strerror or exc}") from exc
    tmp = temporary_path(target)
    try:
        try:
            tmp.mkdir()
        except OSError as exc:
            raise FileError(target, f"cannot create a folder in {target.parent}: "
                                    f"{exc.strerror or exc}") from exc
        write_manifest(tmp, Manifest(kind))
        yield tmp
        _move_into_place(tmp, target, before)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        release_temporary(tmp)

