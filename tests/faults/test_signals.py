"""Signals and pipes, on the real ``hapdata`` entry point in a child process: SIGTERM is
Ctrl-C (workers stopped, nothing partial, exit 143); a parent killed outright leaves no
worker, forkserver or resource tracker behind; a re-run after a kill completes the batch;
two writers of one folder; a closed stdout pipe is a quiet end.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.faults import corpus
from tests.faults.corpus import ENTRYPOINT, hapdata_process

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                reason="reads process trees from /proc")


def _children() -> dict[int, list[int]]:
    tree: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        tree.setdefault(ppid, []).append(int(entry.name))
    return tree


def descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (its forkserver, resource tracker and workers)."""
    tree, out, todo = _children(), [], [pid]
    while todo:
        kids = tree.get(todo.pop(), [])
        out += kids
        todo += kids
    return out


def alive(pids: list[int]) -> list[int]:
    out = []
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            out.append(pid)
    return out


def wait_for(condition: object, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if callable(condition) and condition():
            return
        time.sleep(0.1)
    raise AssertionError(f"{what} within {timeout_s} s")


@pytest.fixture
def long_plans(tmp_path: Path) -> tuple[list[str], Path]:
    """``hapdata plan`` of three episodes, 60 s of planning each, on two workers."""
    for name in ("a", "b", "c"):
        corpus.episode(tmp_path / "eps" / f"{name}.mcap")
    out = tmp_path / "plans"
    return ["plan", str(tmp_path / "eps"), "-o", str(out), "--time", "60", "--workers", "2",
            "--no-progress"], out


def _start(argv: list[str]) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-c", ENTRYPOINT, *argv], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL)


def _workers_running(proc: subprocess.Popen[str]) -> list[int]:
    """Wait until the batch's two workers exist; return the processes below ``proc``."""
    wait_for(lambda: len(descendants(proc.pid)) >= 4, 120, "the forkserver, the resource "
             "tracker and two workers start")
    time.sleep(0.5)  # the workers take their first items
    return descendants(proc.pid)


def test_sigterm_stops_a_batch_like_ctrl_c(long_plans: tuple[list[str], Path]) -> None:
    argv, out = long_plans
    proc = _start(argv)
    below = _workers_running(proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGTERM
    assert "hapdata plan: stopped by SIGTERM" in err
    assert "Traceback" not in err
    wait_for(lambda: not alive(below), 15, "every worker ends")
    assert sorted(p.name for p in out.iterdir()) == ["hapdata.json", "plan.json"]  # all whole


def test_a_killed_parent_leaves_no_process_behind(long_plans: tuple[list[str], Path]) -> None:
    argv, out = long_plans
    proc = _start(argv)
    below = _workers_running(proc)
    proc.kill()
    proc.communicate(timeout=30)
    wait_for(lambda: not alive(below), 20, "the workers, the forkserver and the resource "
             "tracker end by themselves")
    assert corpus.leftovers(out) == []  # the workers unwound their items as they ended
    # and the same command, run again, does the whole batch
    again = [a for a in argv if a not in ("60", "--time", "2", "--workers")]
    hapdata_process(*again, "--iterations", "5", "--workers", "1", timeout_s=240).ok()
    assert sorted(p.name for p in out.iterdir()) == ["a.mcap", "b.mcap", "c.mcap",
                                                     "hapdata.json", "plan.json"]


def test_two_ingests_into_one_folder_at_once(tmp_path: Path) -> None:
    bags = tmp_path / "bags"
    for i in range(2):
        corpus.bag(bags / f"sc1-{i}.bag")
    out = tmp_path / "out"
    both = [_start(["ingest", "rosbag", str(bags), "-o", str(out), "--workers", "1",
                    "--no-progress"]) for _ in range(2)]
    for proc in both:
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["ingest.json", "sc1-0.mcap",
                                                     "sc1-1.mcap"]
    assert hapdata_process("info", *sorted(out.glob("*.mcap"))).code == 0


def test_a_closed_stdout_pipe_is_a_quiet_end(tmp_path: Path) -> None:
    episode = corpus.episode(tmp_path / "a.mcap")
    episodes = [episode] * 200  # more than a pipe holds (about 400 KB of summaries)
    proc = subprocess.Popen([sys.executable, "-c", ENTRYPOINT, "info", *map(str, episodes)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    assert proc.stderr is not None
    first = proc.stdout.readline()  # `| head -1`
    proc.stdout.close()
    err = proc.stderr.read()
    proc.wait(timeout=60)
    assert first.startswith(str(episodes[0]))
    assert proc.returncode == 128 + signal.SIGPIPE
    assert err == ""
