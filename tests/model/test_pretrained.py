"""Shipped weights by name (hapdata.model.pretrained)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.errors import CheckpointError, ConfigError
from hapdata.model.checkpoint import load_checkpoint
from hapdata.model.pretrained import is_pretrained, pretrained_names, resolve_pretrained
from hapdata.model.reference import resolve_model


def test_an_unknown_name_lists_the_shipped_ones() -> None:
    with pytest.raises(ConfigError, match=r"pretrained:nope: no such pretrained model "
                                          r"\(shipped: "):
        resolve_pretrained("pretrained:nope")
    with pytest.raises(ConfigError, match="no such pretrained model"):
        resolve_model("pretrained:nope")


def test_only_pretrained_names_are_pretrained(tmp_path: Path) -> None:
    assert not is_pretrained(tmp_path)
    assert is_pretrained("pretrained:x")
    with pytest.raises(ConfigError, match="not a pretrained:NAME"):
        resolve_pretrained(tmp_path)


def test_names_are_declared_fcn_folders_with_a_checkpoint() -> None:
    assert pretrained_names()
    for name in pretrained_names():
        ref = resolve_model(f"pretrained:{name}")
        assert (ref.path / "best.json").is_file()
        assert (ref.kind, ref.source, ref.encoding) == ("path-prediction", "pretrained", "five")


def test_a_packaged_run_predicts_as_the_run(trained_run: Path, tmp_path: Path) -> None:
    """package_weights keeps the network (same predictions), drops the optimizer state and
    the paths of the machine it was made on, and writes the card."""
    import json

    import numpy as np

    from hapdata.model.loading import load_model
    from hapdata.model.pretrained import MODEL_CARD
    from hapdata.model.ship import main

    out = tmp_path / "shipped"
    card = tmp_path / "card.md"
    card.write_text("# a card\n", encoding="utf-8")
    assert main([str(trained_run), str(out), str(card)]) == 0
    assert (out / MODEL_CARD).read_text(encoding="utf-8") == "# a card\n"
    assert resolve_model(out).kind == "path-prediction"  # declared by its manifest
    meta = json.loads((out / "best.json").read_text(encoding="utf-8"))
    assert "optimizer" not in meta or not meta["optimizer"]
    assert str(tmp_path.parent) not in json.dumps(meta)  # no dataset or run paths
    assert (out / "best.safetensors").stat().st_size < (
        trained_run / "best.safetensors").stat().st_size / 2
    grid = np.random.default_rng(0).integers(0, 256, (48, 48), dtype=np.uint8)
    np.testing.assert_array_equal(load_model(out).predict(grid).values,
                                  load_model(trained_run).predict(grid).values)
    with pytest.raises(CheckpointError, match="holds no optimizer state"):
        load_checkpoint(out, "best", with_optimizer=True)


@pytest.fixture(scope="module")
def unseen_synthetic(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Six scenes of the paper's synthetic recipe drawn with another seed than the shipped
    weights' training data (seed 2018): scenes the network never saw."""
    from hapdata.synth.recipe import build_recipe, load_synth_recipe

    recipe = load_synth_recipe(Path(__file__).resolve().parents[2] / "datasets"
                               / "synthetic_paper.toml")
    out = tmp_path_factory.mktemp("unseen")
    build_recipe(recipe, out, n=6, seed=7, workers=1, progress="never")
    return out


@pytest.mark.parametrize("name", ["synthetic-paper", "synthetic-paper-10k",
                                  "synthetic-paper-10k-lr1e4", "synthetic-paper-10k-ladder"])
def test_the_shipped_synthetic_model_loads_and_predicts_paths(unseen_synthetic: Path,
                                                              name: str) -> None:
    """``pretrained:<name>`` ships with its card, loads by name and predicts the
    expert's path on unseen scenes: far better than predicting no path at all (an untrained
    network or a wrong grey-level encoding does not pass), and higher on the path than off it."""
    import numpy as np

    from hapdata.mcapio import read_episode
    from hapdata.model.loading import load_model
    from hapdata.model.pretrained import model_card
    from hapdata.raster.encoding import encode_label

    assert name in pretrained_names()
    card = model_card(name)
    for heading in ("## Data", "## Command", "## Scores", "## Licence"):
        assert heading in card
    model = load_model(f"pretrained:{name}")
    errors, zero_errors, on, off = [], [], [], []
    for path in sorted(unseen_synthetic.glob("*.mcap")):
        episode = read_episode(path, frames=False)
        label = encode_label(episode.label_grid)[0]
        pred = model.predict(episode.input_grid).values
        assert pred.shape == (200, 200)
        assert np.isfinite(pred).all()
        errors.append(float(np.mean((pred - label) ** 2)))
        zero_errors.append(float(np.mean(label ** 2)))
        on.append(float(pred[label > 0.5].mean()))
        off.append(float(pred[label <= 0.5].mean()))
    assert np.mean(errors) < 0.95 * np.mean(zero_errors)
    assert np.mean(on) > 5 * np.mean(off)
