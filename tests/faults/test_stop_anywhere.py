"""SIGTERM wherever it lands (hapdata.shutdown): the real ``hapdata irl fit``, which draws a
matplotlib plot after every update, stopped at random moments and at the moments that broke
the old handler (an exception raised from the signal handler, inside whatever code ran):
always exit 143, one line, no traceback, nothing partial.
"""

from __future__ import annotations

import json
import random
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from hapdata.dataset import index_dataset, write_split
from hapdata.dataset.split import Split
from tests.faults import corpus
from tests.faults.corpus import ENTRYPOINT

pytestmark = pytest.mark.skipif(not Path("/proc/self/status").exists(),
                                reason="reads a process's signal handlers from /proc")

SPLIT = "small"
TRIALS = 30
AT_ONCE = 3  # commands run side by side (each mostly waits on its plot or its start-up)
LATEST_S = 4.0  # a signal comes up to this long after the command installed its handler
STOPPED = "hapdata irl fit: stopped by SIGTERM"


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Six synthetic demonstrations (RRT* expert), indexed, with the split ``small``."""
    from hapdata.plan import compile_kernels
    from hapdata.synth import SynthConfig, generate_dataset

    compile_kernels()
    root = tmp_path_factory.mktemp("stop") / "episodes"
    config = SynthConfig(expert="rrtstar", rrt_iterations=2000, smooth=False,
                         round_corners_m=0.0)
    assert generate_dataset(root, 6, seed=3, config=config, workers=1, progress="never").ok
    ids = sorted(index_dataset(root, progress="never").table["episode_id"].astype(str))
    write_split(root, Split(SPLIT, {"train": tuple(ids[:5]), "test": tuple(ids[5:])}))
    return root


def _fit_argv(demos: Path, run: Path) -> list[str]:
    """``irl fit`` for far longer than a trial: tiny plans, a plot after every update."""
    return ["irl", "fit", str(demos), "--split", SPLIT, "-o", str(run), "--iterations", "200",
            "--repetitions", "1", "--batch-size", "2", "--epochs", "200", "--workers", "1",
            "--no-progress"]


def catches_sigterm(pid: int) -> bool:
    """Whether process ``pid`` has a handler for SIGTERM (``SigCgt`` in /proc): before, a
    signal ends the interpreter by its default action, before any hapdata code runs."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    for line in status.splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    return False


def _start(argv: list[str], code: str = ENTRYPOINT) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-c", code, *argv], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL)


def _wait_handler(proc: subprocess.Popen[str], timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not catches_sigterm(proc.pid):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the command never installed its handler"
        time.sleep(0.005)


def nothing_partial(run: Path) -> list[str]:
    """What is wrong with the run folder of a stopped ``irl fit`` (empty: nothing)."""
    if not run.exists():
        return []
    wrong = [f"left {name}" for name in corpus.leftovers(run)]
    for path in run.glob("*.json"):
        try:
            json.loads(path.read_text())
        except ValueError as exc:
            wrong.append(f"{path.name}: {exc}")
    png = run / "history.png"
    if png.exists() and not png.read_bytes().endswith(b"IEND\xaeB`\x82"):
        wrong.append("history.png is cut short")
    csv = run / "history.csv"
    if csv.exists():
        widths = {len(line.split(",")) for line in csv.read_text().splitlines()}
        if len(widths) > 1:
            wrong.append(f"history.csv has rows of {sorted(widths)} fields")
    return wrong


def _verdict(proc: subprocess.Popen[str], run: Path, what: str) -> tuple[list[str], str]:
    """Everything a stopped command did wrong (empty: it stopped as it must), and its
    stderr."""
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return [f"{what}: still running 60 s after SIGTERM"], ""
    wrong = []
    if proc.returncode != 128 + signal.SIGTERM:
        wrong.append(f"{what}: exit {proc.returncode}")
    if "Traceback" in err or "Exception ignored" in err:
        wrong.append(f"{what}: {err.strip()[-600:]}")
    lines = err.strip().splitlines()
    if lines.count(STOPPED) != 1 or lines[-1:] != [STOPPED]:
        wrong.append(f"{what}: stderr ends {lines[-3:]}")
    return wrong + [f"{what}: {w}" for w in nothing_partial(run)], err


def _trial(demos: Path, run: Path, delay_s: float, what: str) -> tuple[list[str], float]:
    """One command, sent SIGTERM ``delay_s`` after it installed its handler: what it did
    wrong, and how long it took to end after the signal."""
    proc = _start(_fit_argv(demos, run))
    _wait_handler(proc)
    time.sleep(delay_s)
    if proc.poll() is not None:
        return [f"{what}: ended before its signal: {proc.communicate()}"], 0.0
    proc.send_signal(signal.SIGTERM)
    sent = time.monotonic()
    wrong, _ = _verdict(proc, run, what)
    return wrong, time.monotonic() - sent


def test_sigterm_at_random_moments_always_stops_cleanly(demos: Path, tmp_path: Path) -> None:
    """30 commands, each sent SIGTERM at a random moment of its first seconds (start-up,
    reading the demonstrations, planning, writing the history, drawing the plot), three at
    a time."""
    rng = random.Random(29)
    delays = [rng.uniform(0.0, LATEST_S) for _ in range(TRIALS)]
    start = time.monotonic()
    with ThreadPoolExecutor(AT_ONCE) as pool:
        ends = list(pool.map(lambda i: _trial(demos, tmp_path / f"run{i}", delays[i],
                                              f"trial {i} (SIGTERM {delays[i]:.2f} s in)"),
                             range(TRIALS)))
    wrong = [w for trial_wrong, _ in ends for w in trial_wrong]
    assert wrong == [], "\n".join(wrong)
    print(f"{TRIALS} stops in {time.monotonic() - start:.0f} s; each ended within "
          f"{sorted(round(took, 1) for _, took in ends)} s of its signal")


# The moment that broke the old handler, made certain: SIGTERM while a weakref callback runs
# inside matplotlib's drawing (WeakKeyDictionary's, which runs all through a plot). A profile
# function, set only while the command draws its plot, sends it at the first such call.
SENT = "(test: SIGTERM sent in a weakref callback)"
AT_A_WEAKREF_CALLBACK = f"""
import os, signal, sys
SENT = {SENT!r}
import hapdata.irl.learn as learn
plot = learn.plot_panels
def profile(frame, event, arg):
    if event == "call" and frame.f_code.co_name == "remove" and \\
            frame.f_code.co_filename.endswith("weakref.py"):
        sys.setprofile(None)
        print(SENT, file=sys.stderr, flush=True)
        os.kill(os.getpid(), signal.SIGTERM)
def plot_with_a_signal(*args, **kwargs):
    sys.setprofile(profile)
    try:
        return plot(*args, **kwargs)
    finally:
        sys.setprofile(None)
learn.plot_panels = plot_with_a_signal
""" + ENTRYPOINT


def test_sigterm_inside_a_weakref_callback_stops_the_command(demos: Path,
                                                             tmp_path: Path) -> None:
    run = tmp_path / "run"
    argv = _fit_argv(demos, run)
    argv[argv.index("--epochs") + 1] = "3"  # (the old handler ran on to the end: exit 0)
    proc = _start(argv, AT_A_WEAKREF_CALLBACK)
    wrong, err = _verdict(proc, run, "irl fit")
    assert SENT in err, err  # the plot did call a weakref callback
    assert wrong == []
    assert sorted(p.name for p in run.iterdir() if p.name.startswith("state")) == [
        "state.json"]  # it stopped at the check point after that update: resumable


# A stretch without a check point: one 60-second plan in this process (RRT* runs in compiled
# code, where no Python signal handler can run). The watchdog ends the command.

@pytest.fixture
def one_long_plan(tmp_path: Path) -> tuple[list[str], Path]:
    episode = corpus.episode(tmp_path / "eps" / "a.mcap")
    out = tmp_path / "plans"
    return ["plan", str(episode), "-o", str(out), "--time", "60", "--workers", "1",
            "--no-progress", "--json"], out


def _stop_a_long_plan(argv: list[str], out: Path, signals: int) -> float:
    """Start the plan, send ``signals`` SIGTERMs once it plans; seconds until it ended."""
    proc = _start(argv)
    _wait_handler(proc)
    deadline = time.monotonic() + 120
    while not (out / "plan.json").exists():  # (written before the first plan starts)
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the plan never started"
        time.sleep(0.05)
    time.sleep(1.0)
    sent = time.monotonic()
    for _ in range(signals):
        proc.send_signal(signal.SIGTERM)
        time.sleep(0.1)
    report, err = proc.communicate(timeout=60)
    took = time.monotonic() - sent
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert err.strip().splitlines() == ["hapdata plan: stopped by SIGTERM"], err
    assert json.loads(report)["error"] == "stopped by SIGTERM"  # (--json: still an object)
    assert sorted(p.name for p in out.iterdir()) == ["hapdata.json", "plan.json"]  # nothing partial
    return took


def test_a_command_with_no_check_point_in_sight_is_ended_by_the_watchdog(
        one_long_plan: tuple[list[str], Path]) -> None:
    from hapdata.shutdown import CHECK_POINT_S

    took = _stop_a_long_plan(*one_long_plan, signals=1)
    assert CHECK_POINT_S - 0.5 < took < CHECK_POINT_S + 10  # not the plan's 60 s


def test_a_second_signal_ends_the_command_at_once(one_long_plan: tuple[list[str], Path]
                                                  ) -> None:
    from hapdata.shutdown import CHECK_POINT_S

    assert _stop_a_long_plan(*one_long_plan, signals=2) < CHECK_POINT_S


# Ray's driver start-up installs its own SIGTERM handler (sys.exit wherever the driver is):
# the command keeps its own, during ray.init and after.

@pytest.mark.slow
def test_sigterm_stops_a_ray_batch_cleanly(one_long_plan: tuple[list[str], Path]) -> None:
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'hapdata[ray]')")
    argv, out = one_long_plan
    argv = [a for a in argv if a not in ("--workers", "1", "--json")] + [
        "--executor", "ray", "--workers", "1"]
    proc = _start(argv)
    _wait_handler(proc)
    time.sleep(5.0)  # (Ray starting, or planning: its handler is in place either way)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err  # (Ray's handler: exit 15, silent)
    assert err.strip().splitlines()[-1:] == ["hapdata plan: stopped by SIGTERM"], err
    assert "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["hapdata.json", "plan.json"]  # nothing partial
