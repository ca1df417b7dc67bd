"""The bad inputs of the fault corpus, each written in a few bytes or milliseconds, and the
checks every fault test makes.

A fault test runs a command as a user would (``hapdata.cli.main.main(argv)`` in this
process, or the real ``hapdata`` entry point in a child process where signals or pipes are
the point) on one of these inputs and asserts, with :class:`Ran`: the exit code; one error
line that names the file and the reason; no traceback; the other items done; nothing
partial or overwritten (:func:`snapshot`).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from mcap.writer import Writer as McapWriter

from hapdata.cli.main import main
from hapdata.mcapio import write_episode
from tests.episodes import make_episode
from tests.ingest.bags import write_upo_bag

ENTRYPOINT = "from hapdata.cli.main import entrypoint; entrypoint()"
"""What the ``hapdata`` script runs (argv after it are the command's)."""


@dataclass(frozen=True)
class Ran:
    """What a command did: exit code, stdout, stderr."""

    code: int
    out: str
    err: str

    def errors(self) -> list[str]:
        """The lines of stderr that report an error (``...: error: ...``) or a failed item
        (``failed: ...``)."""
        return [line for line in self.err.splitlines()
                if "error:" in line or line.lstrip().startswith("failed:")]

    def refused(self, path: str | Path, reason: str, *, code: int = 1) -> str:
        """Assert the command exited with ``code`` and one error line naming ``path`` and
        holding ``reason``, and no traceback; return that line."""
        assert self.code == code, (self.code, self.out, self.err)
        assert "Traceback" not in self.err, self.err
        lines = [line for line in self.errors() if f"{path}:" in line]
        assert len(lines) == 1, (str(path), self.err)
        assert reason in lines[0], (reason, lines[0])
        return lines[0]

    def ok(self) -> Ran:
        assert self.code == 0, (self.code, self.out, self.err)
        assert "Traceback" not in self.err, self.err
        return self


def hapdata(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> Ran:
    """Run ``hapdata ARGV`` in this process (an exception other than a usage error's
    SystemExit escaping ``main`` is a traceback: the test fails with it)."""
    capsys.readouterr()
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return Ran(code, captured.out, captured.err)


def hapdata_process(*argv: str | Path, timeout_s: float = 180.0,
                    cwd: Path | None = None) -> Ran:
    """Run ``hapdata ARGV`` in a child process, as a shell would."""
    proc = subprocess.run([sys.executable, "-c", ENTRYPOINT, *map(str, argv)],
                          capture_output=True, text=True, timeout=timeout_s, cwd=cwd,
                          stdin=subprocess.DEVNULL, check=False)
    return Ran(proc.returncode, proc.stdout, proc.stderr)


def snapshot(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (hidden ones too) to the SHA-256 of its bytes."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def leftovers(folder: Path) -> list[str]:
    """Temporary files of atomic writes under ``folder`` (none may be left)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*.tmp-*"))


# --- inputs ---------------------------------------------------------------------------------

def episode(path: Path, episode_id: str | None = None) -> Path:
    """A small, good episode file (the tests' episode factory)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_episode(make_episode(episode_id or path.stem, frames=2), path)


def bag(path: Path) -> Path:
    """A small, good ROS 1 bag in the authors' layout (ingests with the ``upo`` profile)."""
    return write_upo_bag(path)


def truncated(good: Path, path: Path, keep: float = 0.5) -> Path:
    """The first ``keep`` of ``good``'s bytes: an interrupted copy or write."""
    data = good.read_bytes()
    path.write_bytes(data[:int(len(data) * keep)])
    return path


def zero(path: Path) -> Path:
    """An empty file."""
    path.write_bytes(b"")
    return path


def random_bytes(path: Path, n: int = 4096, seed: int = 0) -> Path:
    """``n`` bytes of noise."""
    path.write_bytes(hashlib.shake_256(str(seed).encode()).digest(n))
    return path


def flipped(good: Path, path: Path, at: float = 0.5) -> Path:
    """``good`` with one byte inverted at ``at`` of its length (size kept)."""
    data = bytearray(good.read_bytes())
    data[int(len(data) * at)] ^= 0xFF
    path.write_bytes(bytes(data))
    return path


def fifo(path: Path) -> Path:
    """A named pipe: reading it blocks until something writes to it."""
    os.mkfifo(path)
    return path


def foreign_mcap(path: Path) -> Path:
    """A valid MCAP file written by another tool (no hapdata metadata record)."""
    with path.open("wb") as stream:
        writer = McapWriter(stream)
        writer.start(profile="", library="another-tool")
        schema = writer.register_schema("Note", "jsonschema", b"{}")
        channel = writer.register_channel("/notes", "json", schema)
        writer.add_message(channel, log_time=1, publish_time=1, data=b"{}")
        writer.finish()  # type: ignore[no-untyped-call]
    return path


def not_utf8(path: Path) -> Path:
    """A text file in Latin-1 with a non-ASCII letter: not UTF-8."""
    path.write_bytes("name = \"caf\u00e9\"\n".encode("latin-1"))
    return path
