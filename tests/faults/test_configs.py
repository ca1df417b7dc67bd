"""Configuration files and options: non-UTF-8 and malformed files, split lists, bad option
values (named by their option). Each is one line, exit 1, nothing written.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.dataset.episodes import write_dataset
from tests.faults import corpus
from tests.faults.corpus import hapdata, snapshot


@pytest.fixture
def dataset(tmp_path: Path) -> Path:
    """Three indexed episodes ``a``, ``b``, ``c`` (sources ``a.bag``...)."""
    folder = tmp_path / "ds"
    write_dataset(folder, [("a", "sc1"), ("b", "sc2"), ("c", "sc3")])
    from hapdata.dataset import index_dataset

    index_dataset(folder, progress="never")
    return folder


def test_config_files_that_are_not_utf8_are_one_line(dataset: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    latin = corpus.not_utf8(tmp_path / "latin1.toml")
    bag = corpus.bag(tmp_path / "bags" / "sc1-x.bag")
    hapdata(capsys, "ingest", "rosbag", bag, "-o", tmp_path / "out", "--profile",
            latin).refused(latin, "the profile is not UTF-8 text (byte 11")
    assert not (tmp_path / "out").exists()
    before = snapshot(dataset)
    hapdata(capsys, "split", dataset, "--recipe", latin).refused(
        latin, "the recipe is not UTF-8 text")
    hapdata(capsys, "split", dataset, "--list", f"train={latin}").refused(
        latin, "the list is not UTF-8 text")
    hapdata(capsys, "synth", "-n", "1", "-o", tmp_path / "syn", "--recipe", latin).refused(
        latin, "utf-8")
    assert snapshot(dataset) == before


@pytest.mark.parametrize(("text", "reason"), [
    ("name = [\n", "not valid TOML"),
    ('splits = "no"\n', "splits: expected a table, got 'no'"),
    ('name = "x"\n', "splits: no [splits.<name>] tables"),
    ("[splits.s]\ntrain = [1, 2]\n", "splits.s.train[0]: expected a string, got 1"),
])
def test_malformed_recipes_are_one_line(dataset: Path, tmp_path: Path, text: str, reason: str,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    recipe = tmp_path / "r.toml"
    recipe.write_text(text)
    hapdata(capsys, "split", dataset, "--recipe", recipe).refused(recipe, reason)
    assert not (dataset / "splits").exists()


def test_split_lists_say_what_is_missing(dataset: Path, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    names = [f"gone{i}.bag" for i in range(7)]
    train = tmp_path / "train.txt"
    train.write_text("\n".join(["a.bag", "b", *names]) + "\n")
    test = tmp_path / "test.txt"
    test.write_text("c\n")
    ran = hapdata(capsys, "split", dataset, "--list", f"train={train}", "--list",
                  f"test={test}").ok()
    assert ("train: 2 of 9 listed names present; missing: gone0.bag, gone1.bag, gone2.bag, "
            "gone3.bag, gone4.bag and 2 more") in ran.out
    assert "test: 1 of 1 listed names present\n" in ran.out


def test_a_part_given_twice_is_refused(dataset: Path, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    first, second = tmp_path / "1.txt", tmp_path / "2.txt"
    first.write_text("a\n")
    second.write_text("b\n")
    ran = hapdata(capsys, "split", dataset, "--list", f"train={first}", "--list",
                  f"train={second}")
    ran.refused(f"--list 'train={second}'", "part 'train' is given twice", code=2)
    assert not (dataset / "splits").exists()


def test_a_split_with_an_empty_part_is_not_written(dataset: Path, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    nothing = tmp_path / "none.txt"
    nothing.write_text("x.bag\ny.bag\n")
    ran = hapdata(capsys, "split", dataset, "--list", f"train={nothing}", "--name", "s")
    assert ran.code == 1
    assert ("error: split 's': part 'train' would be empty: none of its 2 listed names is an "
            "episode here (missing: x.bag, y.bag)") in ran.err
    assert not (dataset / "splits" / "s.json").exists()


# (a bad option value is a usage error, exit 2; a folder that is not there, exit 1)
@pytest.mark.parametrize("case", [
    (["split", "{ds}", "--ratios", "0.5,0.5", "--parts", "a,a"], "--parts a,a",
     "part 'a' is named twice", 2),
    (["split", "{ds}", "--ratios", "0.5,0.5", "--parts", "a,b,c"], "--parts a,b,c",
     "3 names for 2 --ratios", 2),
    (["synth", "-n", "1", "-o", "{tmp}/syn", "--preview", "-3"], "--preview",
     "expected a number of episodes ≥ 0, got -3", 2),
    (["train", "{tmp}/nowhere", "--split", "r", "-o", "{tmp}/run"], "{tmp}/nowhere",
     "no such dataset folder", 1),
    (["train", "{ds}", "--split", "r", "-o", "{tmp}/run", "--lr", "-1"], "--lr",
     "expected a number > 0, got -1.0", 2),
    (["plan", "{tmp}/a.mcap", "-o", "{tmp}/syn", "--bias", "2"], "--bias",
     "expected a number in [0, 1], got 2.0", 2),
    (["plan", "{tmp}/a.mcap", "-o", "{tmp}/syn", "--seed", "-1"], "--seed",
     "expected an integer ≥ 0, got -1", 2),
    (["reproduce", "synthetic-paper", "-o", "{tmp}/syn", "--n", "2"], "--n",
     "expected at least 3 episodes (train, val, test), got 2", 2),
    (["reproduce", "synthetic-paper", "-o", "{tmp}/syn", "--bias", "1.5"], "--bias",
     "expected a number in [0, 1], got 1.5", 2),
    (["reproduce", "upo-real", "--bags", "{tmp}", "-o", "{tmp}/syn", "--min-learning", "1"],
     "--min-learning", "expected an integer ≥ 2 (one to learn from, one to validate), got 1",
     2),
])
def test_bad_options_are_one_line(dataset: Path, tmp_path: Path,
                                  case: tuple[list[str], str, str, int],
                                  capsys: pytest.CaptureFixture[str]) -> None:
    argv, where, reason, code = case

    def fill(text: str) -> str:
        return text.format(ds=dataset, tmp=tmp_path)

    hapdata(capsys, *map(fill, argv)).refused(fill(where), reason, code=code)
    assert not (tmp_path / "syn").exists()
    assert not (tmp_path / "run").exists()


def test_a_zero_image_resolution_is_refused_once(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    for sub in ("in", "labels"):
        (tmp_path / sub).mkdir()
        for i in range(3):
            Image.new("L", (8, 8)).save(tmp_path / sub / f"sc1-{i}.png")
    ran = hapdata(capsys, "ingest", "images", tmp_path / "in", tmp_path / "labels", "-o",
                  tmp_path / "out", "--resolution", "0", "--no-progress")
    ran.refused("--resolution", "expected a number > 0, got 0.0", code=2)
    assert "GridSpec(" not in ran.err
    assert not (tmp_path / "out").exists()


def test_a_test_part_that_is_not_there_names_the_option(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    from tests.train.episodes import make_dataset

    ds = make_dataset(tmp_path / "ds", 6, parts={"train": 4, "val": 2})
    ran = hapdata(capsys, "train", ds, "--split", "tiny", "-o", tmp_path / "run",
                  "--test-split-part", "exam", "--no-progress")
    ran.refused("--test-split-part 'exam'", "the split has parts train, val")


def test_a_robot_too_wide_for_the_window_finds_no_path(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    episode = corpus.episode(tmp_path / "a.mcap")
    ran = hapdata(capsys, "plan", episode, "-o", tmp_path / "plans", "--iterations", "20",
                  "--robot-radius", "20", "--workers", "1", "--no-progress").ok()
    assert "0 solved, 1 without a path in budget, 0 failed" in ran.out
