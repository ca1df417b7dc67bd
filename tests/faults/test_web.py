"""``hapdata inspect --web``, used carelessly: ports out of range, IPv6 loopback, a restart
at once after the previous server ended, the server killed under it, a terminal's Ctrl-C
to the whole process group. Each ends in one line, or serves.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from tests.faults.corpus import ENTRYPOINT, hapdata
from tests.inspect.factories import write_pair

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="serves and signals as on Linux")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def result(tmp_path: Path) -> Path:
    return write_pair(tmp_path, "ep-a")[1]


@pytest.mark.parametrize(("option", "value"), [
    ("--web-port", "70000"), ("--grpc-port", "-5"), ("--web-port", "0"), ("--grpc-port", "x"),
])
def test_a_port_out_of_range_is_a_usage_error(result: Path, option: str, value: str,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as ended:  # argparse's own usage error
        hapdata(capsys, "inspect", result, "--web", option, value)
    assert ended.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"hapdata inspect: error: argument {option}: expected a port number" in err


class Served:
    """``hapdata inspect RESULT --web`` in a child process (its own process group, as a
    shell's foreground job), until it prints its URL."""

    def __init__(self, result: Path, grpc: int, web: int, *extra: str) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-c", ENTRYPOINT, "inspect", str(result), "--web", "-q",
             "--grpc-port", str(grpc), "--web-port", str(web), *extra],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            start_new_session=True)
        self.lines: list[str] = []
        assert self.proc.stdout is not None
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line)
            if line.startswith("web viewer: "):
                self.url = line.split()[2]
                return
        self.url = ""

    def end(self, sig: int = signal.SIGINT, *, group: bool = False) -> tuple[int, str]:
        """Send ``sig`` (to the whole group with ``group``); exit code and the rest of the
        output. A command that does not end in 30 s is killed (and the test fails)."""
        if self.proc.poll() is None:
            if group:
                os.killpg(self.proc.pid, sig)
            else:
                self.proc.send_signal(sig)
        try:
            rest, _ = self.proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            rest, _ = self.proc.communicate()
            return -1, rest
        return self.proc.returncode, rest

    def server_pids(self) -> list[int]:
        kids = Path(f"/proc/{self.proc.pid}/task/{self.proc.pid}/children")
        return [int(p) for p in kids.read_text().split()] if kids.exists() else []


def _page(url: str) -> int:
    """The status of ``url``, read to its end (so that the server closes first: its port then
    holds a connection in TIME_WAIT for a minute)."""
    with urllib.request.urlopen(url, timeout=10) as page:
        page.read()
        return int(page.status)


def _has_ipv6_loopback() -> bool:
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_STREAM) as s:
            s.bind(("::1", 0))
    except OSError:
        return False
    return True


@pytest.mark.skipif(not _has_ipv6_loopback(), reason="no IPv6 loopback here")
def test_the_ipv6_loopback_serves(result: Path) -> None:
    """``--bind ::1`` failed after 7 s: the recording was sent to localhost, which the SDK
    tries on 127.0.0.1 only."""
    grpc, web = _free_port(), _free_port()
    served = Served(result, grpc, web, "--bind", "::1")
    try:
        assert served.url == (f"http://[::1]:{web}/?url=rerun%2Bhttp%3A%2F%2F%5B%3A%3A1%5D%3A"
                              f"{grpc}%2Fproxy"), served.lines
        assert _page(f"http://[::1]:{web}/") == 200
    finally:
        code, rest = served.end()
    assert code == 0, rest


def test_a_restart_at_once_on_the_same_ports_serves(result: Path) -> None:
    """The port check bound without SO_REUSEADDR: for a minute after a server that had a
    visitor ended (its socket in TIME_WAIT), "Address already in use"."""
    grpc, web = _free_port(), _free_port()
    first = Served(result, grpc, web)
    try:
        assert first.url, first.lines
        assert _page(f"http://localhost:{web}/") == 200  # a visitor: TIME_WAIT after the end
    finally:
        assert first.end()[0] == 0
    second = Served(result, grpc, web)
    try:
        assert second.url, second.lines
        assert _page(f"http://localhost:{web}/") == 200
    finally:
        assert second.end()[0] == 0


def test_a_killed_server_ends_the_command(result: Path) -> None:
    """hapdata kept running after its server was killed, serving nothing."""
    served = Served(result, _free_port(), _free_port())
    try:
        assert served.url, served.lines
        servers = served.server_pids()
        assert len(servers) == 1
        os.kill(servers[0], signal.SIGKILL)
        code = served.proc.wait(timeout=30)
    finally:
        code, rest = served.end()
    assert code == 1
    assert rest.strip().splitlines() == [
        f"hapdata inspect: error: the Rerun web server (pid {servers[0]}) ended while serving "
        f"(exit status -9): nothing is served any more"]


def test_ctrl_c_to_the_process_group_is_a_quiet_end(result: Path) -> None:
    """A terminal's Ctrl-C reaches the server too; it ended first and the SDK printed Rust
    ERROR lines with colour codes."""
    grpc, web = _free_port(), _free_port()
    served = Served(result, grpc, web)
    assert served.url, served.lines
    code, rest = served.end(signal.SIGINT, group=True)
    assert code == 0
    assert rest == ""
    for port in (grpc, web):  # both servers ended with the command
        with socket.socket() as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind(("127.0.0.1", port))
