"""The metrics of one planning result against its demonstration: a
:class:`~hapdata.results.PathMetrics` (one row of ``metrics.csv``).

Everything is in the scene frame, metres. The **demonstration** is the episode's demonstrated
path cut at the window's edge (:func:`hapdata.raster.clip_path_to_window`, the path the
label draws): the planner plans inside the 10 m x 10 m window, so the path outside it is
not what it is compared with.

- ``mu_m``: the paper's μ (:func:`hapdata.metrics.mu`): the symmetric mean closest-point
  distance, both paths resampled every ``spacing_m`` (0.05 m) so point density does not
  bias it.
- ``mu_far``: 1 where μ exceeds :data:`~hapdata.eval.catalog.FAR_MU_M` (0.6 m), else 0
  (NaN without μ): its mean is the share of plans that went another way than the
  demonstrator (passed the people on the other side, took another route).
- ``F_<feature>_m``: the paper's feature counts ``F(ζ)`` (:func:`hapdata.social.feature_count`,
  the trapezoid rule over the five social features) of the path resampled every
  ``spacing_m``, so a path of few long edges and a dense trajectory integrate alike;
  ``dF_<feature>_m`` = ``F(ζ) − F(ζ_demo)``; ``feature_diff_m`` = ``Σ |dF|`` (the L1 norm:
  the paper writes ``|F(ζ_demo) − F(ζ)|`` without naming the norm).
- ``grid_mse``: mean over the pixels of ``(prediction − label)²``, label 1 on the path pixels
  (:func:`hapdata.raster.encode_label`), 0 elsewhere: the training MSE of the paper.
- ``length_ratio``: planned length over the demonstration's.
- ``min_person_distance_m``: the smallest distance from the path (its segments, exactly) to a
  person's centre; NaN in a scene without people.
- ``intimate_share`` / ``personal_share``: the share of the path's length that lies within
  0.45 m / 1.2 m of a person's centre (exact segment-circle intersections); 0 without people.
- ``social_cost``: ``∫ c ds`` of :func:`hapdata.social.social_cost` along the resampled path
  (the objective of the ``rrtstar-social`` baseline, dimensionless metres).
- ``success``, ``planning_time_s``, ``time_to_first_solution_s``, ``iterations``,
  ``final_cost``: the planner's own stats.

A metric that does not apply is NaN: path metrics of a failed plan, ``grid_mse`` without a
prediction, scene metrics of a grid-only episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hapdata.config import NonNegative, Positive, check_fields
from hapdata.episode import Episode
from hapdata.eval.catalog import (
    FAR_MU_M,
    FEATURE_COUNT_COLUMNS,
    FEATURE_DIFF_COLUMNS,
    INTIMATE_ZONE_M,
    PERSONAL_ZONE_M,
)
from hapdata.metrics import (
    DEFAULT_SPACING_M,
    length_within,
    mu,
    path_length,
    polyline_point_distance,
    resample_polyline,
)
from hapdata.raster import clip_path_to_window, encode_label
from hapdata.results import PathMetrics, PlanResult
from hapdata.scene import Scene
from hapdata.social import DEFAULT_SHAPE, SocialShape, feature_count, social_cost

FloatArray = npt.NDArray[np.float64]
Row = dict[str, float]
"""Metric name to value."""

NAN = math.nan


@dataclass(frozen=True)
class MeasureOptions:
    """How paths are measured (the defaults are the report's)."""

    spacing_m: Positive = DEFAULT_SPACING_M
    """Resampling spacing of μ, the feature counts and the social cost, metres."""
    intimate_m: NonNegative = INTIMATE_ZONE_M
    """Radius of the intimate zone around a person's centre, metres."""
    personal_m: NonNegative = PERSONAL_ZONE_M
    """Radius of the personal zone around a person's centre, metres."""
    shape: SocialShape = DEFAULT_SHAPE
    """Shapes of the social features (the authors')."""

    def __post_init__(self) -> None:
        check_fields(self)


DEFAULT_OPTIONS = MeasureOptions()


def demonstration_path(episode: Episode) -> FloatArray | None:
    """The demonstrated path cut at the window's edge; None when the episode has none."""
    if episode.path is None or len(episode.path) == 0:
        return None
    clipped: FloatArray = clip_path_to_window(episode.path.xy_m, episode.grid)
    return clipped


def _integral(xy: FloatArray, values: FloatArray) -> float:
    """Trapezoid rule of per-point ``values`` along the polyline ``xy``."""
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    return float((0.5 * (values[:-1] + values[1:]) * seg).sum())


def path_feature_count(xy_m: npt.ArrayLike, scene: Scene,
                       options: MeasureOptions = DEFAULT_OPTIONS) -> FloatArray:
    """The report's feature count ``F(ζ)`` ``(5,)`` of a path:
    :func:`hapdata.social.feature_count` of the path resampled every ``options.spacing_m``
    (the ``F_*`` columns; the IRL learners match these counts)."""
    dense = resample_polyline(np.asarray(xy_m, dtype=np.float64).reshape(-1, 2),
                              options.spacing_m)
    return feature_count(dense, scene, options.shape)


def path_measures(xy_m: npt.ArrayLike, scene: Scene | None,
                  options: MeasureOptions = DEFAULT_OPTIONS) -> Row:
    """What a path says on its own: length, proximity to people, social cost and features
    (the ``F_*`` columns). Scene metrics are NaN without a scene."""
    xy = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
    length = path_length(xy)
    row: Row = {"path_length_m": length}
    if scene is None:
        row.update({"min_person_distance_m": NAN, "intimate_share": NAN,
                    "personal_share": NAN, "social_cost": NAN})
        row.update(dict.fromkeys(FEATURE_COUNT_COLUMNS, NAN))
        return row
    people = scene.people.xy_m
    row["min_person_distance_m"] = polyline_point_distance(xy, people)
    for key, radius in (("intimate_share", options.intimate_m),
                        ("personal_share", options.personal_m)):
        row[key] = length_within(xy, people, radius) / length if length > 0 else NAN
    dense = resample_polyline(xy, options.spacing_m)
    counts = path_feature_count(xy, scene, options)
    row.update(zip(FEATURE_COUNT_COLUMNS, map(float, counts), strict=True))
    row["social_cost"] = (_integral(dense, social_cost(dense, scene, shape=options.shape))
                          if len(dense) >= 2 else 0.0)
    return row


def grid_mse(prediction: npt.ArrayLike, label_u8: npt.ArrayLike) -> float:
    """Mean over the pixels of ``(prediction − label)²``, the label 1 on the path, else 0."""
    p = np.asarray(prediction, dtype=np.float64)
    y = encode_label(label_u8)[..., 0, :, :].astype(np.float64)
    if p.shape != y.shape:
        raise ValueError(f"grid_mse: prediction {p.shape} and label {y.shape} differ in shape")
    return float(np.mean((p - y) ** 2))


def demonstration_measures(episode: Episode, options: MeasureOptions = DEFAULT_OPTIONS) -> Row:
    """:func:`path_measures` of the episode's demonstration (NaN without a path)."""
    demo = demonstration_path(episode)
    if demo is None:
        return path_measures(np.zeros((0, 2)), None, options) | {"path_length_m": NAN}
    return path_measures(demo, episode.scene, options)


def measure_result(result: PlanResult, episode: Episode,
                   options: MeasureOptions = DEFAULT_OPTIONS, *,
                   approach: str = "") -> PathMetrics:
    """Every metric of ``result`` against ``episode`` (see the module docstring), with the
    demonstration's own :func:`path_measures` under ``demo_*`` keys."""
    stats = result.stats
    row: Row = {
        "success": float(stats.success),
        "planning_time_s": stats.planning_time_s,
        "time_to_first_solution_s": stats.time_to_first_solution_s,
        "iterations": float(stats.iterations),
        "final_cost": stats.final_cost,
        # (a learned cost map, recorded as the prediction of its plans, is no path grid)
        "grid_mse": (grid_mse(result.prediction.values, episode.label_grid)
                     if result.prediction is not None
                     and not result.metadata.params.get("cost_map") else NAN),
    }
    demo_xy = demonstration_path(episode)
    demo = demonstration_measures(episode, options)
    path_ok = stats.success and result.path is not None and len(result.path) > 0
    if path_ok and result.path is not None:
        plan_xy = result.path.xy_m
        plan = path_measures(plan_xy, episode.scene, options)
    else:
        plan_xy = None
        plan = dict.fromkeys(demo, NAN)
    row.update(plan)
    row["mu_m"] = (mu(plan_xy, demo_xy, options.spacing_m)
                   if plan_xy is not None and demo_xy is not None else NAN)
    row["mu_far"] = float(row["mu_m"] > FAR_MU_M) if math.isfinite(row["mu_m"]) else NAN
    demo_len = demo["path_length_m"]
    row["length_ratio"] = (plan["path_length_m"] / demo_len
                           if math.isfinite(demo_len) and demo_len > 0 else NAN)
    diffs = [plan[f] - demo[f] for f in FEATURE_COUNT_COLUMNS]
    row.update(zip(FEATURE_DIFF_COLUMNS, diffs, strict=True))
    row["feature_diff_m"] = float(np.sum(np.abs(diffs))) if all(map(math.isfinite, diffs)) \
        else NAN
    row.update({f"demo_{k}": v for k, v in demo.items()})
    return PathMetrics(result.metadata.episode_id, approach, row)
