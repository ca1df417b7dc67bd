"""``hapdata reproduce synthetic-paper`` on a tiny recipe of the same form (procedural
worlds, the grid expert), and the paper's recipe shrunk with ``--n`` when its maps are
there."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from hapdata.cli.main import main
from hapdata.pipeline import PAPER_APPROACHES, RunOptions, SyntheticOptions, reproduce_synthetic
from hapdata.pipeline.medirl import MEDIRL_APPROACH

QUICK = RunOptions(epochs=1, batch_size=2, iterations=300, time_s=0.0, workers=1,
                   progress="never", medirl_epochs=1, medirl_iterations=300)
APPROACHES = (*PAPER_APPROACHES, MEDIRL_APPROACH)
RECIPE = """
name = "tiny"
episodes = 10
seed = 5
[synth]
maps = []
procedural = ["open"]
expert = "grid"
[split]
name = "paper"
[split.parts]
train = 6
val = 2
test = 2
"""


def test_reproduce_synthetic_tiny_recipe_then_resume(tmp_path: Path) -> None:
    recipe = tmp_path / "tiny.toml"
    recipe.write_text(RECIPE)
    options = SyntheticOptions(out=tmp_path / "o", recipe=recipe, run=QUICK)
    first = reproduce_synthetic(options)
    assert first.sets == ("paper",)
    assert first.ran == ["synth", "index", "train-paper", "irl-paper-medirl",
                         *(f"plan-paper-{a.name}" for a in APPROACHES), "report"]
    table = pd.read_csv(tmp_path / "o" / "report" / "metrics.csv")
    assert len(table) == 2 * len(APPROACHES)
    assert (table.loc[table["approach"] == "medirl-rrtstar", "success"] == 1.0).all()
    assert set(table["test_set"]) == {"paper"}
    train = next(s for s in first.steps if s.name == "train-paper")
    assert (train.outputs["train_episodes"], train.outputs["val_episodes"]) == (6, 2)
    assert reproduce_synthetic(options).ran == []


@pytest.mark.shared_data
def test_paper_recipe_shrunk(shared_data: Path, tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    # 24 episodes: the paper's parts shrink to 23 train, 0 validation (so training carves
    # 3 of the 23 out), 1 test.
    code = main(["reproduce", "synthetic-paper", "--n", "24", "--expert", "grid",
                 "--map-dir", str(shared_data / "maps"), "-o", str(tmp_path / "o"),
                 "--epochs", "1", "--time", "0", "--iterations", "300", "--workers", "1",
                 "--medirl-epochs", "1", "--medirl-iterations", "300", "--no-progress"])
    assert code == 0
    assert "paper: FCN trained on" in capsys.readouterr().out
    table = pd.read_csv(tmp_path / "o" / "report" / "metrics.csv")
    assert len(table) == len(APPROACHES)
