"""hapdata: learning human-aware robot path planning from demonstrations.

The core types (scene, episode, grid, results) live here; each stage is a subpackage
(``ingest``, ``synth``, ``raster``, ``train``, ``plan``, ``inspect``) that talks to the
others only through these types and MCAP episode files (``hapdata.mcapio``).
"""

from hapdata.episode import SCHEMA_VERSION, Episode, EpisodeMetadata
from hapdata.errors import HapdataError
from hapdata.grid import AUTHORS_STYLE, PAPER_GRID, GridSpec, RasterStyle
from hapdata.results import PathMetrics, PlanResult, PlanStats, PredictionGrid, ResultMetadata, Tree
from hapdata.scene import Frame, Path2D, People, Pose2D, Scene

__version__ = "0.1.0"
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
