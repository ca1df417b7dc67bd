"""Ingest of the authors' published image pairs: grid-only episodes (no scene, no path).

The published datasets are folders of same-named JPEGs: an input raster in the authors'
grey levels and a label with the path in white (``sc3098-2017-06-07_12:47:23.bag.jpg``).
JPEG blurs the levels, so input pixels are snapped to the nearest level by thresholds
halfway between levels (:func:`hapdata.raster.encoding.classify_grey`) and a label pixel is
path (255) when it is at or above the halfway threshold between free and path.

The episode's source is the image name without its image suffix (the authors' bag name,
``sc3098-2017-06-07_12:47:23.bag``), its id that name without a bag suffix, like an episode
ingested from the bag itself. ``source_sha256`` hashes the input file's bytes followed by
the label file's.
"""

from __future__ import annotations

import functools
import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from PIL import Image, UnidentifiedImageError

from hapdata import __version__
from hapdata.command_report import Failure
from hapdata.config import Positive, check_fields
from hapdata.episode import Episode, EpisodeMetadata
from hapdata.errors import ConfigError, EpisodeWriteError, IngestError
from hapdata.executor import ExecutorKind, run_batch
from hapdata.files import make_folder
from hapdata.grid import AUTHORS_STYLE, GridSpec, RasterStyle
from hapdata.ingest.hashing import sha256_file
from hapdata.ingest.outcome import IngestOutcome, IngestReport, existing_source_hash
from hapdata.mcapio import write_episode
from hapdata.naming import episode_file_name
from hapdata.progress import ProgressMode
from hapdata.raster import INPUT_CLASSES, classify_grey

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".pgm", ".bmp")
BAG_SUFFIXES = (".bag", ".mcap", ".db3")
DEFAULT_SCENARIO_REGEX = r"^(sc\d+)-"


@dataclass(frozen=True)
class ImagePair:
    """An input image and its label image."""

    input: Path
    label: Path

    @property
    def source(self) -> str:
        """The image name without its image suffix."""
        return self.input.name[: -len(self.input.suffix)]

    @property
    def episode_id(self) -> str:
        name = self.source
        for suffix in BAG_SUFFIXES:
            if name.endswith(suffix) and len(name) > len(suffix):
                return name[: -len(suffix)]
        return name


@dataclass(frozen=True)
class ImageOptions:
    """How image pairs become episodes."""

    out_dir: Path
    """Folder the episode files are written to."""
    resolution_m: Positive = 0.05
    """Cell size of the images (the grid's rows and columns are the image's)."""
    scenario_regex: str = DEFAULT_SCENARIO_REGEX
    """Regex on the source name; its first group is the scenario ('' to leave it empty)."""
    licence: str = ""
    """Licence recorded in each episode."""
    overwrite: bool = False
    """Redo episodes already written from the same images."""
    style: RasterStyle = AUTHORS_STYLE
    """The grey levels the images use."""

    def __post_init__(self) -> None:
        # Checked once, up front, rather than once per image by the grid of each episode.
        check_fields(self)


def find_pairs(input_dir: Path, labels_dir: Path) -> tuple[list[ImagePair], list[str]]:
    """Same-named images in both folders, and one line per image without its partner."""
    for d in (input_dir, labels_dir):
        if not d.is_dir():
            raise ConfigError(f"{d}: not a folder")

    def images(d: Path) -> dict[str, Path]:
        return {p.name: p for p in sorted(d.iterdir())
                if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES
                and not p.name.startswith(".")}

    inputs, labels = images(input_dir), images(labels_dir)
    pairs = [ImagePair(p, labels[n]) for n, p in inputs.items() if n in labels]
    lonely = [f"{p}: no label image {labels_dir / n}" for n, p in inputs.items()
              if n not in labels]
    lonely += [f"{p}: no input image {input_dir / n}" for n, p in labels.items()
               if n not in inputs]
    return pairs, lonely


def _grey(path: Path) -> npt.NDArray[np.uint8]:
    try:
        with Image.open(path) as img:
            return np.asarray(img.convert("L"), dtype=np.uint8)
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise IngestError(path, f"not a readable image: {exc}") from exc


def decode_pair(pair: ImagePair, style: RasterStyle = AUTHORS_STYLE,
                ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
    """The input grid (snapped to the style's levels) and the label grid (0 / path level)."""
    raw_in, raw_label = _grey(pair.input), _grey(pair.label)
    if raw_in.shape != raw_label.shape:
        raise IngestError(pair.label, f"label is {raw_label.shape[1]}x{raw_label.shape[0]} px, "
                                      f"the input {raw_in.shape[1]}x{raw_in.shape[0]} px")
    threshold = (style.free + style.path) / 2.0
    label = np.where(raw_label >= threshold, style.path, style.free).astype(np.uint8)
    return classify_grey(raw_in, style, INPUT_CLASSES), label


def ingest_pair(pair: ImagePair, options: ImageOptions) -> IngestOutcome:
    """One image pair to ``options.out_dir/<id>.mcap`` (idempotent by the images' hash)."""
    output = options.out_dir / episode_file_name(pair.episode_id)
    h = hashlib.sha256()
    try:
        sha256_file(pair.input, h)
        digest = sha256_file(pair.label, h)
    except OSError as exc:
        raise IngestError(pair.input, f"cannot read: {exc.strerror or exc}") from exc
    if not options.overwrite and output.exists() and existing_source_hash(output) == digest:
        return IngestOutcome(str(pair.input), str(output), pair.episode_id, "skipped")
    input_grid, label_grid = decode_pair(pair, options.style)
    rows, cols = input_grid.shape
    grid = GridSpec(rows=rows, cols=cols, resolution_m=options.resolution_m)
    match = re.search(options.scenario_regex, pair.source) if options.scenario_regex else None
    scenario = "" if match is None else (match.group(1) if match.groups() else match.group(0))
    metadata = EpisodeMetadata(
        episode_id=pair.episode_id, source=pair.source, source_kind="images",
        source_sha256=digest, source_frame="", scenario=scenario,
        scenario_params={"input": pair.input.name, "label": pair.label.name},
        licence=options.licence, hapdata_version=__version__)
    episode = Episode(metadata, input_grid, label_grid, grid=grid, style=options.style)
    try:
        write_episode(episode, output)
    except EpisodeWriteError as exc:
        raise IngestError(pair.input, f"cannot write {output}: {exc.reason}") from exc
    return IngestOutcome(str(pair.input), str(output), pair.episode_id, "written")


def ingest_images(input_dir: str | Path, labels_dir: str | Path, options: ImageOptions, *,
                  workers: int | None = None, executor: ExecutorKind = "local",
                  address: str | None = None, progress: ProgressMode = "auto") -> IngestReport:
    """Ingest every same-named pair of ``input_dir`` and ``labels_dir``.

    An image without its partner is a failure of that image; the others go on.
    """
    try:
        re.compile(options.scenario_regex)
    except re.error as exc:
        raise ConfigError(f"--scenario-regex: {exc}") from exc
    pairs, lonely = find_pairs(Path(input_dir), Path(labels_dir))
    make_folder(options.out_dir, error=IngestError)
    report = run_batch(functools.partial(ingest_pair, options=options), pairs,
                       workers=workers, executor=executor, address=address,
                       desc="ingest images", progress=progress, shared_dir=options.out_dir)
    failures = [f.failure(str(f.item.input)) for f in report.failed]
    failures += [Failure(line.split(": ", 1)[0], line) for line in lonely]
    return IngestReport(tuple(report.done), tuple(failures), report.wall_s)
