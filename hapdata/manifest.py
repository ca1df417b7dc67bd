"""What an output folder is: ``FOLDER/hapdata.json``, written first, read by every command.

Every folder a hapdata command writes as a whole — a training run, a medirl run, an IRL run,
an ensemble, a folder of planning results, an evaluation report, an export, a reproduction —
starts with one small manifest that declares its kind::

    {"format": "hapdata.folder", "version": 1, "kind": "fcn-run",
     "hapdata_version": "0.2.0", ...fields of the kind...}

Two rules follow, and every command keeps them through :func:`claim_folder`:

- **A command writes only into a folder of its own kind** (or a new or empty one): a train
  run given ``-o`` an IRL run's folder is refused with one line naming both kinds, before
  anything is written; ``--overwrite`` (where a command has it) replaces only a folder of its
  own kind, never a folder of user files.
- **What a folder is comes from the manifest's ``kind`` alone**: the model layer
  (:mod:`hapdata.model.reference`) reads it to say what a model is, nothing guesses it from
  the other files.

The manifest is created exclusively (a hard link of a complete temporary file: two commands
claiming one new folder at once cannot both win) and is never rewritten by a command of
another kind. Hidden files (the folder lock, temporary files) do not make a folder
"not empty". Folders written by hapdata before manifests existed (0.1) hold none; they are
refused with a line that says so (:func:`read_manifest`).

This module is torch-free and sits on the ground floor (it uses :mod:`hapdata.files`).
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args

from hapdata import __version__
from hapdata.errors import ConfigError, FileError
from hapdata.files import (
    is_hidden,
    json_text,
    make_folder,
    release_temporary,
    temporary_path,
)

MANIFEST_FILE = "hapdata.json"
"""The manifest's name in its folder."""
MANIFEST_FORMAT = "hapdata.folder"
MANIFEST_VERSION = 1

FolderKind = Literal["fcn-run", "medirl-run", "irl-run", "ensemble", "plan", "eval",
                     "export-hf", "export-lerobot", "export-images", "reproduce", "demo"]
"""The kinds of folder hapdata writes."""
FOLDER_KINDS: tuple[str, ...] = get_args(FolderKind)
"""The kinds of :data:`FolderKind`, in order."""

KIND_WORDS: dict[str, str] = {
    "fcn-run": "an FCN training run (hapdata train)",
    "medirl-run": "a medirl training run (hapdata train --objective medirl)",
    "irl-run": "an IRL run (hapdata irl fit)",
    "ensemble": "an ensemble (hapdata ensemble)",
    "plan": "a folder of planning results (hapdata plan)",
    "eval": "an evaluation report (hapdata eval)",
    "export-hf": "a Hugging Face export (hapdata export hf)",
    "export-lerobot": "a LeRobot export (hapdata export lerobot)",
    "export-images": "an image export (hapdata export images)",
    "reproduce": "a reproduction (hapdata reproduce)",
    "demo": "a demo folder (hapdata demo)",
}
"""Each kind in words, for messages."""


@dataclass(frozen=True)
class Manifest:
    """A folder's manifest, read back."""

    kind: str
    """One of :data:`hapdata.manifest.FOLDER_KINDS`."""
    fields: Mapping[str, Any] = field(default_factory=dict)
    """The kind's own declarations (an ensemble's ``members_kind``...)."""
    hapdata_version: str = __version__
    """The hapdata that wrote it."""

    def to_dict(self) -> dict[str, Any]:
        return {"format": MANIFEST_FORMAT, "version": MANIFEST_VERSION, "kind": self.kind,
                "hapdata_version": self.hapdata_version, **dict(self.fields)}

    @property
    def words(self) -> str:
        """The kind in words (:data:`KIND_WORDS`)."""
        return KIND_WORDS.get(self.kind, self.kind)


_RESERVED = ("format", "version", "kind", "hapdata_version")


def manifest_path(folder: str | os.PathLike[str]) -> Path:
    """``FOLDER/hapdata.json``."""
    return Path(folder) / MANIFEST_FILE


def parse_manifest(path: Path, raw: bytes) -> Manifest:
    """The manifest in ``raw`` (the bytes of ``path``); :class:`FileError` naming the file for
    anything that is not a manifest this hapdata reads."""
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileError(path, f"not a hapdata folder manifest (corrupt or truncated: {exc})"
                        ) from exc
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        raise FileError(path, f"not a hapdata folder manifest (no \"format\": "
                              f"\"{MANIFEST_FORMAT}\")")
    version = data.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version > MANIFEST_VERSION:
        raise FileError(path, f"manifest version {version!r}; this hapdata reads versions up "
                              f"to {MANIFEST_VERSION}")
    kind = data.get("kind")
    if kind not in FOLDER_KINDS:
        raise FileError(path, f"unknown folder kind {kind!r} (this hapdata knows "
                              f"{', '.join(FOLDER_KINDS)})")
    return Manifest(str(kind), {k: v for k, v in data.items() if k not in _RESERVED},
                    str(data.get("hapdata_version", "")))


def read_manifest(folder: str | os.PathLike[str]) -> Manifest | None:
    """The manifest of ``folder``; None when it has none (a new folder, a folder of user
    files, or one written by hapdata 0.1). :class:`FileError` naming the file when it is
    damaged or not hapdata's."""
    path = manifest_path(folder)
    try:
        raw = path.read_bytes()
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:
        raise FileError(path, f"cannot read: {exc.strerror or exc}") from exc
    return parse_manifest(path, raw)


def require_manifest(folder: str | os.PathLike[str], *, wanted: str = "a hapdata folder"
                     ) -> Manifest:
    """The manifest of ``folder``, or a :class:`FileError` saying what the folder is not
    (``wanted``: what the caller expected, in words)."""
    root = Path(folder)
    if not root.exists():
        raise FileError(root, f"no such folder (expected {wanted})")
    if not root.is_dir():
        raise FileError(root, f"not a folder (expected {wanted})")
    manifest = read_manifest(root)
    if manifest is None:
        raise FileError(root, f"not {wanted}: it has no {MANIFEST_FILE} (every folder "
                              f"hapdata >= 0.2 writes declares its kind there; a folder of "
                              f"hapdata 0.1 is declared by writing {MANIFEST_FILE} into it: "
                              f"docs/reliability.md, 'Folder kinds')")
    return manifest


def visible_entries(folder: Path) -> list[str]:
    """The names in ``folder`` but hidden ones (locks, temporary files) and the manifest."""
    try:
        return sorted(e.name for e in os.scandir(folder)
                      if not is_hidden(e.name) and e.name != MANIFEST_FILE)
    except OSError:
        return []


def _create_exclusive(path: Path, manifest: Manifest) -> bool:
    """Write ``path`` if it does not exist (True), atomically and exclusively; False when
    another process made it first."""
    tmp = temporary_path(path)
    try:
        with tmp.open("x", encoding="utf-8") as stream:
            stream.write(json_text(manifest.to_dict()))
            stream.flush()
            os.fsync(stream.fileno())
        try:
            os.link(tmp, path)
        except FileExistsError:
            return False
        return True
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        release_temporary(tmp)


def check_claim(folder: str | os.PathLike[str], kind: FolderKind, *,
                command: str = "this command") -> Manifest | None:
    """What :func:`claim_folder` would refuse, checked without writing anything: the
    folder's manifest when it already is of ``kind`` (None: absent or empty, it would be
    declared). Call it before making or locking a folder, then claim it under the lock."""
    if kind not in FOLDER_KINDS:
        raise ConfigError(f"claim_folder: unknown folder kind {kind!r}")
    root = Path(folder)
    if root.exists() and not root.is_dir():
        raise FileError(root, "exists and is not a folder")
    existing = read_manifest(root) if root.is_dir() else None
    if existing is None:
        others = visible_entries(root) if root.is_dir() else []
        if others:
            more = f" and {len(others) - 1} more" if len(others) > 1 else ""
            raise FileError(root, f"exists, is not empty ({others[0]}{more}) and is not a "
                                  f"folder hapdata wrote (no {MANIFEST_FILE}); {command} "
                                  f"writes {KIND_WORDS[kind]}: choose another folder")
        return None
    if existing.kind != kind:
        raise FileError(root, f"is {existing.words}; {command} writes {KIND_WORDS[kind]} and "
                              f"does not write into a folder of another kind: choose another "
                              f"folder")
    return existing


def claim_folder(folder: str | os.PathLike[str], kind: FolderKind, *,
                 fields: Mapping[str, Any] | None = None,
                 command: str = "this command") -> Manifest:
    """Make ``folder`` (if needed) and declare it ``kind``, before anything else is written.

    Returns the folder's manifest: a new one, or the existing one when the folder already is
    of this kind (a resumed run, a re-run that adds or replaces results: what to do with its
    files is the caller's). Refuses, with a :class:`FileError` on one line naming the folder
    (:func:`check_claim`): a folder of another kind (both kinds named), and a non-empty
    folder without a manifest (files hapdata did not write, or a folder of hapdata 0.1).
    """
    existing = check_claim(folder, kind, command=command)
    if existing is not None:
        return existing
    root = make_folder(folder)
    manifest = Manifest(kind, dict(fields or {}))
    if _create_exclusive(manifest_path(root), manifest):
        return manifest
    # another process claimed it a moment ago: of this kind, or refused
    claimed = check_claim(root, kind, command=command)
    if claimed is None:  # pragma: no cover - it was made, then removed at once
        raise FileError(root, "its manifest appeared and vanished; try again")
    return claimed


def write_manifest(folder: str | os.PathLike[str], manifest: Manifest) -> Path:
    """Write ``manifest`` into a folder nobody else sees yet (a staging folder, a new
    folder made by the caller); returns its path."""
    path = manifest_path(folder)
    if not _create_exclusive(path, manifest):
        raise FileError(path, "already exists")
    return path


def check_replaceable(folder: str | os.PathLike[str], kind: FolderKind, *,
                      command: str = "this command") -> Manifest | None:
    """Refuse to replace ``folder`` (``--overwrite``) unless it is absent, empty, or a
    folder of ``kind`` (what this command wrote before); returns its manifest (None when
    absent or empty). A folder of another kind, or of files hapdata did not write, is a
    :class:`FileError` on one line: ``--overwrite`` never deletes anything else."""
    root = Path(folder)
    if not root.exists():
        return None
    if not root.is_dir():
        raise FileError(root, "exists and is not a folder")
    manifest = read_manifest(root)
    if manifest is None:
        others = visible_entries(root)
        if not others:
            return None
        more = f" and {len(others) - 1} more" if len(others) > 1 else ""
        raise FileError(root, f"is not a folder hapdata wrote (no {MANIFEST_FILE}; it holds "
                              f"{others[0]}{more}): --overwrite replaces only "
                              f"{KIND_WORDS[kind]}, never other files; choose another folder")
    if manifest.kind != kind:
        raise FileError(root, f"is {manifest.words}; --overwrite replaces only "
                              f"{KIND_WORDS[kind]} ({command}'s own output): choose another "
                              f"folder")
    return manifest
