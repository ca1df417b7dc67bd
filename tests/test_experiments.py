"""The docs cite only files in the repository: every number's script is in experiments/.

docs/*.md, BENCHMARKS.md and README.md once cited scratch scripts by absolute paths outside
the repository (lost since); the scripts that make the published tables now live in
experiments/ (experiments/README.md). These tests keep it so: every experiment script is
cited by a doc, every ``experiments/...`` a doc cites exists, no doc cites a path under
/work/ or /tmp/ (the one /tmp/ path allowed is a lock file commands take, not a script), and
every script parses (``bash -n``). experiments/parts.py, the one helper the scripts run,
is tested on a real dataset.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
EXPERIMENTS = REPO / "experiments"
DOCS = sorted([*(REPO / "docs").glob("*.md"), REPO / "BENCHMARKS.md", REPO / "README.md"])
"""The pages whose numbers must be re-makeable from the repository."""
HELPERS = {"lib.sh"}
"""Sourced by the scripts, not an experiment of its own (so cited by no doc)."""
CITATION = re.compile(r"experiments/[A-Za-z0-9_-]+(?:\.[A-Za-z0-9]+)*")
WORK_FOLDER = "experiments/work"
"""The scripts' default output folder: git-ignored, absent from a fresh clone."""
OUTSIDE_PATH = re.compile(r"(?<![\w.~])/(?:work|tmp)/[\w.:/-]*")
ALLOWED_OUTSIDE = {"/tmp/hapdata-cpu.lock"}
"""``flock /tmp/hapdata-cpu.lock CMD``: the lock the benchmarks' commands take on a shared
machine (any path would do; flock makes the file) — a runtime path, not a cited script."""


def _scripts() -> list[Path]:
    return sorted(p for p in EXPERIMENTS.glob("*.sh") if p.name not in HELPERS)


def _citations(page: Path) -> set[str]:
    return {c for c in CITATION.findall(page.read_text(encoding="utf-8"))
            if c != WORK_FOLDER}


def test_there_are_experiment_scripts() -> None:
    assert len(_scripts()) >= 12
    assert (EXPERIMENTS / "README.md").is_file()


def test_every_experiment_script_is_cited_by_a_doc() -> None:
    cited = set().union(*(_citations(page) for page in DOCS))
    uncited = [p.name for p in _scripts() if f"experiments/{p.name}" not in cited]
    assert not uncited, f"experiments/ scripts no doc cites: {uncited}"


def test_every_script_is_in_the_experiments_index() -> None:
    index = (EXPERIMENTS / "README.md").read_text(encoding="utf-8")
    missing = [p.name for p in _scripts() if f"`{p.name}" not in index]
    assert not missing, f"experiments/README.md does not list: {missing}"


@pytest.mark.parametrize("page", [*DOCS, EXPERIMENTS / "README.md"],
                         ids=lambda p: str(p.relative_to(REPO)))
def test_every_cited_experiment_file_exists(page: Path) -> None:
    missing = sorted(c for c in _citations(page) if not (REPO / c).exists())
    assert not missing, f"{page.relative_to(REPO)} cites files not in the repository: {missing}"


@pytest.mark.parametrize("page", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_no_doc_cites_a_path_outside_the_repository(page: Path) -> None:
    text = page.read_text(encoding="utf-8")
    outside = sorted({m.rstrip(".:") for m in OUTSIDE_PATH.findall(text)} - ALLOWED_OUTSIDE)
    assert not outside, (f"{page.relative_to(REPO)} cites paths outside the repository "
                         f"(put the script in experiments/ and cite that): {outside}")


def test_the_outside_path_check_catches_a_scratch_citation() -> None:
    text = "measured with `/work/exp/test10.sh` (runs in /work/scratch-h3b; /tmp/x.sh)."
    found = {m.rstrip(".:") for m in OUTSIDE_PATH.findall(text)} - ALLOWED_OUTSIDE
    assert found == {"/work/exp/test10.sh", "/work/scratch-h3b", "/tmp/x.sh"}
    assert OUTSIDE_PATH.findall("from ../work/x and hapdata/work/y") == []


@pytest.mark.skipif(shutil.which("bash") is None, reason="no bash")
@pytest.mark.parametrize("script", sorted(EXPERIMENTS.glob("*.sh")), ids=lambda p: p.name)
def test_script_parses_and_runs_as_the_docs_say(script: Path) -> None:
    result = subprocess.run(["bash", "-n", str(script)], capture_output=True, text=True,
                            check=False)
    assert result.returncode == 0, f"{script.name}: bash -n: {result.stderr}"
    if script.name in HELPERS:
        return
    text = script.read_text(encoding="utf-8")
    assert text.startswith("#!/usr/bin/env bash\n"), script.name
    assert script.stat().st_mode & 0o111, f"{script.name} is not executable"
    header = text.split("\nset -euo pipefail", 1)[0]
    assert "Produces:" in header, f"{script.name}: no header block"
    assert "Usage" in header, f"{script.name}: its header says no usage"
    assert re.search(r"docs/\w+\.md|BENCHMARKS\.md", header), (
        f"{script.name}: its header names no doc table")
    # Smoke mode, the budgets, the data and the WORK folder all come from lib.sh.
    assert 'source "$(dirname "$0")/lib.sh"' in text, script.name
    assert "/work/" not in text, script.name
    assert "/tmp/" not in text, script.name


def _load_parts() -> ModuleType:
    return _load("parts")


def _load(name: str) -> ModuleType:
    """``experiments/NAME.py`` as a module (the folder is not a package)."""
    spec = importlib.util.spec_from_file_location(f"experiments_{name}",
                                                  EXPERIMENTS / f"{name}.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _parts(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    """``experiments/parts.py ARGV`` in this process: (exit code, stdout, stderr)."""
    code = int(_load_parts().main(list(argv)))
    out, err = capsys.readouterr()
    return code, out, err


def test_parts_lists_the_carved_validation_and_the_test_files(
        tiny_dataset: Path, capsys: pytest.CaptureFixture[str]) -> None:
    listed = {}
    for part in ("train", "val", "test"):
        code, out, err = _parts(capsys, str(tiny_dataset), "novalid", part)
        assert code == 0, err
        listed[part] = [Path(line) for line in out.splitlines()]
        assert all(f.is_file() and f.suffix == ".mcap" for f in listed[part]), listed[part]
    ids = {part: [f.stem for f in files] for part, files in listed.items()}
    # novalid: 18 learning / 2 test; training carves ceil(0.1 * 18) = 2 to validate on.
    assert ids["test"] == ["ep018", "ep019"]
    assert len(ids["val"]) == 2
    assert len(ids["train"]) == 16
    assert sorted(ids["train"] + ids["val"]) == [f"ep{i:03d}" for i in range(18)]
    # As the scripts run it: python -P experiments/parts.py, from the repository root.
    result = subprocess.run([sys.executable, "-P", "experiments/parts.py", str(tiny_dataset),
                             "novalid", "val"], cwd=REPO, capture_output=True, text=True,
                            check=False)
    assert result.returncode == 0, result.stderr
    assert [Path(line) for line in result.stdout.splitlines()] == listed["val"]


def test_parts_refuses_a_missing_split_or_part_in_one_line(
        tiny_dataset: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = _parts(capsys, str(tiny_dataset), "nosuch", "val")
    assert code == 1
    assert out == ""
    assert "nosuch" in err
    assert len(err.strip().splitlines()) == 1
    code, out, err = _parts(capsys, str(tiny_dataset), "novalid", "learning")
    assert code == 2
    assert "usage" in err


def test_agree_keeps_the_plan_the_members_agree_on_most() -> None:
    """experiments/agree.py: the medoid by μ, a failed plan never chosen."""
    agree = _load("agree")
    x = np.linspace(0.0, 4.0, 9)
    line = [np.stack([x, np.full_like(x, y)], axis=1) for y in (0.0, 0.4, 1.5)]
    index, pairs = agree.choose(line)
    assert index == 1  # 0.4 m from one, 1.1 m from the other: the least summed μ
    assert pairs == pytest.approx([0.4, 1.5, 1.1], abs=1e-6)
    assert agree.choose([None, line[2], line[0]])[0] == 1  # (ties: the first given)
    assert agree.choose([None, None, line[2]])[0] == 2


def test_seeds_gives_the_spread_of_a_score_over_planner_seeds(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """experiments/seeds.py: per-episode sd across seeds and each seed's mean."""
    seeds = _load("seeds")
    rows = ["approach,episode_id,mu_m", "s0,a,0.1", "s1,a,0.3", "s0,b,0.2", "s1,b,0.2",
            "s0,c,0.5", "s1,c,"]  # c: no μ under s1, left out
    (tmp_path / "metrics.csv").write_text("\n".join(rows) + "\n")
    assert seeds.main(["seeds.py", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "2 episodes, seeds s0 0.150, s1 0.250" in out
    table = (tmp_path / "seeds.csv").read_text().splitlines()
    assert table[0] == "episode,s0,s1,mean,sd"
    assert table[1] == "a,0.1000,0.3000,0.2000,0.1414"
    assert len(table) == 3


def test_paired_pairs_any_metric_of_a_report_as_eval_pairs_mu(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """experiments/paired.py: the grid MSE paired episode by episode (an unsolved plan left
    out), its p the signed-rank test's; a missing metric or baseline is a one-line error."""
    paired = _load("paired")
    rows = ["test_set,approach,episode_id,success,grid_mse"]
    for i in range(12):
        base = 0.01 + 0.001 * i
        rows += [f"all,a,e{i},1,{base}", f"all,b,e{i},1,{base - 0.0005 - 0.0001 * i}"]
    rows.append("all,a,e12,1,0.02")
    rows.append("all,b,e12,0,0.001")  # not solved: not paired
    (tmp_path / "metrics.csv").write_text("\n".join(rows) + "\n")
    assert paired.main(["paired.py", str(tmp_path), "a", "grid_mse"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    d = [-0.0005 - 0.0001 * i for i in range(12)]
    assert out[0].startswith("all b vs a, grid_mse: 12 episodes, mean Δ ")
    assert f"mean Δ {np.mean(d):+.5g} [" in out[0]
    assert "better 100% / worse 0%" in out[0]
    # Twelve differences of one sign, no ties: the exact two-sided p is 2 / 2**12.
    assert f"Wilcoxon p {2 / 2 ** 12:.2g}" in out[0]
    for argv, what in ((["a", "nosuch"], "no metric nosuch"),
                       (["c", "grid_mse"], "'c': no such approach")):
        assert paired.main(["paired.py", str(tmp_path), *argv]) == 1
        err = capsys.readouterr().err
        assert what in err
        assert len(err.strip().splitlines()) == 1
    assert paired.main(["paired.py", str(tmp_path), "a"]) == 2
    assert "usage" in capsys.readouterr().err


def test_folds_partition_the_learning_part_and_feed_a_list_split(
        tiny_dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """experiments/folds.py: K disjoint folds covering all learning episodes (the share
    training would carve included), each fold's train list the others' ids, seed-free."""
    folds = _load("folds")
    out = tmp_path / "folds"
    assert folds.main([str(tiny_dataset), "novalid", "3", str(out)]) == 0
    assert "3 folds of 18 episodes (6, 6, 6)" in capsys.readouterr().out
    held = [(out / f"fold{i}-test.txt").read_text().split() for i in range(3)]
    learning = [f"ep{i:03d}" for i in range(18)]
    assert sorted(e for fold in held for e in fold) == learning  # disjoint, complete
    for i in range(3):
        train = (out / f"fold{i}-train.txt").read_text().split()
        assert sorted(train + held[i]) == learning
        assert not set(train) & set(held[i])
    assert folds.folds(learning, 3) == held  # the same folds on every call
    assert folds.folds(list(reversed(learning)), 3) == held
    # The lists make a split that training reads as learning + test parts (in a copy: the
    # dataset is the session's).
    dataset = tmp_path / "dataset"
    shutil.copytree(tiny_dataset, dataset)
    split = subprocess.run([sys.executable, "-m", "hapdata", "split", str(dataset),
                            "--list", f"train={out / 'fold0-train.txt'}",
                            "--list", f"test={out / 'fold0-test.txt'}", "--name", "kf0"],
                           capture_output=True, text=True, check=False)
    assert split.returncode == 0, split.stderr
    code, stdout, err = _parts(capsys, str(dataset), "kf0", "test")
    assert code == 0, err
    assert [Path(line).stem for line in stdout.splitlines()] == held[0]


def test_folds_refuse_more_folds_than_episodes_in_one_line(
        tiny_dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folds = _load("folds")
    assert folds.main([str(tiny_dataset), "novalid", "19", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "18 learning episodes, fewer than 19 folds" in err
    assert len(err.strip().splitlines()) == 1
    assert folds.main([str(tiny_dataset), "novalid", "1", str(tmp_path)]) == 2
    assert "usage" in capsys.readouterr().err
