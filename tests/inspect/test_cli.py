"""``hapdata inspect``: saving, failures, and the served web viewer."""

from __future__ import annotations

import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from hapdata.cli.main import main
from tests.inspect.factories import write_pair
from tests.inspect.recording import Recording, verify
from tests.inspect.screenshots import announced_url


def test_save(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_pair(tmp_path, "ep-a")
    write_pair(tmp_path, "ep-b")
    out = tmp_path / "all.rrd"
    assert main(["inspect", str(tmp_path / "episodes"), str(tmp_path / "results"),
                 "--save", str(out)]) == 0
    captured = capsys.readouterr()
    assert "2 episodes (10 frames), 2 results, 0 runs" in captured.out
    assert f"saved {out}" in captured.out
    assert str(tmp_path / "episodes" / "ep-a.mcap") in captured.err  # per-file lines
    verify(out)
    rec = Recording(out)
    rows = rec.rows("/world/plans/rrtstar_prediction_bias70/tree", "LineStrips3D:strips")
    assert [r["episode"] for r in rows] == [0, 1]


def test_bad_files_are_reported_and_the_rest_saved(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    write_pair(tmp_path, "ep-a")
    bad = tmp_path / "episodes" / "bad.mcap"
    bad.write_bytes(b"")
    out = tmp_path / "out.rrd"
    assert main(["inspect", str(tmp_path / "episodes"), "--save", str(out), "-q"]) == 1
    captured = capsys.readouterr()
    assert f"hapdata inspect: error: {bad}: empty file, not an MCAP file" in captured.err
    assert "1 episodes (5 frames), 0 results, 0 runs; 1 failed" in captured.out
    verify(out)
    assert "/world/scene/people" in Recording(out).entities


def test_nothing_to_inspect(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(tmp_path / "nope.mcap"), "--save",
                 str(tmp_path / "o.rrd")]) == 1
    err = capsys.readouterr().err
    assert f"{tmp_path / 'nope.mcap'}: no such file or folder" in err
    assert "nothing to inspect" in err
    assert not (tmp_path / "o.rrd").exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _hapdata() -> list[str]:
    found = shutil.which("hapdata", path=str(Path(sys.executable).parent))
    if found:
        return [found]
    return [sys.executable, "-c", "from hapdata.cli.main import entrypoint; entrypoint()"]


def _ctrl_c(proc: subprocess.Popen[str]) -> int | None:
    """SIGINT, then the exit code within 30 s; None (the process killed) when it hangs."""
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return None


def test_web_serves_until_interrupted(tmp_path: Path) -> None:
    _, res = write_pair(tmp_path, "ep-a")
    grpc, web = _free_port(), _free_port()
    proc = subprocess.Popen([*_hapdata(), "inspect", str(res), "--web", "-q",
                             "--grpc-port", str(grpc), "--web-port", str(web)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = ""
        deadline = time.monotonic() + 60
        assert proc.stdout is not None
        while time.monotonic() < deadline and not url:
            line = proc.stdout.readline()
            if not line:
                break
            if line.startswith("web viewer: "):
                url = line.split()[2]
        assert url == (f"http://localhost:{web}/?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A{grpc}"
                       "%2Fproxy"), url
        with urllib.request.urlopen(f"http://localhost:{web}/", timeout=10) as page:
            assert page.status == 200
            assert b"<html" in page.read().lower()
        assert proc.poll() is None  # still serving
    finally:
        code = _ctrl_c(proc)
    assert code == 0


def test_spawn_without_a_display(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    if not sys.platform.startswith("linux"):
        pytest.skip("the display check is for Linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    ep, _ = write_pair(tmp_path)
    assert main(["inspect", str(ep)]) == 1  # --spawn is the default
    assert "--spawn: no display for the native viewer" in capsys.readouterr().err


def _listening(port: int) -> set[str]:
    """The local addresses (hex, as /proc/net/tcp* writes them) listening on ``port``."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        path = Path(table)
        if not path.is_file():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            address, hex_port = fields[1].rsplit(":", 1)
            if fields[3] == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                found.add(address)
    return found


LOOPBACK_HEX = "0100007F"  # 127.0.0.1 in /proc/net/tcp's byte order
ANY_HEX = "00000000"


# (a shell's `trap '' INT` before `exec` starts the command with SIGINT ignored, as a shell
# starts a background job)
IGNORING_SIGINT = ("sh", "-c", "trap '' INT; exec \"$@\"", "sh")


def _serve(res: Path, *extra: str, ignoring_sigint: bool = False,
           ) -> tuple[subprocess.Popen[str], int, int, list[str]]:
    grpc, web = _free_port(), _free_port()
    prefix = IGNORING_SIGINT if ignoring_sigint else ()
    proc = subprocess.Popen([*prefix, *_hapdata(), "inspect", str(res), "--web", "-q",
                             "--grpc-port", str(grpc), "--web-port", str(web), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    _, lines = announced_url(proc, timeout_s=60)
    return proc, grpc, web, lines


@pytest.mark.parametrize(("extra", "address", "warned"), [
    ((), LOOPBACK_HEX, False),
    (("--bind", "0.0.0.0"), ANY_HEX, True),
])
def test_web_binds_the_loopback_unless_told(tmp_path: Path, extra: tuple[str, ...],
                                            address: str, warned: bool) -> None:
    """Both servers listen on 127.0.0.1 by default; ``--bind 0.0.0.0`` serves every
    interface, and says so."""
    if not Path("/proc/net/tcp").is_file():
        pytest.skip("reads the listening sockets from /proc/net/tcp (Linux)")
    _, res = write_pair(tmp_path, "ep-a")
    proc, grpc, web, lines = _serve(res, *extra)
    try:
        assert any(line.startswith("web viewer: ") for line in lines), "".join(lines)
        assert _listening(grpc) == {address}
        assert _listening(web) == {address}
        assert any("warning: serving on 0.0.0.0" in line for line in lines) == warned
    finally:
        code = _ctrl_c(proc)
    assert code == 0
    # The web server stopped with the command.
    assert not _listening(grpc)
    assert not _listening(web)


def test_web_stops_on_sigint_though_started_ignoring_it(tmp_path: Path) -> None:
    """A shell starts a background job with SIGINT ignored (and Python then installs no
    handler): ``kill -INT`` must still stop the command and its servers."""
    _, res = write_pair(tmp_path, "ep-a")
    proc, grpc, web, lines = _serve(res, ignoring_sigint=True)
    try:
        assert any(line.startswith("web viewer: ") for line in lines), "".join(lines)
    finally:
        code = _ctrl_c(proc)
    assert code == 0
    assert not _listening(grpc)
    assert not _listening(web)


def test_bind_needs_web(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ep, _ = write_pair(tmp_path)
    assert main(["inspect", str(ep), "--save", str(tmp_path / "o.rrd"),
                 "--bind", "0.0.0.0"]) == 2  # a usage error
    assert "--bind is for --web" in capsys.readouterr().err
