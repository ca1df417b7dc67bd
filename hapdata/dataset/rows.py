"""One row of the episode table: an episode's identity, sizes and path statistics.

Distances are in the scene frame, from the demonstrated path (as a polyline) to the
first-frame scene's people centres and obstacle points; NaN where they do not apply
(a grid-only episode, a scene without people).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.episode import Episode
from hapdata.metrics import polyline_point_distance

FloatArray = npt.NDArray[np.float64]

COLUMNS = ("episode_id", "source", "source_sha256", "source_kind", "scenario", "has_scene",
           "n_people", "n_obstacle_points", "n_path_points", "path_length_m",
           "straight_line_m", "goal_distance_m", "min_person_distance_m",
           "min_obstacle_distance_m", "duration_s", "grid_rows", "grid_cols", "resolution_m",
           "style", "licence", "hapdata_version", "file")
"""The index's columns, in order."""


def episode_row(episode: Episode, file: str) -> dict[str, Any]:
    """The index row of an episode read from ``file`` (a path relative to the dataset)."""
    meta, scene, path = episode.metadata, episode.scene, episode.path
    nan = math.nan
    path_xy = path.xy_m if path is not None else np.zeros((0, 2))
    row: dict[str, Any] = {
        "episode_id": meta.episode_id, "source": meta.source,
        "source_sha256": meta.source_sha256, "source_kind": meta.source_kind,
        "scenario": meta.scenario, "has_scene": scene is not None,
        "n_people": len(scene.people) if scene is not None else nan,
        "n_obstacle_points": len(scene.obstacles_xy_m) if scene is not None else nan,
        "n_path_points": len(path_xy),
        "path_length_m": path.length_m if path is not None else nan,
        "straight_line_m": (float(np.linalg.norm(path_xy[-1] - path_xy[0]))
                            if len(path_xy) else nan),
        "goal_distance_m": (float(np.hypot(scene.goal.x_m - scene.robot.x_m,
                                           scene.goal.y_m - scene.robot.y_m))
                            if scene is not None else nan),
        "min_person_distance_m": (polyline_point_distance(path_xy, scene.people.xy_m)
                                  if scene is not None else nan),
        "min_obstacle_distance_m": (polyline_point_distance(path_xy, scene.obstacles_xy_m)
                                    if scene is not None else nan),
        "duration_s": episode.duration_s if path is not None or episode.frames else nan,
        "grid_rows": episode.grid.rows, "grid_cols": episode.grid.cols,
        "resolution_m": episode.grid.resolution_m,
        "style": json.dumps(episode.style.to_dict(), sort_keys=True),
        "licence": meta.licence, "hapdata_version": meta.hapdata_version, "file": file,
    }
    return row
