"""What lerobot 0.4.4 checks and does when it opens and merges a dataset, written out for
the tests where lerobot is not installed (read from its source; where it is installed, the
tests also run the real thing).

- :func:`load_info`: ``lerobot/datasets/utils.py: load_info`` (feature shapes as tuples);
- :func:`validate_all_metadata`: ``lerobot/datasets/aggregate.py: validate_all_metadata``,
  the check ``lerobot-edit-dataset merge`` makes first (same messages);
- :func:`hf_features`: ``utils.get_hf_features_from_features`` (what the frames are read
  as);
- :func:`load_frames`: ``LeRobotDataset.load_hf_dataset`` -> ``utils.load_nested_dataset``:
  every ``data/*/*.parquet``, sorted, read by ``datasets.Dataset.from_parquet`` with the
  filter ``episode_index in episodes`` when ``episodes=`` is given.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from typing import Any


def load_info(out: Path) -> dict[str, Any]:
    info: dict[str, Any] = json.loads((out / "meta" / "info.json").read_text())
    for ft in info["features"].values():
        ft["shape"] = tuple(ft["shape"])
    return info


def validate_all_metadata(outs: list[Path]) -> None:
    first = load_info(outs[0])
    for out in outs[1:]:
        info = load_info(out)
        if info["fps"] != first["fps"]:
            raise ValueError(f"Same fps is expected, but got fps={info['fps']} instead of "
                             f"{first['fps']}.")
        if info["robot_type"] != first["robot_type"]:
            raise ValueError("Same robot_type is expected")
        if info["features"] != first["features"]:
            raise ValueError("Same features is expected")


def hf_features(features: dict[str, Any]) -> Any:
    datasets: Any = importlib.import_module("datasets")
    out: dict[str, Any] = {}
    for key, ft in features.items():
        if ft["dtype"] == "image":
            out[key] = datasets.Image()
        elif ft["shape"] == (1,):
            out[key] = datasets.Value(dtype=ft["dtype"])
        else:
            out[key] = datasets.Sequence(length=ft["shape"][0],
                                         feature=datasets.Value(dtype=ft["dtype"]))
    return datasets.Features(out)


def load_frames(out: Path, episodes: list[int] | None, cache_dir: Path) -> Any:
    import pyarrow.dataset as pa_ds

    datasets: Any = importlib.import_module("datasets")
    paths = sorted((out / "data").glob("*/*.parquet"))
    filters = pa_ds.field("episode_index").isin(episodes) if episodes is not None else None
    return datasets.Dataset.from_parquet([str(p) for p in paths], filters=filters,
                                         features=hf_features(load_info(out)["features"]),
                                         cache_dir=str(cache_dir))
