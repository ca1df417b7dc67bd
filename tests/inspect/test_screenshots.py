"""The default layout as a user sees it: served, opened in Chromium, screenshot, checked.

Skipped without Chromium and Xvfb (CI has neither). A tiny demo gives the recordings: the
demo's own recording, an episode with its results (a real bag planned with the demo's
model when ``../shared/data`` is there) and the training run. The screenshots stay in
``$HAPDATA_SCREENSHOTS`` when it is set (else in pytest's temporary folder, whose path the
failure message names): look at them. ``python -m tests.inspect.screenshots`` does the same
from the command line.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from tests.conftest import SHARED_DATA
from tests.inspect import screenshots


@pytest.mark.slow
# A tiny demo (3 min on a quiet machine, 10 on one at load 10) and five browser shots of 1-4
# min each: measured over pyproject's 900 s for slow tests on the loaded 2-core machine.
@pytest.mark.timeout(2400)
def test_default_layout_shows_the_scene(tmp_path_factory: pytest.TempPathFactory) -> None:
    missing = screenshots.missing_tools()
    if missing:
        pytest.skip(f"no browser to look with: {missing} missing")
    work = tmp_path_factory.mktemp("screens")
    out = Path(os.environ.get("HAPDATA_SCREENSHOTS") or work / "shots")
    demo = screenshots.ensure_demo(work / "demo")
    shots = screenshots.demo_shots(demo, SHARED_DATA if SHARED_DATA.is_dir() else None)
    assert [s.name for s in shots] == ["demo", "per-episode", "episode-results", "pixels",
                                      "training-run"]
    results = screenshots.run_shots(shots, out)
    failed = {c.name: {k: c.measured.get(k, "") for k in c.failed} for c in results}
    assert not any(failed.values()), f"{failed}; screenshots in {out}"
    for shot in shots:
        assert (out / f"{shot.name}.png").stat().st_size > 10_000


def test_a_closed_browser_leaves_no_process_and_no_profile() -> None:
    # CI once failed here: the browser's helpers outlived its main process and wrote into
    # the profile while it was being removed ("Directory not empty: 'Default'").
    missing = screenshots.missing_tools()
    exe = screenshots.chromium()
    if missing or exe is None:
        pytest.skip(f"no browser to look with: {missing} missing")
    with screenshots.virtual_display() as display, \
            screenshots.browser(exe, "about:blank", display) as opened:
        proc, profile = opened.proc, opened.profile
        deadline = time.monotonic() + 60
        while not (profile / "Default").is_dir() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert (profile / "Default").is_dir()  # the browser is up and writes its profile
        assert proc.poll() is None
    assert not screenshots._group_alive(proc.pid)
    assert not profile.exists()
