"""How a command ends: a report that cannot be written, usage errors, ``--json`` on a fatal
error, the prefix of its lines.

- ``> /dev/full`` and ``>&-`` (stdout closed): one line on stderr, exit 1, no traceback.
- A bad option value is a usage error: exit 2, as argparse's own, one line naming it.
- ``--json``: a fatal error still prints one object on stdout, ``{"ok": false, "error": ...}``.
- Every line says the command as typed: ``hapdata export hf:``, not ``hapdata export:``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import TextIO

import pytest

from tests.faults import corpus
from tests.faults.corpus import ENTRYPOINT, hapdata


def _info(episode: Path, stdout: TextIO) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", ENTRYPOINT, "info", str(episode)],
                          text=True, timeout=120, check=False, stderr=subprocess.PIPE,
                          stdout=stdout)


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_a_full_stdout_is_one_line(tmp_path: Path) -> None:
    episode = corpus.episode(tmp_path / "a.mcap")
    with Path("/dev/full").open("w") as full:
        proc = _info(episode, stdout=full)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr == ("hapdata info: error: cannot write the report to stdout: No space "
                           "left on device\n")


def test_a_closed_stdout_is_one_line(tmp_path: Path) -> None:
    episode = corpus.episode(tmp_path / "a.mcap")
    proc = subprocess.run(["sh", "-c", 'exec "$@" >&-', "sh", sys.executable, "-c",
                           ENTRYPOINT, "info", str(episode)], text=True, timeout=120,
                          check=False, stderr=subprocess.PIPE)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr == "hapdata info: error: cannot write the report to stdout: stdout is " \
                          "closed\n"


@pytest.mark.parametrize(("argv", "option", "reason"), [
    (["plan", "{ep}", "-o", "{tmp}/out", "--iterations", "-5"], "--iterations",
     "expected an integer ≥ 0, got -5"),
    (["split", "{tmp}", "--ratios", "a,b"], "--ratios 'a,b'", "expected numbers"),
    (["inspect", "{ep}", "--save", "{tmp}/o.rrd", "--samples", "-1"], "--samples",
     "expected an integer ≥ 0, got -1"),
])
def test_a_bad_option_value_is_a_usage_error(tmp_path: Path, argv: list[str], option: str,
                                             reason: str,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    episode = corpus.episode(tmp_path / "a.mcap")
    filled = [a.format(ep=episode, tmp=tmp_path) for a in argv]
    line = hapdata(capsys, *filled).refused(option, reason, code=2)
    assert line.startswith(f"hapdata {argv[0]}: error: {option}")
    assert not (tmp_path / "out").exists()


def test_json_prints_an_object_on_a_fatal_error(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nowhere"
    ran = hapdata(capsys, "--json", "export", "hf", missing, "-o", tmp_path / "out")
    assert ran.code == 1
    record = json.loads(ran.out)
    assert record["ok"] is False
    assert record["command"] == "export"
    assert str(missing) in record["error"]
    assert ran.err.startswith(f"hapdata export hf: error: {missing}")
    usage = hapdata(capsys, "--json", "plan", tmp_path, "-o", tmp_path / "o", "--bias", "2")
    assert usage.code == 2
    assert json.loads(usage.out)["error"] == "--bias: expected a number in [0, 1], got 2.0"


@pytest.mark.parametrize(("argv", "prefix"), [
    (["export", "hf", "{tmp}/nowhere", "-o", "{tmp}/out"], "hapdata export hf: error: "),
    (["export", "lerobot", "{tmp}/nowhere", "-o", "{tmp}/out"],
     "hapdata export lerobot: error: "),
    (["ingest", "rosbag", "{tmp}/nowhere.bag", "-o", "{tmp}/out", "--profile",
      "{tmp}/none.toml"], "hapdata ingest rosbag: error: "),
    (["irl", "fit", "{tmp}/nowhere", "--split", "s", "-o", "{tmp}/out"],
     "hapdata irl fit: error: "),
])
def test_lines_name_the_command_as_typed(tmp_path: Path, argv: list[str], prefix: str,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    ran = hapdata(capsys, *[a.format(tmp=tmp_path) for a in argv])
    assert ran.code == 1
    assert ran.err.startswith(prefix), ran.err
