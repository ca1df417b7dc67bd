"""What a pipeline run returns: its steps, the sets it ran, where the report is."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hapdata.command_report import Failure
from hapdata.pipeline.setup import Layout
from hapdata.pipeline.steps import StepRecord


@dataclass(frozen=True)
class PipelineResult:
    """One run (or resumed run) of ``hapdata reproduce``/``hapdata demo`` (a
    :class:`hapdata.command_report.Report` whose items are the steps)."""

    layout: Layout
    steps: tuple[StepRecord, ...]
    """Every step in order, run or skipped as done."""
    sets: tuple[str, ...]
    """The test sets run."""
    left_out: tuple[str, ...]
    """One line per set that could not be run, saying why."""
    report: Path
    """The report's ``summary.md``."""
    wall_s: float

    @property
    def ran(self) -> list[str]:
        return [s.name for s in self.steps if not s.skipped]

    @property
    def skipped(self) -> list[str]:
        return [s.name for s in self.steps if s.skipped]

    @property
    def failures(self) -> tuple[Failure, ...]:
        """The steps some of whose items failed (they left no done-marker: the next run
        does them again); a step that fails as a whole raises instead."""
        out = []
        for s in self.steps:
            if s.outputs.get("incomplete"):
                failed = s.outputs.get("failed")
                n = f"{len(failed)} item(s)" if isinstance(failed, list) and failed else \
                    "some items"
                out.append(Failure(s.name, f"{s.name}: {n} failed; the next run does them "
                                           f"again"))
        return tuple(out)

    @property
    def ok(self) -> bool:
        """True when every step finished all its items."""
        return not self.failures

    def summary_lines(self) -> list[str]:
        lines = [f"{len(self.ran)} step(s) run, {len(self.skipped)} already done, in "
                 f"{self.wall_s:.1f} s; sets: {', '.join(self.sets)}"]
        lines += [f"left out: {line}" for line in self.left_out]
        for s in self.steps:
            if s.name.startswith("train-") and s.outputs.get("test_mse") is not None:
                lines.append(f"{s.name.removeprefix('train-')}: FCN trained on "
                             f"{s.outputs['train_episodes']} (+{s.outputs['val_episodes']} "
                             f"validation), test MSE {s.outputs['test_mse']:.4f} on "
                             f"{s.outputs['test_episodes']}")
            elif s.name.startswith("irl-") and "weights" in s.outputs:
                test_set = s.name.removeprefix("irl-").rsplit("-", 1)[0]
                w = ", ".join(f"{k} {v:.3f}" for k, v in s.outputs["weights"].items())
                lines.append(f"{test_set}: {s.outputs['method'].upper()} learned on "
                             f"{s.outputs['learning_episodes']} (+"
                             f"{s.outputs['validation_episodes']} validation): {w}")
            elif s.name.startswith("irl-") and s.outputs.get("method") == "medirl":
                test_set = s.name.removeprefix("irl-").rsplit("-", 1)[0]
                lines.append(f"{test_set}: medirl cost map learned on "
                             f"{s.outputs['learning_episodes']} (+"
                             f"{s.outputs['validation_episodes']} validation): best epoch "
                             f"{s.outputs['best_epoch']}, validation mu "
                             f"{s.outputs['best_val_mu_m']:.3f} m")
        lines.append(f"report: {self.report}")
        return lines
