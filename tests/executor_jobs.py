"""Top-level functions for the executor tests: worker processes and Ray import them by name.

Kept apart from the test module so that a worker imports only this (not pytest).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

from hapdata.errors import IngestError


def square(x: int) -> int:
    return x * x


def shuffled_square(x: int) -> int:
    """``x * x`` after a short sleep that varies with ``x``, so items finish out of order."""
    time.sleep(0.002 * ((x * 7) % 5))
    return x * x


def fail_some(x: int) -> int:
    """``x * x``, except: an IngestError (x % 5 == 3), a missing file (x == 4), a
    ZeroDivisionError (x % 7 == 6) and a ValueError (x % 11 == 10)."""
    if x % 5 == 3:
        raise IngestError(f"item{x}.bag", "truncated before the footer")
    if x == 4:
        raise FileNotFoundError(2, "No such file or directory", f"item{x}.bag")
    if x % 7 == 6:
        return x // 0
    if x % 11 == 10:
        raise ValueError(f"bad value\n  on line {x}")
    return x * x


def pid(x: int) -> int:
    return os.getpid()


def thread_env(x: int) -> str | None:
    return os.environ.get("OMP_NUM_THREADS")


def crash_on_three(x: int) -> int:
    """Kill the worker process on item 3 (a segfault, the OOM killer); sleep a little so
    that other items are in flight with it."""
    if x == 3:
        os._exit(1)
    time.sleep(0.01)
    return x


def unpicklable_on_two(x: int) -> int | Callable[[], int]:
    if x == 2:
        return lambda: x  # a value that cannot travel back from a worker
    return x


def linger(job: tuple[Path, int]) -> int:
    """Note this worker's pid in ``folder``, then sleep long; note ``<pid>.cleaned`` when
    unwound (SIGTERM -> SystemExit runs the finally block)."""
    folder, _ = job
    me = os.getpid()
    (folder / f"{me}.pid").write_text(str(me))
    try:
        time.sleep(30)
    finally:
        (folder / f"{me}.cleaned").write_text("")
    return me


def linger_unless_first(job: tuple[Path, int]) -> int:
    """Item 0 returns at once; the others :func:`linger`."""
    return 0 if job[1] == 0 else linger(job)


def sleep_then_echo(job: tuple[float, int]) -> int:
    time.sleep(job[0])
    return job[1]


def interrupt_on_two(x: int) -> int:
    if x == 2:
        raise KeyboardInterrupt
    return x


def echo(x: object) -> object:
    return x


def working_folder(_x: int) -> str:
    """The folder the item runs in."""
    return str(Path.cwd())
