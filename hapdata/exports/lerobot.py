"""A dataset folder's demonstrations as a LeRobot dataset, format v3.0.

``export_lerobot(DIR, OUT)`` reads the selected episodes twice: a scan (which episodes can
be written, at what rate, how many people slots they need), then, in order, each episode's
frames (drawn and encoded in workers), written as they come: one row group of the data file
and one row of ``meta/episodes`` per episode, the statistics merged as they go. The files
and fields are :mod:`hapdata.exports.lerobot_format`'s, the per-frame values
:mod:`hapdata.exports.timeseries`'.

``fps`` is the recording's rate: the median over the episodes of (frames - 1) / duration,
rounded (10 for the authors' bags, whose header stamps are quantised to 0.1 s and repeat,
which is why they are kept in ``stamp_ns`` rather than used as the time). An episode
recorded at a rate more than :data:`RATE_TOLERANCE` away from ``fps`` fails, as do episodes
without frames (grid-only and synthetic ones).

The people slots are the most people of any exported episode, or ``people_slots`` when
given: a fixed width, so that exports of different dataset folders have the same features
and LeRobot merges them (``lerobot-edit-dataset merge`` requires equal ``features``). An
episode with more people than ``people_slots`` refuses the whole export (a dataset is
written with one width or not at all).
"""

from __future__ import annotations

import functools
import io
import math
import statistics
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd
import pyarrow as pa
from PIL import Image

from hapdata import __version__
from hapdata.command_report import Failure
from hapdata.episode import Episode
from hapdata.errors import ConfigError, FileError
from hapdata.executor import Done, ExecutorKind, iter_batch
from hapdata.exports import card
from hapdata.exports import lerobot_stats as st
from hapdata.exports.lerobot_format import (
    ACTION_SOURCE,
    CARD_FILE,
    CODEBASE_VERSION,
    DATA_PATH,
    DEFAULT_CHUNK_SIZE,
    DEFAULT_DATA_FILE_SIZE_IN_MB,
    DEFAULT_VIDEO_FILE_SIZE_IN_MB,
    EPISODES_PATH,
    IMAGE_KEY,
    INFO_PATH,
    PROVENANCE_PATH,
    STATS_PATH,
    TASKS_PATH,
    data_schema,
    features_of,
    file_path,
    task_text,
)
from hapdata.exports.selection import Selection, left_out_lines, select, stale
from hapdata.exports.shards import IMAGE_TYPE, MIB, ShardWriter
from hapdata.exports.staging import staged_folder
from hapdata.exports.timeseries import (
    episode_series,
    frame_raster,
    frame_rate_hz,
    people_ids,
)
from hapdata.files import write_json, write_text
from hapdata.mcapio import read_episode
from hapdata.progress import ProgressMode

EPISODES_BLOCK = 100
"""Episode rows per row group of ``meta/episodes``."""
RATE_TOLERANCE = 0.25
"""Largest relative difference between an episode's rate and the dataset's fps."""


# --- work on one episode (in a worker) -----------------------------------------------------

@dataclass(frozen=True)
class EpisodeScan:
    """What the export needs to know of an episode before writing any of it."""

    episode_id: str
    n_frames: int
    rate_hz: float
    n_people: int


@dataclass(frozen=True)
class EpisodeFrames:
    """One episode's frames, ready for the data file (a worker's result)."""

    stamps_ns: npt.NDArray[np.int64]
    state: npt.NDArray[np.float32]
    goal: npt.NDArray[np.float32]
    people: npt.NDArray[np.float32]
    action: npt.NDArray[np.float32]
    pngs: list[bytes]
    image_stats: st.FeatureStats
    task: str


def _read(path: str) -> Episode:
    episode = read_episode(path, frames=True)
    if not episode.frames or episode.scene is None:
        raise FileError(path, "no frames: a grid-only or synthetic episode has no time "
                              "series to export")
    return episode


def scan_episode(path: str) -> EpisodeScan:
    """Id, frame count, rate and people of an episode file."""
    episode = _read(path)
    return EpisodeScan(episode.episode_id, len(episode.frames),
                       frame_rate_hz(len(episode.frames), episode.duration_s),
                       len(people_ids(episode.frames)))


def _rgb_png(grid: npt.NDArray[np.uint8]) -> bytes:
    out = io.BytesIO()
    Image.fromarray(np.repeat(grid[:, :, None], 3, axis=2), mode="RGB").save(out, format="PNG")
    return out.getvalue()


def episode_frames(path: str, *, fps: float, slots: int,
                   shape: tuple[int, int]) -> EpisodeFrames:
    """The frames of an episode file at ``fps``, with ``slots`` people slots and rasters
    of ``shape``."""
    episode = _read(path)
    if episode.grid.shape != shape:
        raise FileError(path, f"grid {episode.grid.shape}, the export's is {shape}")
    try:
        series = episode_series(episode, fps=fps, slots=slots)
    except ValueError as exc:
        raise FileError(path, str(exc)) from exc
    goal = series.goal
    grey = np.stack([frame_raster(f, goal, episode.grid, episode.style)
                     for f in episode.frames])
    grey_stats = st.image_stats(grey[..., None])
    rgb_stats = {k: v if k == "count" else np.repeat(v, 3, axis=0)
                 for k, v in grey_stats.items()}
    n = len(series)
    return EpisodeFrames(
        stamps_ns=series.stamps_ns, state=series.state.astype(np.float32),
        goal=np.tile(np.array([goal.x_m, goal.y_m, goal.yaw_rad], np.float32), (n, 1)),
        people=series.people.astype(np.float32), action=series.action.astype(np.float32),
        pngs=[_rgb_png(g) for g in grey], image_stats=rgb_stats,
        task=task_text(goal.x_m, goal.y_m, goal.yaw_rad))


# --- the export ----------------------------------------------------------------------------

@dataclass(frozen=True)
class LeRobotExportReport:
    """What :func:`export_lerobot` wrote (a :class:`hapdata.command_report.Report`)."""

    out_dir: Path
    episodes: int
    frames: int
    fps: int
    splits: dict[str, str]
    """LeRobot's ``splits``: part name to ``"from:to"`` episode indices."""
    failures: tuple[Failure, ...] = ()
    left_out: int = 0
    people_slots: int = 1
    """The people slots of ``observation.environment_state``."""
    people_max: int = 0
    """The most people of an exported episode (``--people-slots`` for a merge: the largest
    of this number over the exports to merge)."""
    datasets: tuple[str, ...] = ()
    """With ``dataset_per_part``: the parts written, each a dataset in ``out_dir/PART``
    (``splits`` then says ``"PART/ 0:N"``)."""

    @property
    def ok(self) -> bool:
        return not self.failures

    def summary_lines(self) -> list[str]:
        where = "episodes " + (", ".join(f"{k} {v}" for k, v in self.splits.items())
                               or "none")
        if self.datasets:
            where = "datasets " + ", ".join(self.splits[d] for d in self.datasets)
        return [f"wrote {self.out_dir}: {self.episodes} episodes, {self.frames} frames at "
                f"{self.fps} fps ({where}), {self.people_slots} people slots (most "
                f"people in an episode: {self.people_max}), {len(self.failures)} failed",
                *left_out_lines(self.left_out)]


@dataclass(frozen=True)
class _Plan:
    """What the scan decided: the episodes to write, in order, and the dataset's shape."""

    selection: Selection
    order: list[tuple[str, int]]
    """(part, index position) of every selected episode, in export order."""
    items: list[str]
    """The episode file of each, parallel to :attr:`order`."""
    keep: list[int]
    """The positions in :attr:`order` that passed the scan."""
    fps: int
    fps_given: bool
    rates: list[float]
    """The scanned episodes' own rates, Hz."""
    slots: int
    slots_given: bool
    most_people: int
    """The most people of any kept episode (at most :attr:`slots`)."""
    shape: tuple[int, int]


@dataclass
class _Writing:
    """The state of an export as episodes are written, in order."""

    data: ShardWriter
    episodes: ShardWriter
    chunks_size: int
    tasks: dict[str, int] = field(default_factory=dict)
    frames: int = 0
    n_episodes: int = 0
    stats: dict[str, st.FeatureStats] = field(default_factory=dict)
    pending: list[dict[str, Any]] = field(default_factory=list)
    licences: Counter[str] = field(default_factory=Counter)
    splits: dict[str, str] = field(default_factory=dict)

    def chunk_file(self, index: int) -> tuple[int, int]:
        return index // self.chunks_size, index % self.chunks_size


def _episode_table(ep: EpisodeFrames, episode_index: int, task_index: int, first: int,
                   fps: int) -> tuple[pa.Table, dict[str, st.FeatureStats]]:
    """The frames of an episode as a table of the data schema, and their statistics."""
    n = len(ep.stamps_ns)
    frame_index = np.arange(n, dtype=np.int64)
    columns: dict[str, npt.NDArray[Any]] = {
        "observation.state": ep.state, "observation.goal": ep.goal,
        "observation.environment_state": ep.people, "action": ep.action,
        "stamp_ns": ep.stamps_ns, "timestamp": (frame_index / fps).astype(np.float32),
        "frame_index": frame_index,
        "episode_index": np.full(n, episode_index, np.int64),
        "index": first + frame_index, "task_index": np.full(n, task_index, np.int64),
    }
    stats = {k: st.vector_stats(v) for k, v in columns.items()}
    stats[IMAGE_KEY] = ep.image_stats
    arrays: dict[str, pa.Array] = {
        k: (pa.FixedSizeListArray.from_arrays(pa.array(v.reshape(-1)), v.shape[1])
            if v.ndim == 2 else pa.array(v))
        for k, v in columns.items()}
    arrays[IMAGE_KEY] = pa.array([{"bytes": b, "path": None} for b in ep.pngs], IMAGE_TYPE)
    return pa.table(arrays), stats


def _flush_episodes(w: _Writing) -> None:
    """Write the pending rows of ``meta/episodes``, which must name their own file."""
    if not w.pending:
        return
    probe = pa.Table.from_pylist(w.pending)
    chunk, file = w.chunk_file(w.episodes.place(probe.num_rows, probe.nbytes))
    for row in w.pending:
        row["meta/episodes/chunk_index"], row["meta/episodes/file_index"] = chunk, file
    w.episodes.append(pa.Table.from_pylist(w.pending))
    w.pending = []


def _no_episode(root: Path, failures: list[Failure]) -> ConfigError:
    first = f": {failures[0]}" if failures else ""
    return ConfigError(f"{root}: no episode to export ({len(failures)} failed){first}")


def _scan(selection: Selection, fps: int | None, people_slots: int | None,
          failures: list[Failure], *, workers: int | None, executor: ExecutorKind,
          progress: ProgressMode) -> _Plan:
    """Read every selected episode once: which can be written, at what rate, how many
    people slots they need (``ConfigError`` if one needs more than ``people_slots``)."""
    order = [(name, p) for name, positions in selection.parts.items() for p in positions]
    items = [str(selection.path(p)) for _, p in order]
    scans: dict[int, EpisodeScan] = {}
    for outcome in iter_batch(scan_episode, items, workers=workers, executor=executor,
                              desc="export lerobot: scan", progress=progress):
        if not isinstance(outcome, Done):
            failures.append(outcome.failure())
        elif outcome.value.episode_id != (expected := selection.episode_id(
                order[outcome.index][1])):
            failures.append(stale(outcome.item, outcome.value.episode_id, expected))
        else:
            scans[outcome.index] = outcome.value
    if not scans:
        raise _no_episode(selection.root, failures)
    rates = [s.rate_hz for s in scans.values() if math.isfinite(s.rate_hz)]
    rate = fps if fps is not None else max(round(statistics.median(rates)) if rates else 1, 1)
    keep = []
    for i, s in sorted(scans.items()):
        if math.isfinite(s.rate_hz) and abs(s.rate_hz - rate) > RATE_TOLERANCE * rate:
            path = items[i]
            failures.append(Failure(path, f"{path}: recorded at {s.rate_hz:.2f} Hz, the "
                                          f"export's rate is {rate} fps"))
        else:
            keep.append(i)
    if not keep:
        raise _no_episode(selection.root, failures)
    most = max(keep, key=lambda i: scans[i].n_people)
    needed = max(scans[most].n_people, 1)
    if people_slots is not None and needed > people_slots:
        crowded = sum(scans[i].n_people > people_slots for i in keep)
        others = f" (and {crowded - 1} more episodes)" if crowded > 1 else ""
        raise ConfigError(f"{items[most]}: {scans[most].n_people} people, more than "
                          f"--people-slots {people_slots}{others}; export with "
                          f"--people-slots {needed} or more")
    slots = needed if people_slots is None else people_slots
    return _Plan(selection, order, items, keep, rate, fps is not None, rates, slots,
                 people_slots is not None, scans[most].n_people, _grid_shape(selection))


def export_lerobot(dataset_dir: str | Path, out_dir: str | Path, *, split: str | None = None,
                   fps: int | None = None, robot_type: str | None = None,
                   data_mb: float = DEFAULT_DATA_FILE_SIZE_IN_MB,
                   chunks_size: int = DEFAULT_CHUNK_SIZE, people_slots: int | None = None,
                   dataset_per_part: bool = False, workers: int | None = 1,
                   executor: ExecutorKind = "local", progress: ProgressMode = "auto",
                   overwrite: bool = False, command: str | None = None) -> LeRobotExportReport:
    """Write the episodes of ``dataset_dir`` (all, or the parts of ``split``, one after the
    other, each a LeRobot split) to ``out_dir`` as a LeRobot v3.0 dataset (module doc).

    ``fps``: the dataset's rate (default: the recording's, estimated). Data files hold at
    most ``data_mb`` MiB, ``chunks_size`` files a chunk folder. ``people_slots``: the width
    of ``observation.environment_state`` in people (default: the most of any episode; give
    the same value to exports that are to be merged). ``dataset_per_part``: write each part
    of ``split`` as a dataset of its own, ``out_dir/PART`` (what ``lerobot-edit-dataset
    split`` makes), all with the same features, rate and people slots. A bad episode is a
    failure in the report and the export goes on; ``out_dir`` appears only when it is
    complete (see :mod:`hapdata.exports.staging`), and must not exist or be empty unless
    ``overwrite``. ``command`` is recorded in the card (default: the equivalent command
    line).
    """
    root, out = Path(dataset_dir), Path(out_dir)
    for name, value, good in (("chunks_size", chunks_size, chunks_size >= 1),
                              ("data_mb", data_mb, 0 < data_mb < math.inf),
                              ("fps", fps, fps is None or fps >= 1)):
        if not good:
            raise ConfigError(f"{name}: expected a number > 0, got {value}")
    if people_slots is not None and people_slots < 1:
        raise ConfigError(f"--people-slots {people_slots}: must be at least 1")
    if dataset_per_part and split is None:
        raise ConfigError("--dataset-per-part needs --split (the parts to write)")
    selection = select(root, split)
    failures: list[Failure] = list(selection.missing)
    plan = _scan(selection, fps, people_slots, failures, workers=workers, executor=executor,
                 progress=progress)
    command = command or card.export_command(
        "lerobot", root, out, split=split,
        extra=("--dataset-per-part",) if dataset_per_part else ())
    options = _Options(robot_type, data_mb, chunks_size, command)
    parts = {None: plan.keep} if not dataset_per_part else {
        name: [i for i in plan.keep if plan.order[i][0] == name] for name in selection.parts}
    written: dict[str | None, _Writing] = {}
    with staged_folder(out, source=root, kind="export-lerobot", overwrite=overwrite,
                       command="hapdata export lerobot") as tmp:
        for part, keep in parts.items():
            folder = tmp if part is None else tmp / part
            w = _write_dataset(folder, plan, keep, part, options, failures=failures,
                               workers=workers, executor=executor, progress=progress)
            if w is not None:
                written[part] = w
        if not written:
            raise _no_episode(root, failures)
    ws = list(written.values())
    splits = (dict(ws[0].splits) if not dataset_per_part else
              {str(part): f"{part}/ 0:{w.n_episodes}" for part, w in written.items()})
    return LeRobotExportReport(out, sum(w.n_episodes for w in ws), sum(w.frames for w in ws),
                               plan.fps, splits, tuple(failures), selection.left_out,
                               plan.slots, plan.most_people,
                               tuple(str(p) for p in written if p is not None))


@dataclass(frozen=True)
class _Options:
    """The export's options that every dataset it writes shares."""

    robot_type: str | None
    data_mb: float
    chunks_size: int
    command: str


def _write_dataset(folder: Path, plan: _Plan, keep: list[int], part: str | None,
                   options: _Options, *, failures: list[Failure], workers: int | None,
                   executor: ExecutorKind, progress: ProgressMode) -> _Writing | None:
    """Write the episodes ``keep`` (positions in ``plan.order``) as one LeRobot dataset in
    ``folder``, the export's ``part`` (None: every part); None if none could be written."""
    features = features_of(*plan.shape, plan.slots)
    bound = max(int(options.data_mb * MIB), 1)
    chunks_size = options.chunks_size
    w = _Writing(
        ShardWriter(folder, data_schema(features),
                    lambda i: file_path(DATA_PATH, i, chunks_size), max_bytes=bound),
        ShardWriter(folder, None, lambda i: file_path(EPISODES_PATH, i, chunks_size),
                    max_bytes=bound),
        chunks_size)
    _write_all(w, plan, keep, failures, workers=workers, executor=executor,
               progress=progress)
    w.data.close()
    w.episodes.close()
    if w.n_episodes == 0:
        return None
    tasks = pd.DataFrame({"task_index": list(w.tasks.values())},
                         index=pd.Index(list(w.tasks), name="task"))
    (folder / TASKS_PATH).parent.mkdir(parents=True, exist_ok=True)
    with (folder / TASKS_PATH).open("wb") as stream:  # (a file: a colon is no URI)
        tasks.to_parquet(stream)
    data_mb = options.data_mb
    info = {
        "codebase_version": CODEBASE_VERSION, "robot_type": options.robot_type,
        "total_episodes": w.n_episodes, "total_frames": w.frames,
        "total_tasks": len(w.tasks), "chunks_size": chunks_size,
        "data_files_size_in_mb": int(data_mb) if data_mb == int(data_mb) else data_mb,
        "video_files_size_in_mb": DEFAULT_VIDEO_FILE_SIZE_IN_MB, "fps": plan.fps,
        "splits": w.splits, "data_path": DATA_PATH, "video_path": None,
        "features": features,
    }
    write_json(folder / INFO_PATH, info)
    write_json(folder / STATS_PATH, st.stats_json(w.stats))
    write_json(folder / PROVENANCE_PATH, _provenance(plan, options.command, w, part))
    write_text(folder / CARD_FILE, _card(plan, info, options.command, w, part))
    return w


def _grid_shape(selection: Selection) -> tuple[int, int]:
    """The most common grid shape of the selected episodes (the export's raster shape)."""
    idx = selection.index
    shapes = Counter((int(idx.iloc[p]["grid_rows"]), int(idx.iloc[p]["grid_cols"]))
                     for ps in selection.parts.values() for p in ps)
    return shapes.most_common(1)[0][0] if shapes else (200, 200)


def _write_all(w: _Writing, plan: _Plan, keep: list[int], failures: list[Failure], *,
               workers: int | None, executor: ExecutorKind, progress: ProgressMode) -> None:
    """Write the episodes ``keep`` (positions in ``plan.order``, scanned and kept): their
    frames and metadata rows, in order."""
    fn = functools.partial(episode_frames, fps=float(plan.fps), slots=plan.slots,
                           shape=plan.shape)
    index = plan.selection.index
    bounds: dict[str, tuple[int, int]] = {}
    for outcome in iter_batch(fn, [plan.items[i] for i in keep], workers=workers,
                              executor=executor, desc="export lerobot", progress=progress):
        if not isinstance(outcome, Done):
            failures.append(outcome.failure())
            continue
        part, position = plan.order[keep[outcome.index]]
        ep: EpisodeFrames = outcome.value
        task_index = w.tasks.setdefault(ep.task, len(w.tasks))
        table, stats = _episode_table(ep, w.n_episodes, task_index, w.frames, plan.fps)
        chunk, file = w.chunk_file(w.data.write(table))
        w.pending.append({
            "episode_index": w.n_episodes, "tasks": [ep.task], "length": table.num_rows,
            "data/chunk_index": chunk, "data/file_index": file,
            "dataset_from_index": w.frames, "dataset_to_index": w.frames + table.num_rows,
            **st.episode_columns(stats),
            "episode_id": plan.selection.episode_id(position),
            "source": str(index.iloc[position]["source"]),
            "source_sha256": str(index.iloc[position]["source_sha256"]),
            "split": part,
        })
        if len(w.pending) >= EPISODES_BLOCK:
            _flush_episodes(w)
        w.stats = {k: st.aggregate_feature([w.stats[k], v]) if k in w.stats else v
                   for k, v in stats.items()}
        w.licences[str(index.iloc[position]["licence"])] += 1
        bounds[part] = (bounds.get(part, (w.n_episodes, 0))[0], w.n_episodes + 1)
        w.n_episodes += 1
        w.frames += table.num_rows
    _flush_episodes(w)
    w.splits = {part: f"{a}:{b}" for part, (a, b) in bounds.items()}


def _provenance(plan: _Plan, command: str, w: _Writing, part: str | None) -> dict[str, Any]:
    rates = plan.rates
    return {
        "format": "hapdata.lerobot-export", "version": 1, "hapdata_version": __version__,
        "command": command, "dataset": plan.selection.root.name,
        "split": plan.selection.split.name if plan.selection.split else None,
        "part": part,
        "fps": plan.fps,
        "fps_source": "given" if plan.fps_given else "the median of the episodes' rates",
        "recording_rate_hz": ({"median": statistics.median(rates), "min": min(rates),
                               "max": max(rates)} if rates else None),
        "timestamp": "frame_index / fps; the source's stamps are in stamp_ns",
        "action": ACTION_SOURCE,
        "people_slots": plan.slots,
        "people_slots_source": ("given" if plan.slots_given
                                else "the most people of an exported episode"),
        "people_max": plan.most_people,
        "frames": "scene frame: the robot's pose at the episode's first frame",
        "image": "the frame's robot-centred raster in the authors' grey levels, the three "
                 "channels equal",
        "licences": dict(w.licences),
    }


def _names(names: list[str] | None) -> str:
    if not names:
        return ""
    if len(names) > 8:
        return f"{', '.join(names[:4])}, ... {names[-1]} ({len(names)})"
    return ", ".join(names)


def _repo_id(plan: _Plan, part: str | None) -> str:
    """The repository id the card's examples load the dataset as (LeRobot names a dataset
    by it; with ``root`` given it needs no Hub)."""
    name = plan.selection.root.name or "dataset"
    return f"hapdata/{name}" if part is None else f"hapdata/{name}_{part}"


def _loading_parts(plan: _Plan, info: dict[str, Any], part: str | None) -> str:
    """The card's lines on loading one part: the ``episodes=`` recipe (LeRobot ignores
    ``splits``), or which part of which split this dataset is."""
    split = plan.selection.split
    if part is not None and split is not None:
        others = ", ".join(f"`../{p}`" for p in plan.selection.parts if p != part)
        return (f"This dataset is the part `{part}` of the split `{split.name}`; the other "
                f"parts are datasets of their own beside it ({others}), with the same "
                f"features, so `lerobot-edit-dataset merge` joins them again.")
    if len(info["splits"]) < 2:
        return ""
    first = next((k for k in info["splits"] if k != "train"), next(iter(info["splits"])))
    a, b = (int(x) for x in info["splits"][first].split(":"))
    listed = ", ".join(map(str, range(a, b))) if b - a <= 4 else f"{a}, {a + 1}, ..., {b - 1}"
    return f"""LeRobot loads every episode whatever `info.json`'s `splits` say: load one part by its
episodes (`meta/info.json`'s `splits`: {", ".join(f"`{k}` {v}" for k, v in
info["splits"].items())}; every episode row also has its `split`):

```python
import json
from pathlib import Path

splits = json.loads(Path("path/to/this/folder/meta/info.json").read_text())["splits"]
a, b = map(int, splits["{first}"].split(":"))    # {a}, {b}
part = LeRobotDataset("{_repo_id(plan, None)}", root="path/to/this/folder",
                      episodes=list(range(a, b)))
```

(`lerobot-train --dataset.episodes="[{listed}]"` does the same.)"""


def _card(plan: _Plan, info: dict[str, Any], command: str, w: _Writing,
          part: str | None) -> str:
    selection = plan.selection
    repo_id = _repo_id(plan, part)
    front = {
        "license": card.hub_licence(w.licences),
        "task_categories": ["robotics"],
        "tags": ["LeRobot", "hapdata", "human-aware-navigation", "social-navigation"],
        "configs": [{"config_name": "default", "data_files": "data/*/*.parquet"}],
    }
    feature_rows = [(k, v["dtype"], v["shape"], _names(v["names"]))
                    for k, v in info["features"].items()]
    splits = ", ".join(f"{k} (episodes {v})" for k, v in info["splits"].items())
    body = f"""
# hapdata {selection.root.name}{f" ({part})" if part else ""}: demonstrations as a LeRobot dataset

Demonstrations of human-aware robot navigation, exported by hapdata in LeRobot's dataset
format {CODEBASE_VERSION}: {info['total_episodes']} episodes, {info['total_frames']} frames
at {info['fps']} fps; splits: {splits}. The task of an episode is to reach its goal among
the people.

## Features

{card.markdown_table(("name", "dtype", "shape", "names"), feature_rows)}

Frames: the scene frame is the robot's pose at the episode's first frame (robot at the
origin facing +x). `observation.environment_state` holds {plan.slots} people slots of (x, y,
yaw, present) (the most people in one episode here: {plan.most_people}); to merge this
dataset with another hapdata export (`lerobot-edit-dataset merge` requires equal features,
fps and robot type), export both with the same `--people-slots` (at least the larger
`people_max` of their `meta/hapdata.json`). `observation.images.raster` is the robot-centred
10 m x 10 m raster of the frame in the authors' grey levels (free 0, goal 63, person 102,
person front 153, obstacle 204; the three channels equal).

**The action is not recorded but {ACTION_SOURCE}.**

`timestamp` is `frame_index / fps`; each frame's stamp in the source is `stamp_ns`.

## Licence

{card.licence_lines(w.licences)}

## How it was made

{card.made_with(command)} Details: `meta/hapdata.json`.

## Loading

```python
from lerobot.datasets.lerobot_dataset import LeRobotDataset

ds = LeRobotDataset("{repo_id}", root="path/to/this/folder")
frame = ds[0]  # observation.state, action, task, observation.images.raster: (3, H, W)
```

{_loading_parts(plan, info, part)}

Without LeRobot, `datasets.load_dataset("path/to/this/folder")` reads the frames (this
card's `configs`), and the parquet files read with pandas or pyarrow.

View an episode in Rerun: `lerobot-dataset-viz --repo-id {repo_id}
--root path/to/this/folder --episode-index 0`.

## Sharing it on the Hub

`LeRobotDataset("USER/NAME", root="path/to/this/folder").push_to_hub()` uploads it and tags
the repository `{CODEBASE_VERSION}` (LeRobot looks for that tag when it downloads), but
replaces this card with LeRobot's own; to keep it, upload the folder with
`huggingface_hub.HfApi().upload_folder(folder_path=..., repo_id="USER/NAME",
repo_type="dataset")` and tag it: `HfApi().create_tag("USER/NAME", tag="{CODEBASE_VERSION}",
repo_type="dataset")`.

## Citation

```bibtex
{card.PAPER_BIBTEX}
```
"""
    return card.card_text(front, body)
