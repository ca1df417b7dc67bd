"""Episode ids and file names from source names: the naming rules every stage follows.

An episode is named after its source: the id is the source's stem (the name without its
``.bag`` / ``.mcap`` / ``.db3`` / image suffix) and the file is ``<id>.mcap``. The authors' bag
names hold colons (``sc1-2017-08-11_10:36:59.bag``); they are kept, since POSIX file systems
and every tool hapdata hands files to (mcap, rosbags, pandas, Rerun given a path) accept them,
so an episode's file, id and source agree to the character. Where the OS forbids characters
in file names (Windows: ``<>:"/\\|?*``), each becomes ``_`` in the file name only; the id keeps
them. A name that would be empty, hidden or a path component is refused: a hidden episode
file (``..dots.mcap``) would be skipped by every command that searches a folder (index, plan,
inspect, export; :func:`hapdata.files.find_mcap_files`), so the source is refused instead,
with the reason, and the user renames it.
"""

from __future__ import annotations

import os

from hapdata.errors import ConfigError
from hapdata.files import is_hidden

EPISODE_SUFFIX = ".mcap"
WINDOWS_FORBIDDEN = '<>:"\\|?*'


def episode_file_name(episode_id: str, *, windows: bool | None = None) -> str:
    """``<episode id>.mcap``, made legal for this OS (see the module docstring)."""
    if not episode_id or episode_id in (".", "..") or "/" in episode_id or "\0" in episode_id:
        raise ConfigError(f"cannot name an episode file after {episode_id!r}")
    if is_hidden(episode_id):
        raise ConfigError(f"its episode would be a hidden file ({episode_id}{EPISODE_SUFFIX}: "
                          f"the name starts with '.'), which commands searching a folder "
                          f"skip; rename the source so that its name does not start with '.'")
    name = episode_id
    if windows if windows is not None else os.name == "nt":
        name = "".join("_" if c in WINDOWS_FORBIDDEN else c for c in name)
    return name + EPISODE_SUFFIX
