"""An export folder that appears whole or not at all.

:func:`staged_folder` yields a hidden temporary folder next to the target
(``.NAME.tmp-XXXXXXXX``); the export writes everything into it, and only when the block ends
without an error is it renamed onto the target. A failed or interrupted export leaves the
target as it was (absent, or the previous export) and removes its temporary folder; a killed
process may leave the hidden folder behind, which is safe to delete. The files inside need
no atomic writes of their own: nobody sees them before the rename.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from hapdata.errors import ConfigError, FileError
from hapdata.files import temporary_path


def check_target(out: Path, *, source: Path, overwrite: bool) -> None:
    """Refuse an export target that would clobber data: a non-empty folder (unless
    ``overwrite``), a file, or the source dataset folder or a folder that contains it."""
    out_r, src_r = out.resolve(), source.resolve()
    if out_r == src_r or out_r in src_r.parents:
        raise ConfigError(f"{out}: the output folder would replace the dataset folder "
                          f"{source}; choose another one")
    if out.is_file() or out.is_symlink():
        raise FileError(out, "exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise FileError(out, "exists and is not empty (use --overwrite to replace it)")


@contextlib.contextmanager
def staged_folder(out: str | os.PathLike[str], *, source: str | os.PathLike[str],
                  overwrite: bool = False) -> Iterator[Path]:
    """Yield an empty hidden folder that becomes ``out`` when the block succeeds.

    ``out`` is checked first (:func:`check_target`); with ``overwrite`` an existing ``out``
    is replaced, only after the new folder is complete.
    """
    target, src = Path(out), Path(source)
    check_target(target, source=src, overwrite=overwrite)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_path(target)
    try:
        tmp.mkdir()
    except OSError as exc:
        raise FileError(target, f"cannot create a folder in {target.parent}: "
                                f"{exc.strerror or exc}") from exc
    try:
        yield tmp
        _move_into_place(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _move_into_place(tmp: Path, target: Path) -> None:
    old = None
    try:
        if target.is_dir():
            # Move the old folder aside first (a rename onto a non-empty folder fails), so
            # that `out` is at every instant either the old folder or the new one.
            old = temporary_path(target)
            target.rename(old)
        tmp.rename(target)
    except OSError as exc:
        if old is not None and not target.exists():
            old.rename(target)
        raise FileError(target, f"cannot move the export into place: "
                                f"{exc.strerror or exc}") from exc
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
