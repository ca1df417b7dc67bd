"""The well-known strings of hapdata's Rerun recordings: entity paths and timelines.

Every path here is relative to the recording's root, or to a ``prefix`` when the loggers are
given one (``prefix="a"`` puts ``world/scene/people`` at ``/a/world/scene/people``). The
table in ``docs/inspect.md`` says what each entity holds.
"""

from __future__ import annotations

import math
import re
from typing import Final

# --- application and timelines -------------------------------------------------------------

APPLICATION_ID: Final = "hapdata"
"""The Rerun application id of every hapdata recording (the viewer keys blueprints by it)."""

EPISODE_TIMELINE: Final = "episode"
"""Sequence timeline: the index of the episode in the recording (0, 1, 2, ...)."""
FRAME_TIMELINE: Final = "frame"
"""Sequence timeline: frame index, running on across the episodes of a recording."""
TIME_TIMELINE: Final = "time"
"""Duration timeline: the episode's own clock since its first frame; in a recording of
several episodes they are laid end to end, :data:`EPISODE_GAP_NS` apart."""
EPOCH_TIMELINE: Final = "epoch"
"""Sequence timeline of a training run (1-based epochs, as in ``metrics.csv``)."""

EPISODE_GAP_NS: Final = 1_000_000_000
"""Gap between two episodes on the ``time`` timeline (1 s)."""

# --- the scene frame (metres) --------------------------------------------------------------

WORLD: Final = "world"
"""The scene frame: x forward of the robot's first pose, y to its left, z up, metres."""
INPUT_GRID: Final = "world/input/grid"
LABEL_GRID: Final = "world/input/label"
"""The label's path cells as points, for an episode without a demonstrated path (a grid
pair); with a path, the path itself is drawn (``DEMO_PATH``)."""
SCENE_OBSTACLES: Final = "world/scene/obstacles"
SCENE_PEOPLE: Final = "world/scene/people"
SCENE_GOAL: Final = "world/scene/goal"
SCENE_ROBOT: Final = "world/scene/robot"
DEMO_PATH: Final = "world/demonstration/path"
ROBOT: Final = "world/robot"
"""The robot frame (``base_link``), moved per frame by a Transform3D."""
ROBOT_BODY: Final = "world/robot/body"
FRAME_PEOPLE: Final = "world/frames/people"
FRAME_OBSTACLES: Final = "world/frames/obstacles"
TITLE: Final = "world/title"
"""The episode's name, drawn above its window in the metre views."""
PLANS: Final = "world/plans"
"""One sub-tree per planning result: ``world/plans/<name>/{prediction,legend,tree,path}``."""

# --- pixels, text, plots -------------------------------------------------------------------

PIXEL_INPUT: Final = "grids/input"
PIXEL_LABEL: Final = "grids/label"
EPISODE_INFO: Final = "info/episode"
COMPARISON: Final = "info/plans"
"""Every result of the slot against the demonstration (μ, social metrics): a table drawn as
a picture, a row per approach with its name and colour."""
PLAN_DETAILS: Final = "info/plan_details"
"""The same comparison and every result's planner, parameters and stats, Markdown (a column
per approach)."""
PER_EPISODE: Final = "info/per_episode"
"""Per-episode charts of every approach (μ, length, closest person, social cost, planning
time, iterations; the episode on the x axis), drawn once for the whole recording (static)."""
EPISODE_LIST: Final = "info/episodes"
"""Every episode of the recording with its index and each approach's μ, Markdown (static)."""
SERIES_CHART: Final = "info/series"
"""The episode's distances and speed against its own time, a chart (an image)."""
COST_CHART: Final = "info/cost_curves"
"""Each result's best cost against planning time, a chart (an image)."""
SERIES: Final = "timeseries"
DISTANCES: Final = "timeseries/distance"
DISTANCE_TO_GOAL: Final = "timeseries/distance/goal_m"
CLOSEST_PERSON: Final = "timeseries/distance/closest_person_m"
SPEED: Final = "timeseries/speed_m_s"
STATS: Final = "stats"
"""One sub-tree per planning result: ``stats/<name>/{summary,<scalar>}``."""
RUNS: Final = "runs"
"""One sub-tree per training run: ``runs/<name>/...``."""

PLAN_PARTS: Final = ("prediction", "legend", "tree", "path")
STAT_SCALARS: Final = ("mu_m", "path_length_m", "min_person_distance_m", "personal_share",
                       "social_cost", "planning_time_s", "time_to_first_solution_s",
                       "iterations", "final_cost")
"""The per-result scalars logged under ``stats/<name>/`` on the episode's slot (μ and the
social metrics need the episode: NaN for a result logged without it)."""


def join(prefix: str, path: str) -> str:
    """``/<prefix>/<path>`` (``/<path>`` without a prefix)."""
    parts = [p for p in (prefix.strip("/"), path.strip("/")) if p]
    return "/" + "/".join(parts)


_UNSAFE = re.compile(r"[^A-Za-z0-9_\-]+")


def path_part(name: str) -> str:
    """A name made safe as one entity-path part (letters, digits, ``_`` and ``-``)."""
    out = _UNSAFE.sub("_", name).strip("_")
    return out or "_"


def plan_name(planner: str, cost: str, bias: float) -> str:
    """The sub-tree name of a result: ``<planner>_<cost>`` and ``_bias<percent>`` when biased.

    E.g. ``rrtstar_length`` or ``rrtstar_prediction_bias70``.
    """
    name = f"{planner}_{cost}"
    if bias > 0 and math.isfinite(bias):
        name += f"_bias{round(bias * 100):d}"
    return path_part(name)


def plan_entity(prefix: str, name: str, part: str) -> str:
    """``world/plans/<name>/<part>``, under ``prefix``."""
    return join(prefix, f"{PLANS}/{name}/{part}")


def stats_entity(prefix: str, name: str, part: str) -> str:
    """``stats/<name>/<part>``, under ``prefix``."""
    return join(prefix, f"{STATS}/{name}/{part}")


def run_entity(prefix: str, run: str, part: str) -> str:
    """``runs/<run>/<part>``, under ``prefix``."""
    return join(prefix, f"{RUNS}/{run}/{part}")
