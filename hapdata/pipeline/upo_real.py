"""``hapdata reproduce upo-real``: the paper's comparison on its real demonstrations.

Steps (each resumable, :mod:`hapdata.pipeline.steps`): ingest the bags present under
``--bags`` (profile ``upo``), index them, apply the paper's three split lists
(``datasets/upo_real_trajs.toml``: 250 learning / 50 test bags each); then for each asked
set with learning and test bags present: train the FCN on its learning bags (a tenth of
them carved out for validation) and learn the social cost's weights with RTIRL and RLT on
the same bags (:mod:`hapdata.pipeline.irl`), plan on its test bags with FCN+RRT*, uniform
RRT* on the RTIRL and RLT weights, on the hand-set social cost and on length
(:mod:`hapdata.pipeline.experiment`), and with the authors' published model of the set
through the same planner when ``published`` holds it; finally one report over every set run
(:mod:`hapdata.eval`): per set the mean μ ± standard error of every approach, the CDF of μ
and the CDF of the feature-count difference (the paper's three figures), compared episode
by episode with the published model (or, without one, with the social-cost baseline). A set
is left out, with a line saying why, when fewer than ``min_learning`` of its learning bags
or none of its test bags are present.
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
from hapdata.pipeline.data import default_recipe, index_step, recipe_split_step
from hapdata.pipeline.eval_step import eval_step
from hapdata.pipeline.experiment import run_set
from hapdata.pipeline.irl import IRL_APPROACHES
from hapdata.pipeline.medirl import MEDIRL_APPROACH
from hapdata.pipeline.outcome import PipelineResult
from hapdata.pipeline.setup import (
    BASELINE,
    PAPER_APPROACHES,
    PUBLISHED_APPROACH,
    REAL_PLANNER,
    REAL_TRAINING,
    Layout,
    RunOptions,
    check_models,
)
from hapdata.pipeline.steps import Steps

PAPER_SETS = ("set1", "set2", "set3")
RECIPE = "upo_real_trajs.toml"
APPROACHES = (*PAPER_APPROACHES, *IRL_APPROACHES, MEDIRL_APPROACH)
"""What ``reproduce upo-real`` compares: the paper's FCN+RRT*, its IRL baselines (RTIRL,
RLT), uniform RRT* on the hand-set social cost and on length, and on the cost map the medirl
objective learns (docs/medirl.md)."""


@dataclass(frozen=True)
class UpoRealOptions:
    """What ``hapdata reproduce upo-real`` does; saved as ``OUT/reproduce.json``."""

    bags: tuple[Path, ...]
    """Folders or files of the authors' bags (any subset of the 300)."""
    out: Path
    """Output root (:class:`~hapdata.pipeline.experiment.Layout`)."""
    sets: tuple[str, ...] = PAPER_SETS
    """The paper's sets to run."""
    recipe: Path | None = None
    """The split recipe (default: the source tree's ``datasets/upo_real_trajs.toml``)."""
    min_learning: int = 2
    """Fewest learning bags present for a set to be trained."""
    run: RunOptions = field(default_factory=lambda: RunOptions(**REAL_PLANNER,
                                                               **REAL_TRAINING))
    """Training and planning settings (default: the paper's training started from the
    shipped synthetic pretraining with early stopping, :data:`REAL_TRAINING`, and FCN+RRT*
    planning on the prediction scaled by its maximum, :data:`REAL_PLANNER`)."""
    published: Path | None = None
    """Folder of the authors' published models (``real_set1.h5`` ...): each set present
    there is also planned with its published model (approach ``published-rrtstar``), through
    the same planner, and the report compares every approach with it episode by episode."""

    def __post_init__(self) -> None:
        check_fields(self)
        bad = [s for s in self.sets if s not in PAPER_SETS]
        if bad:
            raise ConfigError(f"--sets: unknown set {bad[0]!r} (the paper's: 1, 2, 3)")
        if self.min_learning < 2:
            raise ConfigFieldError("min_learning", f"expected an integer ≥ 2 (one to learn "
                                   f"from, one to validate), got {self.min_learning}",
                                   "UpoRealOptions")

    def to_dict(self) -> dict[str, Any]:
        return {"pipeline": "upo-real", "bags": [str(b) for b in self.bags],
                "out": str(self.out), "sets": list(self.sets),
                "recipe": None if self.recipe is None else str(self.recipe),
                "min_learning": self.min_learning, "run": asdict(self.run),
                "published": None if self.published is None else str(self.published)}


def bag_fingerprint(bags: tuple[Path, ...]) -> list[list[Any]]:
    """Name, size and mtime of every bag found: a changed or added bag re-runs ingest."""
    from hapdata.ingest import find_sources

    out = []
    for src in find_sources(list(bags)):
        st = src.path.stat()
        out.append([src.path.name, st.st_size, st.st_mtime_ns])
    return sorted(out)


def published_name(test_set: str) -> str:
    """The file name of the authors' published model of a set: ``real_set1.h5``."""
    return f"real_{test_set}.h5"


def published_model(folder: Path | None, test_set: str) -> Path | None:
    """The published model of ``test_set`` in ``folder``, if it is there."""
    if folder is None:
        return None
    if not folder.is_dir():
        raise ConfigError(f"{folder}: --published must be a folder of the authors' models "
                          f"({published_name('set1')}, ...)")
    path = folder / published_name(test_set)
    return path if path.is_file() else None


def reproduce_upo_real(options: UpoRealOptions, *,
                       say: Callable[[str], None] = print) -> PipelineResult:
    """Run (or resume) the whole comparison; see the module docstring."""
    t0 = time.perf_counter()
    layout = Layout(options.out)
    run = options.run
    recipe = default_recipe(RECIPE, options.recipe)
    check_models(run)  # every model option, before the first step
    for name in options.sets:
        published = published_model(options.published, name)
        if published is not None:
            from hapdata.model.reference import resolve_model

            resolve_model(published, kinds=("path-prediction",), what="--published")
    steps = Steps(layout.steps, say=say)
    claim_folder(layout.root, "reproduce", command="hapdata reproduce")
    write_json(layout.root / "reproduce.json", options.to_dict())

    def ingest() -> dict[str, Any]:
        from hapdata.ingest import IngestOptions, ingest_rosbags, load_profile

        report = ingest_rosbags(list(options.bags),
                                IngestOptions(layout.episodes, load_profile("upo")),
                                workers=run.workers, progress=run.progress)
        for line in report.summary_lines():
            steps.say(f"       {line}")
        if not report.outcomes:
            raise ConfigError(f"no bag could be ingested from {', '.join(map(str, options.bags))}")
        # Outputs that do not depend on what an earlier run wrote already, so that a re-run
        # of an incomplete ingest keeps the digest the later steps were made with.
        return {"episodes": sorted(o.episode_id for o in report.outcomes),
                "failed": [f.error for f in report.failures], "incomplete": not report.ok}

    ingested = steps.run("ingest", {"bags": bag_fingerprint(options.bags), "profile": "upo"},
                         ingest, expect=[layout.episodes / "ingest.json"])
    indexed = index_step(steps, layout.episodes, ingested.digest, workers=run.workers,
                         progress=run.progress)
    split = recipe_split_step(steps, layout.episodes, recipe, indexed.digest)
    present: dict[str, dict[str, list[int]]] = split.outputs["splits"]
    ran, left_out, digests = [], [], []
    results: list[Path] = []
    for name in options.sets:
        parts = present.get(name, {})
        learning, test = parts.get("train", [0, 0]), parts.get("test", [0, 0])
        if learning[0] < options.min_learning or test[0] == 0:
            left_out.append(f"{name}: {learning[0]} of {learning[1]} learning and {test[0]} "
                            f"of {test[1]} test bags present (need ≥ {options.min_learning} "
                            f"and ≥ 1)")
            steps.say(f"[skip] {left_out[-1]}")
            continue
        model_file = published_model(options.published, name)
        if options.published is not None and model_file is None:
            steps.say(f"[note] {name}: no published model {published_name(name)} in "
                      f"{options.published}")
        approaches = (*APPROACHES, *([PUBLISHED_APPROACH] if model_file else []))
        records = run_set(steps, layout, name, split=name, options=run, upstream=split.digest,
                          approaches=approaches, published=model_file)
        digests += [r.digest for r in records]
        ran.append(name)
        results += [layout.results(name, a.name) for a in approaches]
    if not ran:
        raise ConfigError("no set could be run: " + "; ".join(left_out))
    with_published = any(p.name == PUBLISHED_APPROACH.name for p in results)
    report = eval_step(steps, layout, results, digests,
                       title="hapdata reproduce upo-real (Pérez-Higueras et al., ICRA 2018)",
                       workers=run.workers, progress=run.progress,
                       baseline=PUBLISHED_APPROACH.name if with_published else BASELINE)
    return PipelineResult(layout, tuple(steps.records), tuple(ran), tuple(left_out),
                          Path(report.outputs["report"]), time.perf_counter() - t0)
