"""hapdata.pipeline: the end-to-end runs, ``hapdata reproduce`` and ``hapdata demo``.

Each is a chain of resumable steps (:mod:`~hapdata.pipeline.steps`: a done-marker per
finished step, skipped on the next run): data (ingest or synth, index, split), then per test
set the FCN's training and the three approaches' plans
(:mod:`~hapdata.pipeline.experiment`), then one :mod:`hapdata.eval` report.
:func:`reproduce_upo_real` runs the paper's real-data comparison on the authors' bags,
:func:`reproduce_synthetic` its synthetic one, :func:`run_demo` a small built-in default.
"""

from hapdata.pipeline.demo import (
    DEMO_APPROACHES,
    SIZES,
    DemoSize,
    approach_lines,
    artefact_lines,
    resolve_size,
    run_demo,
)
from hapdata.pipeline.experiment import run_set
from hapdata.pipeline.outcome import PipelineResult
from hapdata.pipeline.setup import (
    BASELINE,
    PAPER_APPROACHES,
    PUBLISHED_APPROACH,
    REAL_PLANNER,
    REAL_TRAINING,
    Approach,
    Layout,
    RunOptions,
)
from hapdata.pipeline.steps import StepRecord, Steps
from hapdata.pipeline.synthetic import SyntheticOptions, reproduce_synthetic
from hapdata.pipeline.upo_real import PAPER_SETS, UpoRealOptions, reproduce_upo_real

__all__ = [
    "BASELINE",
    "DEMO_APPROACHES",
    "PAPER_APPROACHES",
    "PAPER_SETS",
    "PUBLISHED_APPROACH",
    "REAL_PLANNER",
    "REAL_TRAINING",
    "SIZES",
    "Approach",
    "DemoSize",
    "Layout",
    "PipelineResult",
    "RunOptions",
    "StepRecord",
    "Steps",
    "SyntheticOptions",
    "UpoRealOptions",
    "approach_lines",
    "artefact_lines",
    "reproduce_synthetic",
    "reproduce_upo_real",
    "resolve_size",
    "run_demo",
    "run_set",
]
