"""``--nproc`` ranks as local processes: rank 0's messages and value reach the caller, a
rank's failure stops the others and is raised as it was, and SIGTERM or a killed parent
leaves no rank behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hapdata.errors import ConfigError
from hapdata.train.parallel.distributed import World
from hapdata.train.parallel.launch import RankFailedError, Send, run_ranks
from tests.faults.test_signals import alive, descendants, wait_for
from tests.train.episodes import make_dataset

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                reason="reads process trees from /proc")


# --- targets, run in the ranks (top-level: the ranks import them) -------------------------

def _report(world: World, init_method: str, payload: str, send: Send) -> str:
    if world.main:
        send(f"{payload} from rank 0")
    return f"{payload}:{world.rank}/{world.size}:{init_method.startswith('file://')}"


def _fail(world: World, _init: str, kind: str, _send: Send) -> None:
    if world.rank == 0:
        time.sleep(120)  # (stopped by the parent long before)
    if kind == "config":
        raise ConfigError("rank 1 says no")
    if kind == "bug":
        raise ZeroDivisionError("division by zero")
    os.kill(os.getpid(), signal.SIGKILL)


def test_rank_0s_messages_and_value_come_back() -> None:
    seen: list[object] = []
    assert run_ranks(_report, "hello", 2, on_message=seen.append) == "hello:0/2:True"
    assert seen == ["hello from rank 0"]


@pytest.mark.parametrize(("kind", "error", "message"), [
    ("config", ConfigError, "^rank 1 says no$"),
    ("bug", RankFailedError, "rank 1 of 2 failed: ZeroDivisionError: division by zero"),
    ("kill", RankFailedError, r"rank 1 of 2 ended \(exit code -9\) before the run"),
])
def test_a_failing_rank_stops_the_run(kind: str, error: type[Exception],
                                      message: str) -> None:
    start = time.monotonic()
    with pytest.raises(error, match=message):
        run_ranks(_fail, kind, 2)
    assert time.monotonic() - start < 60  # rank 0 was stopped, not waited for


# --- the command, interrupted -------------------------------------------------------------

@pytest.fixture
def long_training(tmp_path: Path) -> tuple[list[str], Path]:
    """``hapdata train --nproc 2`` for 1,000 epochs of a tiny dataset."""
    ds = make_dataset(tmp_path / "ds", 8, parts={"train": 6, "val": 2})
    run = tmp_path / "run"
    return [sys.executable, "-m", "hapdata", "train", str(ds), "--split", "tiny", "-o",
            str(run), "--nproc", "2", "--epochs", "1000", "--batch-size", "2",
            "--threads", "1", "--no-progress"], run


def _training(argv: list[str], run: Path) -> tuple[subprocess.Popen[str], list[int]]:
    proc = subprocess.Popen(argv, text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL)
    wait_for(lambda: (run / "metrics.csv").exists() or proc.poll() is not None, 240,
             "the ranks finish their first epoch")
    assert proc.poll() is None, proc.communicate()
    return proc, descendants(proc.pid)


def test_sigterm_stops_every_rank(long_training: tuple[list[str], Path]) -> None:
    proc, below = _training(*long_training)
    assert len(below) >= 2  # the two ranks (and multiprocessing's helpers)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM
    assert "hapdata train: stopped by SIGTERM" in err
    wait_for(lambda: not alive(below), 15, "every rank ends")


def test_a_killed_parent_leaves_no_rank_behind(long_training: tuple[list[str], Path]) -> None:
    proc, below = _training(*long_training)
    proc.kill()
    proc.communicate(timeout=30)
    wait_for(lambda: not alive(below), 20, "the ranks end by themselves")
