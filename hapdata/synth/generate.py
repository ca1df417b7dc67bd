"""Synthetic episodes: one scene, one expert path, one MCAP file each; whole datasets.

Episode ``index`` of a dataset with seed ``seed`` depends on nothing else (its random
generator is ``numpy.random.SeedSequence(seed, spawn_key=(index,))``, the ``index``-th child
of the seed's sequence), so a dataset is the same whatever the number of workers, whichever
executor runs it and in whatever order the episodes finish; the files are byte-identical
(nothing in them depends on the time or the machine: maps are recorded by name and SHA-256,
not by path).

An episode: its scenario source (a map file or a procedural kind) is drawn once; then up to
``max_attempts`` scenes are drawn (:func:`hapdata.synth.sampler.sample_scenario`) until one
has an expert path no longer than ``max_detour`` times the robot-goal distance. The
episode holds the scene (laser points, people, goal), the authors' input raster of it, the
label (the expert path, 3 px wide) and the path itself; no time series. ``source_origin``
places the scene frame in the world map (``source_frame`` ``map``).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from hapdata import __version__
from hapdata.command_report import Failure
from hapdata.config import NonNegativeInt, check_value
from hapdata.episode import Episode, EpisodeMetadata
from hapdata.errors import ConfigError, FileError
from hapdata.executor import BatchReport, ExecutorKind, Failed, run_batch
from hapdata.files import make_folder, write_json
from hapdata.grid import AUTHORS_STYLE, PAPER_GRID
from hapdata.mcapio import write_episode
from hapdata.progress import ProgressMode
from hapdata.raster import clip_path_to_window, rasterize_path, rasterize_scene
from hapdata.scene import Path2D
from hapdata.social import social_cost_grid
from hapdata.synth.config import SynthConfig
from hapdata.synth.expert import expert_path
from hapdata.synth.maps import load_map, map_dir_of
from hapdata.synth.procedural import procedural_map
from hapdata.synth.sampler import World, prepare_world, sample_scenario

CONFIG_FILE = "synth.json"
"""The dataset's generation record, next to the episodes."""
SYNTH_FORMAT = "hapdata.synth"
LICENCE = "BSD-3-Clause"
"""Licence of a synthetic episode (hapdata's; the authors' maps are BSD-3-Clause too)."""


def episode_rng(seed: int, index: int) -> np.random.Generator:
    """The random generator of episode ``index`` of a dataset with ``seed``."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(index,))))


def episode_id(seed: int, index: int) -> str:
    """``synth-<seed>-<index, 6 digits>``: unique in a dataset, sorted in index order."""
    return f"synth-{seed}-{index:06d}"


def _check_seed(seed: int) -> int:
    out: int = check_value("seed", seed, NonNegativeInt)
    return out


@functools.lru_cache(maxsize=16)
def _map_world(path: str, unknown_blocks: bool) -> World:
    """A map file made ready for sampling, once per process (workers reuse it)."""
    return prepare_world(load_map(path), unknown_blocks)


def resolve_maps(config: SynthConfig, base: str | os.PathLike[str] | None = None) -> SynthConfig:
    """``config`` with its map paths made absolute (relative ones against ``base``, default
    the working folder; ``hapdata:maps`` is the package's maps folder), each checked to
    exist, so that workers find them."""
    root = map_dir_of(base) if base is not None else Path.cwd()
    paths = []
    for m in config.maps:
        p = Path(m).expanduser()
        p = p if p.is_absolute() else root / p
        if not p.is_file():
            raise FileError(p, "no such map file")
        paths.append(str(p.resolve()))
    return replace(config, maps=tuple(paths))


def _world(source: str, config: SynthConfig, rng: np.random.Generator) -> World:
    if source.startswith("procedural:"):
        kind = source.split(":", 1)[1]
        return prepare_world(procedural_map(kind, rng), config.laser.unknown_blocks)
    return _map_world(source, config.laser.unknown_blocks)


def _record_config(config: SynthConfig) -> dict[str, Any]:
    """The config as an episode records it: map files by name (paths differ by machine)."""
    out = config.to_dict()
    out["maps"] = [Path(m).stem for m in config.maps]
    return out


def _detour(xy: np.ndarray) -> float:
    """Path length over the straight start-goal distance."""
    straight = float(np.linalg.norm(xy[-1] - xy[0]))
    return Path2D(xy).length_m / straight if straight > 0 else 1.0


def generate_episode(config: SynthConfig, seed: int, index: int) -> Episode:
    """Episode ``index`` of the dataset with ``seed`` (see the module docstring).

    Raises :class:`ConfigError` when no valid scene is found in ``config.max_attempts``.
    """
    _check_seed(seed)
    rng = episode_rng(seed, index)
    sources = config.sources()
    source = sources[int(rng.integers(0, len(sources)))]
    grid, style = PAPER_GRID, AUTHORS_STYLE
    world = _world(source, config, rng)
    for attempt in range(1, config.max_attempts + 1):
        if source.startswith("procedural:") and attempt > 1 and attempt % 20 == 1:
            world = _world(source, config, rng)  # a fresh layout now and then
        scenario = sample_scenario(world, config, rng, grid)
        if scenario is None:
            continue
        cost = social_cost_grid(scenario.scene, grid, config.weights, config.shape)
        planner_seed = int(rng.integers(0, 2**31))
        path = expert_path(scenario, cost, config, planner_seed, grid)
        if path is None or _detour(path.xy_m) > config.max_detour > 0:
            continue
        scene = scenario.scene
        label_xy = clip_path_to_window(path.xy_m, grid)
        params: dict[str, Any] = {
            "seed": seed, "index": index, "source": world.map.name,
            "map": world.map.describe(), "attempts": attempt,
            **scenario.params,
            "expert": {"planner": path.planner, "cost": path.cost,
                       "iterations": path.iterations, "planner_seed": planner_seed,
                       "length_m": Path2D(path.xy_m).length_m},
            "config": _record_config(config),
        }
        meta = EpisodeMetadata(
            episode_id=episode_id(seed, index), source=f"synth:{seed}:{index}",
            source_kind="synth", source_frame="map", scenario=world.map.name,
            scenario_params=params, licence=LICENCE, hapdata_version=__version__)
        return Episode(metadata=meta, input_grid=rasterize_scene(scene, grid, style),
                       label_grid=rasterize_path(label_xy, grid, style), scene=scene,
                       path=Path2D(path.xy_m), grid=grid, style=style,
                       source_origin=scenario.robot_in_map)
    raise ConfigError(f"episode {index} (seed {seed}): no valid scene with an expert path in "
                      f"{config.max_attempts} attempts on {world.map.name} (too little free "
                      f"space for the goal range and the people?)")


# --- datasets -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeSummary:
    """What a worker reports of one episode it wrote."""

    index: int
    episode_id: str
    file: str
    """The episode file's name in the output folder."""
    scenario: str
    n_people: int
    path_length_m: float
    expert_cost: float
    attempts: int


@dataclass(frozen=True)
class SynthJob:
    """What every worker needs to make and write episodes (picklable)."""

    config: SynthConfig
    """The generation settings, map paths absolute."""
    seed: int
    """The dataset's seed."""
    out_dir: str
    """The output folder (it must exist)."""


def write_one(job: SynthJob, index: int) -> EpisodeSummary:
    """Make episode ``index`` and write it to ``<out_dir>/<episode id>.mcap``."""
    episode = generate_episode(job.config, job.seed, index)
    name = f"{episode.episode_id}.mcap"
    write_episode(episode, Path(job.out_dir) / name)
    params = episode.metadata.scenario_params
    path_len = episode.path.length_m if episode.path is not None else math.nan
    return EpisodeSummary(index, episode.episode_id, name, episode.metadata.scenario,
                          int(params["n_people"]), path_len, float(params["expert"]["cost"]),
                          int(params["attempts"]))


@dataclass(frozen=True)
class SynthReport:
    """What :func:`generate_dataset` did (a :class:`hapdata.command_report.Report`)."""

    out_dir: Path
    seed: int
    batch: BatchReport[int, EpisodeSummary]
    """One outcome per index, in index order."""

    @property
    def episodes(self) -> list[EpisodeSummary]:
        """The episodes written, in index order."""
        return self.batch.done

    @property
    def failed(self) -> list[Failed[int]]:
        """The indices that failed, with their errors."""
        return self.batch.failed

    @property
    def failures(self) -> tuple[Failure, ...]:
        return self.batch.failures

    @property
    def ok(self) -> bool:
        return self.batch.ok

    def summary_lines(self) -> list[str]:
        """``"N done, M failed in S s -> OUT_DIR"`` (the failures are in :attr:`failures`)."""
        return [f"{self.batch.summary(max_failures=0).rstrip('.')} -> {self.out_dir}"]


def synth_record(config: SynthConfig, seed: int, indices: Sequence[int]) -> dict[str, Any]:
    """The ``synth.json`` record of a dataset (no times: it is deterministic too)."""
    first = indices[0] if len(indices) else 0
    return {"format": SYNTH_FORMAT, "version": 1, "seed": seed, "episodes": len(indices),
            "first_index": first, "config": _record_config(config),
            "hapdata_version": __version__}


def generate_dataset(out_dir: str | os.PathLike[str], n: int, *, seed: int,
                     config: SynthConfig | None = None, start: int = 0,
                     workers: int | None = None, executor: ExecutorKind = "local",
                     address: str | None = None, progress: ProgressMode = "auto",
                     map_base: str | os.PathLike[str] | None = None) -> SynthReport:
    """Write episodes ``start .. start + n - 1`` of the dataset ``seed`` into ``out_dir``.

    Map paths in ``config`` are resolved against ``map_base`` (default: the working folder).
    Writes ``out_dir/synth.json`` too. One episode's failure (no valid scene) is reported in
    the batch and does not stop the others.
    """
    _check_seed(seed)
    check_value("-n", n, NonNegativeInt)
    check_value("start index", start, NonNegativeInt)
    cfg = resolve_maps(config or SynthConfig(), map_base)
    for m in cfg.maps:  # fail early on a bad map file, with its name, before any work
        _map_world(m, cfg.laser.unknown_blocks)
    out = Path(out_dir)
    make_folder(out)
    indices = range(start, start + n)
    record = synth_record(cfg, seed, indices)
    target = out / CONFIG_FILE
    write_json(target, record, sort_keys=True)
    job = SynthJob(cfg, seed, str(out))
    batch = run_batch(functools.partial(write_one, job), indices, workers=workers,
                      executor=executor, address=address, desc="synth", progress=progress,
                      shared_dir=out)
    return SynthReport(out, seed, batch)
