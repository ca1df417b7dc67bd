"""A small dataset folder for the export tests: factory episodes, their index, a split."""

from __future__ import annotations

from pathlib import Path

from hapdata.dataset import Split, index_dataset, write_split
from hapdata.mcapio import write_episode
from hapdata.scene import Pose2D
from tests.episodes import make_episode

IDS = ("ep-a", "ep-b", "ep-c", "ep-d", "ep-e")
PARTS = {"train": ("ep-a", "ep-b", "ep-d"), "test": ("ep-c", "ep-e")}
PEOPLE = {"ep-a": 2, "ep-b": 3, "ep-c": 0, "ep-d": 1, "ep-e": 2}
FRAMES = {"ep-a": 5, "ep-b": 4, "ep-c": 6, "ep-d": 3, "ep-e": 5}
GOALS = {"ep-a": Pose2D(3.0, -1.0, 0.3), "ep-b": Pose2D(2.0, 1.5, -1.0),
         "ep-c": Pose2D(-1.0, 3.0, 2.0), "ep-d": Pose2D(4.0, 0.0, 0.0),
         "ep-e": Pose2D(3.0, -1.0, 0.3)}
"""Goals (scene frame): ep-a and ep-e share theirs, hence their task."""


def write_dataset(folder: Path) -> Path:
    """Five episodes (people, frames and goals per :data:`PEOPLE`, :data:`FRAMES`,
    :data:`GOALS`; frames 0.1 s apart; ep-d in a sub-folder), indexed, with the split
    ``halves`` (:data:`PARTS`)."""
    folder.mkdir(parents=True)
    for eid in IDS:
        sub = folder / ("sub" if eid == "ep-d" else "")
        sub.mkdir(exist_ok=True)
        write_episode(make_episode(eid, people=PEOPLE[eid], frames=FRAMES[eid], goal=GOALS[eid],
                                   source_kind="rosbag1"), sub / f"{eid}.mcap")
    index_dataset(folder, progress="never")
    write_split(folder, Split("halves", dict(PARTS)))
    return folder
