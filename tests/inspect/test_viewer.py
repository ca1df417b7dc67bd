"""``hapdata.inspect.viewer``: why a Rerun web server that exits while starting did."""

from __future__ import annotations

import socket
import subprocess
import tempfile

import pytest

from hapdata.errors import HapdataError
from hapdata.inspect import viewer


def test_a_server_that_exits_at_start_says_why(monkeypatch: pytest.MonkeyPatch) -> None:
    # A port taken between hapdata's check and the server's own bind (another process's
    # connection can take a free port at any time): the real server, a real taken port.
    # The quiet CLI turns Rerun's log off for its process; the server's stays on.
    monkeypatch.setenv("RUST_LOG", "off")
    with socket.socket() as held, socket.socket() as idle, \
            tempfile.TemporaryFile() as log:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        idle.bind(("127.0.0.1", 0))  # bound, never listening: a connection is refused
        server = subprocess.Popen(
            [viewer.rerun_executable(), "--serve-web", "--bind", "127.0.0.1",
             "--port", str(port), "--web-viewer-port", "0"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log,
            env=viewer.server_env())
        try:
            with pytest.raises(HapdataError) as raised:
                viewer._wait_listening("127.0.0.1", idle.getsockname()[1], server, 60.0,
                                       log)
        finally:
            server.kill()
            server.wait()
    message = str(raised.value)
    assert message.startswith("the Rerun web server exited with status 1: ")
    assert "Address already in use" in message
    assert "\x1b" not in message  # one plain line
    assert "\n" not in message


def test_no_log_or_a_quiet_log_adds_nothing() -> None:
    assert viewer._last_words(None) == ""
    with tempfile.TemporaryFile() as log:
        log.write(b"\x1b[2m2026-12-24T03:49:02Z\x1b[0m \x1b[32m INFO\x1b[0m telemetry: on\n")
        assert viewer._last_words(log) == ""
