"""``find_sources`` and ``plan_slots``: what the paths are, and which result goes where."""

from __future__ import annotations

from pathlib import Path

from hapdata.inspect import find_sources, plan_slots
from hapdata.mcapio import write_episode, write_result
from tests.episodes import make_episode
from tests.inspect.factories import make_result, write_pair, write_run_dir


def test_classify_folder_with_bad_files_and_runs(tmp_path: Path) -> None:
    write_pair(tmp_path, "ep-a")
    write_pair(tmp_path, "ep-b")
    (tmp_path / "episodes" / "broken.mcap").write_bytes(b"not an mcap at all")
    (tmp_path / "episodes" / "notes.txt").write_text("ignored")
    (tmp_path / "episodes" / ".hidden.mcap").write_bytes(b"ignored too")
    write_run_dir(tmp_path / "runs" / "r1")
    sources = find_sources([tmp_path, tmp_path / "missing.mcap"])
    assert [e.episode_id for e in sources.episodes] == ["ep-a", "ep-b"]
    assert [r.name for r in sources.results] == ["rrtstar_prediction_bias70"] * 2
    assert [r.path.name for r in sources.runs] == ["r1"]
    assert len(sources.failures) == 2
    assert sources.failures[0].error.startswith(str(tmp_path / "episodes" / "broken.mcap"))
    assert "not an MCAP file" in sources.failures[0].error
    assert sources.failures[1].error == f"{tmp_path / 'missing.mcap'}: no such file or folder"


def test_empty_folder_and_duplicates(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    ep = write_episode(make_episode(), tmp_path / "a.mcap")
    sources = find_sources([tmp_path / "empty", ep, tmp_path])
    assert len(sources.episodes) == 1
    assert [f.error for f in sources.failures] == [
        f"{tmp_path / 'empty'}: no episodes, results or training runs in this folder"]


def test_results_pair_with_their_episodes(tmp_path: Path) -> None:
    ep_a, res_a = write_pair(tmp_path, "ep-a")
    ep_b, _ = write_pair(tmp_path, "ep-b")
    # A second planner on ep-a, and a result whose episode file is gone but whose id is known.
    (tmp_path / "other").mkdir()
    res_a2 = write_result(make_result("ep-a", cost="length", bias=0.0),
                          tmp_path / "other" / "ep-a.mcap")
    # Two results with the same name on one episode get distinct names.
    res_a3 = write_result(make_result("ep-a", episode_file=str(ep_a)), tmp_path / "x.mcap")
    orphan = write_result(make_result("nowhere"), tmp_path / "orphan.mcap")
    slots = plan_slots(find_sources([tmp_path / "episodes", res_a, res_a2, res_a3, orphan]))
    assert [s.episode.episode_id if s.episode else None for s in slots] == ["ep-a", "ep-b",
                                                                             None]
    assert [r.name for r in slots[0].results] == ["rrtstar_prediction_bias70",
                                                  "rrtstar_length",
                                                  "rrtstar_prediction_bias70_2"]
    assert slots[1].results == ()
    assert [r.path for r in slots[2].results] == [orphan]
    assert slots[1].episode is not None
    assert slots[1].episode.path == ep_b


def test_result_brings_its_episode(tmp_path: Path) -> None:
    """Given only a result, its episode (named in the metadata) joins the recording."""
    ep, res = write_pair(tmp_path, "ep-a")
    slots = plan_slots(find_sources([res]))
    assert len(slots) == 1
    assert slots[0].episode is not None
    assert slots[0].episode.path == ep
    # Recorded as a relative name: found next to the result.
    write_episode(make_episode("ep-c"), tmp_path / "results" / "ep-c-episode.mcap")
    rel = write_result(make_result("ep-c", episode_file="elsewhere/ep-c-episode.mcap"),
                       tmp_path / "results" / "ep-c.mcap")
    [slot] = plan_slots(find_sources([rel]))
    assert slot.episode is not None
    assert slot.episode.episode_id == "ep-c"


def test_results_named_by_their_approach_folders(tmp_path: Path) -> None:
    """Results laid out one folder per approach (``reproduce``'s ``results/<set>/<approach>``)
    are named by the folder, on every slot alike; a planner's name otherwise."""
    ep_a, _ = write_pair(tmp_path, "ep-a")
    ep_b, _ = write_pair(tmp_path, "ep-b")
    for approach, cost in (("fcn-rrtstar", "prediction"), ("rrtstar-length", "length")):
        folder = tmp_path / "results" / "set3" / approach
        folder.mkdir(parents=True)
        for ep in (ep_a, ep_b):
            write_result(make_result(ep.stem, episode_file=str(ep), cost=cost,
                                     bias=0.7 if cost == "prediction" else 0.0),
                         folder / ep.name)
    slots = plan_slots(find_sources([tmp_path / "episodes", tmp_path / "results" / "set3"]))
    assert [[r.name for r in s.results] for s in slots] == [["fcn-rrtstar", "rrtstar-length"]] * 2
    # One of those folders alone: the planner's name.
    [slot] = plan_slots(find_sources([tmp_path / "results" / "set3" / "rrtstar-length" /
                                      "ep-a.mcap"]))
    assert [r.name for r in slot.results] == ["rrtstar_length"]
