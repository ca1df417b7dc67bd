"""``hapdata reproduce synthetic-paper``: the paper's pipeline on its synthetic dataset.

Steps: build the recipe's dataset (``datasets/synthetic_paper.toml``: 10,500 scenes in the
authors' four maps with an RRT* expert on the social cost; ``n`` shrinks it, its split
parts in proportion), index it, train on its learning part (validating on its validation
part), plan on its test part with the three approaches, report. The test set is labelled
by the recipe's split name (``paper``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from hapdata.config import check_fields
from hapdata.errors import ConfigError, ConfigFieldError
from hapdata.files import write_json
from hapdata.manifest import claim_folder
from hapdata.pipeline.data import default_recipe, file_digest, index_step
from hapdata.pipeline.eval_step import eval_step
from hapdata.pipeline.experiment import run_set
from hapdata.pipeline.medirl import MEDIRL_APPROACH
from hapdata.pipeline.outcome import PipelineResult
from hapdata.pipeline.setup import PAPER_APPROACHES, Layout, RunOptions, check_models
from hapdata.pipeline.steps import Steps

RECIPE = "synthetic_paper.toml"


@dataclass(frozen=True)
class SyntheticOptions:
    """What ``hapdata reproduce synthetic-paper`` does; saved as ``OUT/reproduce.json``."""

    out: Path
    """Output root (:class:`~hapdata.pipeline.experiment.Layout`)."""
    n: int | None = None
    """Episodes to generate (None: the recipe's 10,500)."""
    recipe: Path | None = None
    """The synth recipe (default: the source tree's ``datasets/synthetic_paper.toml``)."""
    map_dir: Path | None = None
    """Folder of the recipe's maps (default: the recipe's ``map_dir``)."""
    expert: str | None = None
    """Expert planner override (``rrtstar``, as the paper, or ``grid``, faster)."""
    run: RunOptions = field(default_factory=RunOptions)
    """Training and planning settings."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.n is not None and self.n < 3:
            raise ConfigFieldError("n", f"expected at least 3 episodes (train, val, test), "
                                   f"got {self.n}", "SyntheticOptions")

    def to_dict(self) -> dict[str, Any]:
        return {"pipeline": "synthetic-paper", "out": str(self.out), "n": self.n,
                "recipe": None if self.recipe is None else str(self.recipe),
                "map_dir": None if self.map_dir is None else str(self.map_dir),
                "expert": self.expert, "run": asdict(self.run)}


def reproduce_synthetic(options: SyntheticOptions, *,
                        say: Callable[[str], None] = print) -> PipelineResult:
    """Run (or resume) the synthetic comparison; see the module docstring."""
    from hapdata.synth.recipe import build_recipe, load_synth_recipe, with_overrides

    t0 = time.perf_counter()
    layout = Layout(options.out)
    run = options.run
    recipe_path = default_recipe(RECIPE, options.recipe)
    recipe = load_synth_recipe(recipe_path)
    if not recipe.split_name:
        raise ConfigError(f"{recipe_path}: the recipe has no [split]; reproduce needs one")
    config = with_overrides(recipe.config, expert=options.expert)
    check_models(run)  # every model option, before the first step
    steps = Steps(layout.steps, say=say)
    claim_folder(layout.root, "reproduce", command="hapdata reproduce")
    write_json(layout.root / "reproduce.json", options.to_dict())

    def synth() -> dict[str, Any]:
        build = build_recipe(recipe, layout.episodes, n=options.n, config=config,
                             map_dir=options.map_dir, workers=run.workers,
                             progress=run.progress)
        report = build.report
        for failure in report.failures:
            steps.say(f"       failed: {failure}")
        sizes = {k: len(v) for k, v in build.split.parts.items()} if build.split else {}
        steps.say(f"       {len(report.episodes)} episodes; split {recipe.split_name}: {sizes}")
        return {"episodes": len(report.episodes), "split": sizes,
                "failed": [f.error for f in report.failures], "incomplete": not report.ok}

    made = steps.run("synth", {"recipe": str(recipe_path),
                               "recipe_sha256": file_digest(recipe_path), "n": options.n,
                               "expert": options.expert,
                               "map_dir": None if options.map_dir is None
                               else str(options.map_dir)}, synth,
                     expect=[layout.episodes / "synth.json",
                             layout.episodes / "splits" / f"{recipe.split_name}.json"])
    indexed = index_step(steps, layout.episodes, made.digest, workers=run.workers,
                         progress=run.progress)
    name = recipe.split_name
    approaches = (*PAPER_APPROACHES, MEDIRL_APPROACH)
    records = run_set(steps, layout, name, split=name, options=run,
                      upstream=indexed.digest, approaches=approaches)
    report = eval_step(steps, layout, [layout.results(name, a.name) for a in approaches],
                       [r.digest for r in records],
                       title="hapdata reproduce synthetic-paper", workers=run.workers,
                       progress=run.progress)
    return PipelineResult(layout, tuple(steps.records), (name,), (),
                          Path(report.outputs["report"]), time.perf_counter() - t0)
