"""hapdata.synth.recipe: the paper's recipe parses; a recipe builds episodes and its split."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from hapdata.dataset import load_split, read_split
from hapdata.errors import ConfigError, FileError
from hapdata.synth.maps import builtin_map_dir
from hapdata.synth.recipe import (
    build_recipe,
    load_synth_recipe,
    scaled_parts,
    with_overrides,
)

PAPER = Path(__file__).resolve().parents[2] / "datasets" / "synthetic_paper.toml"
VARIED = PAPER.with_name("synthetic_varied.toml")


def test_paper_recipe() -> None:
    recipe = load_synth_recipe(PAPER)
    assert recipe.name == "synthetic_paper"
    assert recipe.episodes == 10500
    assert recipe.split_name == "paper"
    assert recipe.split_parts == (("train", 9900), ("val", 100), ("test", 500))
    assert recipe.config.expert == "rrtstar"
    assert recipe.config.procedural == ()
    assert [Path(m).stem for m in recipe.config.maps] == [
        "upo_45", "centre_sportif", "elderly_center", "uva_demo"]
    assert recipe.map_dir == builtin_map_dir()  # map_dir = "hapdata:maps"
    for m in recipe.config.maps:
        assert (recipe.map_dir / m).is_file()


def test_varied_recipe_differs_from_the_papers_only_in_its_scenes() -> None:
    """datasets/synthetic_varied.toml (the "more varied synthetic scenes" lever): the
    paper's expert, goals, robot, laser and weights; the procedural kinds beside the maps,
    up to 6 people, more groups, its own seed and split name."""
    paper, varied = load_synth_recipe(PAPER), load_synth_recipe(VARIED)
    assert (varied.name, varied.seed, varied.split_name) == ("synthetic_varied", 2026, "varied")
    assert (varied.episodes, varied.split_parts) == (paper.episodes, paper.split_parts)
    assert varied.config.maps == paper.config.maps
    assert varied.config.procedural == ("rooms", "corridors", "open")
    people = varied.config.people
    assert len(people.count_weights) == 7  # 0-6 people, 0 never
    assert people.count_weights[0] == 0.0
    assert people.group_probability == 0.4
    assert replace(varied.config, procedural=(), people=paper.config.people) == paper.config


def test_map_dir_overrides_the_recipes(tmp_path: Path) -> None:
    """``--map-dir`` (``map_dir=``) reads the recipe's map names from another folder."""
    recipe = load_synth_recipe(PAPER)
    with pytest.raises(FileError, match=str(tmp_path / "upo_45.yaml")):
        build_recipe(recipe, tmp_path / "out", n=1, map_dir=tmp_path, workers=1,
                     progress="never")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_the_paper_recipe_runs_from_a_fresh_clone(tmp_path: Path) -> None:
    """A clone without ``../shared``: the package and the recipes copied alone, the recipe
    run as written from the clone's folder (its maps come from the package)."""
    repo = PAPER.parents[1]
    clone = tmp_path / "clone"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(repo / "hapdata", clone / "hapdata", ignore=ignore)
    shutil.copytree(repo / "datasets", clone / "datasets", ignore=ignore)
    assert not (clone.parent / "shared").exists()
    env = {**os.environ, "PYTHONPATH": str(clone)}
    done = subprocess.run([sys.executable, "-m", "hapdata", "synth", "--recipe",
                           "datasets/synthetic_paper.toml", "-n", "2", "-o", "out",
                           "--workers", "1", "--no-progress"], cwd=clone, env=env,
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr
    out = clone / "out"
    assert sorted(p.name for p in out.glob("*.mcap")) == ["synth-2018-000000.mcap",
                                                          "synth-2018-000001.mcap"]
    record = json.loads((out / "synth.json").read_text())
    assert record["config"]["maps"] == ["upo_45", "centre_sportif", "elderly_center",
                                        "uva_demo"]
    assert (out / "splits" / "paper.json").is_file()


def write_recipe(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "r.toml"
    path.write_text(body, encoding="utf-8")
    return path


def test_build_writes_episodes_and_the_split(tmp_path: Path) -> None:
    path = write_recipe(tmp_path, """
name = "tiny"
episodes = 5
seed = 4
[synth]
procedural = ["open"]
rrt_iterations = 1500
[split]
name = "tiny"
[split.parts]
train = 3
val = 1
test = 1
""")
    build = build_recipe(load_synth_recipe(path), tmp_path / "out", workers=1,
                         progress="never")
    assert build.split_path == tmp_path / "out" / "splits" / "tiny.json"
    parts = load_split(tmp_path / "out", "tiny")
    assert parts == {"train": ["synth-4-000000", "synth-4-000001", "synth-4-000002"],
                     "val": ["synth-4-000003"], "test": ["synth-4-000004"]}
    assert read_split(tmp_path / "out", "tiny").params["recipe"] == "tiny"
    # Fewer episodes: the parts shrink in proportion.
    small = build_recipe(load_synth_recipe(path), tmp_path / "small", n=2, workers=1,
                         progress="never")
    assert small.split is not None
    assert sum(len(v) for v in small.split.parts.values()) == 2


def test_scaled_parts() -> None:
    parts = (("train", 9900), ("val", 100), ("test", 500))
    assert scaled_parts(parts, 10500) == parts
    assert scaled_parts(parts, 105) == (("train", 99), ("val", 1), ("test", 5))
    assert sum(n for _, n in scaled_parts(parts, 7)) == 7


@pytest.mark.parametrize(("body", "reason"), [
    ("episodes = 3\nflavour = 1\n", "unknown key 'flavour'"),
    ("episodes = -3\n", "episodes: expected an integer ≥ 0, got -3"),
    ("seed = 1\n", "missing key 'episodes'"),
    ("episodes = 3\n[synth]\nexpert = 'astar'\n",
     "synth.expert: expected one of 'rrtstar', 'grid', got 'astar'"),
    ("episodes = 3\n[synth.people]\ngroup_probability = 2\n",
     r"synth.people.group_probability: expected a number in \[0, 1\], got 2"),
    ("episodes = 3\n[synth]\nspeed = 2\n", "unknown key 'speed' in synth"),
    ("episodes = 3\n[split]\nname = 'a/b'\n[split.parts]\ntrain = 3\n", "split: "),
    ("episodes = 3\n[split]\nname = 's'\n[split.parts]\ntrain = 2\n", "sum to 2"),
    ("episodes = [\n", "not valid TOML"),
])
def test_bad_recipes(tmp_path: Path, body: str, reason: str) -> None:
    path = write_recipe(tmp_path, body)
    with pytest.raises(ConfigError, match=reason) as info:
        load_synth_recipe(path)
    assert str(info.value).startswith(str(path))


def test_overrides() -> None:
    config = load_synth_recipe(PAPER).config
    assert with_overrides(config, expert="grid").expert == "grid"
    mine = with_overrides(config, maps=("a.yaml",))
    assert mine.maps == ("a.yaml",)
    assert mine.procedural == ()
    assert with_overrides(config, procedural=("rooms",)).procedural == ("rooms",)
