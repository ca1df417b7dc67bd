"""hapdata.naming: episode file names from ids."""

from __future__ import annotations

import pytest

from hapdata.errors import ConfigError
from hapdata.naming import episode_file_name


def test_episode_file_name_keeps_colons() -> None:
    assert episode_file_name("sc1-2017-08-11_10:36:59", windows=False) == \
        "sc1-2017-08-11_10:36:59.mcap"
    assert episode_file_name("sc1-2017-08-11_10:36:59", windows=True) == \
        "sc1-2017-08-11_10_36_59.mcap"
    for bad in ("", "..", "a/b"):
        with pytest.raises(ConfigError):
            episode_file_name(bad)
