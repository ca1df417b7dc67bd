"""``inspect_paths``: a folder of episodes and results becomes one recording with slots."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from hapdata.inspect import InspectReport, find_sources, inspect_paths, log_sources
from hapdata.inspect import entities as ent
from hapdata.mcapio import write_episode
from tests.episodes import FRAME_NS, make_episode
from tests.inspect.factories import write_pair
from tests.inspect.recording import Recording, verify


def _inspect(tmp_path: Path, paths: list[Path], *, frames: bool = True,
             workers: int | None = None, progress: Callable[[str], None] | None = None
             ) -> tuple[Recording, InspectReport]:
    out = tmp_path / "out.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(out)
    report = inspect_paths(paths, stream, frames=frames, workers=workers, progress=progress)
    stream.flush()
    stream.disconnect()
    verify(out)
    return Recording(out), report


def test_folder_of_episodes_and_results(tmp_path: Path) -> None:
    write_pair(tmp_path, "ep-a")
    write_episode(make_episode("ep-b", people=3, frames=3), tmp_path / "episodes" / "ep-b.mcap")
    write_episode(make_episode("ep-c", scene=False), tmp_path / "episodes" / "ep-c.mcap")
    (tmp_path / "episodes" / "bad.mcap").write_bytes(b"\x89MCAP0\r\ntruncated")
    seen: list[str] = []
    rec, report = _inspect(tmp_path, [tmp_path], progress=seen.append)
    assert (report.episodes, report.results, report.runs) == (3, 1, 0)
    assert len(report.failures) == 1
    assert "bad.mcap" in report.failures[0].error
    assert report.contents.plans == ("rrtstar_prediction_bias70",)
    assert report.counts["frames"] == 8
    assert len(seen) == 4
    # Slots: ep-a (5 frames), ep-b (3 frames), ep-c (none), end to end on every timeline.
    rows = rec.rows("/world/input/grid", "GridMap:data")
    assert [(r["episode"], r["frame"]) for r in rows] == [(0, 0), (1, 5), (2, 8)]
    gap = ent.EPISODE_GAP_NS
    assert [r["time"] for r in rows] == [0, 4 * FRAME_NS + gap, 6 * FRAME_NS + 2 * gap]
    people = rec.rows("/world/scene/people", "Points3D:positions")
    assert [len(r["Points3D:positions"]) for r in people] == [2, 3]
    robot = [r for r in rec.rows("/world/robot", "Transform3D:translation")
             if r.get("frame") is not None]
    assert [r["frame"] for r in robot] == [0, 1, 2, 3, 4, 5, 6, 7]
    # What ep-b and ep-c lack is cleared at their slot's start; ep-a's plan at ep-b's.
    clears = {(e, r["episode"]) for e in rec.entities
              for r in rec.rows(e, "Clear:is_recursive")}
    assert ("/world/plans/rrtstar_prediction_bias70/tree", 1) in clears
    assert ("/world/scene/people", 2) in clears
    assert ("/world/frames/people", 2) in clears
    assert ("/world/input/grid", 1) not in clears
    # The default blueprint went into the file.
    assert len(rec.blueprints) == 1


def test_prediction_shown_with_its_episode(tmp_path: Path) -> None:
    _, res = write_pair(tmp_path, "ep-a")
    rec, report = _inspect(tmp_path, [res], frames=False)
    assert (report.episodes, report.results) == (1, 1)
    assert "/world/frames/people" not in rec.entities
    grid = rec.rows("/world/input/grid", "GridMap:data")[0]
    pred = rec.rows("/world/plans/rrtstar_prediction_bias70/prediction", "GridMap:data")[0]
    assert (grid["episode"], grid["time"]) == (pred["episode"], pred["time"])
    assert np.frombuffer(bytes(pred["GridMap:data"][0]), np.float32).size == 200 * 200


def test_reader_processes_keep_the_order(tmp_path: Path) -> None:
    """With reader processes (8+ slots), the slots come back in order, and a file that
    breaks between the scan and the read is reported while the others are logged."""
    folder = tmp_path / "many"
    folder.mkdir()
    for i in range(9):
        write_episode(make_episode(f"ep-{i}", frames=2 + i % 3), folder / f"ep-{i}.mcap")
    sources = find_sources([folder])
    (folder / "ep-4.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(100))
    out = tmp_path / "many.rrd"
    stream = rr.RecordingStream(ent.APPLICATION_ID, recording_id="test")
    stream.save(out)
    report = log_sources(sources, stream, workers=2)
    stream.flush()
    stream.disconnect()
    verify(out)
    assert report.episodes == 8
    assert len(report.failures) == 1
    assert report.failures[0].error.startswith(str(folder / "ep-4.mcap"))
    infos = Recording(out).rows("/info/episode", "TextDocument:text")
    assert [r["episode"] for r in infos] == list(range(8))
    assert [r["TextDocument:text"][0].split("`")[1] for r in infos] == [
        f"ep-{i}" for i in range(9) if i != 4]


def test_plans_compared_in_their_colours(tmp_path: Path) -> None:
    """Two results on one episode: each path in its own colour, the same in the table; the
    table's μ is eval's; the cost chart is a picture at the slot's start."""
    from hapdata.eval import measure_result
    from hapdata.inspect.palette import plan_color, plan_color_name
    from hapdata.mcapio import read_episode, read_result, write_result
    from tests.inspect.factories import make_result

    ep, res = write_pair(tmp_path, "ep-a")
    other = write_result(make_result("ep-a", episode_file=str(ep), cost="length", bias=0.0),
                         tmp_path / "results" / "length.mcap")
    rec, report = _inspect(tmp_path, [ep, res, other], frames=False)
    assert report.contents.plans == ("rrtstar_prediction_bias70", "rrtstar_length")
    assert report.contents.predictions == ("rrtstar_prediction_bias70", "rrtstar_length")
    for k, name in enumerate(report.contents.plans):
        color = rec.one(f"/world/plans/{name}/path", "LineStrips3D:colors")[0]
        assert color == int.from_bytes(bytes([*plan_color(k), 255]), "big")
    # The table: a picture (a row per approach, its colour's swatch beside its name) and
    # the same numbers as Markdown, a column per approach headed by its name and colour.
    picture = bytes(rec.one("/info/plans", "EncodedImage:blob")[0])
    assert picture.startswith(b"\x89PNG")
    table = rec.one("/info/plan_details", "TextDocument:text")[0]
    header = next(line for line in table.splitlines() if "demonstration" in line)
    assert [c.strip() for c in header.strip("|").split("|")][2:] == [
        f"{name} ({plan_color_name(k)})" for k, name in enumerate(report.contents.plans)]
    mu = measure_result(read_result(res), read_episode(ep)).values["mu_m"]
    mu_row = next(line for line in table.splitlines() if line.startswith("| μ"))
    assert f"{mu:.3f}" in mu_row
    png = bytes(rec.one("/info/cost_curves", "EncodedImage:blob")[0])
    assert png.startswith(b"\x89PNG")


def test_layout_planned_from_the_summaries_goes_first(tmp_path: Path) -> None:
    """The layout is made from the files' summaries before anything is read (which results
    have a prediction, which episodes have frames), is the one what was logged calls for,
    and is in the stream before the episodes' data: a viewer lays out the first episode as
    soon as it arrives. Sent once: nothing differed."""
    import subprocess

    from hapdata.inspect.session import planned_contents
    from hapdata.inspect.sources import plan_slots
    from hapdata.mcapio import write_result
    from tests.inspect.factories import make_result
    from tests.inspect.recording import rerun_exe

    ep, res = write_pair(tmp_path, "ep-a")
    other = write_result(make_result("ep-a", episode_file=str(ep), cost="length", bias=0.0,
                                     prediction=False), tmp_path / "results" / "length.mcap")
    still = write_episode(make_episode("ep-b", frames=0), tmp_path / "episodes" / "ep-b.mcap")
    paths = [ep, still, res, other]
    planned = planned_contents(plan_slots(find_sources(paths)))
    assert planned.plans == ("rrtstar_prediction_bias70", "rrtstar_length")
    assert planned.predictions == ("rrtstar_prediction_bias70",)
    assert (planned.frames, planned.slots) == (True, 2)
    rec, report = _inspect(tmp_path, paths)
    assert report.contents == planned
    assert len(rec.blueprints) == 1
    printed = subprocess.run([rerun_exe(), "rrd", "print", str(tmp_path / "out.rrd")],
                             capture_output=True, text=True, timeout=120, check=True).stdout
    chunks = [line for line in printed.splitlines() if line.startswith("Chunk(")]
    first_view = next(i for i, line in enumerate(chunks) if " - /view/" in line)
    first_grid = next(i for i, line in enumerate(chunks) if " - /world/input/grid " in line)
    assert first_view < first_grid
    assert not planned_contents(plan_slots(find_sources(paths)), frames=False).frames


def test_cost_curves_share_one_axis_relative_to_their_final_cost() -> None:
    """The cost chart puts every result's curve on one axis: best cost over its final
    cost (the factory's curve inf, 6, 5, 4.5: the infinite start left out, ending at 1);
    a result without a positive final cost has no curve."""
    import math
    from dataclasses import replace

    from hapdata.inspect.comparison import Compared, relative_costs
    from tests.inspect.factories import make_result

    result = make_result("ep-a")
    t, rel = relative_costs(Compared("a", result, (0, 0, 0), "black", {}))
    assert t.tolist() == [0.01, 0.05, 0.2]
    assert np.allclose(rel, [6.0 / 4.5, 5.0 / 4.5, 1.0])
    stats = replace(result.stats, cost_curve_cost=np.full(4, math.inf))
    failed = replace(result, stats=stats)
    t, rel = relative_costs(Compared("b", failed, (0, 0, 0), "black", {}))
    assert len(t) == len(rel) == 0


def test_no_trees_leaves_the_trees_and_their_tab_out(tmp_path: Path) -> None:
    """``hapdata inspect --no-trees``: a test set's trees are most of its recording and none
    is in the default tab; without them it is smaller and opens sooner (BENCHMARKS.md)."""
    from hapdata.cli.main import main

    write_pair(tmp_path, "ep-a")
    with_trees, without = tmp_path / "with.rrd", tmp_path / "without.rrd"
    assert main(["inspect", str(tmp_path / "episodes"), str(tmp_path / "results"), "--save",
                 str(with_trees), "-q"]) == 0
    assert main(["inspect", str(tmp_path / "episodes"), str(tmp_path / "results"), "--save",
                 str(without), "--no-trees", "-q"]) == 0
    verify(without)
    full, lean = Recording(with_trees), Recording(without)
    tree = "/world/plans/rrtstar_prediction_bias70/tree"
    assert tree in full.entities
    assert tree not in lean.entities
    assert "/world/plans/rrtstar_prediction_bias70/path" in lean.entities
    assert any(v.startswith("Tree: ") for v in full.views)
    assert not any(v.startswith("Tree: ") for v in lean.views)
    assert without.stat().st_size < with_trees.stat().st_size


def test_trees_are_left_out_past_the_limit_unless_asked_for(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """By default a recording of more than ``TREES_MAX_EPISODES`` episodes has no trees (they
    are most of its bytes, and the web viewer's first render waits on them) and says so;
    ``--trees`` or ``--open trees`` puts them in."""
    from hapdata.cli.main import main
    from hapdata.inspect import session

    monkeypatch.setattr(session, "TREES_MAX_EPISODES", 2)
    for name in ("ep-a", "ep-b", "ep-c"):
        write_pair(tmp_path, name)
    tree = "/world/plans/rrtstar_prediction_bias70/tree"
    paths = [str(tmp_path / "episodes"), str(tmp_path / "results")]
    outs = {}
    for name, extra in (("auto", []), ("trees", ["--trees"]), ("open", ["--open", "trees"])):
        outs[name] = tmp_path / f"{name}.rrd"
        assert main(["inspect", *paths, "--save", str(outs[name]), "-q", *extra]) == 0
        err = capsys.readouterr().err
        assert ("trees are left out: 3 episodes, more than 2" in err) == (name == "auto")
    assert tree not in Recording(outs["auto"]).entities
    assert tree in Recording(outs["trees"]).entities
    assert tree in Recording(outs["open"]).entities
    monkeypatch.setattr(session, "TREES_MAX_EPISODES", 3)
    assert main(["inspect", *paths, "--save", str(tmp_path / "three.rrd"), "-q"]) == 0
    assert tree in Recording(tmp_path / "three.rrd").entities
    assert "left out" not in capsys.readouterr().err
