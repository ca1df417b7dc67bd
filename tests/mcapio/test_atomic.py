"""Writes are atomic: a failed or killed write never leaves a partial target."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hapdata.episode import Episode
from hapdata.errors import EpisodeWriteError
from hapdata.mcapio import read_episode, write_episode
from hapdata.scene import Frame, People, Pose2D
from tests.mcapio.factories import assert_episode_exact, random_episode

ROOT = Path(__file__).resolve().parents[2]


def _with_bad_frame(seed: int) -> Episode:
    """An episode whose 10th frame has a stamp no ROS time can hold: fails mid-write."""
    episode = random_episode(seed, grid_only=False)
    good = Frame(1, Pose2D(0, 0), People(), np.zeros((500, 2)))
    frames = (good,) * 9 + (Frame(-5, Pose2D(0, 0), People(), np.zeros((0, 2))),)
    return replace(episode, frames=frames)


def test_failed_write_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "ep.mcap"
    with pytest.raises(EpisodeWriteError) as info:
        write_episode(_with_bad_frame(3), target)
    assert str(target) in str(info.value)
    assert "frame 9" in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_previous_file(tmp_path: Path) -> None:
    target = tmp_path / "ep.mcap"
    previous = random_episode(4)
    write_episode(previous, target)
    with pytest.raises(EpisodeWriteError):
        write_episode(_with_bad_frame(3), target)
    assert_episode_exact(previous, read_episode(target))
    assert [p.name for p in tmp_path.iterdir()] == ["ep.mcap"]


def test_unwritable_folder(tmp_path: Path) -> None:
    target = tmp_path / "absent" / "ep.mcap"
    with pytest.raises(EpisodeWriteError) as info:
        write_episode(random_episode(1), target)
    assert str(target) in str(info.value)
    assert not target.exists()


_WRITER = textwrap.dedent("""
    import sys
    import numpy as np
    from hapdata.episode import Episode, EpisodeMetadata
    from hapdata.mcapio import write_episode
    from hapdata.scene import Frame, People, Pose2D

    rng = np.random.default_rng(0)
    points = rng.uniform(-5, 5, (700, 2))  # float64 fields: the largest messages
    frames = tuple(Frame(i, Pose2D(0.0, 0.0, 0.1), People(), points) for i in range(20_000))
    grid = np.zeros((200, 200), np.uint8)
    episode = Episode(EpisodeMetadata("big", "test"), grid, grid, frames=frames)
    print("writing", flush=True)
    write_episode(episode, sys.argv[1])
    print("done", flush=True)
""")


def test_killed_write_leaves_no_target(tmp_path: Path) -> None:
    target = tmp_path / "big.mcap"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(target)],
                            stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "writing"
        deadline = time.monotonic() + 30
        temps: list[Path] = []
        while time.monotonic() < deadline:
            temps = [p for p in tmp_path.glob(".big.mcap.tmp-*") if p.stat().st_size > 0]
            if temps:
                break
            time.sleep(0.005)
        assert temps, "the writer never started its temporary file"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not target.exists()
    # A killed process cannot clean up: only its hidden temporary file is left.
    assert [p.name.startswith(".big.mcap.tmp-") for p in tmp_path.iterdir()] == [True]
