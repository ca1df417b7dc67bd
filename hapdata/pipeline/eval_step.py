"""The report step of a pipeline: ``hapdata eval`` over every results directory."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hapdata.pipeline.setup import BASELINE, Layout
from hapdata.pipeline.steps import StepRecord, Steps
from hapdata.progress import ProgressMode


def eval_step(steps: Steps, layout: Layout, results: Sequence[Path], upstream: Sequence[str],
              *, title: str, workers: int | None, progress: ProgressMode,
              baseline: str = BASELINE, notes: str = "") -> StepRecord:
    """Evaluate ``results`` into ``layout.report`` (sets labelled by their folders;
    ``notes``: Markdown under the report's title)."""

    def work() -> dict[str, Any]:
        from hapdata.eval import EvalOptions, evaluate_results

        report = evaluate_results(list(results), EvalOptions(layout.report, baseline=baseline,
                                                             title=title, notes=notes),
                                  workers=workers, progress=progress)
        for line in report.summary_lines()[1:-1]:
            steps.say(f"      {line}")
        return {"report": str(report.files[0]), "evaluated": len(report.table),
                "failed": [f.error for f in report.failures], "incomplete": not report.ok}

    return steps.run("report", {"results": [str(p) for p in results],
                                "upstream": list(upstream), "baseline": baseline,
                                "title": title, **({"notes": notes} if notes else {})},
                     work,
                     expect=[layout.report / "summary.md", layout.report / "metrics.csv"])
