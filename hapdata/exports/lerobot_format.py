"""LeRobot's dataset format v3.0, as hapdata's export writes it.

:func:`hapdata.exports.export_lerobot` writes what LeRobot's ``LeRobotDataset``
(``CODEBASE_VERSION = "v3.0"``) reads, every path and field as LeRobot's source defines it
(``lerobot/datasets/utils.py``: ``INFO_PATH``, ``STATS_PATH``, ``DEFAULT_TASKS_PATH``,
``DEFAULT_EPISODES_PATH``, ``DEFAULT_DATA_PATH``, ``DEFAULT_FEATURES``; the metadata written
by ``LeRobotDatasetMetadata.save_episode``)::

    OUT/meta/info.json                          format, fps, features, counts, splits, paths
    OUT/meta/stats.json                         per-feature statistics (lerobot_stats)
    OUT/meta/tasks.parquet                      task string (index "task") -> task_index
    OUT/meta/episodes/chunk-000/file-000.parquet  one row per episode: length, tasks, where
                                                its frames are, its statistics
    OUT/data/chunk-000/file-000.parquet         one row per frame, one row group per episode
    OUT/meta/hapdata.json                       how the export was made (LeRobot ignores it)
    OUT/README.md                               the dataset card

One frame of an episode (see :mod:`hapdata.exports.timeseries` for the definitions):

========================================  ==============================================
``observation.state`` float32 (3)          robot x, y, yaw, scene frame
``observation.goal`` float32 (3)           goal x, y, yaw, scene frame (also the task)
``observation.environment_state`` (4K)     K people slots: x, y, yaw, present
``observation.images.raster`` image        the frame's robot-centred raster, 200x200x3
``action`` float32 (3)                     linear.x, linear.y, angular.z (body frame),
                                           **derived from the poses**
``stamp_ns`` int64                         the frame's stamp in the source
``timestamp``, ``frame_index``, ...        LeRobot's own columns
========================================  ==============================================

``timestamp`` is ``frame_index / fps``: LeRobot expects frames ``1/fps`` apart.

Images, not videos: a video codec (LeRobot's default is AV1 in yuv420p) would blur the grey
levels that are the classes; PNGs keep them exactly and cost ~1 kB a frame. The three
channels are equal (LeRobot's image statistics and vision backbones expect three).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyarrow as pa

from hapdata.exports.shards import IMAGE_TYPE, hf_schema_metadata
from hapdata.exports.timeseries import ACTION_NAMES, PERSON_FIELDS, STATE_NAMES

CODEBASE_VERSION = "v3.0"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
EPISODES_DIR = "meta/episodes"
DATA_DIR = "data"
CHUNK_FILE_PATTERN = "chunk-{chunk_index:03d}/file-{file_index:03d}"
DATA_PATH = DATA_DIR + "/" + CHUNK_FILE_PATTERN + ".parquet"
EPISODES_PATH = EPISODES_DIR + "/" + CHUNK_FILE_PATTERN + ".parquet"
PROVENANCE_PATH = "meta/hapdata.json"
CARD_FILE = "README.md"
DEFAULT_CHUNK_SIZE = 1000
"""Files per chunk folder (LeRobot's ``DEFAULT_CHUNK_SIZE``)."""
DEFAULT_DATA_FILE_SIZE_IN_MB = 100
"""Data file size bound (LeRobot's ``DEFAULT_DATA_FILE_SIZE_IN_MB``)."""
DEFAULT_VIDEO_FILE_SIZE_IN_MB = 200
"""LeRobot's ``DEFAULT_VIDEO_FILE_SIZE_IN_MB`` (info.json states it; no video is written)."""

IMAGE_KEY = "observation.images.raster"

DEFAULT_FEATURES: dict[str, dict[str, Any]] = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}
"""LeRobot's ``DEFAULT_FEATURES``: every dataset has them, after its own."""

ACTION_SOURCE = ("derived from the poses: the body-frame velocity (linear.x, linear.y, "
                 "angular.z) that takes the robot from each frame's pose to the next one's "
                 "in 1/fps s; zero at the last frame. hapdata's episodes keep no commanded "
                 "velocity (ingest does not read the bags' velocity topic)")
"""How the action was made: recorded in ``meta/hapdata.json`` and the card."""


def features_of(rows: int, cols: int, slots: int) -> dict[str, dict[str, Any]]:
    """The ``features`` of ``info.json``, for ``rows x cols`` rasters and ``slots`` people."""
    people = [f"person{i}.{f}" for i in range(slots) for f in PERSON_FIELDS]
    own: dict[str, dict[str, Any]] = {
        "observation.state": {"dtype": "float32", "shape": [3], "names": list(STATE_NAMES)},
        "observation.goal": {"dtype": "float32", "shape": [3], "names": list(STATE_NAMES)},
        "observation.environment_state": {"dtype": "float32", "shape": [len(people)],
                                          "names": people},
        IMAGE_KEY: {"dtype": "image", "shape": [rows, cols, 3],
                    "names": ["height", "width", "channels"]},
        "action": {"dtype": "float32", "shape": [3], "names": list(ACTION_NAMES)},
        "stamp_ns": {"dtype": "int64", "shape": [1], "names": None},
    }
    return {**own, **DEFAULT_FEATURES}


def _arrow_type(ft: dict[str, Any]) -> pa.DataType:
    if ft["dtype"] == "image":
        return IMAGE_TYPE
    scalar = pa.from_numpy_dtype(np.dtype(ft["dtype"]))
    return scalar if ft["shape"] == [1] else pa.list_(scalar, ft["shape"][0])


def _hf_feature(ft: dict[str, Any]) -> dict[str, Any]:
    """The ``datasets`` feature of a LeRobot feature (``get_hf_features_from_features``),
    as ``datasets`` writes it into parquet metadata (``Sequence``: read by every version)."""
    if ft["dtype"] == "image":
        return {"_type": "Image"}
    value = {"dtype": ft["dtype"], "_type": "Value"}
    if ft["shape"] == [1]:
        return value
    return {"feature": value, "length": ft["shape"][0], "_type": "Sequence"}


def data_schema(features: dict[str, dict[str, Any]]) -> pa.Schema:
    """The frames' parquet schema, with ``datasets``' feature metadata."""
    hf = {k: _hf_feature(v) for k, v in features.items()}
    return pa.schema([pa.field(k, _arrow_type(v)) for k, v in features.items()],
                     metadata=hf_schema_metadata(hf))


def task_text(goal_x_m: float, goal_y_m: float, goal_yaw_rad: float) -> str:
    """An episode's task: reach its goal, given in the scene frame (the robot starts at the
    origin facing +x)."""
    return (f"go to the goal at x = {goal_x_m:.2f} m, y = {goal_y_m:.2f} m, heading "
            f"{goal_yaw_rad:.2f} rad (the robot starts at the origin facing +x)")


def file_path(pattern: str, index: int, chunks_size: int) -> str:
    """The path of the ``index``-th file (counted across chunks) of ``DATA_PATH`` or
    ``EPISODES_PATH``."""
    return pattern.format(chunk_index=index // chunks_size, file_index=index % chunks_size)
