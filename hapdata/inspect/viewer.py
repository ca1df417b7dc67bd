"""Where a recording goes: an ``.rrd`` file, a spawned native viewer, a served web viewer.

:func:`open_stream` makes the recording stream with every sink asked for at once (a file
and a viewer can be fed by the same logging); :func:`serve_forever` keeps a served web
viewer up until Ctrl-C. Rerun 0.41's web viewer is two servers: a gRPC server that buffers
the recording (up to ``server_memory_limit``, after which the oldest data is dropped) and an
HTTP server for the viewer's page; the page is told where the data is by its ``?url=``
parameter.

Both listen on :attr:`ViewerOptions.bind`, the loopback interface unless told otherwise:
whoever reaches the gRPC port reads the whole recording, i.e. the dataset. The SDK's own
``serve_web_viewer`` always listens on every interface (0.41 has no address for it), so the
two servers are the ``rerun`` executable's (``rerun --serve-web --bind ADDRESS``), a child
of this process that it stops when it ends, and the recording is streamed to it
(``GrpcSink``) like to a spawned viewer.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import rerun as rr

from hapdata import shutdown
from hapdata.errors import ConfigError, FileError, HapdataError
from hapdata.inspect.entities import APPLICATION_ID

DEFAULT_GRPC_PORT = 9876
DEFAULT_WEB_PORT = 9090
DEFAULT_SERVER_MEMORY = "2GiB"
DEFAULT_BIND = "127.0.0.1"
"""The served web viewer's address: this machine only."""
LOOPBACK = ("127.0.0.1", "localhost", "::1")
SERVER_START_S = 60.0
"""How long the ``rerun`` web server may take to listen."""


def port_problem(port: object) -> str | None:
    """Why ``port`` is not a port the viewer can serve on, or None. 0 ("any free port") is
    refused: the URL printed must name the port, and the ``rerun`` server picks its own."""
    if not isinstance(port, int) or isinstance(port, bool) or not 1 <= port <= 65535:
        return f"expected a port number from 1 to 65535, got {port!r}"
    return None


@dataclass(frozen=True)
class ViewerOptions:
    """The sinks of a recording (at least one)."""

    save: Path | None = None
    """Write the recording to this ``.rrd`` file."""
    spawn: bool = False
    """Start the native viewer (``rerun``) and stream to it."""
    web: bool = False
    """Serve the web viewer (gRPC + HTTP) from this process."""
    grpc_port: int = DEFAULT_GRPC_PORT
    """Port of the spawned viewer, or of the served gRPC server."""
    web_port: int = DEFAULT_WEB_PORT
    """HTTP port of the served web viewer."""
    server_memory_limit: str = DEFAULT_SERVER_MEMORY
    """How much recording the gRPC server keeps for viewers that connect late."""
    bind: str = DEFAULT_BIND
    """Address the served web viewer and recording listen on: the loopback interface by
    default; ``0.0.0.0`` (or a machine's address) serves them to the network."""

    def __post_init__(self) -> None:
        for name, port in (("grpc_port", self.grpc_port), ("web_port", self.web_port)):
            problem = port_problem(port)
            if problem is not None:
                raise ConfigError(f"{name}: {problem}")

    @property
    def exposed(self) -> bool:
        """Whether the served recording is reachable from other machines."""
        return self.web and self.bind not in LOOPBACK


@dataclass
class Viewer:
    """An open recording stream and, when serving, the web viewer's address."""

    stream: rr.RecordingStream
    url: str = ""
    """The web viewer's URL (with ``--web``), else ''."""
    server: subprocess.Popen[bytes] | None = field(default=None, repr=False)
    """The ``rerun --serve-web`` child serving the web viewer (with ``--web``)."""

    def flush(self) -> None:
        """Wait until everything logged so far has reached the sinks."""
        try:
            self.stream.flush()
        except RuntimeError as exc:  # a viewer that never came up, a server that went away
            raise HapdataError(f"the recording did not reach its sinks: {exc}") from exc

    def close(self) -> None:
        """Flush everything to the sinks, end the stream and stop the web server."""
        try:
            self.flush()
        finally:
            self.stream.disconnect()
            self.stop_server()

    def stop_server(self) -> None:
        """Stop the web server child, if any (SIGTERM, then SIGKILL after 10 s)."""
        if self.server is None or self.server.poll() is not None:
            return
        self.server.terminate()
        try:
            self.server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.server.kill()
            self.server.wait()


def _family(bind: str) -> socket.AddressFamily:
    return socket.AF_INET6 if ":" in bind else socket.AF_INET


def _check_port(bind: str, port: int, what: str) -> None:
    """Refuse an address or a port something else listens on (the server would fail late,
    in its own log). The probe binds as the server does, with ``SO_REUSEADDR``: a port whose
    last server has just ended (its socket in TIME_WAIT for a minute) is free to serve on
    again; one with a listening socket is not."""
    try:
        probe = socket.socket(_family(bind), socket.SOCK_STREAM)
    except OSError as exc:  # no IPv6 on this machine
        raise HapdataError(f"cannot serve the {what} on {bind}: {exc.strerror or exc}"
                           ) from exc
    with probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((bind, port))
        except (OSError, OverflowError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
            raise HapdataError(f"cannot serve the {what} on {bind} port {port}: "
                               f"{reason}; pick another port or --bind") from exc


def connect_host(bind: str) -> str:
    """The address this machine reaches a server listening on ``bind`` at."""
    if bind in ("0.0.0.0", "localhost"):
        return "127.0.0.1"
    if bind == "::":
        return "::1"
    return bind


def _url_host(host: str) -> str:
    """``host`` in a URL: ``localhost`` for 127.0.0.1 (what a browser shows), an IPv6
    address in brackets (``[::1]``: the SDK resolves ``localhost`` to 127.0.0.1 only, and a
    server on ::1 alone is then never reached)."""
    return "localhost" if host == "127.0.0.1" else (f"[{host}]" if ":" in host else host)


def web_url(bind: str, grpc_port: int, web_port: int) -> str:
    """The address to open in a browser: the viewer's page told where the data is."""
    host = _url_host(connect_host(bind))
    data = f"rerun+http://{host}:{grpc_port}/proxy"
    return f"http://{host}:{web_port}/?url={urllib.parse.quote(data, safe='')}"


def rerun_executable() -> str:
    """The ``rerun`` binary of this Python's rerun-sdk (``rerun_cli``'s, as its ``rerun``
    script finds it, but run directly: the script runs it as a child and, stopped, leaves
    it serving), else ``rerun`` on the path."""
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        return override
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        folder = Path(spec.origin).parent
        suffix = ".exe" if sys.platform.startswith("win") else ""
        for candidate in (folder / "Rerun.app" / "Contents" / "MacOS" / "Rerun",
                          folder / f"rerun{suffix}"):
            if candidate.is_file():
                return str(candidate)
    found = shutil.which("rerun", path=str(Path(sys.executable).parent)) or \
        shutil.which("rerun")
    if found is None:
        raise HapdataError("--web: the rerun executable (of rerun-sdk) is not installed")
    return found


def _wait_listening(host: str, port: int, server: subprocess.Popen[bytes],
                    timeout_s: float, log: IO[bytes] | None = None) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if server.poll() is not None:
            raise HapdataError(f"the Rerun web server exited with status {server.returncode}"
                               f"{_last_words(log)}")
        with socket.socket(_family(host), socket.SOCK_STREAM) as probe:
            probe.settimeout(1.0)
            if probe.connect_ex((host, port)) == 0:
                return
        time.sleep(0.1)
    raise HapdataError(f"the Rerun web server did not listen on {host} port {port} within "
                       f"{timeout_s:.0f} s")


_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_LOG_LINE = re.compile(r"\b(?:WARN|ERROR)\s+\S+:\s*(.+)$")


def _last_words(log: IO[bytes] | None) -> str:
    """``": REASON"``, the last warning or error the server logged (``"Address already in
    use (os error 98)"``), or '' when it logged none."""
    if log is None:
        return ""
    log.seek(0)
    lines = _ANSI.sub("", log.read().decode("utf-8", "replace")).splitlines()
    reasons = [m.group(1).strip() for m in map(_LOG_LINE.search, lines) if m]
    return f": {reasons[-1]}" if reasons else ""


def _die_with_parent() -> Callable[[], None] | None:
    """On Linux, a pre-exec hook making the child get SIGTERM when this process dies (a
    SIGKILL included), so a server never outlives its ``hapdata inspect``; the libc
    function is resolved here, in the parent, so the child only calls it."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    pr_set_pdeathsig = 1

    def hook() -> None:
        prctl(pr_set_pdeathsig, int(signal.SIGTERM), 0, 0, 0)

    return hook


def server_env() -> dict[str, str]:
    """The web server's environment: this process's, with the server's warnings on (the
    quiet CLI sets ``RUST_LOG=off`` for its own Rerun SDK; the server's log is read only to
    explain an early exit)."""
    return {**os.environ, "RUST_LOG": "warn"}


def start_web_server(options: ViewerOptions) -> subprocess.Popen[bytes]:
    """``rerun --serve-web`` on ``options.bind``, listening (its output kept only to explain
    an early exit); it stops when this process does."""
    _check_port(options.bind, options.grpc_port, "recording (gRPC)")
    _check_port(options.bind, options.web_port, "web viewer")
    # The server's log goes to an unlinked file, read only if it exits while starting: its
    # reason (a port taken since the check above) then goes into the error. The server keeps
    # writing to it once started; this process's handle is closed.
    with tempfile.TemporaryFile() as log:
        try:
            server = subprocess.Popen(
                [rerun_executable(), "--serve-web", "--bind", options.bind,
                 "--port", str(options.grpc_port), "--web-viewer-port", str(options.web_port),
                 "--server-memory-limit", options.server_memory_limit],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=log,
                env=server_env(),
                # Its own session: a terminal's Ctrl-C (sent to the whole foreground group)
                # is hapdata's to act on, which ends the recording stream before the
                # server; a server that went first would make the SDK print Rust ERROR
                # lines.
                start_new_session=True,
                preexec_fn=_die_with_parent())  # noqa: PLW1509 (a resolved libc call only)
        except OSError as exc:
            raise HapdataError(f"cannot start the Rerun web server: {exc}") from exc
        try:
            host = connect_host(options.bind)
            _wait_listening(host, options.grpc_port, server, SERVER_START_S, log)
            _wait_listening(host, options.web_port, server, SERVER_START_S, log)
        except BaseException:
            server.kill()
            server.wait()
            raise
    return server


def open_stream(options: ViewerOptions, *, recording_name: str = "") -> Viewer:
    """A fresh recording stream (application ``hapdata``) with the sinks of ``options``.

    Raises :class:`~hapdata.errors.FileError` when the ``.rrd`` cannot be created and
    :class:`~hapdata.errors.HapdataError` when a port is taken or no viewer can start.
    """
    if not (options.save or options.spawn or options.web):
        raise HapdataError("no sink: pass --save, --spawn or --web")
    stream = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    sinks: list[rr.FileSink | rr.GrpcSink] = []
    if options.save is not None:
        try:
            sinks.append(rr.FileSink(options.save))
        except RuntimeError as exc:
            raise FileError(options.save, f"cannot write the recording: {exc}") from exc
    if options.spawn:
        if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                     or os.environ.get("WAYLAND_DISPLAY")):
            raise HapdataError("--spawn: no display for the native viewer (DISPLAY and "
                               "WAYLAND_DISPLAY are unset); use --save OUT.rrd or --web")
        try:
            rr.spawn(port=options.grpc_port, connect=False, recording=stream)
        except (RuntimeError, OSError) as exc:
            raise HapdataError(f"cannot start the Rerun viewer: {exc}") from exc
        sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{options.grpc_port}/proxy"))
    server = start_web_server(options) if options.web else None
    viewer = Viewer(stream, "", server)
    try:
        if options.web:
            host = _url_host(connect_host(options.bind))
            sinks.append(rr.GrpcSink(f"rerun+http://{host}:{options.grpc_port}/proxy"))
            viewer.url = web_url(options.bind, options.grpc_port, options.web_port)
        stream.set_sinks(*sinks)
        if recording_name:
            stream.send_recording_name(recording_name)
    except BaseException:
        viewer.stop_server()
        raise
    return viewer


class ServerGoneError(HapdataError):
    """The web server child ended while serving (killed, or crashed)."""


def serve_forever(announce: str = "", server: subprocess.Popen[bytes] | None = None) -> None:
    """Print ``announce`` and serve until Ctrl-C or SIGTERM (the normal end of a served
    viewer), or until ``server`` (the ``rerun --serve-web`` child) ends by itself, which is
    a :class:`ServerGoneError`: nothing is served any more.

    The signals are :mod:`hapdata.shutdown`'s stop requests, taken here as the end of the
    command. Ctrl-C (SIGINT) stops it whatever this process inherited: a shell starts a
    background job (``hapdata inspect --web ... &`` in a script) with SIGINT ignored, and
    ``kill -INT`` would otherwise leave the server up for good."""
    with shutdown.handling_signals(sigint_even_if_ignored=True):
        if announce:
            print(announce, flush=True)
        while shutdown.requested() is None:
            if server is not None and server.poll() is not None:
                raise ServerGoneError(
                    f"the Rerun web server (pid {server.pid}) ended while serving (exit "
                    f"status {server.returncode}): nothing is served any more")
            time.sleep(shutdown.POLL_S)
        shutdown.take_request()
