"""``hapdata demo``: the whole toolkit on a small built-in default, in a few minutes.

Steps (resumable, like ``hapdata reproduce``): synthetic episodes generated on the spot
(procedural rooms, corridors and halls: no data files needed; the grid expert on the social
cost), indexed and split at random (80 / 10 / 10 %), a short training of the paper's FCN,
planning on the test episodes with the three approaches of :data:`DEMO_APPROACHES` (an
iteration budget, not a time budget, so the plans do not depend on the machine's speed),
the evaluation report, and a Rerun recording of a few test episodes with their three plans
and the training run.

The demo's labels come from an expert planning on the social cost, so RRT* on that same
cost is an **oracle** here (it plans on the expert's own cost), not a baseline: the demo
names it ``oracle-social`` and compares against ``rrtstar-length``, the planner that knows
nothing of people. (On real demonstrations, ``hapdata reproduce upo-real``, the social cost is only
the authors' guess at what people mind, and ``rrtstar-social`` is a true baseline.) The
report and the final message say what each approach is and what to look at
(:data:`GUIDE`). :data:`SIZES` are the presets: ``small`` (the default, a few minutes
on two cores) and ``tiny`` (CI: well under a minute of work); ``HAPDATA_DEMO_SIZE`` picks
one when ``--size`` is not given.
"""

from __future__ import annotations

import os
import textwrap
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from hapdata.errors import ConfigError
from hapdata.files import walk_mcap, write_json
from hapdata.manifest import claim_folder
from hapdata.pipeline.data import index_step
from hapdata.pipeline.eval_step import eval_step
from hapdata.pipeline.experiment import run_set
from hapdata.pipeline.outcome import PipelineResult
from hapdata.pipeline.setup import Approach, Layout, RunOptions
from hapdata.pipeline.steps import StepRecord, Steps
from hapdata.progress import ProgressMode

SIZE_ENV = "HAPDATA_DEMO_SIZE"
"""Environment variable naming the preset when ``size`` is not given."""
SPLIT = "demo"
RECORDING = "demo.rrd"

DEMO_APPROACHES = (
    Approach("fcn-rrtstar", "prediction", True,
             description="the paper's method: RRT* on the FCN's predicted path (its cost, "
                         "and 70 % of its samples)"),
    Approach("oracle-social", "social", False,
             description="the oracle: RRT* on the expert's own cost (the social cost the "
                         "demo's labels were planned on), the floor to approach, not a "
                         "baseline to beat"),
    Approach("rrtstar-length", "length", False,
             description="the baseline: RRT* on path length, blind to people"),
)
"""What the demo plans with: the method, the oracle and the people-blind baseline."""
BASELINE = "rrtstar-length"
"""The approach the demo's report compares the others with, episode by episode."""

GUIDE = ("What to look at: μ, the mean distance (m) between a plan and the demonstrated "
         "path, lower is closer to the expert. fcn-rrtstar should come below "
         "rrtstar-length (it has learnt something of where the expert goes around people) "
         "and towards "
         "oracle-social, which plans on the very cost the labels came from: the gap to the "
         "oracle is what the short training has not learnt yet. The intimate / personal "
         "zone shares say how much of each path runs close to people. In the recording, "
         "each episode shows the demonstration and the three plans over the scene.")
"""The report's and the final message's explanation of the comparison."""
TINY_NOTE = ("At --size tiny (a couple of test episodes, one epoch) the numbers only show "
             "that everything runs; the default size shows the comparison.")


@dataclass(frozen=True)
class DemoSize:
    """A preset of the demo."""

    episodes: int
    """Synthetic episodes (80 % to learn from, 10 % validation, 10 % test)."""
    epochs: int
    """Training epochs."""
    iterations: int
    """RRT* iterations per plan."""
    recorded: int
    """Test episodes (with their plans) in the Rerun recording."""


SIZES = {
    "tiny": DemoSize(episodes=20, epochs=1, iterations=3000, recorded=2),
    "small": DemoSize(episodes=120, epochs=10, iterations=20000, recorded=5),
}
"""``small``: the default; ``tiny``: for CI."""
DEFAULT_SIZE = "small"


def resolve_size(size: str | None) -> str:
    """``size``, else ``$HAPDATA_DEMO_SIZE``, else ``small``; checked."""
    name = size or os.environ.get(SIZE_ENV) or DEFAULT_SIZE
    if name not in SIZES:
        raise ConfigError(f"demo size {name!r}: expected one of {', '.join(SIZES)} "
                          f"(--size or ${SIZE_ENV})")
    return name


def recording_step(steps: Steps, layout: Layout, episodes: list[Path],
                   upstream: list[str]) -> StepRecord:
    """A Rerun recording of ``episodes`` with their plans and the training run."""
    target = layout.root / RECORDING
    results = [layout.results(SPLIT, a.name) / e.name for a in DEMO_APPROACHES
               for e in episodes]
    paths = [*episodes, *(r for r in results if r.is_file()), layout.model(SPLIT)]

    def work() -> dict[str, Any]:
        from hapdata.inspect import ViewerOptions, inspect_paths, open_stream

        viewer = open_stream(ViewerOptions(save=target), recording_name="hapdata demo")
        try:
            report = inspect_paths(paths, viewer.stream)
        finally:
            viewer.close()
        for line in report.failures:
            steps.say(f"       not recorded: {line}")
        return {"recording": str(target), "episodes": report.episodes,
                "results": report.results}

    return steps.run("recording", {"paths": [str(p) for p in paths], "upstream": upstream},
                     work, expect=[target])


def run_demo(out: str | os.PathLike[str], *, size: str | None = None, seed: int = 0,
             workers: int | None = None, progress: ProgressMode = "auto",
             say: Callable[[str], None] = print) -> PipelineResult:
    """Run (or resume) the demo into ``out``; see the module docstring."""
    from hapdata.synth import SynthConfig, episode_id

    t0 = time.perf_counter()
    name = resolve_size(size)
    preset = SIZES[name]
    layout = Layout(Path(out))
    # Plans take milliseconds at this budget: one process beats a pool's start-up.
    run = RunOptions(epochs=preset.epochs, iterations=preset.iterations, time_s=0.0,
                     seed=seed, workers=1, progress=progress)
    steps = Steps(layout.steps, say=say)
    claim_folder(layout.root, "demo", command="hapdata demo")
    write_json(layout.root / "demo.json", {"pipeline": "demo", "size": name,
                                           "preset": asdict(preset), "seed": seed,
                                           "run": asdict(run)})
    config = SynthConfig(expert="grid")

    def synth() -> dict[str, Any]:
        from hapdata.synth import generate_dataset

        # A pool's start-up costs more than a few dozen episodes (~35 ms each) take.
        n_workers = workers if workers is not None else (1 if preset.episodes < 100 else None)
        report = generate_dataset(layout.episodes, preset.episodes, seed=seed, config=config,
                                  workers=n_workers, progress=progress)
        for failure in report.failures:
            say(f"       failed: {failure}")
        return {"episodes": len(report.episodes), "incomplete": not report.ok}

    made = steps.run("synth", {"episodes": preset.episodes, "seed": seed,
                               "expert": config.expert}, synth,
                     expect=[layout.episodes / f"{episode_id(seed, i)}.mcap"
                             for i in range(preset.episodes)])
    indexed = index_step(steps, layout.episodes, made.digest, workers=1, progress=progress)

    def split() -> dict[str, Any]:
        from hapdata.dataset import load_index, split_random, write_split

        parts = split_random(load_index(layout.episodes), [0.8, 0.1, 0.1], seed=seed,
                             name=SPLIT)
        write_split(layout.episodes, parts)
        return {k: len(v) for k, v in parts.parts.items()}

    made_split = steps.run("split", {"upstream": indexed.digest, "seed": seed}, split,
                           expect=[layout.episodes / "splits" / f"{SPLIT}.json"])
    records = run_set(steps, layout, SPLIT, split=SPLIT, options=run,
                      upstream=made_split.digest, approaches=DEMO_APPROACHES)
    digests = [r.digest for r in records]
    report = eval_step(steps, layout, [layout.results(SPLIT, a.name) for a in DEMO_APPROACHES],
                       digests, title=f"hapdata demo ({name})", workers=1, progress=progress,
                       baseline=BASELINE, notes=report_notes(name))
    from hapdata.pipeline.setup import part_files

    shown = part_files(layout.episodes, SPLIT, "test")[:preset.recorded]
    recording_step(steps, layout, shown, [*digests, report.digest])
    return PipelineResult(layout, tuple(steps.records), (SPLIT,), (),
                          Path(report.outputs["report"]), time.perf_counter() - t0)


def _guide(size: str) -> str:
    return f"{GUIDE} {TINY_NOTE}" if size == "tiny" else GUIDE


def report_notes(size: str) -> str:
    """The Markdown under the demo report's title: the approaches and what to look at."""
    rows = "\n".join(f"- **{a.name}**: {a.description}." for a in DEMO_APPROACHES)
    return f"The three approaches:\n\n{rows}\n\n{_guide(size)}"


def approach_lines(size: str) -> list[str]:
    """The final message's lines on the approaches and what to look at."""
    width = max(len(a.name) for a in DEMO_APPROACHES)
    return ["The approaches:",
            *(f"  {a.name:<{width}}  {a.description}" for a in DEMO_APPROACHES),
            *textwrap.wrap(_guide(size), 92)]


def artefact_lines(result: PipelineResult) -> list[str]:
    """Where each artefact of a demo run is, and how to open it."""
    lay = result.layout
    first = next(iter(walk_mcap(lay.episodes)), lay.episodes / "*.mcap")
    model = lay.model(SPLIT)
    rep = lay.report
    return [
        f"  episodes   {lay.episodes}/  (synthetic scenes, MCAP: `hapdata info {first}`, or "
        f"open one in Foxglove / `rerun {first}`)",
        f"  split      {lay.episodes / 'splits' / (SPLIT + '.json')}",
        f"  model      {model}/  (loss.png, metrics.csv, best.safetensors; "
        f"`hapdata inspect {model}`)",
        f"  results    {lay.root / 'results' / SPLIT}/"
        f"{{{','.join(a.name for a in DEMO_APPROACHES)}}}/  (one results MCAP per test "
        f"episode)",
        f"  report     {rep / 'summary.md'}  (tables; metrics.csv, summary.csv, paired.csv)",
        f"  plots      {rep / 'cdf_mu.png'}, {rep / 'cdf_feature_diff.png'}, "
        f"{rep / 'bar_mu.png'}",
        f"  recording  {lay.root / RECORDING}  (open with `rerun {lay.root / RECORDING}`)",
    ]
