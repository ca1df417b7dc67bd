"""Episodes and results survive write -> read bit for bit."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hapdata.episode import Episode, EpisodeMetadata
from hapdata.grid import GridSpec
from hapdata.mcapio import read_episode, read_result, write_episode, write_result
from hapdata.mcapio.reader import McapFile
from hapdata.mcapio.topics import FRAME_OBSTACLES, SCENE_OBSTACLES
from hapdata.scene import Frame, People, Pose2D, Scene
from tests.mcapio.factories import (
    assert_episode_exact,
    assert_result_exact,
    random_episode,
    random_result,
)


@pytest.mark.parametrize("seed", range(12))
def test_seeded_episodes_round_trip(tmp_path: Path, seed: int) -> None:
    episode = random_episode(seed)
    path = write_episode(episode, tmp_path / "ep.mcap")
    assert path == tmp_path / "ep.mcap"
    assert_episode_exact(episode, read_episode(path))
    assert_episode_exact(episode, read_episode(path, frames=False), frames=False)


@given(seed=st.integers(0, 2**32 - 1))
@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_random_episodes_round_trip(tmp_path: Path, seed: int) -> None:
    episode = random_episode(seed)
    path = write_episode(episode, tmp_path / f"{seed}.mcap")
    assert_episode_exact(episode, read_episode(path))


def test_grid_only_episode_round_trips(tmp_path: Path) -> None:
    episode = random_episode(5, grid_only=True)
    assert episode.scene is None
    assert episode.path is None
    assert episode.frames == ()
    back = read_episode(write_episode(episode, tmp_path / "grid.mcap"))
    assert_episode_exact(episode, back)
    assert back.scene is None
    assert back.path is None


def test_empty_scene_round_trips(tmp_path: Path) -> None:
    """No people, no points, one frame with nothing in it."""
    grid = GridSpec()
    scene = Scene(np.zeros((0, 2)), People(), Pose2D(1.0, 2.0, -3.0))
    frame = Frame(0, Pose2D(0.0, 0.0), People(), np.zeros((0, 2)))
    episode = Episode(EpisodeMetadata("empty", "test"), np.zeros(grid.shape, np.uint8),
                      np.zeros(grid.shape, np.uint8), scene=scene, frames=(frame,))
    assert_episode_exact(episode, read_episode(write_episode(episode, tmp_path / "e.mcap")))


def _point_layouts(path: Path) -> list[tuple[str, int, set[int], int]]:
    with McapFile(path) as file:
        return sorted((m.topic, m.sequence, {f.datatype for f in m.message.fields},
                       m.message.point_step)
                      for m in file.messages([SCENE_OBSTACLES, FRAME_OBSTACLES]))


def test_point_fields_are_float32_only_when_exact(tmp_path: Path) -> None:
    """FLOAT32 (7) when every value of every message of the channel is a float32."""
    exact = np.array([[0.5, -1.25], [3.0, 2.0**-20], [-0.0, 2.0**100]])
    inexact = np.array([[0.1, 0.2]])
    grid = np.zeros((200, 200), np.uint8)
    scene = Scene(exact, People(), Pose2D(1, 1))

    def frames(*points: np.ndarray) -> tuple[Frame, ...]:
        return tuple(Frame(i, Pose2D(0, 0), People(), p) for i, p in enumerate(points))

    laser = Episode(EpisodeMetadata("f32", "test"), grid, grid, scene=scene,
                    frames=frames(exact, exact))
    path = write_episode(laser, tmp_path / "f32.mcap")
    assert _point_layouts(path) == [(FRAME_OBSTACLES, 0, {7}, 12), (FRAME_OBSTACLES, 1, {7}, 12),
                                    (SCENE_OBSTACLES, 0, {7}, 12)]
    assert_episode_exact(laser, read_episode(path))

    # One inexact frame makes the whole channel FLOAT64 (Rerun needs one layout per channel).
    mixed = Episode(EpisodeMetadata("mixed", "test"), grid, grid, scene=scene,
                    frames=frames(exact, inexact))
    path = write_episode(mixed, tmp_path / "mixed.mcap")
    assert _point_layouts(path) == [(FRAME_OBSTACLES, 0, {8}, 24), (FRAME_OBSTACLES, 1, {8}, 24),
                                    (SCENE_OBSTACLES, 0, {7}, 12)]
    back = read_episode(path)
    assert back.scene is not None
    assert back.scene.obstacles_xy_m.dtype == np.float64
    assert_episode_exact(mixed, back)


@pytest.mark.parametrize("seed", range(10))
def test_results_round_trip(tmp_path: Path, seed: int) -> None:
    result = random_result(seed)
    path = write_result(result, tmp_path / "r.mcap")
    assert_result_exact(result, read_result(path))


def test_results_without_the_tree(tmp_path: Path) -> None:
    result = random_result(3)
    assert len(result.tree) > 0
    path = write_result(result, tmp_path / "r.mcap")
    back = read_result(path, tree=False)
    assert len(back.tree) == 0
    assert_result_exact(dataclasses.replace(result, tree=back.tree), back)


def test_write_replaces_an_existing_file(tmp_path: Path) -> None:
    target = tmp_path / "ep.mcap"
    write_episode(random_episode(1), target)
    second = random_episode(2)
    write_episode(second, target)
    assert_episode_exact(second, read_episode(target))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ep.mcap"]
