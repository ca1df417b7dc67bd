"""A demonstration as a learner plans on it, read once per process: :func:`load_problem`.

The learners that plan in their loop — the FCN's selection by μ (:mod:`hapdata.eval.validation`),
medirl's visitations (:mod:`hapdata.irl.medirl`), the IRL baselines (:mod:`hapdata.irl.demos`)
— plan on the same demonstrations every epoch or update, in worker processes, and reading an
episode costs more than a third of a 6000-iteration plan. :func:`load_problem` reads one
episode file into what they all need — its planning problem (``hapdata plan``'s,
:func:`hapdata.plan.problem_from_episode`: the input raster's obstacles and people, the
scene's goal moved onto the window's edge when it lies beyond, so a cost is learned on the
problems it will plan on), the demonstrated path cut at the window's edge as ``hapdata eval``
cuts it (:func:`hapdata.eval.measure.demonstration_path`), the scene and the raster geometry
— and keeps it per process, keyed by the file's path, size and modification time (~0.1 MB
each; a changed file is read again).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from hapdata.errors import ConfigError, PlanError
from hapdata.eval.measure import demonstration_path
from hapdata.grid import GridSpec, RasterStyle
from hapdata.mcapio import read_episode
from hapdata.plan import PlanningProblem, problem_from_episode
from hapdata.scene import Scene


@dataclass(frozen=True)
class DemoProblem:
    """One demonstration, as its file holds it, ready to plan on (scene frame, metres)."""

    episode_id: str
    file: Path
    scene: Scene | None
    """Its scene (None: a grid-only episode, an imported image pair)."""
    grid: GridSpec
    style: RasterStyle
    """How its label was drawn (a plan's visitation is drawn the same way)."""
    problem: PlanningProblem
    """The planning problem without a cost (the learner adds its own per plan)."""
    demo_xy_m: npt.NDArray[np.float64] | None
    """The demonstrated path cut at the window's edge (None: it has none)."""


@functools.lru_cache(maxsize=1024)
def _read(file: str, size: int, mtime_ns: int) -> DemoProblem:  # noqa: ARG001 (cache key)
    path = Path(file)
    episode = read_episode(path, frames=False)
    try:
        problem = problem_from_episode(episode)
    except (ConfigError, ValueError) as exc:
        raise PlanError(path, f"cannot build the planning problem: {exc}") from exc
    return DemoProblem(episode.episode_id, path, episode.scene, episode.grid, episode.style,
                       problem, demonstration_path(episode))


def load_problem(episode_file: str | os.PathLike[str]) -> DemoProblem:
    """The demonstration of an episode file, kept per process (module docstring); the
    reader's error naming the file when it cannot be read, a :class:`PlanError` when no
    planning problem can be built from it."""
    path = os.fspath(episode_file)
    try:
        st = Path(path).stat()
    except OSError:
        return _read(path, -1, -1)  # reading it says what is wrong, on one line
    return _read(path, st.st_size, st.st_mtime_ns)
