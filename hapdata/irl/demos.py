"""A demonstration as the learners see it: the planning problem, the features, the path.

Read from an episode file in the worker that plans on it (:func:`load_demonstration`,
through the one cached reader of the learners, :func:`hapdata.eval.demonstrations.load_problem`):

- the planning problem is ``hapdata plan``'s (:func:`hapdata.plan.problem_from_episode`:
  the input raster's obstacles and people, the scene's goal moved onto the window's edge
  when it lies beyond), so a learned cost is learned on the problems it will plan on;
- the five features at every cell (:func:`hapdata.social.grid_features`), computed once:
  every new set of weights is one weighted sum of them (:func:`hapdata.social.combine_grid`);
- the demonstrated path cut at the window's edge, as ``hapdata eval`` cuts it
  (:func:`hapdata.eval.measure.demonstration_path`), and its feature count ``F`` as the
  report measures it (:func:`hapdata.eval.measure.path_feature_count`): the learners match
  exactly the counts the report compares.

A grid-only episode (an imported image pair) has no scene to compute features from: it is
an :class:`IRLError` naming the file, as is an episode without a demonstrated path.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from hapdata.errors import FileError, PlanError
from hapdata.eval.demonstrations import load_problem
from hapdata.eval.measure import MeasureOptions, path_feature_count
from hapdata.grid import GridSpec
from hapdata.plan import PlanningProblem
from hapdata.scene import Scene
from hapdata.social import DEFAULT_SHAPE, SocialShape, grid_features

FloatArray = npt.NDArray[np.float64]


class IRLError(FileError):
    """A demonstration cannot be learned from (grid-only, no path, no planning problem)."""


@dataclass(frozen=True)
class Demonstration:
    """One learning or validation demonstration, scene frame, metres."""

    episode_id: str
    file: Path
    scene: Scene
    grid: GridSpec
    problem: PlanningProblem
    """The planning problem without a cost (the learner adds its cost grid per plan)."""
    features: FloatArray
    """The five features at every cell centre, ``(rows, cols, 5)``."""
    path_xy_m: FloatArray
    """The demonstrated path cut at the window's edge, ``(K, 2)``."""
    feature_count: FloatArray
    """``F`` of the demonstrated path, ``(5,)``."""


def load_demonstration(episode_file: str | os.PathLike[str],
                       shape: SocialShape = DEFAULT_SHAPE) -> Demonstration:
    """Read one episode as a demonstration (module docstring); :class:`IRLError` when it
    cannot be learned from.

    The parts read from the file (scene, problem, path: ~0.1 MB) are kept per process
    (:func:`hapdata.eval.demonstrations.load_problem`, the one reader of every learner that
    plans in its loop): a learner's workers plan on the same demonstrations every update.
    The feature grid (1.6 MB) is computed again each time (~10 ms).
    """
    path = Path(episode_file)
    try:
        demo = load_problem(path)
    except PlanError as exc:
        raise IRLError(path, exc.reason) from exc
    if demo.scene is None:
        raise IRLError(path, "grid-only episode (an imported image pair, no scene): the IRL "
                             "learners need its people, goal and obstacles to compute the "
                             "features; learn from ingested bags or synthetic episodes")
    if demo.demo_xy_m is None or len(demo.demo_xy_m) < 2:
        raise IRLError(path, "no demonstrated path inside the window to learn from")
    return Demonstration(
        episode_id=demo.episode_id, file=path, scene=demo.scene, grid=demo.grid,
        problem=demo.problem, features=grid_features(demo.scene, demo.grid, shape),
        path_xy_m=demo.demo_xy_m,
        feature_count=path_feature_count(demo.demo_xy_m, demo.scene,
                                         MeasureOptions(shape=shape)),
    )
