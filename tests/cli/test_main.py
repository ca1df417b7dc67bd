"""The `hapdata` command: every command of the toolkit is listed and runs its handler."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from hapdata.cli.main import build_parser, main

COMMANDS = ("ingest", "synth", "split", "index", "train", "ensemble", "irl", "plan", "eval",
            "inspect", "export", "reproduce", "demo", "info")


def test_help_lists_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    for name in COMMANDS:
        assert f"    {name}" in out, name
    assert "not built" not in out


def test_every_command_has_a_handler() -> None:
    parser = build_parser()
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert len(subs) == 1
    choices: dict[str, argparse.ArgumentParser] = subs[0].choices
    assert set(COMMANDS) <= set(choices)
    kinds = {"ingest": ["rosbag", "images"], "export": ["images", "onnx"], "irl": ["fit"],
             "reproduce": ["upo-real", "synthetic-paper"]}
    for name in COMMANDS:
        for kind in kinds.get(name, [""]):
            sub = choices[name]
            if kind:
                nested = [a for a in sub._actions if isinstance(a, argparse._SubParsersAction)]
                sub = nested[0].choices[kind]
            assert callable(sub.get_default("handler")), (name, kind)


def test_a_hapdata_error_is_one_line_and_exit_1(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"")
    assert main(["info", str(bad)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert str(bad) in err[0]


def test_usage_error_exits_2() -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["plan"])
    assert exit_info.value.code == 2


def test_version_is_written_once(capsys: pytest.CaptureFixture[str]) -> None:
    """``hapdata.__version__`` is the one source: the installed metadata (pyproject's dynamic
    version) and ``hapdata --version`` say the same."""
    import importlib.metadata

    import hapdata

    assert importlib.metadata.version("hapdata") == hapdata.__version__
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out == f"hapdata {hapdata.__version__}\n"
    pyproject = (Path(__file__).resolve().parents[2] / "pyproject.toml").read_text()
    assert 'dynamic = ["version"]' in pyproject
    assert '\nversion = "' not in pyproject


def test_reproduce_options_pick_the_datasets_defaults() -> None:
    """upo-real trains from the shipped pretraining with early stopping unless told
    otherwise; ``--init-from none --patience 0`` is the paper's training."""
    from hapdata.cli.reproduce import run_options
    from hapdata.pipeline import REAL_PLANNER, REAL_TRAINING

    defaults = {**REAL_PLANNER, **REAL_TRAINING}
    parser = build_parser()
    args = parser.parse_args(["reproduce", "upo-real", "--bags", "b", "-o", "o"])
    run = run_options(args, defaults)
    assert (run.init_from, run.patience, run.prediction_scale, run.medirl_init_from) == (
        "pretrained:synthetic-paper-10k-ladder", 8, "max", "pretrained:synthetic-paper-10k")
    args = parser.parse_args(["reproduce", "upo-real", "--bags", "b", "-o", "o",
                              "--init-from", "none", "--patience", "0",
                              "--medirl-init-from", "none"])
    run = run_options(args, defaults)
    assert (run.init_from, run.patience, run.medirl_init_from) == ("", 0, "")
    assert "init_from" not in run.train_params()  # the paper's steps keep their digests
    args = parser.parse_args(["reproduce", "synthetic-paper", "-o", "o"])
    assert (run_options(args).init_from, run_options(args).patience) == ("", 0)
