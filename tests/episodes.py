"""The tests' one episode factory: episodes whose scene, path and frames are known exactly.

Built from the core types (and the raster stage for the grids), so a test that writes one
with ``hapdata.mcapio`` reads back what a real stage would have written.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from hapdata.episode import Episode, EpisodeMetadata
from hapdata.grid import PAPER_GRID, GridSpec
from hapdata.raster import rasterize_path, rasterize_scene
from hapdata.scene import Frame, Path2D, People, Pose2D, Scene

T0_NS = 1_700_000_000 * 10**9
FRAME_NS = 100_000_000
PEOPLE_IDS = (7, 42, 1001)
PEOPLE_XY = ((1.0, 2.0), (-2.5, 0.5), (2.0, -3.0))
PEOPLE_YAW = (0.0, math.pi / 2, -math.pi / 4)
GOAL = Pose2D(3.0, -1.0, 0.3)
OBSTACLES = (*((float(x), 4.0) for x in np.linspace(-4.0, 4.0, 33)), (-4.5, -4.5))


def _people(people: int | Sequence[tuple[float, float]]) -> People:
    if isinstance(people, int):
        return People(np.array(PEOPLE_IDS[:people], np.int64), np.array(PEOPLE_XY[:people]),
                      np.array(PEOPLE_YAW[:people]))
    xy = np.array(people, np.float64).reshape(-1, 2)
    return People(np.arange(len(xy), dtype=np.int64), xy, np.zeros(len(xy)))


def make_episode(episode_id: str = "ep-a", *, people: int | Sequence[tuple[float, float]] = 2,
                 frames: int = 5, path_points: int = 7, goal: Pose2D = GOAL,
                 obstacles: Sequence[tuple[float, float]] = OBSTACLES, scene: bool = True,
                 grid: GridSpec = PAPER_GRID,
                 grids: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]] | None = None,
                 **metadata: Any) -> Episode:
    """An episode of known geometry (the defaults are the module's constants).

    - Scene (first frame, ``T0_NS``): ``obstacles``; ``people``: the first N of
      ``PEOPLE_*`` for an int N, else people at the given points (ids 0.., facing +x);
      the goal ``goal``; the robot at the origin.
    - Path: ``path_points`` points on the straight line from the origin to the goal, stamps
      ``T0_NS + k * FRAME_NS``.
    - Frames: frame k has the robot at (0.2 k, 0.05 k) facing 0.1 k rad, the people shifted
      by 0.1 k m in x (person k % N absent from frame k when there are 2+ people), 10 + k
      laser points on the line y = 3, stamp ``T0_NS + k * FRAME_NS``.
    - Grids: the scene and the path rasterised on ``grid``, or ``grids`` (input, label).
    - ``scene=False``: a grid-only episode (no scene, path or frames), as image pairs give.
    - ``metadata``: :class:`~hapdata.episode.EpisodeMetadata` fields; by default source
      ``<id>.bag``, kind ``test``, scenario ``sc1``, licence ``CC0``.
    """
    meta = EpisodeMetadata(**{"episode_id": episode_id, "source": f"{episode_id}.bag",
                              "source_kind": "test", "scenario": "sc1", "licence": "CC0",
                              **metadata})
    ppl = _people(people)
    sc = Scene(np.array(obstacles, np.float64).reshape(-1, 2), ppl, goal, stamp_ns=T0_NS)
    path_xy = np.linspace([0.0, 0.0], [goal.x_m, goal.y_m], path_points)
    input_grid, label = grids if grids is not None else (rasterize_scene(sc, grid),
                                                         rasterize_path(path_xy, grid))
    if not scene:
        return Episode(meta, input_grid, label, grid=grid)
    path = Path2D(path_xy, T0_NS + np.arange(path_points) * FRAME_NS)
    n = len(ppl)
    frame_list = []
    for k in range(frames):
        keep = [i for i in range(n) if n < 2 or i != k % n]
        frame_people = People(ppl.ids[keep], ppl.xy_m[keep] + np.array([0.1 * k, 0.0]),
                              ppl.yaw_rad[keep])
        laser = np.column_stack([np.linspace(-3.0, 3.0, 10 + k), np.full(10 + k, 3.0)])
        frame_list.append(Frame(T0_NS + k * FRAME_NS, Pose2D(0.2 * k, 0.05 * k, 0.1 * k),
                                frame_people, laser))
    return Episode(meta, input_grid, label, scene=sc, path=path, frames=tuple(frame_list),
                   grid=grid)
