"""A social cost on disk: the weights (and feature shapes) a run folder holds.

A learner of the social cost's weights (``hapdata irl fit``: RTIRL, RLT) leaves
``RUN_DIR/social_cost.json`` in its run folder (declared an ``irl-run`` by its manifest);
``hapdata plan --model RUN_DIR`` resolves the folder as social-cost weights
(:mod:`hapdata.model.reference`) and plans on that social cost (uniform sampling, as the
authors' planner) instead of running a network. The file is the contract between the two,
so neither imports the other:

.. code-block:: text

    {"format": "hapdata.social-cost", "version": 1,
     "weights": {"goal": 0.1, "obstacle": 0.2, "front": 0.25, "back": 0.15, "side": 0.3},
     "shape": {...every SocialShape field...},
     "source": {"method": "rtirl", ...}}

``source`` is free-form provenance (the learner, its run); readers ignore it.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hapdata.errors import ConfigError, FileError
from hapdata.files import read_text, write_json
from hapdata.social import DEFAULT_SHAPE, SocialShape, SocialWeights

SOCIAL_MODEL_FILE = "social_cost.json"
"""The file of a run folder that makes it a social-cost model."""
SOCIAL_MODEL_FORMAT = "hapdata.social-cost"
SOCIAL_MODEL_VERSION = 1


@dataclass(frozen=True)
class SocialModel:
    """A social cost: the weights of the five features and their shapes."""

    weights: SocialWeights
    shape: SocialShape = DEFAULT_SHAPE
    source: dict[str, Any] = field(default_factory=dict)
    """Provenance (the learner and its settings); not used to plan."""

    def to_dict(self) -> dict[str, Any]:
        return {"format": SOCIAL_MODEL_FORMAT, "version": SOCIAL_MODEL_VERSION,
                "weights": self.weights.to_dict(), "shape": self.shape.to_dict(),
                "source": self.source}


def social_model_path(run_dir: str | os.PathLike[str]) -> Path:
    """``RUN_DIR/social_cost.json``."""
    return Path(run_dir) / SOCIAL_MODEL_FILE


def write_social_model(run_dir: str | os.PathLike[str], model: SocialModel) -> Path:
    """Write ``RUN_DIR/social_cost.json`` (atomically)."""
    return write_json(social_model_path(run_dir), model.to_dict(), what="the social cost")


def load_social_model(run_dir: str | os.PathLike[str]) -> SocialModel:
    """The social cost of ``run_dir``; :class:`FileError` naming the file when it is not one."""
    path = social_model_path(run_dir)
    text = read_text(path, what="the social cost")
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise FileError(path, f"not JSON: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != SOCIAL_MODEL_FORMAT:
        raise FileError(path, f"not a hapdata social cost (format "
                              f"{data.get('format') if isinstance(data, dict) else None!r})")
    if data.get("version") != SOCIAL_MODEL_VERSION:
        raise FileError(path, f"social cost version {data.get('version')!r}; this hapdata "
                              f"reads version {SOCIAL_MODEL_VERSION}")
    try:
        weights = SocialWeights.from_dict(dict(data["weights"]))
        shape = SocialShape.from_dict(dict(data.get("shape", {})))
    except (KeyError, TypeError, ValueError, ConfigError) as exc:
        raise FileError(path, f"bad social cost: {exc}") from exc
    source = data.get("source", {})
    return SocialModel(weights, shape, source if isinstance(source, dict) else {})
