"""The dataset steps shared by the pipelines: index a folder of episodes, apply split
recipes, and find the recipes that ship with hapdata's source tree."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from hapdata.errors import ConfigError
from hapdata.pipeline.steps import StepRecord, Steps
from hapdata.progress import ProgressMode

DATASETS_DIR = Path(__file__).resolve().parents[2] / "datasets"
"""``datasets/`` of the source tree (the recipes; absent from a wheel)."""


def default_recipe(name: str, given: Path | None) -> Path:
    """``given``, else ``datasets/<name>`` of the source tree (``ConfigError`` if absent)."""
    path = given if given is not None else DATASETS_DIR / name
    if not path.is_file():
        raise ConfigError(f"{path}: no such recipe; pass --recipe FILE (hapdata's "
                          f"datasets/{name})")
    return path


def file_digest(path: Path) -> str:
    """SHA-256 (hex, 16 characters) of a file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def index_step(steps: Steps, dataset_dir: Path, upstream: str, *, workers: int | None,
               progress: ProgressMode) -> StepRecord:
    """``hapdata index`` of the dataset folder."""

    def work() -> dict[str, Any]:
        from hapdata.dataset import index_dataset

        result = index_dataset(dataset_dir, workers=workers, progress=progress)
        for line in result.failures:
            steps.say(f"       not indexed: {line}")
        return {"episodes": len(result.table), "failed": [f.error for f in result.failures]}

    return steps.run("index", {"dataset": str(dataset_dir), "upstream": upstream}, work,
                     expect=[dataset_dir / "index.parquet"])


def recipe_split_step(steps: Steps, dataset_dir: Path, recipe: Path,
                      upstream: str) -> StepRecord:
    """``hapdata split --recipe``: every split of a list recipe, with what of each part's
    list is present (``outputs["splits"][name][part] = [found, listed]``)."""

    def work() -> dict[str, Any]:
        from hapdata.dataset import load_index, load_recipe, write_split
        from hapdata.dataset.recipe import recipe_splits

        made: dict[str, dict[str, list[int]]] = {}
        for split, matches in recipe_splits(load_index(dataset_dir), load_recipe(recipe)):
            write_split(dataset_dir, split)
            made[split.name] = {m.part: [m.found, m.listed] for m in matches}
            steps.say("       " + split.name + ": " + ", ".join(
                f"{m.part} {m.found} of {m.listed}" for m in matches) + " present")
        return {"splits": made}

    from hapdata.dataset import load_recipe

    names = load_recipe(recipe).splits
    return steps.run("split", {"recipe": str(recipe), "recipe_sha256": file_digest(recipe),
                               "upstream": upstream}, work,
                     expect=[dataset_dir / "splits" / f"{n}.json" for n in names])
