"""``hapdata.command_report``: every stage's report has the one shape (ok, failures, summary_lines).

The list below is typed ``list[Report]``, so mypy checks each class against the protocol;
the test checks what the names mean.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from hapdata.command_report import Failure, Report
from hapdata.dataset import ExportReport, IndexResult, IndexStats
from hapdata.eval import EvalReport
from hapdata.executor import BatchReport, Done, Failed
from hapdata.ingest.outcome import IngestOutcome, IngestReport
from hapdata.inspect import InspectReport
from hapdata.pipeline import Layout, PipelineResult, StepRecord
from hapdata.synth import SynthReport
from hapdata.synth.generate import EpisodeSummary

FAILURE = Failure("b.bag", "b.bag: truncated (IngestError)")


def _reports(failures: tuple[Failure, ...], out: Path) -> list[Report]:
    """One report of every kind, failing exactly ``failures``."""
    batch: BatchReport[str, int] = BatchReport(
        (Done(0, "a.bag", 1, 0.0),
         *(Failed(i + 1, f.item, "IngestError", f.error.removesuffix(" (IngestError)"), True)
           for i, f in enumerate(failures))), wall_s=0.5)
    synth: BatchReport[int, EpisodeSummary] = BatchReport(
        tuple(Failed(i, 7 + i, "ConfigError", f"episode {7 + i} (seed 0): no valid scene", True)
              for i, _ in enumerate(failures)), wall_s=0.5)
    eval_table = pd.DataFrame({"approach": ["a"], "test_set": ["s"]})
    summary = pd.DataFrame({"metric": ["mu_m"], "n": [0], "test_set": ["s"],
                            "approach": ["a"], "mean": [0.0], "median": [0.0]})
    step = StepRecord("plan-s-a", {}, {"incomplete": bool(failures),
                                       "failed": [f.error for f in failures]}, 1.0, False, "d")
    return [
        batch,
        IngestReport((IngestOutcome("a.bag", "a.mcap", "a", "written"),), failures, 0.5),
        SynthReport(out, 0, synth),
        IndexResult(out / "index.parquet", pd.DataFrame(), IndexStats(), failures),
        ExportReport(out, (("a.mcap", "a.png", "a.png"),), failures),
        EvalReport(out, eval_table, summary, None, (), (out / "summary.md",), failures, 0, 0.5),
        InspectReport(episodes=1, failures=failures),
        PipelineResult(Layout(out), (step,), ("s",), (), out / "summary.md", 1.0),
    ]


def test_ok_means_no_failures(tmp_path: Path) -> None:
    for report in _reports((), tmp_path):
        assert isinstance(report, Report), type(report)
        assert report.ok, type(report)
        assert tuple(report.failures) == (), type(report)
        assert report.summary_lines(), type(report)
    for report in _reports((FAILURE,), tmp_path):
        assert not report.ok, type(report)
        [failure] = report.failures
        assert isinstance(failure, Failure), type(report)
        assert report.summary_lines(), type(report)


def test_failures_name_the_item_and_print_as_their_line(tmp_path: Path) -> None:
    by_kind = {type(r).__name__: r for r in _reports((FAILURE,), tmp_path)}
    for name in ("BatchReport", "IngestReport", "IndexResult", "ExportReport", "EvalReport",
                 "InspectReport"):
        assert by_kind[name].failures[0] == FAILURE, name
    assert str(FAILURE) == "b.bag: truncated (IngestError)"
    assert by_kind["SynthReport"].failures == (
        Failure("7", "7: episode 7 (seed 0): no valid scene (ConfigError)"),)
    # A pipeline's items are its steps: a step with failed items is its failure.
    [step] = by_kind["PipelineResult"].failures
    assert step == Failure("plan-s-a", "plan-s-a: 1 item(s) failed; the next run does them "
                                       "again")
