"""``hapdata info MODEL``: what a run, an ensemble, shipped weights or a published file is."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from hapdata.cli.main import main
from hapdata.model.config import ModelConfig
from hapdata.model.describe import describe_model, parameter_count


def test_the_paper_network_has_its_parameters() -> None:
    assert parameter_count(ModelConfig()) == 108_161  # DESIGN.md: MSFCN8, one input channel
    assert parameter_count(ModelConfig(in_channels=4)) > 108_161


def test_a_run_says_what_it_is_trained_on_and_its_scores(trained_run: Path) -> None:
    info = describe_model(str(trained_run))
    assert (info["kind"], info["source"], info["encoding"]) == ("path-prediction", "run",
                                                                "five")
    assert info["network"]["parameters"] == 108_161
    assert info["trained_on"]["split"] == "tiny"
    assert info["epoch"] >= 1
    assert "val_loss" in info["validation"]
    assert "tiny-test" in info["evaluations"]


def test_info_describes_models_and_files_in_one_call(
        trained_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ensemble", str(trained_run), "pretrained:synthetic-paper", "-o",
                 str(tmp_path / "ens")]) == 0
    capsys.readouterr()
    assert main(["info", "--json", "pretrained:synthetic-paper-10k", str(tmp_path / "ens")]) == 0
    record = json.loads(capsys.readouterr().out)
    shipped, ensemble = record["files"]
    assert shipped["kind"] == "path-prediction"
    assert shipped["source"] == "pretrained"
    assert "BSD-3-Clause" in shipped["licence"]
    assert shipped["validation"]["val_mse"] == pytest.approx(0.00851, abs=1e-5)
    assert ensemble["source"] == "ensemble"
    assert [m["source"] for m in ensemble["members"]] == ["run", "pretrained"]
    assert main(["info", "pretrained:synthetic-paper"]) == 0
    text = capsys.readouterr().out
    assert "an FCN path prediction (shipped weights pretrained:synthetic-paper" in text
    assert "MSFCN8 (108,161 parameters)" in text
    assert "licence: BSD-3-Clause" in text


def test_info_on_a_folder_that_is_not_a_model_is_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "notes").mkdir()
    assert main(["info", str(tmp_path / "notes")]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "not a model" in err


def test_a_published_file_says_which_of_the_authors_it_is(tmp_path: Path) -> None:
    pytest.importorskip("h5py")
    from hapdata.model.network import build_model
    from tests.model.keras_h5 import write_keras_h5

    path = write_keras_h5(tmp_path / "m.h5", build_model(ModelConfig(pool_origin=-1)))
    info = describe_model(str(path))
    assert (info["source"], info["encoding"]) == ("published", "five")
    assert info["network"]["pool_origin"] == -1
    assert "not one of the authors' four files" in info["licence"]


@pytest.mark.parametrize("command", [["plan"], ["train"]])
def test_the_help_lists_the_shipped_models(command: list[str],
                                           capsys: pytest.CaptureFixture[str]) -> None:
    from hapdata.model.pretrained import pretrained_names

    with pytest.raises(SystemExit) as done:
        main([*command, "--help"])
    assert done.value.code == 0
    # argparse wraps the help at spaces and after hyphens ("pretrained:synthetic-\n paper-...")
    text = re.sub(r"-\s+", "-", " ".join(capsys.readouterr().out.split()))
    for name in pretrained_names():
        assert f"pretrained:{name}" in text, name
