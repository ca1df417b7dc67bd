"""``hapdata eval`` from the command line: exit codes, output, one-line errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from hapdata.cli.main import main


def test_eval_writes_the_report_and_prints_where(planned: tuple[list[Path], list[Path]],
                                                 tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    _, dirs = planned
    out = tmp_path / "report"
    code = main(["eval", *map(str, dirs), "-o", str(out), "--baseline", "rrtstar-social",
                 "--workers", "1", "--no-progress"])
    assert code == 0
    stdout = capsys.readouterr().out
    assert "evaluated 6 results of 2 approaches in 1 test set(s)" in stdout
    assert f"report: {out / 'summary.md'}" in stdout
    assert (out / "paired.csv").is_file()


def test_eval_exits_1_when_a_result_fails(planned: tuple[list[Path], list[Path]],
                                          tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    _, dirs = planned
    broken = tmp_path / "setA" / "broken"
    shutil.copytree(dirs[0], broken)
    (broken / "ep1.mcap").write_bytes(b"\x89MCAP0\r\n")
    code = main(["eval", str(dirs[1]), str(broken), "-o", str(tmp_path / "r"), "--workers",
                 "1", "--no-progress"])
    assert code == 1
    err = capsys.readouterr().err
    assert f"not evaluated: {broken / 'ep1.mcap'}: " in err


def test_eval_usage_errors_are_one_line(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", str(tmp_path / "nothing"), "-o", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("hapdata eval: error: ")
    assert "nothing" in err
    assert len(err.splitlines()) == 1
    assert main(["eval", str(tmp_path), "-o", str(tmp_path / "r"), "--spacing", "0"]) == 2
    assert "--spacing" in capsys.readouterr().err
