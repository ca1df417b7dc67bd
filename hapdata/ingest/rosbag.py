"""Ingest of ROS bags: one bag to one episode file, and batches of bags in parallel.

:func:`ingest_bag` reads one bag with its profile (:mod:`~hapdata.ingest.bagread`), pairs
frames (:mod:`~hapdata.ingest.frames`), builds the episode (:mod:`~hapdata.ingest.assemble`)
and writes ``OUT_DIR/<stem>.mcap`` atomically. It is idempotent: an output already written
from a source with the same SHA-256 is left alone (``overwrite`` redoes it).
:func:`ingest_rosbags` runs it over many bags with :func:`hapdata.executor.run_batch`.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from hapdata import __version__
from hapdata.command_report import Failure
from hapdata.errors import ConfigError, EpisodeWriteError, IngestError
from hapdata.executor import ExecutorKind, run_batch
from hapdata.files import make_folder, require_regular_file, write_json
from hapdata.grid import AUTHORS_STYLE, PAPER_GRID, GridSpec, RasterStyle
from hapdata.ingest.assemble import build_episode
from hapdata.ingest.bagread import read_bag
from hapdata.ingest.frames import pair_frames
from hapdata.ingest.hashing import sha256_source
from hapdata.ingest.outcome import IngestOutcome, IngestReport, existing_source_hash
from hapdata.ingest.profile import Profile
from hapdata.ingest.sources import BagSource, find_sources
from hapdata.ingest.typestore import DefinitionKey
from hapdata.mcapio import write_episode
from hapdata.naming import episode_file_name
from hapdata.progress import ProgressMode


@dataclass(frozen=True)
class IngestOptions:
    """How bags become episodes (shared by every bag of a batch)."""

    out_dir: Path
    """Folder the episode files are written to (created if missing)."""
    profile: Profile
    """Topic profile of the bags."""
    extra_types: DefinitionKey = ()
    """Message definitions from ``--msg-dir`` (:func:`~hapdata.ingest.typestore.load_msg_dirs`)."""
    licence: str | None = None
    """Licence recorded in each episode; None: the profile's."""
    overwrite: bool = False
    """Redo episodes already written from the same source hash."""
    grid: GridSpec = PAPER_GRID
    """Grid of the input and label rasters."""
    style: RasterStyle = AUTHORS_STYLE
    """Grey levels and shapes of the rasters."""


CONFIG_FILE = "ingest.json"
"""The options of the last ``ingest rosbag`` run into a folder, saved next to its episodes."""


def write_config(options: IngestOptions) -> Path:
    """Save the run's options (profile, licence, raster) as ``OUT_DIR/ingest.json``."""
    path = options.out_dir / CONFIG_FILE
    data = {"hapdata_version": __version__, "profile": options.profile.to_dict(),
            "msg_types": sorted({name for name, _, _ in options.extra_types}),
            "licence": options.licence, "overwrite": options.overwrite,
            "grid": options.grid.to_dict(), "style": options.style.to_dict()}
    return write_json(path, data, what="the run's options", error=IngestError)


def ingest_bag(source: BagSource, options: IngestOptions) -> IngestOutcome:
    """Ingest one bag into ``options.out_dir`` (see the module docstring)."""
    output = options.out_dir / episode_file_name(source.stem)
    if not source.path.is_dir():  # a FIFO or a device named .bag would block or never end
        require_regular_file(source.path, error=IngestError)
    try:
        sha256 = sha256_source(source.path)
    except OSError as exc:
        raise IngestError(source.path, f"cannot read: {exc.strerror or exc}") from exc
    if not options.overwrite and output.exists() and existing_source_hash(output) == sha256:
        return IngestOutcome(str(source.path), str(output), source.stem, "skipped")
    series = read_bag(source, options.profile, options.extra_types)
    pairing = pair_frames(series, options.profile.sync)
    licence = options.licence if options.licence is not None else options.profile.licence
    try:
        built = build_episode(series, pairing, source=source, sha256=sha256,
                              profile=options.profile, licence=licence, grid=options.grid,
                              style=options.style)
    except ValueError as exc:  # a core type refused a value (e.g. a non-finite result)
        raise IngestError(source.path, f"cannot build the episode: {exc}") from exc
    try:
        write_episode(built.episode, output)
    except EpisodeWriteError as exc:
        raise IngestError(source.path, f"cannot write {output}: {exc.reason}") from exc
    return IngestOutcome(str(source.path), str(output), source.stem, "written", built.warnings)


def ingest_rosbags(paths: Iterable[str | Path], options: IngestOptions, *,
                   workers: int | None = None, executor: ExecutorKind = "local",
                   address: str | None = None,
                   progress: ProgressMode = "auto") -> IngestReport:
    """Ingest every bag under ``paths`` (files or folders) into ``options.out_dir``.

    Bags are processed in parallel; one bag's failure never stops the others. Two sources
    that would write the same episode file fail (all but the first) before any work starts.
    """
    make_folder(options.out_dir, error=IngestError)
    write_config(options)
    failures: list[tuple[int, Failure]] = []  # (position among the sources, failure)
    sources: list[BagSource] = []
    for raw in paths:  # a missing or foreign path fails alone; the others go on
        try:
            sources += find_sources([raw], exclude=options.out_dir)
        except IngestError as exc:
            failures.append((len(sources), Failure(str(raw), str(exc))))
    seen: dict[str, BagSource] = {}
    resolved: set[Path] = set()
    todo: list[BagSource] = []
    position: dict[Path, int] = {}
    for i, src in enumerate(sources):
        key = src.path.resolve()
        if key in resolved:
            continue  # the same bag named twice (a file and its folder)
        resolved.add(key)
        try:
            name = episode_file_name(src.stem)
        except ConfigError as exc:
            failures.append((i, Failure(str(src.path), f"{src.path}: {exc}")))
            continue
        if name in seen:
            failures.append((i, Failure(str(src.path), f"{src.path}: its episode {name} is "
                                                       f"also the episode of "
                                                       f"{seen[name].path}; rename one")))
            continue
        seen[name] = src
        position[src.path] = i
        todo.append(src)
    fn = functools.partial(ingest_bag, options=options)
    report = run_batch(fn, todo, workers=workers, executor=executor, address=address,
                       desc="ingest", progress=progress, shared_dir=options.out_dir)
    failures += [(position[f.item.path], f.failure(str(f.item.path))) for f in report.failed]
    failures.sort(key=lambda f: f[0])
    return IngestReport(tuple(report.done), tuple(f for _, f in failures), report.wall_s)

