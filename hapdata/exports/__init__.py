"""hapdata.exports: a dataset folder in the formats other ecosystems train from.

``export_hf(DIR, OUT)`` writes a Hugging Face ``datasets`` dataset (parquet shards of the
grids and the index's columns, one split per part of a hapdata split, a dataset card);
``export_lerobot(DIR, OUT)`` writes the demonstrations as time series in LeRobot's dataset
format v3.0. Both read only hapdata's episodes and index, write with pyarrow, and need
neither ``datasets`` nor ``lerobot`` installed (only to load the result).
"""

from hapdata.exports.huggingface import HfExportReport, export_hf
from hapdata.exports.lerobot import LeRobotExportReport, export_lerobot

__all__ = ["HfExportReport", "LeRobotExportReport", "export_hf", "export_lerobot"]
