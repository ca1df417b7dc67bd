"""The Rerun versions hapdata supports: the check, and a recording made with the lowest.

The lowest supported version (0.24, what LeRobot 0.4.4's ``>=0.24,<0.27`` admits) is tested
where one is installed apart from this environment's: ``HAPDATA_RERUN_OLD=DIR`` names a
folder made with ``pip install --no-deps --target DIR rerun-sdk==0.24.1``, as ``.ci/run``
makes it (skipped without it; ``scripts/lerobot_roundtrip.sh`` runs the whole chain with
LeRobot's).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from hapdata.inspect.compat import REQUIREMENT, SUPPORTED, installed_version, problem
from tests.inspect.factories import write_pair

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("version", ["0.24.0", "0.24.1", "0.26.2", "0.41.0", "0.41.3"])
def test_supported_versions(version: str) -> None:
    assert problem(version) == ""


@pytest.mark.parametrize("version", ["0.23.4", "0.42.0", "1.0.0"])
def test_other_versions_named_in_one_line(version: str) -> None:
    reason = problem(version)
    assert reason == (f"rerun-sdk {version} is installed; hapdata needs {REQUIREMENT}: "
                      f"pip install '{REQUIREMENT}'")
    assert problem(None) == f"rerun-sdk is not installed: pip install '{REQUIREMENT}'"


def test_this_environment_is_supported() -> None:
    version = installed_version()
    assert version is not None
    assert problem(version) == ""
    assert SUPPORTED == ((0, 24), (0, 42))


def test_pyproject_states_the_same_range() -> None:
    text = (REPO / "pyproject.toml").read_text(encoding="utf-8")
    assert f'"{REQUIREMENT}"' in text


def test_a_recording_with_the_lowest_supported_rerun(tmp_path: Path) -> None:
    """With rerun-sdk 0.24 in place of this environment's: ``hapdata inspect --save`` of an
    episode, its result and a run writes a recording that version's ``rerun rrd verify``
    accepts, and the viewer's blueprint goes with it."""
    old = os.environ.get("HAPDATA_RERUN_OLD")
    if not old:
        pytest.skip("HAPDATA_RERUN_OLD (a --target install of rerun-sdk 0.24) is not set")
    folder = Path(old)
    ep, res = write_pair(tmp_path, "ep-a")
    out = tmp_path / "old.rrd"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(folder / "rerun_sdk"), str(folder), str(REPO)])}
    done = subprocess.run(
        [sys.executable, "-c", "import rerun, sys; print(rerun.__version__); "
         "from hapdata.cli.main import main; sys.exit(main(sys.argv[1:]))",
         "inspect", str(ep), str(res), "--save", str(out)],
        env=env, capture_output=True, text=True, timeout=240, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    version = done.stdout.splitlines()[0]
    assert problem(version) == ""
    assert version.startswith("0.2"), version
    cli = folder / "rerun_sdk" / "rerun_cli" / "rerun"
    verified = subprocess.run([str(cli), "rrd", "verify", str(out)], capture_output=True,
                              text=True, timeout=120, check=False)
    assert verified.returncode == 0, verified.stdout + verified.stderr
