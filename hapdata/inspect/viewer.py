"""Where a recording goes: an ``.rrd`` file, a spawned native viewer, a served web viewer.

:func:`open_stream` makes the recording stream with every sink asked for at once (a file
and a viewer can be fed by the same logging); :func:`serve_forever` keeps a served web
viewer up until Ctrl-C. Rerun 0.41's web viewer is two servers: a gRPC server that buffers
the recording (``GrpcServerSink``, up to ``server_memory_limit``, after which the oldest
data is dropped) and an HTTP server for the viewer's page (``serve_web_viewer``); the page
is told where the data is by its ``?url=`` parameter.
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import time
import urllib.parse
import uuid
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

import rerun as rr

from hapdata.errors import FileError, HapdataError
from hapdata.inspect.entities import APPLICATION_ID

DEFAULT_GRPC_PORT = 9876
DEFAULT_WEB_PORT = 9090
DEFAULT_SERVER_MEMORY = "2GiB"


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


@dataclass
class Viewer:
    """An open recording stream and, when serving, the web viewer's address."""

    stream: rr.RecordingStream
    url: str = ""
    """The web viewer's URL (with ``--web``), else ''."""

    def flush(self) -> None:
        """Wait until everything logged so far has reached the sinks."""
        try:
            self.stream.flush()
        except RuntimeError as exc:  # a viewer that never came up, a server that went away
            raise HapdataError(f"the recording did not reach its sinks: {exc}") from exc

    def close(self) -> None:
        """Flush everything to the sinks and end the stream."""
        try:
            self.flush()
        finally:
            self.stream.disconnect()


def _check_port(port: int, what: str) -> None:
    """Refuse a port something else listens on (the gRPC sink would only log an error)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        try:
            probe.bind(("0.0.0.0", port))  # the servers bind all interfaces
        except OSError as exc:
            raise HapdataError(f"cannot serve the {what} on port {port}: "
                               f"{exc.strerror or exc}; pick another port") from exc


def web_url(grpc_uri: str, web_port: int) -> str:
    """The address to open in a browser: the viewer's page told where the data is."""
    local = grpc_uri.replace("0.0.0.0", "localhost")
    return f"http://localhost:{web_port}/?url={urllib.parse.quote(local, safe='')}"


def open_stream(options: ViewerOptions, *, recording_name: str = "") -> Viewer:
    """A fresh recording stream (application ``hapdata``) with the sinks of ``options``.

    Raises :class:`~hapdata.errors.FileError` when the ``.rrd`` cannot be created and
    :class:`~hapdata.errors.HapdataError` when a port is taken or no viewer can start.
    """
    if not (options.save or options.spawn or options.web):
        raise HapdataError("no sink: pass --save, --spawn or --web")
    stream = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    sinks: list[rr.FileSink | rr.GrpcSink | rr.GrpcServerSink] = []
    url = ""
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
    if options.web:
        _check_port(options.grpc_port, "recording (gRPC)")
        _check_port(options.web_port, "web viewer")
        server = rr.GrpcServerSink(port=options.grpc_port,
                                   server_memory_limit=options.server_memory_limit)
        sinks.append(server)
        url = web_url(server.uri, options.web_port)
    stream.set_sinks(*sinks)
    if options.web:
        try:
            rr.serve_web_viewer(web_port=options.web_port, open_browser=False,
                                connect_to=url)
        except RuntimeError as exc:
            raise HapdataError(f"cannot serve the web viewer: {exc}") from exc
    if recording_name:
        stream.send_recording_name(recording_name)
    return Viewer(stream, url)


def _interrupt(_signum: int, _frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def serve_forever(announce: str = "", poll_s: float = 3600.0) -> None:
    """Print ``announce`` and block until Ctrl-C or SIGTERM (the servers live as long as this
    process). The line is printed inside the interruptible block: a Ctrl-C sent as soon as
    it is read stops the server cleanly instead of escaping as an interrupt."""
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        if announce:
            print(announce, flush=True)
        while True:
            time.sleep(poll_s)
    except KeyboardInterrupt:
        return
    finally:
        signal.signal(signal.SIGTERM, previous)
