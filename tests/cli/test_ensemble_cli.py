"""``hapdata ensemble``."""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.cli.main import main


def test_ensemble_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``hapdata ensemble``: writes the folder, reports it as JSON; a member that does not
    load is one line naming its file, and nothing is written."""
    import json

    from hapdata.model.loading import load_predictor

    assert main(["ensemble", "pretrained:synthetic-paper", "pretrained:synthetic-paper",
                 "-o", str(tmp_path / "ens"), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["ok"]
    assert record["ensemble"] == str(tmp_path / "ens" / "ensemble.json")
    assert len(load_predictor(tmp_path / "ens").members) == 2  # type: ignore[union-attr]
    assert main(["ensemble", str(tmp_path / "nope"), "pretrained:synthetic-paper",
                 "-o", str(tmp_path / "bad")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"hapdata ensemble: error: {tmp_path / 'nope'}: no such file or "
                             f"folder (an ensemble member: expected a model")
    assert not (tmp_path / "bad").exists()
