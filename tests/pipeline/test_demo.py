"""``hapdata demo`` at its CI size: every artefact, under a minute of work, resumable."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from hapdata.cli.main import main
from hapdata.errors import ConfigError
from hapdata.pipeline import resolve_size
from tests.eval.test_evaluation import REPORT_FILES, assert_real_image


@pytest.mark.slow
def test_demo_tiny_runs_end_to_end_and_resumes(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demo"
    t0 = time.perf_counter()
    assert main(["demo", "-o", str(out), "--size", "tiny", "--no-progress"]) == 0
    elapsed = time.perf_counter() - t0
    assert elapsed < 90, f"the tiny demo took {elapsed:.0f} s"
    stdout = capsys.readouterr().out
    for name in REPORT_FILES:
        assert (out / "report" / name).is_file(), name
    assert_real_image(out / "report" / "cdf_mu.png")
    recording = out / "demo.rrd"
    assert recording.stat().st_size > 10_000
    assert recording.read_bytes()[:4] == b"RRF2"
    for line in (f"recording  {recording}", f"`rerun {recording}`",
                 f"report     {out / 'report' / 'summary.md'}", "demo: FCN trained on"):
        assert line in stdout, line
    # The demo says what each approach is: the social cost is the expert's own (an oracle).
    assert sorted(p.name for p in (out / "results" / "demo").iterdir()) == [
        "fcn-rrtstar", "oracle-social", "rrtstar-length"]
    assert "oracle-social   the oracle: RRT* on the expert's own cost" in stdout
    assert "rrtstar-length  the baseline" in stdout
    assert "What to look at: μ" in stdout
    summary = (out / "report" / "summary.md").read_text()
    assert "- **oracle-social**: the oracle: RRT* on the expert's own cost" in summary
    assert "What to look at: μ" in summary
    assert "rrtstar-length (baseline)" in summary
    assert main(["demo", "-o", str(out), "--quick", "--no-progress"]) == 0
    assert "(0 steps run, 9 already done)" in capsys.readouterr().out


def test_demo_size_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HAPDATA_DEMO_SIZE", "tiny")
    assert resolve_size(None) == "tiny"
    assert resolve_size("small") == "small"
    monkeypatch.setenv("HAPDATA_DEMO_SIZE", "huge")
    with pytest.raises(ConfigError, match="HAPDATA_DEMO_SIZE"):
        resolve_size(None)
