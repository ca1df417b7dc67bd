"""Resumable steps: each finished step leaves a done-marker, and a re-run skips it.

A step has a name and **parameters** (plain JSON: the options it ran with, and the digests
of the steps it builds on). When it finishes, :meth:`Steps.run` writes
``STEPS_DIR/<name>.json`` with the parameters, what the step returned (its **outputs**,
plain JSON too), the time it took and a **digest** of parameters and outputs. On the next
run a step whose marker holds the same parameters, and whose output files are still there,
is skipped and its recorded outputs are returned; a step whose parameters changed (other
options, or a step before it that ran again and so has a new digest) runs again. A step
interrupted half-way leaves no marker and runs again; the work under it is written so that
this is safe (atomic files, training's exact resume). A step whose outputs say
``"incomplete": true`` (some items of its batch failed) gets no marker either, so the next
run tries it again. Markers are written atomically.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hapdata import __version__
from hapdata.files import make_folder, write_json

MARKER_FORMAT = "hapdata.step"
Json = dict[str, Any]


def digest(value: Any) -> str:
    """SHA-256 (hex, 16 characters) of a JSON value, keys sorted."""
    text = json.dumps(value, sort_keys=True, default=str, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class StepRecord:
    """A finished (or skipped) step."""

    name: str
    params: Json
    outputs: Json
    seconds: float
    """Time the step took when it ran (for a skipped step: when it ran before)."""
    skipped: bool
    """True when a marker said it was done already."""
    digest: str
    """Digest of parameters and outputs: what later steps put in their parameters."""


@dataclass
class Steps:
    """The done-markers of one pipeline, in ``folder``; ``say`` reports each step."""

    folder: Path
    say: Callable[[str], None] = print
    records: list[StepRecord] = field(default_factory=list)
    """Every step run or skipped so far, in order."""

    def marker(self, name: str) -> Path:
        return self.folder / f"{name}.json"

    def _read(self, name: str) -> Json | None:
        path = self.marker(name)
        if not path.is_file():
            return None
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            return None  # a damaged marker: the step runs again and rewrites it
        return data if isinstance(data, dict) and data.get("format") == MARKER_FORMAT else None

    def run(self, name: str, params: Json, fn: Callable[[], Json | None], *,
            expect: Sequence[Path] = ()) -> StepRecord:
        """Run ``fn`` unless the marker of ``name`` holds ``params`` and every path of
        ``expect`` (the step's outputs) exists; return its record."""
        params = json.loads(json.dumps(params, default=str))  # as the marker will hold it
        done = self._read(name)
        if done is not None and done.get("params") == params and all(
                p.exists() for p in expect):
            record = StepRecord(name, params, dict(done.get("outputs") or {}),
                                float(done.get("seconds", 0.0)), True, str(done["digest"]))
            self.say(f"[done] {name} (finished before, {record.seconds:.0f} s; "
                     f"{self.marker(name)})")
            self.records.append(record)
            return record
        self.say(f"[run ] {name}")
        t0 = time.perf_counter()
        outputs = json.loads(json.dumps(fn() or {}, default=str))
        seconds = time.perf_counter() - t0
        record = StepRecord(name, params, outputs, seconds, False,
                            digest({"params": params, "outputs": outputs}))
        self.records.append(record)
        if outputs.get("incomplete"):
            self.say(f"[part] {name} ({seconds:.1f} s): some items failed; no done-marker, "
                     f"so the next run does it again")
            return record
        make_folder(self.folder, what="the steps folder")
        write_json(self.marker(name), {"format": MARKER_FORMAT, "version": 1, "name": name,
                                       "params": params, "outputs": outputs,
                                       "seconds": seconds, "digest": record.digest,
                                       "hapdata_version": __version__})
        self.say(f"[ok  ] {name} ({seconds:.1f} s)")
        return record
