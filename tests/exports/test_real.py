"""Both exports of episodes ingested from the authors' bags (../shared/data; skipped when
absent)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from PIL import Image

from hapdata.cli.main import main
from hapdata.exports import export_hf, export_lerobot
from hapdata.mcapio import read_episode

BAGS = ("bags/sc1-2017-08-11_10:36:59.bag", "bags_lz4/sc13-2017-08-28_16:41:41.bag")

pytestmark = pytest.mark.shared_data


@pytest.fixture(scope="module")
def real_dataset(shared_data: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    ds = tmp_path_factory.mktemp("real") / "ds"
    bags = [str(shared_data / "upo_real_trajs" / b) for b in BAGS]
    assert main(["ingest", "rosbag", *bags, "-o", str(ds), "--workers", "1",
                 "--no-progress"]) == 0
    assert main(["index", str(ds), "--no-progress"]) == 0
    return ds


def test_the_lerobot_export_of_real_demonstrations(real_dataset: Path, tmp_path: Path) -> None:
    report = export_lerobot(real_dataset, tmp_path / "lr", progress="never")
    assert report.ok
    assert report.fps == 10
    assert report.episodes == 2
    prov = json.loads((tmp_path / "lr" / "meta" / "hapdata.json").read_text())
    assert 9.5 < prov["recording_rate_hz"]["min"] <= prov["recording_rate_hz"]["max"] < 10.5
    table = pq.read_table(tmp_path / "lr" / "data" / "chunk-000" / "file-000.parquet")
    first = table.slice(0, 1).to_pylist()[0]
    episode = read_episode(real_dataset / f"{Path(BAGS[0]).stem}.mcap")
    # Ingest's scene is the first frame: the first image is the episode's input grid.
    image = np.asarray(Image.open(io.BytesIO(first["observation.images.raster"]["bytes"])))
    np.testing.assert_array_equal(image[:, :, 0], episode.input_grid)
    assert first["observation.state"] == [0.0, 0.0, 0.0]
    assert first["stamp_ns"] == episode.frames[0].stamp_ns
    speeds = np.array([r[0] for r in table.column("action").to_pylist()])
    assert 0.0 <= speeds.mean() < 1.0  # m/s: a teleoperated robot


def test_the_hf_export_of_real_demonstrations(real_dataset: Path, tmp_path: Path) -> None:
    report = export_hf(real_dataset, tmp_path / "hf", progress="never")
    assert report.ok
    assert report.splits == {"train": 2}
    card = (tmp_path / "hf" / "README.md").read_text()
    assert "license: bsd-3-clause\n" in card
    assert "BSD-3-Clause (Service Robotics Lab, Universidad Pablo de Olavide): 2 episodes" in card
