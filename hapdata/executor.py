"""Parallel work over items (files, episodes): the one executor of ingest, synth and plan.

``run_batch(fn, items)`` calls ``fn(item)`` for every item and returns a :class:`BatchReport`
(a :class:`hapdata.command_report.Report`) with one outcome per item, in input order whatever the
number of workers: a :class:`Done` with the value, or a :class:`Failed` with the error's type
and one-line message. One item's
failure never stops the batch. Ctrl-C does: pending work is cancelled, the workers are
stopped, and ``KeyboardInterrupt`` propagates. :func:`iter_batch` is the same, streamed: it
yields the outcomes in input order as they are ready, so nothing accumulates.

Where the work runs:

- ``executor="local", workers=1``: in this process, one item after another, no pool (a
  debugger, a profiler and ``print`` work as usual).
- ``executor="local", workers=N``: a pool of N worker processes (forkserver start method,
  see ``_start_method``).
- ``executor="ray"``: Ray tasks, on a local Ray started for the batch (``address=None``) and
  shut down at its end (seconds each way, BENCHMARKS.md: call ``ray.init`` first to keep one
  for several batches), on the Ray this process already initialised (left running), or on a
  cluster (``address``). Ray is an optional extra: ``pip install 'hapdata[ray]'``.

Several batches in a row (an iterative algorithm's rounds) can share their workers: open a
:class:`WorkerPool` and pass it as ``pool=``; the local processes (and the numerical
kernels they loaded) or the local Ray then live as long as the pool, not one batch each
(a fresh pool of 2 here costs ~2-4 s of start-up and kernel loading per batch).

Pool workers ignore Ctrl-C (the parent decides) and run numerical libraries with one thread
each unless the environment sets ``OMP_NUM_THREADS`` and co., as Ray does for its tasks. A
worker whose parent process is gone (killed by SIGKILL, or by a SIGTERM that nothing
handled) stops by itself, as if the parent had stopped it: its item unwinds (temporary files
are removed) and it exits, so no worker, forkserver or resource tracker is left behind
(``_watch_parent``). The ``hapdata`` command turns SIGTERM and Ctrl-C into a stop request
that the batch acts on before each item and while it waits for its workers
(:mod:`hapdata.shutdown`), so ``timeout``, systemd, container stops and cluster schedulers
stop a batch as Ctrl-C does. A
worker process that dies (a crash in native code, the out-of-memory killer) breaks the pool
for every item in it: the pool is replaced and those items are rerun one at a time, so that
only the item that kills its worker fails.

``fn`` must be picklable, i.e. a top-level function of an importable module (or a
``functools.partial`` of one), and so must the items and the values. On a Ray cluster,
hapdata and ``fn``'s module must be installed on the workers, in the driver's version (a
task on a node with another hapdata fails with both versions named, rather than writing
other bytes), and every path the items name must mean the same file on every node: shared
storage mounted at the same path. Each Ray task runs in the driver's working folder where
the node has it (as a local pool's processes do), so relative paths mean the same as in the
driver. A batch that writes into a folder names it (``shared_dir``): the driver puts a
hidden probe file there for the batch, and a task on a node that does not see it (no shared
storage, or another folder behind the same path) fails its items saying so, instead of
writing files where the driver will never find them. Each outcome of a Ray batch names the
node that ran it (:attr:`Done.node`). docs/scale.md: running on a cluster.

Memory stays constant however many items there are: items are pulled from the iterable
lazily, and at most ``max_in_flight`` chunks of ``chunksize`` items are submitted ahead of
the oldest outcome not yet returned.
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import logging
import math
import multiprocessing as mp
import os
import pickle
import signal
import socket
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Generator, Iterable, Iterator, Sequence, Sized
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import connection as mp_connection
from pathlib import Path
from types import FrameType, ModuleType
from typing import Any, Generic, Literal, Protocol, TypeVar

from hapdata import __version__, shutdown
from hapdata.command_report import Failure
from hapdata.config import PositiveInt, check_value
from hapdata.errors import ConfigError, FileError, HapdataError, MissingDependencyError
from hapdata.progress import Progress, ProgressMode

ItemT = TypeVar("ItemT")
ResultT = TypeVar("ResultT")

#: Where a batch runs: a local process pool (or this process) or Ray.
ExecutorKind = Literal["local", "ray"]
EXECUTORS: tuple[ExecutorKind, ...] = ("local", "ray")

#: Default number of chunks in flight per worker: enough that a worker never waits for the
#: next item while results travel back, few enough that memory does not grow with the batch.
IN_FLIGHT_PER_WORKER = 4

#: After an interrupt, seconds the workers get to unwind (``finally`` blocks, temporary
#: files) after SIGTERM before they are killed.
INTERRUPT_GRACE_S = 2.0

# Thread pools of numerical libraries, limited to one thread per pool worker unless the
# environment says otherwise: N workers x N BLAS/OpenMP threads oversubscribe the machine.
# Ray does the same for its one-CPU tasks, so both executors behave alike.
_THREAD_ENV_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                    "VECLIB_MAXIMUM_THREADS", "NUMBA_NUM_THREADS")

_LABEL_CHARS = 120  # an item's label in a failure line is cut to this many characters


# ---------------------------------------------------------------------------------------------
# Outcomes and the report


@dataclass(frozen=True)
class Done(Generic[ItemT, ResultT]):
    """An item that ``fn`` finished, and its value."""

    index: int  # position of the item in the input
    item: ItemT
    value: ResultT
    elapsed_s: float  # time fn took on this item, measured in its worker
    node: str | None = None  # the Ray node that ran it (hex node id); None: local executor


@dataclass(frozen=True)
class Failed(Generic[ItemT]):
    """An item that failed: the error's type name and message (the exception stays behind).

    ``expected`` is true for a :class:`~hapdata.errors.HapdataError` or an ``OSError`` (bad
    or missing input); false for anything else: a bug (``traceback`` then holds the worker's
    formatted traceback) or a worker process that died under the item.
    """

    index: int  # position of the item in the input
    item: ItemT
    error_type: str  # the exception's class name, e.g. "IngestError", "ZeroDivisionError"
    message: str  # the exception's message on one line ("" when it had none)
    expected: bool  # HapdataError or OSError
    traceback: str | None = None  # formatted traceback of an unexpected error, where known
    elapsed_s: float = 0.0  # time fn took on this item before it failed (0 if unknown)
    path: str | None = None  # the file a hapdata FileError names (its message starts with it)
    node: str | None = None  # the Ray node that ran it (hex node id); None: local, or unknown

    def describe(self, max_chars: int = 300) -> str:
        """One line: ``"<item>: <message> (<error type>)"``, the item left out when the
        message already names it or the file at fault (hapdata's file errors do), the
        message cut to ``max_chars`` (some third-party messages run to pages)."""
        label = _label(self.item)
        message = _shorten(self.message, max_chars)
        text = message or self.error_type
        named = message.startswith(label) or (self.path is not None
                                              and message.startswith(self.path))
        if not named:
            text = f"{label}: {text}"
        return text if not message else f"{text} ({self.error_type})"

    def failure(self, item: str | None = None) -> Failure:
        """The report's :class:`~hapdata.command_report.Failure`: ``item`` (default: the item's
        label) and :meth:`describe`'s line."""
        return Failure(_label(self.item) if item is None else item, self.describe())


#: What happened to one item.
Outcome = Done[ItemT, ResultT] | Failed[ItemT]


@dataclass(frozen=True)
class BatchReport(Generic[ItemT, ResultT]):
    """The outcome of every item of a batch, in input order, and the batch's wall time."""

    outcomes: tuple[Outcome[ItemT, ResultT], ...]
    wall_s: float  # wall-clock time of the whole batch, start-up included

    @property
    def done(self) -> list[ResultT]:
        """The values of the items that succeeded, in input order."""
        return [o.value for o in self.outcomes if isinstance(o, Done)]

    @property
    def failed(self) -> list[Failed[ItemT]]:
        """The outcomes of the items that failed (error type, traceback...), in input order."""
        return [o for o in self.outcomes if isinstance(o, Failed)]

    @property
    def failures(self) -> tuple[Failure, ...]:
        """:attr:`failed` as the report's :class:`~hapdata.command_report.Failure` lines."""
        return tuple(f.failure() for f in self.failed)

    @property
    def ok(self) -> bool:
        """True when no item failed."""
        return self.n_failed == 0

    @property
    def n_done(self) -> int:
        return sum(isinstance(o, Done) for o in self.outcomes)

    @property
    def n_failed(self) -> int:
        return len(self.outcomes) - self.n_done

    def __len__(self) -> int:
        return len(self.outcomes)

    def summary_lines(self) -> list[str]:
        """:meth:`summary`, as the one line of the report."""
        return [self.summary()]

    def summary(self, max_failures: int = 5) -> str:
        """One paragraph for the CLI: ``"12 done, 1 failed in 3.1 s: a.bag: reason (Error)."``

        At most ``max_failures`` failures are listed, then how many more there are.
        """
        head = f"{self.n_done} done, {self.n_failed} failed in {self.wall_s:.1f} s"
        failures = self.failed
        if not failures:
            return head + "."
        lines = [f.describe() for f in failures[:max_failures]]
        if len(failures) > max_failures:
            lines.append(f"and {len(failures) - max_failures} more")
        text = f"{head}: " + "; ".join(lines) + "."
        n_bugs = sum(not f.expected for f in failures)
        if n_bugs:
            text += (f" {n_bugs} of them unexpected (a bug, or a worker process that died);"
                     " their tracebacks are in the report.")
        return text


# ---------------------------------------------------------------------------------------------
# Public entry points


def default_workers() -> int:
    """The number of CPUs this process may run on (its affinity mask where the OS has one,
    which respects ``taskset`` and container CPU sets; else ``os.cpu_count()``)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def run_batch(
    fn: Callable[[ItemT], ResultT],
    items: Iterable[ItemT],
    *,
    workers: int | None = None,
    executor: ExecutorKind = "local",
    address: str | None = None,
    chunksize: int = 1,
    max_in_flight: int | None = None,
    desc: str | None = None,
    progress: ProgressMode = "auto",
    pool: WorkerPool | None = None,
    shared_dir: str | os.PathLike[str] | None = None,
) -> BatchReport[ItemT, ResultT]:
    """Run ``fn`` on every item; collect every outcome, in input order, into a report.

    :param fn: a picklable function of one item (a top-level function, or a
        ``functools.partial`` of one).
    :param items: any iterable, consumed lazily (a generator of 10,000 paths is fine).
    :param workers: processes (``"local"``; ``1`` runs in this process), or the CPUs of the
        local Ray started for the batch (``"ray"``; on a Ray already running it only
        sizes the in-flight window: use ``max_in_flight`` to cap concurrency there).
        ``None``: :func:`default_workers` (on a running Ray: its CPUs).
    :param executor: ``"local"`` or ``"ray"``.
    :param address: the Ray cluster to connect to (``"auto"``, ``"host:6379"``,
        ``"ray://host:10001"``); ``None`` starts a local Ray for the batch (or uses the
        one this process already initialised). Only with ``executor="ray"``.
    :param chunksize: items sent to a worker at a time. ``1`` suits items that take
        milliseconds or more (files, episodes); larger chunks amortise the per-chunk
        overhead (BENCHMARKS.md, Executor) for tiny items. A Ray worker that dies fails its
        whole chunk.
    :param max_in_flight: chunks submitted ahead of the oldest outcome not yet returned;
        ``None``: ``IN_FLIGHT_PER_WORKER`` per worker.
    :param desc: the progress bar's label.
    :param progress: ``"auto"`` (a bar on stderr when it is a terminal), ``"always"``,
        ``"never"``; ``True``/``False`` mean ``"auto"``/``"never"``.
    :param pool: run on an open :class:`WorkerPool`'s workers (its executor, worker count
        and address; ``executor``, ``workers`` and ``address`` must then be left unset).
    :param shared_dir: the existing folder the items write into, as the items name it
        (relative or absolute). On Ray, each task first checks that it sees the probe file
        the driver put there for the batch; on a node that does not, the items fail with the
        reason. Unused by the local executor (one machine).

    :raises ConfigError: an invalid option, or an ``fn`` that cannot be sent to workers.
    :raises MissingDependencyError: ``executor="ray"`` without Ray installed.
    :raises KeyboardInterrupt: the batch was interrupted (pending work cancelled).
    """
    start = time.perf_counter()
    outcomes = tuple(iter_batch(fn, items, workers=workers, executor=executor, address=address,
                                chunksize=chunksize, max_in_flight=max_in_flight, desc=desc,
                                progress=progress, pool=pool, shared_dir=shared_dir))
    return BatchReport(outcomes, wall_s=time.perf_counter() - start)


def iter_batch(
    fn: Callable[[ItemT], ResultT],
    items: Iterable[ItemT],
    *,
    workers: int | None = None,
    executor: ExecutorKind = "local",
    address: str | None = None,
    chunksize: int = 1,
    max_in_flight: int | None = None,
    desc: str | None = None,
    progress: ProgressMode = "auto",
    pool: WorkerPool | None = None,
    shared_dir: str | os.PathLike[str] | None = None,
) -> Generator[Outcome[ItemT, ResultT], None, None]:
    """Like :func:`run_batch`, but yield each outcome, in input order, as soon as it and all
    before it are ready. The options are checked now; the work starts at the first ``next``.
    Closing the iterator early cancels the pending work and stops the workers."""
    check_value("executor", executor, ExecutorKind)
    check_value("workers", workers, PositiveInt | None)
    check_value("chunksize", chunksize, PositiveInt)
    check_value("max_in_flight", max_in_flight, PositiveInt | None)
    if address is not None and executor != "ray":
        raise ConfigError("address: only for executor='ray'")
    check_value("progress", progress, ProgressMode)
    if pool is not None:
        if workers is not None or address is not None or executor != "local":
            raise ConfigError("pool: the pool's own executor, workers and address apply; "
                              "leave executor, workers and address unset")
        pool.check_open()
        executor, workers, address = pool.executor, pool.workers, pool.address
    total = len(items) if isinstance(items, Sized) else None

    make_backend: Callable[[], _Backend]
    if executor == "ray":
        ray = _import_ray()  # now, so that a missing Ray is reported before any work

        def make_backend() -> _Backend:
            return _RayBackend(ray, fn, workers, address, shared_dir)

        n_slots = workers  # None: known once connected (the cluster's CPUs)
    else:
        n_workers = default_workers() if workers is None else workers
        if n_workers == 1:
            def make_backend() -> _Backend:
                return _InProcessBackend(fn)

            n_slots = 1
        else:
            _check_picklable(fn)
            if total is not None and pool is None:  # no idle processes for small batches
                n_workers = max(1, min(n_workers, math.ceil(total / chunksize)))

            def make_backend() -> _Backend:
                return _PoolBackend(fn, n_workers, pool)

            n_slots = n_workers
    return _stream(make_backend, enumerate(items), total=total, chunksize=chunksize,
                   max_in_flight=max_in_flight, n_slots=n_slots, desc=desc, progress=progress)


# ---------------------------------------------------------------------------------------------
# What runs in a worker (top-level, so that workers can unpickle it)


@dataclass(frozen=True)
class _Ok:
    value: Any
    elapsed_s: float
    node: str | None = None


@dataclass(frozen=True)
class _Error:
    # Strings only: an exception does not always survive pickling (hapdata's own errors do,
    # through their __reduce__, but a third-party exception whose __init__ takes other
    # arguments than its args, or that holds an unpicklable value, does not); a record of
    # strings always does.
    error_type: str
    message: str
    expected: bool
    traceback: str | None
    elapsed_s: float
    path: str | None = None
    node: str | None = None


_Record = _Ok | _Error


def _run_chunk(fn: Callable[[Any], Any], items: Sequence[Any]) -> list[_Record]:
    """Run ``fn`` on each item of a chunk; one record per item, never an exception."""
    return [_run_one(fn, item) for item in items]


@dataclass(frozen=True)
class _Driver:
    """What a Ray task needs to know of the process that submitted it."""

    cwd: str  # its working folder: relative paths in items mean the same on every node
    version: str  # its hapdata version: a node with another one would write other bytes
    probe: str | None = None  # a file it put in the batch's shared_dir, as the items name it


def _run_ray_chunk(driver: _Driver, fn: Callable[[Any], Any], items: Sequence[Any]
                   ) -> list[_Record]:
    """:func:`_run_chunk` in a Ray task: in the driver's working folder (restored after),
    with the driver's hapdata, every record naming this node."""
    import ray

    node = ray.get_runtime_context().get_node_id()
    where = f"node {os.uname().nodename} ({node[:8]})"
    problem = None
    if __version__ != driver.version:
        problem = (f"{where} runs hapdata {__version__}, the driver {driver.version}: install "
                   f"the same hapdata on every node")
    try:
        previous: Path | None = Path.cwd()
    except OSError:  # this worker's folder was removed under it
        previous = None
    moved = False
    if problem is None:
        with contextlib.suppress(OSError):  # not on this node: absolute paths still work
            os.chdir(driver.cwd)
            moved = True
    if problem is None and driver.probe is not None and not Path(driver.probe).is_file():
        folder = Path(driver.probe).parent
        problem = (f"{where} does not see the folder {folder} as the driver does (the file "
                   f"the driver put there is missing"
                   + ("" if moved else f"; nor has it the driver's working folder "
                                       f"{driver.cwd}")
                   + "): outputs must be on storage every node mounts at the same path")
    if problem is not None:
        error = _Error("ConfigError", problem, True, None, 0.0, None, node)
        return [error] * len(items)
    try:
        return [dataclasses.replace(r, node=node) for r in _run_chunk(fn, items)]
    finally:
        if moved and previous is not None:
            with contextlib.suppress(OSError):
                os.chdir(previous)


def _run_one(fn: Callable[[Any], Any], item: Any) -> _Record:
    start = time.perf_counter()
    try:
        value = fn(item)
    # The one place in hapdata where catching broadly is right: whatever one item raises must
    # become that item's failure record, so that the batch goes on and the other items'
    # results are kept. HapdataError and OSError are expected (bad input); anything else is
    # recorded with its type name and traceback. KeyboardInterrupt and SystemExit are not
    # Exceptions: they still stop the batch.
    except Exception as exc:  # noqa: BLE001
        return _error_record(exc, time.perf_counter() - start)
    return _Ok(value, time.perf_counter() - start)


def _error_record(exc: BaseException, elapsed_s: float, *,
                  expected: bool | None = None) -> _Error:
    if expected is None:
        expected = isinstance(exc, HapdataError | OSError)
    return _Error(
        error_type=type(exc).__name__,
        message=_one_line(str(exc)),
        expected=expected,
        traceback=None if expected else "".join(traceback.format_exception(exc)),
        elapsed_s=elapsed_s,
        path=str(exc.path) if isinstance(exc, FileError) else None,
    )


def _init_worker() -> None:
    """Set up a pool worker: the parent alone decides when to stop (it ignores Ctrl-C, which
    the terminal sends to the whole process group); SIGTERM unwinds the current item; and
    the worker stops itself when the parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    for var in _THREAD_ENV_VARS:
        os.environ.setdefault(var, "1")
    parent = mp.parent_process()
    if parent is not None:
        threading.Thread(target=_watch_parent, args=(parent.sentinel,), daemon=True,
                         name="hapdata-parent-watch").start()


def _watch_parent(sentinel: int) -> None:
    """Wait until the parent process is gone, then stop this worker as the parent would
    have: SIGTERM to itself (the item unwinds; see :func:`_exit_on_sigterm`), and the end
    of the process ``INTERRUPT_GRACE_S`` later.

    Without it, an idle worker of a parent that died waits on its task queue forever: the
    queue's pipe never reports the end, because every worker holds a copy of its writing
    end (and of the forkserver's, which keeps the forkserver and the resource tracker up
    too). ``sentinel`` is multiprocessing's handle of the parent (readable once the parent
    has exited, however it exited): no polling, nothing to mistake for a reused pid.
    """
    mp_connection.wait([sentinel])
    # To the main thread itself: a signal sent to the process may be taken by any thread
    # (this one, a BLAS thread), and would then not interrupt the main thread's blocking
    # read of the task queue, which must end for the handler to run.
    main = threading.main_thread().ident
    if main is not None:
        signal.pthread_kill(main, signal.SIGTERM)
    # The pool's worker loop takes the SystemExit of a running item for the item's error
    # and goes back to waiting for the next one; so end the process, as the parent's
    # SIGKILL would, once the item has had its time to unwind.
    time.sleep(INTERRUPT_GRACE_S)
    os._exit(128 + signal.SIGTERM)


def _exit_on_sigterm(signum: int, _frame: FrameType | None) -> None:
    # SystemExit runs the item's finally blocks (e.g. removing a temporary file); a second
    # SIGTERM, or the parent's SIGKILL after INTERRUPT_GRACE_S, ends the process outright.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    raise SystemExit(128 + signum)


# ---------------------------------------------------------------------------------------------
# Workers kept across batches


class WorkerPool:
    """Workers that several batches share (``run_batch(fn, items, pool=pool)``), started at
    the first batch and stopped when the pool closes (a ``with`` block).

    ``executor="local"``: one process pool of ``workers`` processes (``workers=1``: this
    process, as for a single batch), replaced by a fresh one if a worker dies or a batch is
    interrupted. ``executor="ray"``: the Ray this process uses, started by the pool (and
    shut down with it) unless one is running already. Each batch behaves as it would on its
    own (ordered outcomes, a failing item fails alone, Ctrl-C stops the workers); only the
    start-up is shared. The pool belongs to the thread that opened it.
    """

    def __init__(self, workers: int | None = None, *, executor: ExecutorKind = "local",
                 address: str | None = None) -> None:
        if executor not in EXECUTORS:
            raise ConfigError(f"executor: expected one of {EXECUTORS}, got {executor!r}")
        if workers is not None and workers < 1:
            raise ConfigError(f"workers: expected at least 1, got {workers}")
        if address is not None and executor != "ray":
            raise ConfigError("address: only for executor='ray'")
        self.executor: ExecutorKind = executor
        self.address = address
        self.workers: int | None = (default_workers() if workers is None and executor == "local"
                                    else workers)
        self._processes: ProcessPoolExecutor | None = None
        self._ray_started = False
        self._open = False

    def __enter__(self) -> WorkerPool:
        if self.executor == "ray":
            ray = _import_ray()
            self._ray_started = _connect_ray(ray, workers=self.workers, address=self.address)
        self._open = True
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def check_open(self) -> None:
        if not self._open:
            raise ConfigError("pool: the WorkerPool is not open (use it in a with block)")

    def process_pool(self) -> ProcessPoolExecutor:
        """The local processes, started on first use."""
        if self._processes is None:
            self._processes = _new_process_pool(self.workers or default_workers())
        return self._processes

    def forget(self, processes: ProcessPoolExecutor) -> None:
        """A batch stopped (or lost) these processes: the next batch starts fresh ones."""
        if self._processes is processes:
            self._processes = None

    def close(self) -> None:
        """Stop the workers (idempotent)."""
        self._open = False
        if self._processes is not None:
            processes, self._processes = self._processes, None
            processes.shutdown(wait=True)
        if self._ray_started:
            self._ray_started = False
            _import_ray().shutdown()


# ---------------------------------------------------------------------------------------------
# Backends: where chunks run. Each submits a chunk, waits for some to finish, collects a
# finished chunk's records (None: the pool broke while the chunk was in it, outcome unknown),
# and closes (normal end) or aborts (interrupt, error, iterator closed early).


class _Backend(Protocol):
    workers: int

    def submit(self, items: list[Any], /) -> object: ...

    def wait(self, handles: list[object], /) -> list[object]: ...

    def collect(self, handle: object, n_items: int, /) -> list[_Record] | None: ...

    def close(self) -> None: ...

    def abort(self, handles: list[object], /) -> None: ...


class _InProcessBackend:
    """``workers=1``: each chunk runs in this process when it is submitted."""

    def __init__(self, fn: Callable[[Any], Any]) -> None:
        self.workers = 1
        self._fn = fn
        self._done: dict[object, list[_Record]] = {}
        self._tokens = itertools.count()

    def submit(self, items: list[Any]) -> object:
        token = next(self._tokens)
        self._done[token] = _run_chunk(self._fn, items)
        return token

    def wait(self, handles: list[object]) -> list[object]:
        return handles

    def collect(self, handle: object, _n_items: int) -> list[_Record] | None:
        return self._done.pop(handle)

    def close(self) -> None:
        self._done.clear()

    def abort(self, _handles: list[object]) -> None:
        self._done.clear()


def _start_method() -> str:
    """The pool's multiprocessing start method: forkserver where there is one, else spawn.

    Not fork: the processes that run batches (plan, train's tools) hold threads from torch,
    numba, OpenBLAS or Ray, and forking a process with threads can deadlock the child on a
    lock some thread held (Python 3.12 warns about it; 3.14 made forkserver the default).
    forkserver forks each worker from a small server process, started once per parent from
    a clean interpreter and single-threaded; spawn starts each worker from scratch.

    A pool's start-up is nearly all each worker importing numpy and hapdata, which the work
    needs anyway (BENCHMARKS.md, Executor). Preloading hapdata into the server would make
    later pools start faster, but importing numpy starts an OpenBLAS thread, so the server
    would be a threaded process that forks, the very thing forkserver avoids; and preloading
    is process-wide multiprocessing state. So no preload.
    """
    return "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"


def _new_process_pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, mp_context=mp.get_context(_start_method()),
                               initializer=_init_worker)


class _PoolBackend:
    """A process pool (this batch's own, or a :class:`WorkerPool`'s, which outlives the
    batch); replaced by a fresh one when a worker process dies."""

    def __init__(self, fn: Callable[[Any], Any], workers: int,
                 shared: WorkerPool | None = None) -> None:
        self.workers = workers
        self._fn = fn
        self._shared = shared
        self._pool = self._new_pool()
        self._generation: dict[object, ProcessPoolExecutor] = {}  # future -> its pool

    def _new_pool(self) -> ProcessPoolExecutor:
        if self._shared is not None:
            return self._shared.process_pool()
        return _new_process_pool(self.workers)

    def submit(self, items: list[Any]) -> object:
        future = self._pool.submit(_run_chunk, self._fn, items)
        self._generation[future] = self._pool
        return future

    def wait(self, handles: list[object]) -> list[object]:
        futures: list[Future[list[_Record]]] = handles  # type: ignore[assignment]
        while True:  # a check point every POLL_S: a stop request ends the wait
            done, _ = wait(futures, timeout=shutdown.POLL_S, return_when=FIRST_COMPLETED)
            if done:
                return list(done)
            shutdown.check()

    def collect(self, handle: object, n_items: int) -> list[_Record] | None:
        future: Future[list[_Record]] = handle  # type: ignore[assignment]
        pool = self._generation.pop(future)
        exc = future.exception()
        if exc is None:
            return future.result()
        if isinstance(exc, BrokenProcessPool):
            # A worker died (a crash in native code, a signal, the out-of-memory killer). The
            # pool marks every pending chunk broken, whichever worker ran what: the caller
            # reruns those items one at a time to find the culprit. Start a fresh pool once.
            if pool is self._pool:
                self._pool.shutdown(wait=True)
                if self._shared is not None:
                    self._shared.forget(pool)
                self._pool = self._new_pool()
            return None
        # The chunk or its values could not cross the process boundary (pickling), or the
        # call raised something that is not an Exception (KeyboardInterrupt in fn).
        return [_error_record(exc, 0.0, expected=False)] * n_items

    def close(self) -> None:
        if self._shared is None:  # a WorkerPool's processes stay up for its next batch
            self._pool.shutdown(wait=True)

    def abort(self, handles: list[object]) -> None:
        for handle in handles:
            handle.cancel()  # type: ignore[attr-defined]
        _stop_pool(self._pool)
        if self._shared is not None:  # stopped: its next batch starts fresh processes
            self._shared.forget(self._pool)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel a pool's queued work and stop its workers now: SIGTERM (the item unwinds), then
    SIGKILL after ``INTERRUPT_GRACE_S``. Reaches into the pool's processes, which
    ``ProcessPoolExecutor`` exposes only from Python 3.14 (``terminate_workers``)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    deadline = time.monotonic() + INTERRUPT_GRACE_S
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
    for process in processes:
        if process.is_alive():
            process.kill()
            process.join(1.0)
    if manager is not None:
        manager.join(INTERRUPT_GRACE_S)


def _check_picklable(fn: Callable[[Any], Any]) -> None:
    try:
        pickle.dumps(fn)
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        raise ConfigError(
            f"fn {fn!r} cannot be sent to worker processes ({exc}): use a top-level function "
            "of an importable module (or a functools.partial of one), or workers=1"
        ) from exc


def _import_ray() -> ModuleType:
    try:
        import ray
    except ImportError as exc:
        raise MissingDependencyError("ray", "ray", "executor='ray'") from exc
    return ray


class _RayBackend:
    """One Ray task per chunk, on the Ray this process uses (started here if need be)."""

    def __init__(self, ray: Any, fn: Callable[[Any], Any], workers: int | None,
                 address: str | None, shared_dir: str | os.PathLike[str] | None = None
                 ) -> None:
        self._ray = ray
        self._probe: Path | None = None
        self._started = _connect_ray(ray, workers=workers, address=address)
        try:
            self.workers = (workers if workers is not None
                            else max(1, int(ray.cluster_resources().get("CPU", 1))))
            # One retry for a task whose worker died, like the pool's rerun of its suspects.
            self._remote = ray.remote(num_cpus=1, max_retries=1)(_run_ray_chunk)
            self._fn_ref = ray.put(fn)  # sent once to the object store, not once per chunk
            if shared_dir is not None:
                self._probe = _write_probe(Path(shared_dir))
            self._driver = _Driver(str(Path.cwd()), __version__,
                                   None if self._probe is None else str(self._probe))
        except BaseException:
            self.close()
            raise

    def submit(self, items: list[Any]) -> object:
        try:
            return self._remote.remote(self._driver, self._fn_ref, items)
        except TypeError as exc:  # Ray could not serialise the chunk's items
            failed = [_error_record(exc, 0.0, expected=False)] * len(items)
            return self._ray.put(failed)

    def wait(self, handles: list[object]) -> list[object]:
        while True:  # a check point every POLL_S: a stop request ends the wait
            ready, _ = self._ray.wait(handles, num_returns=1, timeout=shutdown.POLL_S)
            if ready:
                return list(ready)
            shutdown.check()

    def collect(self, handle: object, n_items: int) -> list[_Record] | None:
        try:
            records: list[_Record] = self._ray.get(handle)
        except self._ray.exceptions.RayError as exc:  # worker died, object lost, cancelled
            return [_error_record(exc, 0.0, expected=False)] * n_items
        return records

    def close(self) -> None:
        if self._probe is not None:
            with contextlib.suppress(OSError):
                self._probe.unlink()
            self._probe = None
        if self._started:
            self._ray.shutdown()

    def abort(self, handles: list[object]) -> None:
        for handle in handles:
            self._ray.cancel(handle)  # KeyboardInterrupt in the task; its finally blocks run
        if self._started and handles:  # let them unwind before the local Ray goes down
            self._ray.wait(handles, num_returns=len(handles), timeout=INTERRUPT_GRACE_S)
        self.close()


#: Seconds to wait for a Ray cluster's head to accept a connection before saying it cannot
#: be reached (``ray.init`` itself keeps retrying an address nobody listens on for minutes).
CONNECT_TIMEOUT_S = 10.0


def _check_reachable(address: str) -> None:
    """Fail fast on a ``host:port`` where nothing listens (``auto``, ``local`` and
    ``ray://`` addresses are Ray's to resolve)."""
    host, sep, port = address.rpartition(":")
    if not sep or "://" in address or not port.isdigit():
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise ConfigError(f"executor='ray': could not connect to Ray at {address!r}: "
                          f"{exc.strerror or exc} (is its head node up, on that port?)") from exc


def _write_probe(folder: Path) -> Path:
    """A hidden file in ``folder`` for the batch's tasks to look for (removed at its end; a
    killed driver leaves it, hidden and harmless)."""
    probe = folder / f".hapdata-probe-{os.getpid()}-{time.time_ns()}"
    try:
        probe.write_text("hapdata: a Ray batch's check that every node sees this folder\n")
    except OSError as exc:
        raise FileError(folder, f"cannot write in the output folder: "
                                f"{exc.strerror or exc}") from exc
    return probe


def _connect_ray(ray: Any, *, workers: int | None, address: str | None) -> bool:
    """Make sure Ray is initialised; True when it was started here (and is to be shut down
    here). A Ray this process already initialised is used as it is, whatever ``address``."""
    if ray.is_initialized():
        return False
    quiet: dict[str, Any] = {"include_dashboard": False, "logging_level": logging.WARNING}
    with _ray_keeps_off_sigterm(ray):
        _init_ray(ray, quiet, workers=workers, address=address)
    return True


@contextlib.contextmanager
def _ray_keeps_off_sigterm(ray: Any) -> Iterator[None]:
    """``ray.init`` in the driver makes SIGTERM raise ``SystemExit`` wherever the program is
    (``sys.exit`` from its handler: an exit 15 without a word, or a traceback from inside
    its own start-up), which :mod:`hapdata.shutdown` exists to avoid. While a command
    handles its signals, Ray's setter (a private function, looked up at each call) does
    nothing during ``init``, and the command's handler is put back after it whatever
    happened (should a newer Ray install it another way)."""
    utils = getattr(getattr(ray, "_private", None), "utils", None)
    setter = getattr(utils, "set_sigterm_handler", None)
    patched = setter is not None and shutdown.handling()
    if patched:
        utils.set_sigterm_handler = lambda _handler: None  # type: ignore[union-attr]
    try:
        yield
    finally:
        if patched:
            utils.set_sigterm_handler = setter  # type: ignore[union-attr]
        shutdown.reclaim()


def _init_ray(ray: Any, quiet: dict[str, Any], *, workers: int | None,
              address: str | None) -> None:
    if address is None and not os.environ.get("RAY_ADDRESS"):
        try:
            ray.init(num_cpus=workers or default_workers(), **quiet)
        except (ConnectionError, RuntimeError, ValueError, OSError) as exc:
            raise HapdataError(f"executor='ray': could not start a local Ray: {exc}") from exc
    else:
        where = address or os.environ.get("RAY_ADDRESS", "")
        _check_reachable(where)
        try:
            ray.init(address=address, **quiet)
        except (ConnectionError, RuntimeError, ValueError, OSError) as exc:
            raise ConfigError(f"executor='ray': could not connect to Ray at {where!r}: "
                              f"{exc}") from exc


# ---------------------------------------------------------------------------------------------
# The scheduler shared by all backends


@dataclass
class _Chunk:
    entries: list[tuple[int, Any]]  # (index, item)
    alone: bool = False  # a suspect rerun alone after the pool broke


def _stream(
    make_backend: Callable[[], _Backend],
    numbered: Iterator[tuple[int, Any]],
    *,
    total: int | None,
    chunksize: int,
    max_in_flight: int | None,
    n_slots: int | None,
    desc: str | None,
    progress: ProgressMode,
) -> Generator[Any, None, None]:
    """Submit chunks (bounded), collect their records, yield outcomes in input order."""
    if total == 0:
        return
    with Progress(total, desc=desc, mode=progress) as bar:
        backend = make_backend()
        slots = backend.workers if n_slots is None else n_slots
        window_items = chunksize * (max_in_flight or IN_FLIGHT_PER_WORKER * slots)
        if isinstance(backend, _InProcessBackend):
            window_items = chunksize  # nothing runs ahead in this process: stay lazy
        pending: dict[object, _Chunk] = {}
        suspects: deque[tuple[int, Any]] = deque()  # items of chunks a broken pool lost
        finished: dict[int, Any] = {}  # outcomes not yet yielded, by index
        next_out = 0  # index of the next outcome to yield
        pulled = 0  # items taken from the input
        exhausted = False
        completed = False
        try:
            while True:
                shutdown.check()  # before each chunk (workers=1 runs it at submit)
                if suspects:  # after a worker died: rerun its pool's items one at a time
                    if not pending:
                        chunk = _Chunk([suspects.popleft()], alone=True)
                        pending[backend.submit([chunk.entries[0][1]])] = chunk
                else:
                    while not exhausted and pulled - next_out + chunksize <= window_items:
                        entries = list(itertools.islice(numbered, chunksize))
                        if not entries:
                            exhausted = True
                            break
                        pulled += len(entries)
                        pending[backend.submit([item for _, item in entries])] = _Chunk(entries)
                if not pending:
                    break
                for handle in backend.wait(list(pending)):
                    chunk = pending.pop(handle)
                    records = backend.collect(handle, len(chunk.entries))
                    if records is None and not chunk.alone:
                        suspects.extend(chunk.entries)
                        continue
                    if records is None:
                        records = [_crashed_record()]
                    for (index, item), record in zip(chunk.entries, records, strict=True):
                        finished[index] = _outcome(index, item, record)
                    bar.update(len(records),
                               failed=sum(isinstance(r, _Error) for r in records))
                while next_out in finished:
                    yield finished.pop(next_out)
                    next_out += 1
            completed = True
        finally:
            if completed:
                backend.close()
            else:  # an interrupt, an error, or the consumer closed the iterator early
                backend.abort(list(pending))


def _crashed_record() -> _Error:
    return _Error(
        error_type="BrokenProcessPool",
        message=("the worker process died while running this item (a crash in native code, "
                 "a signal, or the out-of-memory killer); run it with workers=1 to see why"),
        expected=False, traceback=None, elapsed_s=0.0,
    )


def _outcome(index: int, item: Any, record: _Record) -> Done[Any, Any] | Failed[Any]:
    if isinstance(record, _Ok):
        return Done(index, item, record.value, record.elapsed_s, record.node)
    return Failed(index, item, record.error_type, record.message, record.expected,
                  record.traceback, record.elapsed_s, record.path, record.node)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _label(item: object) -> str:
    return _shorten(str(item) if isinstance(item, str | Path) else repr(item), _LABEL_CHARS)


def _shorten(text: str, max_chars: int) -> str:
    return text if len(text) <= max_chars else text[:max(0, max_chars - 3)] + "..."
