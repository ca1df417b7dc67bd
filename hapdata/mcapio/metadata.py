"""The hapdata metadata records: typed metadata <-> MCAP ``dict[str, str]``.

Strings are stored as they are; integers in decimal; booleans as ``true``/``false``; floats
as ``repr`` (exact, and ``nan``/``inf`` survive); nested values (dicts) as JSON. The parsers
raise ``KeyError`` / ``ValueError`` / ``TypeError`` on a malformed record; the reader names
the file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from hapdata.episode import SCHEMA_VERSION, Episode, EpisodeMetadata
from hapdata.grid import GridSpec, RasterStyle
from hapdata.results import PlanResult, PlanStats, ResultMetadata

Record = dict[str, str]


def _bool(value: str) -> bool:
    if value not in ("true", "false"):
        raise ValueError(f"expected true or false, got {value!r}")
    return value == "true"


def _int(value: str) -> int:
    return int(value, 10)


def _json_dict(value: str) -> dict[str, Any]:
    out = json.loads(value)
    if not isinstance(out, dict):
        raise TypeError(f"expected a JSON object, got {value[:40]!r}")
    return out


def _json(value: Any) -> str:
    return json.dumps(value, allow_nan=False, sort_keys=True)


def schema_version_of(record: Record) -> str:
    """The raw ``schema_version`` entry ('' if absent), for the reader's version check."""
    return record.get("schema_version", "")


def check_schema_version(raw: str) -> str | None:
    """None if this code can read ``raw``, else the reason it cannot."""
    try:
        version = _int(raw)
    except ValueError:
        return f"unknown schema version {raw!r}"
    if version > SCHEMA_VERSION:
        return (f"schema version {version} is newer than this hapdata reads "
                f"({SCHEMA_VERSION}); upgrade hapdata")
    if version < 1:
        return f"unknown schema version {version}"
    return None


# --- episodes ------------------------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeContents:
    """What an episode file declares it holds (the reader checks the channels against it)."""

    has_scene: bool
    has_path: bool
    frame_count: int


def episode_record(episode: Episode) -> Record:
    """The ``hapdata.episode`` metadata record of an episode."""
    m = episode.metadata
    return {
        "schema_version": str(SCHEMA_VERSION),
        "episode_id": m.episode_id,
        "source": m.source,
        "source_kind": m.source_kind,
        "source_sha256": m.source_sha256,
        "source_frame": m.source_frame,
        "scenario": m.scenario,
        "scenario_params": _json(m.scenario_params),
        "licence": m.licence,
        "hapdata_version": m.hapdata_version,
        "grid": _json(episode.grid.to_dict()),
        "style": _json(episode.style.to_dict()),
        "has_scene": "true" if episode.scene is not None else "false",
        "has_path": "true" if episode.path is not None else "false",
        "frame_count": str(len(episode.frames)),
    }


def episode_of_record(
    record: Record,
) -> tuple[EpisodeMetadata, GridSpec, RasterStyle, EpisodeContents]:
    """Parse a ``hapdata.episode`` record (``KeyError``/``ValueError``/``TypeError``)."""
    metadata = EpisodeMetadata(
        episode_id=record["episode_id"],
        source=record["source"],
        source_kind=record["source_kind"],
        source_sha256=record["source_sha256"],
        source_frame=record["source_frame"],
        scenario=record["scenario"],
        scenario_params=_json_dict(record["scenario_params"]),
        licence=record["licence"],
        hapdata_version=record["hapdata_version"],
        schema_version=_int(record["schema_version"]),
    )
    contents = EpisodeContents(
        has_scene=_bool(record["has_scene"]),
        has_path=_bool(record["has_path"]),
        frame_count=_int(record["frame_count"]),
    )
    if contents.frame_count < 0:
        raise ValueError(f"negative frame_count {contents.frame_count}")
    grid = GridSpec.from_dict(_json_dict(record["grid"]))
    style = RasterStyle.from_dict(_json_dict(record["style"]))
    return metadata, grid, style, contents


# --- results -------------------------------------------------------------------------------


@dataclass(frozen=True)
class ResultContents:
    has_path: bool
    has_prediction: bool
    curve_points: int | None = None
    """Messages on ``/result/cost_curve``, one per point; None in results written before
    the curve was a series (one 2 x N table)."""


_STATS_FLOATS = ("planning_time_s", "time_to_first_solution_s", "final_cost", "path_length_m")


def result_record(result: PlanResult) -> Record:
    """The ``hapdata.result`` metadata record: ResultMetadata and the PlanStats scalars."""
    m, s = result.metadata, result.stats
    record = {
        "schema_version": str(SCHEMA_VERSION),
        "episode_id": m.episode_id,
        "episode_file": m.episode_file,
        "episode_sha256": m.episode_sha256,
        "stamp_ns": str(m.stamp_ns),
        "planner": m.planner,
        "cost": m.cost,
        "bias": repr(float(m.bias)),
        "seed": str(int(m.seed)),
        "model": m.model,
        "params": _json(m.params),
        "hapdata_version": m.hapdata_version,
        "success": "true" if s.success else "false",
        "iterations": str(s.iterations),
        "has_path": "true" if result.path is not None else "false",
        "has_prediction": "true" if result.prediction is not None else "false",
        "cost_curve_points": str(len(s.cost_curve_time_s)),
    }
    record.update({k: repr(float(getattr(s, k))) for k in _STATS_FLOATS})
    if result.prediction is not None:
        record["grid"] = _json(result.prediction.grid.to_dict())
    return record


def _float(value: str) -> float:
    """Inverse of ``repr(float)``: exact, including ``nan`` and ``inf``."""
    return float(value)


def result_of_record(record: Record) -> tuple[ResultMetadata, dict[str, Any], ResultContents,
                                              GridSpec | None]:
    """Parse a ``hapdata.result`` record: metadata, PlanStats scalars, contents, grid."""
    metadata = ResultMetadata(
        episode_id=record["episode_id"],
        episode_file=record["episode_file"],
        # (absent from results written before hapdata recorded them)
        episode_sha256=record.get("episode_sha256", ""),
        stamp_ns=_int(record.get("stamp_ns", "0")),
        planner=record["planner"],
        cost=record["cost"],
        bias=_float(record["bias"]),
        seed=_int(record["seed"]),
        model=record["model"],
        params=_json_dict(record["params"]),
        hapdata_version=record["hapdata_version"],
        schema_version=_int(record["schema_version"]),
    )
    stats: dict[str, Any] = {k: _float(record[k]) for k in _STATS_FLOATS}
    stats["success"] = _bool(record["success"])
    stats["iterations"] = _int(record["iterations"])
    points = record.get("cost_curve_points")
    contents = ResultContents(has_path=_bool(record["has_path"]),
                              has_prediction=_bool(record["has_prediction"]),
                              curve_points=None if points is None else _int(points))
    if contents.curve_points is not None and contents.curve_points < 0:
        raise ValueError(f"cost_curve_points {contents.curve_points} is negative")
    grid = GridSpec.from_dict(_json_dict(record["grid"])) if "grid" in record else None
    if contents.has_prediction and grid is None:
        raise ValueError("has_prediction is true but there is no grid entry")
    return metadata, stats, contents, grid


def stats_of(scalars: dict[str, Any], time_s: Any, cost: Any) -> PlanStats:
    """PlanStats from the record's scalars and the cost curve."""
    return PlanStats(cost_curve_time_s=time_s, cost_curve_cost=cost, **scalars)
