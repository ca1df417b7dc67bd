"""How a command stops on SIGTERM or Ctrl-C (SIGINT): the one way, used by every command.

A signal only **records** a request to stop; nothing is raised from the signal handler. The
command acts on the request at its **check points** (:func:`check`), places where stopping
is clean: before each item of a batch and while it waits for its workers
(:mod:`hapdata.executor`), at every progress bar's update (every step of training), while
it waits for its training ranks, between an IRL run's updates, and when the command ends.
There :class:`Stopped` (a ``KeyboardInterrupt``) is raised in hapdata's own code, so every
``finally`` block and ``with`` unwinds as for Ctrl-C: the batch's workers are stopped, the
temporary files of the writes in flight are removed, and ``hapdata`` prints one line and
exits 143 (SIGTERM) or 130 (SIGINT). A request that comes after the command's last check
point is acted on when it ends: the outputs are complete, and it still exits 143 or 130.

**Why not raise from the handler**, as Python does for Ctrl-C: a signal handler runs between
any two bytecodes of the main thread, inside whatever code runs there. An exception raised
inside a weakref callback or a ``__del__`` is printed ("Exception ignored ...") and dropped,
so the command ran on to exit 0 (``WeakKeyDictionary`` callbacks run all the time inside
matplotlib's drawing: about one signal in eight that lands in a plot); one raised inside a
library's ``try`` block can come out as another error (``ValueError: Invalid affine
transformation matrix``, with a traceback).

**Stretches without a check point** (a long plan or a native call in this process, an
import, a blocked network flush) are covered by a watchdog thread. It learns of the signal
at once, even while the main thread is stuck in native code where no Python handler can run
(``signal.set_wakeup_fd``: the interpreter's C-level handler writes the signal's number to a
pipe the watchdog reads). If the command has not reached a check point
:data:`CHECK_POINT_S` after the signal, or when a second signal comes, the watchdog ends the
process itself: it runs the :func:`on_forced_exit` hooks (:mod:`hapdata.files` removes the
temporary files and staging folders of the writes in flight), prints the same one line and
exits 143 or 130 with ``os._exit``. Such an end is a SIGKILL with the cleanup done, and
hapdata is built to survive a SIGKILL (``docs/reliability.md``): every output is complete or
absent, pool workers and training ranks see their parent gone and stop themselves, a web
server child gets SIGTERM from the kernel. Once a check point has raised :class:`Stopped`
the command is unwinding (stopping a pool takes up to ~4 s, a local Ray longer): the
watchdog then waits :data:`UNWIND_S` before it ends the process.

A process without :func:`handling_signals` (hapdata used as a library) keeps Python's own
behaviour: Ctrl-C raises ``KeyboardInterrupt`` wherever the program is, and :func:`check`
never raises.

This module is the ground floor's ground floor: it imports nothing of hapdata.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from types import FrameType
from typing import Any

CHECK_POINT_S = 5.0
"""Seconds after a signal within which the command must reach a check point; after them
the watchdog ends the process itself (module docstring)."""
UNWIND_S = 30.0
"""Seconds a command that stopped at a check point gets to unwind (stop its workers, its
ranks, a local Ray) before the watchdog ends it."""
POLL_S = 0.2
"""How often a wait on workers, ranks or a server looks at the request (:func:`check`)."""

WATCHED = (signal.SIGTERM, signal.SIGINT)
"""The signals that request a stop."""


class Stopped(KeyboardInterrupt):
    """Raised at a check point once a stop was requested (a ``KeyboardInterrupt``, so that
    everything that unwinds on Ctrl-C unwinds on it too)."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


@dataclass
class _State:
    signum: int | None = None  # the first signal of the request (None: no request)
    handled: int = 0  # signals the Python handler saw
    delivered: int = 0  # signals the watchdog read from the wakeup pipe
    taken: int = 0  # signals a command took as its normal end (take_request)
    raised_at: float | None = None  # when a check point first raised Stopped
    depth: int = 0  # nested handling_signals blocks
    announce: Callable[[int], None] | None = None
    hooks: list[Callable[[], None]] = field(default_factory=list)


_state = _State()
_ending = threading.Lock()  # held by whoever ends the process (the watchdog) or disarms it


def on_forced_exit(hook: Callable[[], None]) -> None:
    """Run ``hook`` (quick, and safe to run in another thread while the main thread is
    anywhere) when the watchdog ends the process; exceptions in it are ignored."""
    _state.hooks.append(hook)


def requested() -> int | None:
    """The signal of a pending stop request, else None."""
    return _state.signum


def check() -> None:
    """A check point: raise :class:`Stopped` when a stop was requested (module docstring).

    Call it only where an exception is safe: in hapdata's own loops, not in callbacks that
    a library calls and may swallow errors of. It raises in the main thread only (where the
    command runs; a helper thread that updates a progress bar goes on)."""
    signum = _state.signum
    if signum is None or threading.current_thread() is not threading.main_thread():
        return
    if _state.raised_at is None:
        _state.raised_at = time.monotonic()
    raise Stopped(signum)


def take_request() -> int | None:
    """Take a pending request as the command's normal end (``inspect --web`` serves until
    Ctrl-C): the request is cleared and the watchdog disarmed; return its signal."""
    signum = _state.signum
    _state.taken = max(_state.handled, _state.delivered)
    _state.signum = None
    _state.raised_at = None
    return signum


def _handler(signum: int, _frame: FrameType | None) -> None:
    # Only assignments: no lock, no I/O, nothing that a nested signal could deadlock on.
    _state.handled += 1
    # One signal reaches both this handler and the watchdog's pipe, in either order and
    # possibly after take_request() took it: a signal already taken is no new request (it
    # made `inspect --web` exit 130 after its normal end, under load).
    if _state.signum is None and _state.handled > _state.taken:
        _state.signum = signum


def _pending() -> int:
    return max(_state.handled, _state.delivered) - _state.taken


def _force(signum: int) -> None:
    """End the process now (in the watchdog thread): the hooks, the line, ``os._exit``."""
    for hook in (*_state.hooks,):
        with contextlib.suppress(BaseException):
            hook()
    announce = _state.announce
    if announce is not None:
        with contextlib.suppress(BaseException):
            announce(signum)
    os._exit(128 + signum)


class _Watchdog:
    """The thread of the module docstring: reads the wakeup pipe, ends a process that does
    not stop in time."""

    def __init__(self) -> None:
        self.read_fd, self.write_fd = os.pipe()
        for fd in (self.read_fd, self.write_fd):
            os.set_blocking(fd, False)
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, name="hapdata-stop-watchdog",
                                       daemon=True)

    def _run(self) -> None:
        first: float | None = None
        while not self.done.is_set():
            try:
                ready, _, _ = select.select([self.read_fd], [], [], POLL_S)
                data = os.read(self.read_fd, 512) if ready else b""
            except (BlockingIOError, InterruptedError):
                data = b""
            except (OSError, ValueError):  # closed under us: the block is ending
                return
            for byte in data:
                if byte in WATCHED:
                    _state.delivered += 1
                    if _state.signum is None and _state.delivered > _state.taken:
                        _state.signum = byte  # (not one take_request took: _handler)
            pending = _pending()
            if pending <= 0 or _state.signum is None:
                first = None
                continue
            now = time.monotonic()
            first = now if first is None else first
            raised = _state.raised_at
            limit = raised + UNWIND_S if raised is not None else first + CHECK_POINT_S
            if pending >= 2 or now >= limit:
                if self.done.is_set() or not _ending.acquire(blocking=False):
                    return  # the command is ending by itself
                _force(_state.signum)

    def close(self) -> None:
        self.done.set()
        with contextlib.suppress(OSError):  # wake the thread now (0 is no signal's number)
            os.write(self.write_fd, b"\0")
        self.thread.join(2 * POLL_S + 1.0)
        for fd in (self.read_fd, self.write_fd):
            with contextlib.suppress(OSError):
                os.close(fd)


def _install(signum: int) -> Any:
    return signal.signal(signum, _handler)


def handling() -> bool:
    """Whether this thread is the main one inside :func:`handling_signals` (a command)."""
    return _state.depth > 0 and threading.current_thread() is threading.main_thread()


def reclaim() -> None:
    """Take SIGTERM back after a library installed its own handler for it (``ray.init``
    makes SIGTERM raise ``SystemExit`` wherever the driver is: the very thing this module
    avoids). A no-op outside :func:`handling_signals` or the main thread."""
    if handling():
        _install(signal.SIGTERM)


@contextlib.contextmanager
def handling_signals(announce: Callable[[int], None] | None = None, *,
                     sigint_even_if_ignored: bool = False) -> Iterator[None]:
    """While the block runs, SIGTERM and SIGINT request a stop (module docstring).

    ``announce(signum)`` prints the command's one line when the watchdog ends the process
    (it runs in the watchdog thread while the main thread is anywhere: write with
    ``os.write``, take no lock). SIGINT is left alone when this process ignores it (a
    shell's background job, ``nohup``), unless ``sigint_even_if_ignored``. Outside the main
    thread, or nested in another block, only ``sigint_even_if_ignored`` has an effect.
    The previous handlers come back when the block ends.
    """
    main = threading.current_thread() is threading.main_thread()
    restore: dict[int, Any] = {}
    if main and _state.depth > 0:  # nested: the outer block watches; maybe add SIGINT
        if sigint_even_if_ignored and signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
            restore[signal.SIGINT] = _install(signal.SIGINT)
        try:
            yield
        finally:
            for signum, previous in restore.items():
                signal.signal(signum, previous)
        return
    if not main:
        yield
        return
    _state.signum, _state.handled, _state.delivered, _state.taken = None, 0, 0, 0
    _state.raised_at, _state.announce = None, announce
    watchdog = _Watchdog()
    restore[signal.SIGTERM] = _install(signal.SIGTERM)
    if sigint_even_if_ignored or signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        restore[signal.SIGINT] = _install(signal.SIGINT)
    previous_fd = signal.set_wakeup_fd(watchdog.write_fd, warn_on_full_buffer=False)
    _state.depth += 1
    watchdog.thread.start()
    try:
        yield
    finally:
        _state.depth -= 1
        # Disarm the watchdog before anything else ends: the command is ending by itself.
        _ending.acquire()
        try:
            watchdog.close()
            signal.set_wakeup_fd(previous_fd)
            for signum, previous in restore.items():
                signal.signal(signum, previous)
            # The request was the command's: code that runs after it (a library user, the
            # next test) starts with none.
            _state.signum, _state.raised_at, _state.announce = None, None, None
        finally:
            _ending.release()
