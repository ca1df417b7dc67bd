"""Export of episodes as the authors' published image pairs: ``input/`` and ``labels/`` PNGs.

Each episode becomes ``OUT/input/NAME.png`` (its input grid, in the authors' grey levels as
stored) and ``OUT/labels/NAME.png`` (its label grid: path 255, else 0), where ``NAME`` is the
episode's source (``sc1-2017-08-16_12:32:01.bag`` gives ``sc1-2017-08-16_12:32:01.bag.png``,
the published naming with PNG, which is lossless, for JPEG). Files are written atomically,
into a folder that declares itself an image export (``OUT/hapdata.json``,
:func:`hapdata.manifest.claim_folder`): a re-run writes into it again, a folder of other
files is refused.
"""

from __future__ import annotations

import functools
import io
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from PIL import Image

from hapdata.command_report import Failure
from hapdata.executor import ExecutorKind, run_batch
from hapdata.files import find_mcap_files, make_folder, write_atomic
from hapdata.manifest import claim_folder
from hapdata.mcapio import read_episode
from hapdata.naming import WINDOWS_FORBIDDEN
from hapdata.progress import ProgressMode

INPUT_DIR = "input"
LABELS_DIR = "labels"


@dataclass(frozen=True)
class ExportReport:
    """What :func:`export_images` wrote (a :class:`hapdata.command_report.Report`)."""

    out_dir: Path
    written: tuple[tuple[str, str, str], ...]
    """``(episode file, input png, label png)`` per exported episode, in input order."""
    failures: tuple[Failure, ...] = ()
    """Each episode file that could not be exported (or whose images another's overwrote)."""
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        """True when every episode was exported under its own name."""
        return not self.failures

    def summary_lines(self) -> list[str]:
        return [f"{len(self.written)} episodes exported to {self.out_dir}, "
                f"{len(self.failures)} failed"]


def image_name(source: str) -> str:
    """``<source>.png``, with '/' (and on Windows the forbidden characters) as '_'."""
    bad = "/" + (WINDOWS_FORBIDDEN if os.name == "nt" else "")
    return "".join("_" if c in bad else c for c in source) + ".png"


def _write_png(grid: npt.NDArray[np.uint8], path: Path) -> None:
    png = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(grid), mode="L").save(png, format="PNG")
    write_atomic(path, png.getvalue())


def export_episode(path: Path, out_dir: Path) -> tuple[str, str, str]:
    """Write the input and label PNGs of one episode file."""
    episode = read_episode(path, frames=False)
    name = image_name(episode.metadata.source or episode.episode_id)
    inp, lab = out_dir / INPUT_DIR / name, out_dir / LABELS_DIR / name
    _write_png(episode.input_grid, inp)
    _write_png(episode.label_grid, lab)
    return str(path), str(inp), str(lab)


def export_images(episodes: Iterable[str | Path], out_dir: str | Path, *,
                  workers: int | None = 1, executor: ExecutorKind = "local",
                  progress: ProgressMode = "auto") -> ExportReport:
    """Export episode files (and the episodes of the folders given, found by the rule of
    :func:`hapdata.files.find_mcap_files`) as image pairs."""
    out = Path(out_dir)
    files = find_mcap_files(episodes)
    claim_folder(out, "export-images", command="hapdata export images")
    for sub in (INPUT_DIR, LABELS_DIR):
        make_folder(out / sub)
    report = run_batch(functools.partial(export_episode, out_dir=out), files, workers=workers,
                       executor=executor, desc="export", progress=progress)
    names: dict[str, str] = {}
    failures = list(report.failures)
    for src, inp, _ in report.done:
        if inp in names:
            failures.append(Failure(src, f"{src}: wrote {inp} over the export of {names[inp]} "
                                         f"(same source name)"))
        names[inp] = src
    return ExportReport(out, tuple(report.done), tuple(failures), report.wall_s)
