"""hapdata.shutdown: a signal records a stop request, check points act on it, the handlers
come back afterwards; without handling_signals nothing changes."""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
import weakref
from pathlib import Path

import pytest

from hapdata import shutdown


def _deliver(signum: int) -> None:
    """Send ``signum`` to this process and let its Python handler run."""
    os.kill(os.getpid(), signum)
    for _ in range(100):  # (a few bytecodes: the handler runs between them)
        if shutdown.requested() is not None:
            return
        time.sleep(0.001)


def test_a_signal_is_a_request_that_check_points_act_on() -> None:
    with shutdown.handling_signals():
        shutdown.check()  # no request: nothing
        _deliver(signal.SIGTERM)
        assert shutdown.requested() == signal.SIGTERM
        with pytest.raises(shutdown.Stopped) as stopped:
            shutdown.check()
        assert stopped.value.signum == signal.SIGTERM
        assert isinstance(stopped.value, KeyboardInterrupt)  # unwinds as Ctrl-C does
        with pytest.raises(shutdown.Stopped):  # every later check point stops too
            shutdown.check()
        raised: list[BaseException] = []
        helper = threading.Thread(target=lambda: raised.extend(_check_in_thread()))
        helper.start()
        helper.join()
        assert raised == []  # a helper thread goes on: the main thread stops
    assert shutdown.requested() is None  # the request was the command's
    shutdown.check()


def _check_in_thread() -> list[BaseException]:
    try:
        shutdown.check()
    except BaseException as exc:  # noqa: BLE001 (what the helper thread would have raised)
        return [exc]
    return []


def test_nothing_is_raised_where_the_signal_lands(monkeypatch: pytest.MonkeyPatch) -> None:
    """Inside a weakref callback an exception would be printed and dropped: the request
    stays, and the next check point stops."""
    unraisable: list[object] = []

    class Thing:
        pass

    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    with shutdown.handling_signals():
        thing = Thing()
        weakref.finalize(thing, _deliver, signal.SIGTERM)
        del thing  # the callback runs here, and the signal lands inside it
        assert unraisable == []
        with pytest.raises(shutdown.Stopped):
            shutdown.check()


def test_ctrl_c_too_and_take_request_clears_it() -> None:
    # Python's own SIGINT handler first: a test process a script started in the background
    # inherits SIGINT ignored, which handling_signals() keeps by design
    # (test_an_ignored_ctrl_c_stays_ignored_unless_asked).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_then_take()
    finally:
        signal.signal(signal.SIGINT, previous)


def _ctrl_c_then_take() -> None:
    with shutdown.handling_signals():
        _deliver(signal.SIGINT)
        assert shutdown.take_request() == signal.SIGINT
        shutdown.check()  # taken: the command goes on
        assert shutdown.requested() is None


def _wakeup_fd() -> int:
    fd = signal.set_wakeup_fd(-1)
    signal.set_wakeup_fd(fd, warn_on_full_buffer=False)
    return fd


def _settle() -> None:
    time.sleep(4 * shutdown.POLL_S)  # the watchdog reads its pipe every POLL_S


@pytest.mark.parametrize("late", ["watchdog", "handler"])
def test_a_taken_signal_that_one_half_sees_late_is_no_new_request(late: str) -> None:
    """One signal reaches the Python handler and the watchdog's pipe (the C-level wakeup
    fd), in either order; under load the second can come after the command took the request
    as its normal end (``inspect --web`` ending on Ctrl-C), and it made a new request: the
    command exited 130 after serving. The two halves are played here in each order."""
    with shutdown.handling_signals():
        if late == "watchdog":
            shutdown._handler(signal.SIGINT, None)
        else:
            os.write(_wakeup_fd(), bytes([signal.SIGINT]))
            for _ in range(100):
                if shutdown.requested() is not None:
                    break
                time.sleep(0.01)
        assert shutdown.take_request() == signal.SIGINT
        if late == "watchdog":
            os.write(_wakeup_fd(), bytes([signal.SIGINT]))
        else:
            shutdown._handler(signal.SIGINT, None)
        _settle()
        assert shutdown.requested() is None
        shutdown.check()  # no request: the command ends as it would have
        _deliver(signal.SIGTERM)  # a signal after the taken one is a request again
        assert shutdown.requested() == signal.SIGTERM
        with pytest.raises(shutdown.Stopped):
            shutdown.check()
        shutdown.take_request()


def test_the_handlers_come_back_and_a_library_user_keeps_ctrl_c() -> None:
    before = (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT))
    with shutdown.handling_signals():
        assert signal.getsignal(signal.SIGTERM) is not before[0]
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before
    shutdown.check()  # outside: never raises


def test_an_ignored_ctrl_c_stays_ignored_unless_asked() -> None:
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with shutdown.handling_signals():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            with shutdown.handling_signals(sigint_even_if_ignored=True):
                assert signal.getsignal(signal.SIGINT) is not signal.SIG_IGN
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_outside_the_main_thread_nothing_is_installed() -> None:
    seen: list[object] = []

    def run() -> None:
        with shutdown.handling_signals():
            seen.append(signal.getsignal(signal.SIGTERM))

    before = signal.getsignal(signal.SIGTERM)
    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    assert seen == [before]


def test_temporaries_in_flight_are_what_a_forced_end_removes(tmp_path: Path) -> None:
    from hapdata.files import release_temporary, remove_temporaries_in_flight, temporary_path

    kept = tmp_path / "kept.txt"
    kept.write_text("whole")
    a, b = temporary_path(tmp_path / "a"), temporary_path(tmp_path / "b")
    a.write_text("half")
    b.mkdir()
    (b / "inside").write_text("half")
    done = temporary_path(tmp_path / "c")
    done.write_text("whole")
    done.replace(tmp_path / "c")  # renamed onto its target: nothing there any more
    release_temporary(done)
    remove_temporaries_in_flight()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c", "kept.txt"]
