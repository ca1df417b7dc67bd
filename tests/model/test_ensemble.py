"""Several networks of one kind as one model (hapdata.model.ensemble)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from hapdata.errors import ConfigError, FileError
from hapdata.manifest import read_manifest
from hapdata.model.ensemble import write_ensemble
from hapdata.model.loading import load_model, load_predictor
from hapdata.model.reference import ENSEMBLE_FILE, resolve_model


def test_an_ensemble_predicts_its_members_mean(trained_run: Path, tmp_path: Path) -> None:
    members: list[str | Path] = [trained_run, "pretrained:synthetic-paper"]
    target = write_ensemble(members, tmp_path / "ens")
    assert target == tmp_path / "ens" / ENSEMBLE_FILE
    manifest = read_manifest(tmp_path / "ens")
    assert manifest is not None
    assert (manifest.kind, manifest.fields["members_kind"]) == ("ensemble", "path-prediction")
    ref = resolve_model(tmp_path / "ens")
    assert (ref.kind, ref.source) == ("path-prediction", "ensemble")
    assert [m.spec for m in ref.members][1] == "pretrained:synthetic-paper"
    grid = np.random.default_rng(1).integers(0, 256, (48, 48), dtype=np.uint8)
    ens = load_predictor(tmp_path / "ens").predict(grid).values
    a = load_model(trained_run).predict(grid).values
    b = load_model("pretrained:synthetic-paper").predict(grid).values
    np.testing.assert_allclose(ens, (a + b) / 2, rtol=1e-6, atol=1e-7)
    assert not np.allclose(ens, a)  # both members count
    # A run folder is its own predictor; an ensemble is not one network.
    np.testing.assert_array_equal(load_predictor(trained_run).predict(grid).values, a)
    with pytest.raises(ConfigError, match="is several networks, not one"):
        load_model(tmp_path / "ens")


def test_each_members_weights_are_recorded_and_checked(trained_run: Path,
                                                       tmp_path: Path) -> None:
    """A member replaced by another network after the ensemble was made is refused (the
    issue's reproduction: it used to be used silently)."""
    member = Path(shutil.copytree(trained_run, tmp_path / "member"))
    write_ensemble([member, "pretrained:synthetic-paper"], tmp_path / "ens")
    record = json.loads((tmp_path / "ens" / ENSEMBLE_FILE).read_text(encoding="utf-8"))
    assert record["version"] == 2
    assert all(len(m["weights_sha256"]) == 64 for m in record["members"])
    for name in ("best.json", "best.safetensors"):  # another network in the member's place
        shutil.copy(Path(str(resolve_model("pretrained:synthetic-paper-10k").path)) / name,
                    member / name)
    with pytest.raises(FileError, match=r"member \.\./member is not the network the "
                                        r"ensemble was made of") as info:
        load_predictor(tmp_path / "ens")
    assert "\n" not in str(info.value)


def test_the_output_folder_may_not_be_a_member(trained_run: Path, tmp_path: Path) -> None:
    """``hapdata ensemble R1 R2 -o R1`` used to exit 0 and leave R1 unusable."""
    member = Path(shutil.copytree(trained_run, tmp_path / "r1"))
    before = sorted(p.name for p in member.iterdir())
    with pytest.raises(ConfigError, match=r"is the member"):
        write_ensemble([member, "pretrained:synthetic-paper"], member)
    assert sorted(p.name for p in member.iterdir()) == before
    assert resolve_model(member).source == "run"


def test_bad_ensembles_are_refused(trained_run: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="two members or more"):
        write_ensemble([trained_run], tmp_path / "one")
    with pytest.raises(FileError, match=r"no such file or folder"):
        write_ensemble([trained_run, tmp_path / "missing"], tmp_path / "bad")
    assert not (tmp_path / "bad").exists()
    _plan_folder(tmp_path / "plans")
    with pytest.raises(FileError, match="is a folder of planning results"):
        write_ensemble([trained_run, tmp_path / "plans"], tmp_path / "bad")
    broken = tmp_path / "broken"
    write_ensemble([trained_run, "pretrained:synthetic-paper"], broken)
    (broken / ENSEMBLE_FILE).write_text('{"format": "x"}', encoding="utf-8")
    with pytest.raises(FileError, match=r"ensemble.json: not a hapdata.ensemble record"):
        load_predictor(broken)


def _plan_folder(path: Path) -> None:
    from hapdata.manifest import claim_folder

    claim_folder(path, "plan")
