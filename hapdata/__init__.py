"""hapdata: learning human-aware robot path planning from demonstrations.

The core types (scene, episode, grid, results) live here; each stage is a subpackage
(``ingest``, ``synth``, ``raster``, ``train``, ``plan``, ``eval``, ``inspect``, ...) that
talks to the others only through these types, MCAP episode files (``hapdata.mcapio``) and
the stages' public APIs.

The rule, checked in CI by import-linter (the contracts in ``pyproject.toml``): a layer may
import the layers below it, never one above, and packages of one layer do not import each
other::

    cli
    pipeline
    inspect | exports | irl
    eval
    synth
    plan
    train
    dataset | ingest
    model                                              (what a model is; loading it)
    raster | mcapio | social | executor | naming | manifest | history   (the ground floor)
    spatial | metrics | command_report | progress | files | references | results
    shutdown                                           (how a command stops on a signal)
    episode
    scene | grid                                       (the core types)
    config                                             (configurations checked once)
    errors

A stage's modules are its own: other packages import the stage's package (its
``__init__``) or one of the few entry modules the contracts name public. torch is imported
only inside ``model`` and ``train``, and rerun only inside ``inspect``; the others reach them
lazily (the planner loads a network through ``model`` only when it is given one, never the
trainer). No module imports another that imports it back. See ``docs/architecture.md``.
"""

from hapdata.episode import SCHEMA_VERSION, Episode, EpisodeMetadata
from hapdata.errors import HapdataError
from hapdata.grid import AUTHORS_STYLE, PAPER_GRID, GridSpec, RasterStyle
from hapdata.results import PathMetrics, PlanResult, PlanStats, PredictionGrid, ResultMetadata, Tree
from hapdata.scene import Frame, Path2D, People, Pose2D, Scene

__version__ = "0.2.0"
"""hapdata's version, written only here (``pyproject.toml`` reads it: ``dynamic``)."""

__all__ = [
    "AUTHORS_STYLE",
    "PAPER_GRID",
    "SCHEMA_VERSION",
    "Episode",
    "EpisodeMetadata",
    "Frame",
    "GridSpec",
    "HapdataError",
    "Path2D",
    "PathMetrics",
    "People",
    "PlanResult",
    "PlanStats",
    "Pose2D",
    "PredictionGrid",
    "RasterStyle",
    "ResultMetadata",
    "Scene",
    "Tree",
    "__version__",
]
