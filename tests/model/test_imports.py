"""What importing and planning cost: the model reference is torch-free, train's API is
torch-free until a run trains, and planning with a model imports no trainer module."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(code: str) -> dict[str, object]:
    """Run ``code`` in a fresh interpreter; it prints one JSON object last."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=240, check=False)
    assert done.returncode == 0, done.stderr
    out: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return out


def test_what_a_model_is_costs_no_torch() -> None:
    out = _run("""
import json, sys
from hapdata.model.reference import resolve_model
import hapdata.model, hapdata.train
ref = resolve_model("pretrained:synthetic-paper")
print(json.dumps({"kind": ref.kind, "torch": "torch" in sys.modules}))
""")
    assert out == {"kind": "path-prediction", "torch": False}


@pytest.mark.slow
def test_planning_with_a_model_imports_no_trainer(tmp_path: Path) -> None:
    """The issue's reproduction: plan/batch.py loading a model ran hapdata/train/__init__.py,
    so every planning worker imported the trainer, the grid store and the medirl trainer.
    Planning (in this process: one worker) loads the network through hapdata.model only."""
    from hapdata.mcapio import write_episode
    from tests.episodes import make_episode

    episode = write_episode(make_episode(), tmp_path / "ep.mcap")
    out = _run(f"""
import json, sys
from hapdata.plan.batch import make_options, plan_episodes
options = make_options({str(tmp_path / 'out')!r}, model="pretrained:synthetic-paper",
                       iterations=300)
report = plan_episodes([{str(episode)!r}], options, workers=1, progress="never")
train = sorted(m for m in sys.modules if m == "hapdata.train" or m.startswith("hapdata.train."))
print(json.dumps({{"ok": report.ok, "torch": "torch" in sys.modules, "train": train}}))
""")
    assert out == {"ok": True, "torch": True, "train": []}


def test_train_api_is_torch_free_until_a_run_trains() -> None:
    out = _run("""
import json, sys
from hapdata.train import TrainConfig, load_config, train
config = TrainConfig.build(dataset_dir="d", split="s", run_dir="r", epochs=3)
print(json.dumps({"epochs": config.optim.epochs, "torch": "torch" in sys.modules}))
""")
    assert out == {"epochs": 3, "torch": False}
