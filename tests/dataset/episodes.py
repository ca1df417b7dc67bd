"""Dataset folders for the dataset tests: episodes of the shared factory, written with
hapdata.mcapio."""

from __future__ import annotations

from pathlib import Path

from hapdata.mcapio import write_episode
from tests.episodes import make_episode


def write_dataset(folder: Path, specs: list[tuple[str, str]]) -> list[Path]:
    """Episodes ``(id, scenario)`` written to ``folder/<id>.mcap`` (as from ROS 1 bags)."""
    folder.mkdir(parents=True, exist_ok=True)
    return [write_episode(make_episode(eid, scenario=sc, source_kind="rosbag1"),
                          folder / f"{eid}.mcap")
            for eid, sc in specs]
