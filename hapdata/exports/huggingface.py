"""A dataset folder as a Hugging Face ``datasets`` dataset: parquet shards and a card.

``export_hf(DIR, OUT)`` writes::

    OUT/README.md                              the dataset card (YAML: configs, features, licence)
    OUT/data/<part>-00000-of-00002.parquet     one example per episode, size-bounded shards
    OUT/data/<part>-00001-of-00002.parquet

which ``datasets.load_dataset(OUT)`` loads as it is, one dataset split per part (``train``
without ``--split``), as does ``load_dataset("parquet", data_dir=OUT/"data")`` (the file
names carry the splits). It is a Hub-style folder of parquet files, not what
``Dataset.save_to_disk`` writes, so ``datasets.load_from_disk(OUT)`` refuses it; the card
says so and how to make one (``load_dataset(OUT).save_to_disk(DIR)``). The ``file`` column
names each episode's MCAP file relative to the source dataset folder; with
``with_episodes`` the export holds them too, at ``OUT/episodes/<file>``. An example holds
the episode's ``input_grid`` and ``label_grid`` as PNG images (8-bit grey, lossless: the
authors' grey levels exactly) and every column of the folder's index
(``hapdata.dataset.rows.COLUMNS``).

Why images and not ``Array2D``: on disk both are small (measured on 49 of the authors'
episodes: a grid is ~0.6 kB as PNG, ~0.45 kB as snappy-compressed uint8 parquet), but
``datasets`` turns parquet into an uncompressed Arrow cache, where an ``Array2D`` grid takes
its full 40 kB (0.8 GB for the paper's 10,500 synthetic episodes) and a PNG stays 0.6 kB;
and the Hub's viewer shows images. ``ds.with_format("numpy")`` still gives the uint8
arrays. The shards need only pyarrow: the ``datasets`` library is needed to load them, not
to write them.
"""

from __future__ import annotations

import functools
import io
import math
import shutil
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pyarrow as pa
from PIL import Image

from hapdata import __version__
from hapdata.command_report import Failure
from hapdata.dataset.rows import COLUMNS
from hapdata.errors import ConfigError, FileError
from hapdata.executor import Done, ExecutorKind, iter_batch
from hapdata.exports import card
from hapdata.exports.selection import Selection, left_out_lines, select, stale
from hapdata.exports.shards import (
    IMAGE_TYPE,
    MIB,
    ShardFile,
    ShardWriter,
    hf_schema_metadata,
)
from hapdata.exports.staging import staged_folder
from hapdata.files import write_text
from hapdata.mcapio import read_episode
from hapdata.progress import ProgressMode

DATA_DIR = "data"
EPISODES_DIR = "episodes"
"""Where ``with_episodes`` copies the episode files (``EPISODES_DIR/<file>``)."""
CARD_FILE = "README.md"
IMAGE_COLUMNS = ("input_grid", "label_grid")
BLOCK_ROWS = 100
"""Examples per parquet row group (fewer when a shard holds fewer): what ``datasets``
writes for image data."""
DEFAULT_SHARD_MB = 256
"""Shard size bound: the Hub advises parquet files of a few hundred MB at most."""


COLUMN_DOCS = {
    "episode_id": "the episode's id, unique in the dataset (usually the source's name)",
    "input_grid": "the network input: the first frame's scene, robot-centred, 8-bit grey "
                  "levels (free 0, goal 63, person 102, person front 153, obstacle 204)",
    "label_grid": "the demonstrated path: 255 on the path (a band ~5 cells wide), else 0",
    "source": "the source file's name (a bag, an image pair, synth:SEED:INDEX)",
    "source_sha256": "SHA-256 of the source file",
    "source_kind": "rosbag1, rosbag2, images, synth or test",
    "scenario": "scenario id (the authors' bags: the scN prefix)",
    "has_scene": "whether the episode has a scene (false for imported image pairs)",
    "n_people": "people in the first frame",
    "n_obstacle_points": "obstacle (laser) points in the first frame",
    "n_path_points": "points of the demonstrated path",
    "path_length_m": "length of the demonstrated path, metres",
    "straight_line_m": "distance from the path's first point to its last, metres",
    "goal_distance_m": "distance from the robot to the goal, metres",
    "min_person_distance_m": "closest approach of the path to a person's centre, metres",
    "min_obstacle_distance_m": "closest approach of the path to an obstacle point, metres",
    "duration_s": "duration of the demonstration, seconds",
    "grid_rows": "rows of the grids", "grid_cols": "columns of the grids",
    "resolution_m": "edge of a grid cell, metres",
    "style": "the raster's grey levels and shape sizes, JSON",
    "licence": "licence of the source data",
    "hapdata_version": "hapdata version that wrote the episode",
    "file": "the episode's MCAP file, relative to the source dataset folder (in this export "
            "under episodes/ only if it was made with --with-episodes)",
}


@dataclass(frozen=True)
class HfExportReport:
    """What :func:`export_hf` wrote (a :class:`hapdata.command_report.Report`)."""

    out_dir: Path
    splits: dict[str, int]
    """Examples written per split."""
    shards: tuple[str, ...]
    """The parquet files, relative to :attr:`out_dir`."""
    failures: tuple[Failure, ...] = ()
    """Episodes that could not be exported, one line each."""
    left_out: int = 0
    """Index episodes in no part of the split."""

    @property
    def ok(self) -> bool:
        return not self.failures

    def summary_lines(self) -> list[str]:
        parts = ", ".join(f"{k} {v}" for k, v in self.splits.items()) or "none"
        return [f"wrote {self.out_dir}: {sum(self.splits.values())} examples ({parts}) in "
                f"{len(self.shards)} parquet shards, {len(self.failures)} failed",
                *left_out_lines(self.left_out)]


def _episodes_text(selection: Selection, with_episodes: bool) -> str:
    """The card's paragraph on the episode files the ``file`` column names."""
    name = selection.root.name or "dataset"
    if with_episodes:
        return (f"The episodes' MCAP files are in `{EPISODES_DIR}/`, each at its `file` "
                f"path (`{EPISODES_DIR}/<file>`): the episode with its scene, frames and "
                f"demonstration, which `hapdata.mcapio.read_episode` reads and Foxglove or "
                f"Rerun open.")
    return (f"The MCAP files themselves are not part of this export: `file` is relative to "
            f"the source dataset folder `{name}`. Export with `--with-episodes` to include "
            f"them (`{EPISODES_DIR}/<file>`).")


def png_bytes(grid: npt.NDArray[np.uint8]) -> bytes:
    """A uint8 grid as an 8-bit grey PNG (lossless)."""
    out = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(grid), mode="L").save(out, format="PNG")
    return out.getvalue()


def episode_images(path: str) -> tuple[str, bytes, bytes]:
    """The id, and the input and label PNGs, of an episode file."""
    episode = read_episode(path, frames=False)
    return episode.episode_id, png_bytes(episode.input_grid), png_bytes(episode.label_grid)


# --- schema and features -------------------------------------------------------------------

def _value_dtype(t: pa.DataType) -> str:
    """The ``datasets.Value`` dtype of an Arrow type of the index."""
    if pa.types.is_string(t) or pa.types.is_large_string(t):
        return "string"
    if pa.types.is_boolean(t):
        return "bool"
    if pa.types.is_integer(t) or pa.types.is_floating(t):
        return str(t.to_pandas_dtype().__name__)
    raise ConfigError(f"index column of type {t}: not exportable")


def index_arrow(selection: Selection) -> pa.Table:
    """The index as Arrow, strings as ``string`` (what ``datasets.Value('string')`` is)."""
    table = pa.Table.from_pandas(selection.index, preserve_index=False)
    fields = [pa.field(f.name, pa.string() if _value_dtype(f.type) == "string" else f.type)
              for f in table.schema]
    return table.cast(pa.schema(fields))


def example_schema(index: pa.Table) -> tuple[pa.Schema, dict[str, Any], list[dict[str, Any]]]:
    """The parquet schema (with ``datasets``' feature metadata), the features as
    ``datasets.Features.to_dict`` writes them, and as the card's ``dataset_info`` lists."""
    meta_cols = [f for f in index.schema if f.name != "episode_id"]
    fields = [pa.field("episode_id", pa.string()),
              *(pa.field(c, IMAGE_TYPE) for c in IMAGE_COLUMNS), *meta_cols]
    features: dict[str, Any] = {}
    yaml: list[dict[str, Any]] = []
    for f in fields:
        if f.name in IMAGE_COLUMNS:
            features[f.name] = {"_type": "Image"}
            yaml.append({"name": f.name, "dtype": "image"})
        else:
            dtype = _value_dtype(f.type)
            features[f.name] = {"dtype": dtype, "_type": "Value"}
            yaml.append({"name": f.name, "dtype": dtype})
    return pa.schema(fields, metadata=hf_schema_metadata(features)), features, yaml


# --- the export ----------------------------------------------------------------------------

@dataclass
class _Part:
    name: str
    shards: list[ShardFile]
    rows: int = 0
    num_bytes: int = 0


def _blocks(outcomes: Iterator[Any], positions: tuple[int, ...], index: pa.Table, *,
            failures: list[Failure], licences: Counter[str],
            block_rows: int) -> Iterator[pa.Table]:
    """The exported examples, ``block_rows`` at a time, in the part's order."""
    rows: list[int] = []
    images: dict[str, list[dict[str, Any]]] = {c: [] for c in IMAGE_COLUMNS}

    def block() -> pa.Table:
        meta = index.take(pa.array(rows, pa.int64()))
        cols = {"episode_id": meta.column("episode_id"),
                **{c: pa.array(images[c], IMAGE_TYPE) for c in IMAGE_COLUMNS}}
        for name in meta.column_names:
            if name != "episode_id":
                cols[name] = meta.column(name)
        return pa.table(cols)

    licence_col = index.column("licence").to_pylist()
    ids = index.column("episode_id").to_pylist()
    for outcome in outcomes:
        if not isinstance(outcome, Done):
            failures.append(outcome.failure())
            continue
        pos = positions[outcome.index]
        found, *pngs = outcome.value
        if found != ids[pos]:
            failures.append(stale(outcome.item, found, ids[pos]))
            continue
        rows.append(pos)
        for c, png in zip(IMAGE_COLUMNS, pngs, strict=True):
            images[c].append({"bytes": png, "path": None})
        licences[str(licence_col[pos])] += 1
        if len(rows) == block_rows:
            yield block()
            rows, images = [], {c: [] for c in IMAGE_COLUMNS}
    if rows:
        yield block()


def export_hf(dataset_dir: str | Path, out_dir: str | Path, *, split: str | None = None,
              shard_mb: float = DEFAULT_SHARD_MB, shard_rows: int | None = None,
              workers: int | None = 1, executor: ExecutorKind = "local",
              progress: ProgressMode = "auto", overwrite: bool = False,
              with_episodes: bool = False, command: str | None = None) -> HfExportReport:
    """Write the episodes of ``dataset_dir`` (all, or the parts of ``split``) to ``out_dir``
    as a Hugging Face dataset (module docstring).

    Shards hold at most ``shard_mb`` MiB of examples (and ``shard_rows`` examples, if
    given). A bad episode is a failure in the report and the export goes on; ``out_dir``
    appears only when the export is complete (see :mod:`hapdata.exports.staging`), and must
    not exist or be empty unless ``overwrite``. ``with_episodes``: copy the exported
    episodes' MCAP files into ``out_dir/episodes``, each at its ``file`` path. ``command`` is
    recorded in the card (default: the equivalent ``hapdata export hf`` command line, with
    the folders' names).
    """
    root, out = Path(dataset_dir), Path(out_dir)
    if not 0 < shard_mb < math.inf:
        raise ConfigError(f"shard_mb: expected a number > 0, got {shard_mb}")
    if shard_rows is not None and shard_rows < 1:
        raise ConfigError(f"shard_rows: expected an integer ≥ 1, got {shard_rows}")
    selection = select(root, split)
    index = index_arrow(selection)
    missing_cols = [c for c in COLUMNS if c not in index.column_names]
    if missing_cols:
        raise ConfigError(f"{root}: index lacks columns {missing_cols}: run 'hapdata index "
                          f"{root}' again")
    schema, _, yaml_features = example_schema(index)
    failures: list[Failure] = list(selection.missing)
    licences: Counter[str] = Counter()
    parts: list[_Part] = []
    with staged_folder(out, source=root, kind="export-hf", overwrite=overwrite,
                       command="hapdata export hf") as tmp:
        for name, positions in selection.parts.items():
            writer = ShardWriter(tmp / DATA_DIR, schema, functools.partial(_partial_name, name),
                                 max_bytes=max(int(shard_mb * MIB), 1), max_rows=shard_rows)
            items = [str(selection.path(p)) for p in positions]
            outcomes = iter_batch(episode_images, items, workers=workers, executor=executor,
                                  desc=f"export hf {name}", progress=progress)
            part = _Part(name, [])
            block_rows = min(BLOCK_ROWS, shard_rows or BLOCK_ROWS)
            for block in _blocks(outcomes, positions, index, failures=failures,
                                 licences=licences, block_rows=block_rows):
                writer.write(block)
                if with_episodes:
                    _copy_episodes(root, tmp / EPISODES_DIR, block.column("file").to_pylist())
                part.rows += block.num_rows
                part.num_bytes += block.nbytes
            part.shards = writer.close()
            parts.append(part)
        written = [p for p in parts if p.rows]
        if not written:
            first = f": {failures[0]}" if failures else ""
            raise ConfigError(f"{root}: no episode to export ({len(failures)} failed){first}")
        shard_names = _name_shards(tmp, written)
        command = command or card.export_command(
            "hf", root, out, split=split, extra=("--with-episodes",) if with_episodes else ())
        write_text(tmp / CARD_FILE, _card(selection, written, yaml_features,
                                          licences=licences, command=command,
                                          with_episodes=with_episodes))
    return HfExportReport(out, {p.name: p.rows for p in written}, tuple(shard_names),
                          tuple(failures), selection.left_out)


def _copy_episodes(root: Path, into: Path, files: list[str]) -> None:
    """Copy the episode files ``files`` (relative to ``root``) to the same paths in ``into``
    (the staged export: no atomic write needed)."""
    for name in files:
        src, dst = root / name, into / name
        try:
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
        except OSError as exc:
            raise FileError(src, f"cannot copy into the export: {exc.strerror or exc}") from exc


def _partial_name(part: str, index: int) -> str:
    """A shard's name until the part's shard count is known."""
    return f".{part}-{index:05d}.partial"


def _name_shards(tmp: Path, parts: list[_Part]) -> list[str]:
    """Give the shards their final ``<part>-IIIII-of-NNNNN.parquet`` names."""
    names = []
    for part in parts:
        n = len(part.shards)
        renamed = []
        for i, shard in enumerate(part.shards):
            final = tmp / DATA_DIR / f"{part.name}-{i:05d}-of-{n:05d}.parquet"
            shard.path.rename(final)
            renamed.append(ShardFile(final, shard.rows, shard.bytes))
            names.append(final.relative_to(tmp).as_posix())
        part.shards = renamed
    return names


def _card(selection: Selection, parts: list[_Part], features: list[dict[str, Any]], *,
          licences: Counter[str], command: str, with_episodes: bool) -> str:
    n = sum(p.rows for p in parts)
    split_info = [{"name": p.name, "num_bytes": p.num_bytes, "num_examples": p.rows}
                  for p in parts]
    download = sum((s.path.stat().st_size for p in parts for s in p.shards), 0)
    front: dict[str, Any] = {
        "license": card.hub_licence(licences),
        "pretty_name": f"hapdata {selection.root.name or 'dataset'}"
                       + (f" ({selection.split.name})" if selection.split else ""),
        "task_categories": ["robotics", "image-to-image"],
        "tags": ["hapdata", "human-aware-navigation", "path-planning", "social-navigation"],
        "size_categories": [card.size_category(n)],
        "configs": [{"config_name": "default",
                     "data_files": [{"split": p.name, "path": f"{DATA_DIR}/{p.name}-*"}
                                    for p in parts]}],
        "dataset_info": {"features": features, "splits": split_info,
                         "download_size": download,
                         "dataset_size": sum(p.num_bytes for p in parts)},
    }
    kinds = Counter(selection.index["source_kind"].astype(str))
    scenarios = sorted({str(s) for s in selection.index["scenario"] if str(s)})
    split_text = ("all the folder's episodes, as one split (`train`)"
                  if selection.split is None else
                  f"its split `{selection.split.name}` (scheme `{selection.split.scheme}`), "
                  f"one dataset split per part")
    feature_rows = [(f["name"], f["dtype"], COLUMN_DOCS.get(f["name"], "")) for f in features]
    body = f"""
# {front['pretty_name']}

Demonstrations of human-aware robot navigation, exported by
hapdata for learning path planning from
demonstrations after Pérez-Higueras, Caballero and Merino, *Learning Human-Aware Path
Planning with Fully Convolutional Networks* (ICRA 2018). One example is one demonstration:
a 10 m x 10 m robot-centred grid of the scene (obstacle points, people with their heading,
the goal) and the grid of the path the expert drove, 0.05 m per cell, robot at the centre,
x to the right and y up (column = floor((5 + x) / 0.05), row = floor((5 - y) / 0.05)).

## Splits

{card.markdown_table(("split", "examples"), [(p.name, p.rows) for p in parts])}

## Features

{card.markdown_table(("name", "type", "meaning"), feature_rows)}

The grids are 8-bit grey PNGs, lossless: `numpy.asarray(example["input_grid"])` is the
uint8 grid exactly. The `style` column holds the grey levels and shape sizes used.

## Source

The hapdata dataset folder `{selection.root.name}` ({len(selection.index)} episodes,
{", ".join(f"{v} {k}" for k, v in sorted(kinds.items()))}; scenarios:
{", ".join(scenarios) or "none"}), {split_text}. `source` and `source_sha256` identify each
episode's source file.

## Licence

The licences in the episodes' metadata:

{card.licence_lines(licences)}

## How it was made

{card.made_with(command)} hapdata reads each episode's MCAP file (`file`, relative to the
dataset folder), writes its two grids as PNG and copies its row of the folder's index
(`index.parquet`).

{_episodes_text(selection, with_episodes)}

## Loading

```python
from datasets import load_dataset

ds = load_dataset("path/to/this/folder")          # or the Hub repository's name
example = ds["{parts[0].name}"][0]
grid = example["input_grid"]                       # a PIL image, mode "L"
arrays = ds["{parts[0].name}"].with_format("numpy")  # uint8 (200, 200) arrays
```

Without the card: `load_dataset("parquet", data_dir="path/to/this/folder/data")` (the
file names give the splits). This is a folder of parquet files as the Hub holds them, not
what `Dataset.save_to_disk` writes: `datasets.load_from_disk("path/to/this/folder")`
refuses it ("neither a Dataset directory nor a DatasetDict directory"); `load_dataset` is
the way, and `load_dataset("path/to/this/folder").save_to_disk("DIR")` makes a folder that
`load_from_disk("DIR")` reads.

## Sharing it on the Hub

```python
from huggingface_hub import HfApi

HfApi().upload_folder(folder_path="path/to/this/folder", repo_id="USER/NAME",
                      repo_type="dataset")
```

uploads the folder as it is, card included (log in first with `hf auth login`).
`load_dataset("path/to/this/folder").push_to_hub("USER/NAME")` works too, but writes its
own shards and a card without this text.

## Citation

```bibtex
{card.PAPER_BIBTEX}
```

Written by hapdata {__version__}.
"""
    return card.card_text(front, body)
