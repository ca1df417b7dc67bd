"""``hapdata train --nproc N``: the ranks of one run as processes of this machine, started,
watched and stopped together.

:func:`run_ranks` starts ``N`` processes (the ``spawn`` start method: a fresh interpreter
each, as CUDA requires), which meet in a rendezvous file of a temporary folder
(``file://``, no port to pick) and run ``target(world, init_method, payload, send)``.
Rank 0's ``send`` passes messages (the epoch records) to this process, which hands them to
``on_message`` as they come; rank 0's return value is :func:`run_ranks`' value.

Stopping, as the executor's workers stop (``hapdata.executor``): the ranks ignore Ctrl-C
(the terminal sends it to the whole process group; this process decides) and unwind on
SIGTERM. When this process is interrupted (Ctrl-C or SIGTERM: the ``hapdata`` command's
stop request, which the wait for the ranks looks at, :mod:`hapdata.shutdown`), when a rank
fails or when a rank dies, the other ranks get SIGTERM and, ``GRACE_S`` later, SIGKILL — a
rank blocked in a collective that waits for a dead peer does not run Python code again, so
it is killed. A rank whose parent is gone (this process killed outright) stops itself the
same way (``_watch_parent``). No rank outlives the run.

A rank's :class:`~hapdata.errors.HapdataError` (a bad option, a damaged file) is raised
here again as it was, so ``hapdata train --nproc 2`` reports it in the same one line as a
single process; any other failure is a :class:`RankFailedError`, its traceback printed on
stderr by the rank.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable
from multiprocessing import connection as mp_connection
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from types import FrameType
from typing import Any, TypeVar, cast

from hapdata import shutdown
from hapdata.errors import HapdataError
from hapdata.train.parallel.distributed import World

PayloadT = TypeVar("PayloadT")
ResultT = TypeVar("ResultT")

GRACE_S = 2.0
"""Seconds the ranks get to unwind after SIGTERM before they are killed."""

Send = Callable[[object], None]
"""What a rank calls to pass a message to the launching process."""


class RankFailedError(HapdataError):
    """A rank of a run failed otherwise than with a hapdata error (a bug, or a process
    killed by the system); the message says which rank and how."""


def run_ranks(target: Callable[[World, str, PayloadT, Callable[[object], None]], ResultT],
              payload: PayloadT, nproc: int, *,
              on_message: Callable[[Any], None] | None = None) -> ResultT:
    """Run ``target`` on ranks ``0..nproc-1`` of this machine; return rank 0's value (see
    the module docstring). ``target`` and ``payload`` must be picklable."""
    ctx = mp.get_context("spawn")
    procs: list[BaseProcess] = []
    with tempfile.TemporaryDirectory(prefix="hapdata-ranks-") as tmp:
        init_method = f"file://{tmp}/rendezvous"
        try:
            conns: list[Connection] = []
            for rank in range(nproc):
                receive, send = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_rank_process, name=f"hapdata-rank-{rank}",
                                   args=(target, payload, World(rank, nproc, rank, nproc),
                                         init_method, send))
                proc.start()
                send.close()  # (the rank's end: EOF here once the rank has gone)
                procs.append(proc)
                conns.append(receive)
            return cast(ResultT, _supervise(procs, conns, on_message))
        finally:
            _stop(procs)


def _supervise(procs: list[BaseProcess], conns: list[Connection],
               on_message: Callable[[Any], None] | None) -> Any:
    """Relay rank 0's messages until every rank has ended; the first failure stops all."""
    rank_of = {id(c): r for r, c in enumerate(conns)}
    live = list(conns)
    finished: set[int] = set()
    result: Any = None
    while live:
        ready_now = mp_connection.wait(live, timeout=shutdown.POLL_S)
        if not ready_now:
            shutdown.check()  # (a stop request: the finally of run_ranks stops the ranks)
        for ready in ready_now:
            conn = cast(Connection, ready)  # (wait returns what it was given)
            rank = rank_of[id(conn)]
            try:
                kind, value = conn.recv()
            except EOFError:
                live.remove(conn)
                procs[rank].join(GRACE_S)
                if rank not in finished:
                    code = procs[rank].exitcode
                    raise RankFailedError(f"rank {rank} of {len(procs)} ended (exit code "
                                          f"{code}) before the run was over") from None
                continue
            if kind == "message" and on_message is not None:
                on_message(value)
            elif kind == "done":
                finished.add(rank)
                if rank == 0:
                    result = value
            elif kind == "error":
                raise value
            elif kind == "crash":
                raise RankFailedError(f"rank {rank} of {len(procs)} failed: {value} (its "
                                      f"traceback is above)")
    return result


def _stop(procs: list[BaseProcess]) -> None:
    """SIGTERM to every rank still running, SIGKILL to those left after ``GRACE_S``."""
    running = [p for p in procs if p.is_alive()]
    for proc in running:
        proc.terminate()
    deadline = time.monotonic() + GRACE_S
    for proc in running:
        proc.join(max(0.0, deadline - time.monotonic()))
    for proc in running:
        if proc.is_alive():
            proc.kill()
            proc.join()


# --- in a rank ----------------------------------------------------------------------------

def _rank_process(target: Callable[[World, str, Any, Send], Any], payload: Any,
                  world: World, init_method: str, conn: Connection) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    parent = mp.parent_process()
    if parent is not None:
        threading.Thread(target=_watch_parent, args=(parent.sentinel,), daemon=True,
                         name="hapdata-parent-watch").start()
    code = 1
    try:
        value = target(world, init_method, payload, lambda m: conn.send(("message", m)))
        conn.send(("done", value if world.main else None))
        code = 0
    except HapdataError as exc:  # reported by the parent, as one line
        conn.send(("error", exc))
    # Whatever else a rank raises must reach the parent as a failure of that rank (the
    # parent then stops the others); KeyboardInterrupt and SystemExit (SIGTERM) are not
    # Exceptions and end the rank as they should.
    except Exception as exc:  # noqa: BLE001
        traceback.print_exc(file=sys.stderr)
        conn.send(("crash", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()
    sys.exit(code)


def _watch_parent(sentinel: int) -> None:
    """When the parent is gone, stop as it would have stopped this rank: SIGTERM to the
    main thread (unwind), and the end of the process ``GRACE_S`` later."""
    mp_connection.wait([sentinel])
    main = threading.main_thread().ident
    if main is not None:
        signal.pthread_kill(main, signal.SIGTERM)
    time.sleep(GRACE_S)
    os._exit(128 + signal.SIGTERM)


def _exit_on_sigterm(signum: int, _frame: FrameType | None) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a second one ends the rank outright
    raise SystemExit(128 + signum)
