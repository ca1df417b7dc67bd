"""Image pairs to grid-only episodes, and back (export): grey levels by thresholds."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from PIL import Image

from hapdata.dataset import export_images
from hapdata.grid import AUTHORS_STYLE as S
from hapdata.ingest import ImageOptions, ingest_images
from hapdata.mcapio import read_episode

NAME = "sc3098-2017-06-07_12:47:23.bag"


def _grids() -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
    inp = np.zeros((200, 200), np.uint8)
    for k, level in enumerate((S.goal, S.person, S.person_front, S.obstacle)):
        inp[20 + 40 * k: 50 + 40 * k, 30:90] = level
    lab = np.zeros((200, 200), np.uint8)
    lab[95:100, 20:180] = S.path
    return inp, lab


def _write_pair(root: Path, name: str, fmt: str = "JPEG") -> None:
    inp, lab = _grids()
    for sub, grid in (("input", inp), ("labels", lab)):
        (root / sub).mkdir(parents=True, exist_ok=True)
        Image.fromarray(grid, mode="L").save(root / sub / f"{name}.jpg", format=fmt, quality=75)


def test_jpeg_pair_to_episode(tmp_path: Path) -> None:
    _write_pair(tmp_path, NAME)
    report = ingest_images(tmp_path / "input", tmp_path / "labels",
                           ImageOptions(out_dir=tmp_path / "out", licence="BSD-3-Clause"),
                           workers=1, progress="never")
    assert report.ok
    (outcome,) = report.written
    ep = read_episode(outcome.output)
    assert outcome.output.endswith("sc3098-2017-06-07_12:47:23.mcap")
    m = ep.metadata
    assert (m.episode_id, m.source, m.source_kind, m.scenario) == (
        "sc3098-2017-06-07_12:47:23", NAME, "images", "sc3098")
    raw = (tmp_path / "input" / f"{NAME}.jpg").read_bytes() + \
        (tmp_path / "labels" / f"{NAME}.jpg").read_bytes()
    assert m.source_sha256 == hashlib.sha256(raw).hexdigest()
    assert ep.scene is None
    assert ep.path is None
    assert ep.frames == ()
    inp, _lab = _grids()
    # JPEG ringing stays inside its class at block interiors; edges may blur by a pixel
    interior = np.ones_like(inp, bool)
    for k in range(4):
        interior[20 + 40 * k - 2: 20 + 40 * k + 2, :] = False
        interior[50 + 40 * k - 2: 50 + 40 * k + 2, :] = False
    interior[:, 27:33] = False
    interior[:, 87:93] = False
    np.testing.assert_array_equal(ep.input_grid[interior], inp[interior])
    assert set(np.unique(ep.input_grid)) <= {0, 63, 102, 153, 204, 255}
    assert set(np.unique(ep.label_grid)) <= {0, 255}
    assert (ep.label_grid[96:99, 25:175] == 255).all()
    again = ingest_images(tmp_path / "input", tmp_path / "labels",
                          ImageOptions(out_dir=tmp_path / "out"), workers=1, progress="never")
    assert len(again.skipped) == 1


def test_unpaired_images_are_reported(tmp_path: Path) -> None:
    _write_pair(tmp_path, NAME)
    _write_pair(tmp_path, "sc1-x.bag")
    (tmp_path / "labels" / "sc1-x.bag.jpg").unlink()
    (tmp_path / "labels" / "broken.jpg").write_bytes(b"nope")
    (tmp_path / "input" / "broken.jpg").write_bytes(b"nope")
    report = ingest_images(tmp_path / "input", tmp_path / "labels",
                           ImageOptions(out_dir=tmp_path / "out"), workers=1, progress="never")
    assert len(report.written) == 1
    reasons = sorted(f.error for f in report.failures)
    assert any("broken.jpg: not a readable image" in r for r in reasons)
    assert any(r.startswith(str(tmp_path / "input" / "sc1-x.bag.jpg") + ": no label image")
               for r in reasons)


def test_export_then_import_round_trip(tmp_path: Path) -> None:
    _write_pair(tmp_path, NAME)
    ingest_images(tmp_path / "input", tmp_path / "labels", ImageOptions(out_dir=tmp_path / "eps"),
                  workers=1, progress="never")
    report = export_images([tmp_path / "eps"], tmp_path / "png", progress="never")
    assert not report.failures
    (_, inp_png, _lab_png), = report.written
    assert Path(inp_png).name == f"{NAME}.png"
    first = read_episode(tmp_path / "eps" / "sc3098-2017-06-07_12:47:23.mcap")
    with Image.open(inp_png) as img:
        np.testing.assert_array_equal(np.asarray(img), first.input_grid)
    back = ingest_images(tmp_path / "png" / "input", tmp_path / "png" / "labels",
                         ImageOptions(out_dir=tmp_path / "eps2"), workers=1, progress="never")
    (o,) = back.written
    second = read_episode(o.output)
    assert second.episode_id == first.episode_id
    np.testing.assert_array_equal(second.input_grid, first.input_grid)
    np.testing.assert_array_equal(second.label_grid, first.label_grid)


@pytest.mark.shared_data
def test_published_sample(shared_data: Path, tmp_path: Path) -> None:
    root = shared_data / "upo_rrt_test_sample"
    report = ingest_images(root / "input", root / "labels", ImageOptions(out_dir=tmp_path),
                           workers=1, progress="never")
    assert report.ok
    assert len(report.written) == 50
    ep = read_episode(report.written[0].output)
    levels = set(np.unique(ep.input_grid).tolist())
    assert levels <= {0, 63, 102, 153, 204}
    assert {0, 63, 102, 153}.issubset(levels)
    assert (ep.label_grid == 255).sum() > 100
