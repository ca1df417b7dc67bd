"""Mergeable statistics of an episode table: counts, sums, minima and maxima.

Two :class:`IndexStats` of disjoint sets of episodes merge into the stats of their union, so
stats can be computed per worker, per folder or per day and combined without the rows.
NaN values (a metric that does not apply, e.g. the path length of a grid-only episode) are
left out of a field's count, sum, minimum and maximum.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

STAT_FIELDS = ("n_people", "n_obstacle_points", "path_length_m", "straight_line_m",
               "goal_distance_m", "min_person_distance_m", "min_obstacle_distance_m",
               "duration_s")
"""The numeric index columns summarised by :class:`IndexStats`."""


@dataclass(frozen=True)
class FieldStats:
    """Count, sum, min and max of the finite values of one column."""

    count: int = 0
    sum: float = 0.0
    min: float = math.inf
    max: float = -math.inf

    @classmethod
    def of(cls, values: Iterable[float]) -> FieldStats:
        vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
        if not vals:
            return cls()
        return cls(len(vals), math.fsum(vals), min(vals), max(vals))

    def merge(self, other: FieldStats) -> FieldStats:
        return FieldStats(self.count + other.count, self.sum + other.sum,
                          min(self.min, other.min), max(self.max, other.max))

    @property
    def mean(self) -> float:
        return self.sum / self.count if self.count else math.nan

    def to_dict(self) -> dict[str, Any]:
        return {"count": self.count, "sum": self.sum,
                "min": self.min if self.count else None, "max": self.max if self.count else None}


def _merge_counts(a: Mapping[str, int], b: Mapping[str, int]) -> dict[str, int]:
    out = dict(a)
    for k, v in b.items():
        out[k] = out.get(k, 0) + v
    return dict(sorted(out.items()))


@dataclass(frozen=True)
class IndexStats:
    """Summary of a set of episodes (see the module docstring)."""

    n_episodes: int = 0
    """Episodes counted."""
    n_with_scene: int = 0
    """Of which with a scene (bag or synthetic episodes; image pairs have none)."""
    by_kind: dict[str, int] = field(default_factory=dict)
    """Episodes per ``source_kind``."""
    by_scenario: dict[str, int] = field(default_factory=dict)
    """Episodes per scenario id ('' for unknown)."""
    fields: dict[str, FieldStats] = field(default_factory=dict)
    """Per numeric column (:data:`STAT_FIELDS`)."""

    @classmethod
    def of_rows(cls, rows: Iterable[Mapping[str, Any]]) -> IndexStats:
        """The stats of index rows (dicts with the index's columns)."""
        rows = list(rows)
        by_kind: dict[str, int] = {}
        by_scenario: dict[str, int] = {}
        for r in rows:
            by_kind[str(r["source_kind"])] = by_kind.get(str(r["source_kind"]), 0) + 1
            by_scenario[str(r["scenario"])] = by_scenario.get(str(r["scenario"]), 0) + 1
        return cls(
            n_episodes=len(rows),
            n_with_scene=sum(bool(r["has_scene"]) for r in rows),
            by_kind=dict(sorted(by_kind.items())),
            by_scenario=dict(sorted(by_scenario.items())),
            fields={f: FieldStats.of(r[f] for r in rows) for f in STAT_FIELDS},
        )

    def merge(self, other: IndexStats) -> IndexStats:
        """The stats of the union of two disjoint sets of episodes."""
        names = list(dict.fromkeys([*self.fields, *other.fields]))
        return IndexStats(
            n_episodes=self.n_episodes + other.n_episodes,
            n_with_scene=self.n_with_scene + other.n_with_scene,
            by_kind=_merge_counts(self.by_kind, other.by_kind),
            by_scenario=_merge_counts(self.by_scenario, other.by_scenario),
            fields={n: self.fields.get(n, FieldStats()).merge(other.fields.get(n, FieldStats()))
                    for n in names},
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return {"n_episodes": self.n_episodes, "n_with_scene": self.n_with_scene,
                "by_kind": self.by_kind, "by_scenario": self.by_scenario,
                "fields": {k: v.to_dict() for k, v in self.fields.items()}}
