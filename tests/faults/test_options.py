"""Options that were silently ignored or accepted, and errors that did not say where:

- ``train``: an option of the other objective (``--plans`` without ``--objective medirl``)
  or of selection by μ (``--select-scale`` without ``--select-by mu``) is a usage error.
- ``export``: ``--shard-mb 0`` was accepted; ``--shard-rows``, ``--data-mb``, ``--fps``
  errors did not name the option. Now argparse refuses each, naming it (exit 2).
- an empty dataset said "index column of type null"; now its index is named.
- ``inspect --save`` on a full disk said "File-writer thread shut down prematurely"; now
  "no space left on device", naming the file. A full disk is a small tmpfs where this test
  may mount one (root), and a file size limit (RLIMIT_FSIZE, "File too large") everywhere.
"""

from __future__ import annotations

import contextlib
import resource
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.exports.datasets import write_dataset
from tests.faults.corpus import ENTRYPOINT, hapdata
from tests.inspect.factories import write_pair


@pytest.mark.parametrize(("extra", "option", "belongs"), [
    (["--plans", "3"], "--plans", "--objective medirl; this run's objective is fcn"),
    (["--plan-iterations", "100"], "--plan-iterations", "--objective medirl"),
    (["--select-scale", "max"], "--select-scale",
     "--select-by mu; this run selects its best epoch by loss"),
    (["--select-iterations", "100"], "--select-iterations", "--select-by mu"),
    (["--objective", "medirl", "--select-alpha", "2"], "--select-alpha",
     "--select-by mu; the medirl objective validates by its own plans"),
])
def test_train_options_of_another_mode_are_refused(tmp_path: Path, extra: list[str],
                                                   option: str, belongs: str,
                                                   capsys: pytest.CaptureFixture[str]
                                                   ) -> None:
    from tests.train.episodes import make_dataset

    ds = make_dataset(tmp_path / "ds", 4, parts={"train": 3, "val": 1})
    ran = hapdata(capsys, "train", ds, "--split", "tiny", "-o", tmp_path / "run", *extra,
                  "--no-progress")
    line = ran.refused(option, f"an option of {belongs}", code=2)
    assert line.startswith(f"hapdata train: error: {option}: an option of")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("case", [
    ("hf", "--shard-mb", "0", "expected a number > 0, got 0"),
    ("hf", "--shard-mb", "-1", "expected a number > 0, got -1"),
    ("hf", "--shard-rows", "0", "expected an integer ≥ 1, got 0"),
    ("lerobot", "--data-mb", "0", "expected a number > 0, got 0"),
    ("lerobot", "--fps", "0", "expected an integer ≥ 1, got 0"),
    ("lerobot", "--fps", "ten", "expected an integer ≥ 1, got 'ten'"),
])
def test_export_option_values_are_checked_and_named(tmp_path: Path,
                                                    case: tuple[str, str, str, str],
                                                    capsys: pytest.CaptureFixture[str]
                                                    ) -> None:
    kind, option, value, reason = case
    with pytest.raises(SystemExit) as ended:  # argparse's own usage error
        hapdata(capsys, "export", kind, tmp_path, "-o", tmp_path / "out", option, value)
    assert ended.value.code == 2
    err = capsys.readouterr().err
    assert f"hapdata export {kind}: error: argument {option}: {reason}" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("kind", ["hf", "lerobot"])
def test_an_empty_dataset_names_its_folder(tmp_path: Path, kind: str,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    hapdata(capsys, "index", empty).ok()
    ran = hapdata(capsys, "export", kind, empty, "-o", tmp_path / "out", "--no-progress")
    line = ran.refused(empty / "index.parquet", "lists no episode")
    assert "type null" not in line
    assert not (tmp_path / "out").exists()


def test_the_export_library_names_its_parameters(tmp_path: Path) -> None:
    from hapdata.errors import ConfigError
    from hapdata.exports import export_hf, export_lerobot

    ds = write_dataset(tmp_path / "ds")
    with pytest.raises(ConfigError, match="shard_mb: expected a number > 0, got 0"):
        export_hf(ds, tmp_path / "out", shard_mb=0)
    with pytest.raises(ConfigError, match="fps: expected a number > 0, got 0"):
        export_lerobot(ds, tmp_path / "out", fps=0)
    assert not (tmp_path / "out").exists()


# --- inspect --save on a full disk ----------------------------------------------------------

@contextlib.contextmanager
def _small_tmpfs(folder: Path, size: str = "64k") -> Iterator[Path]:
    folder.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs",
                              str(folder)], capture_output=True, check=False)
    if mounted.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=False)


def _inspect_saving(sources: Path, out: Path, *, file_size_limit: int | None = None
                    ) -> subprocess.CompletedProcess[str]:
    def limit() -> None:
        if file_size_limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (file_size_limit, file_size_limit))

    return subprocess.run([sys.executable, "-c", ENTRYPOINT, "inspect", str(sources),
                           "--save", str(out), "-q"], capture_output=True, text=True,
                          timeout=180, check=False, preexec_fn=limit)


def _sources(tmp_path: Path) -> Path:
    for name in ("ep-a", "ep-b", "ep-c"):  # a recording of about 150 KB
        write_pair(tmp_path, name)
    return tmp_path / "results"


def test_inspect_save_on_a_full_disk_says_so(tmp_path: Path) -> None:
    sources = _sources(tmp_path)
    with _small_tmpfs(tmp_path / "full") as full:
        proc = _inspect_saving(sources, full / "all.rrd")
        left = sorted(p.name for p in full.iterdir())
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr == (f"hapdata inspect: error: {full / 'all.rrd'}: cannot write the "
                           f"recording: No space left on device\n")
    assert left == []  # nothing partial


def test_inspect_save_over_a_file_size_limit_says_so(tmp_path: Path) -> None:
    sources = _sources(tmp_path)
    out = tmp_path / "all.rrd"
    proc = _inspect_saving(sources, out, file_size_limit=16 * 1024)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr == (f"hapdata inspect: error: {out}: cannot write the recording: File "
                           f"too large\n")
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
