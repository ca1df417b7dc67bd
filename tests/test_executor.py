"""hapdata.executor: same outcomes in the same order in-process, in a pool and on Ray;
failures collected per item; bounded in flight; interrupts stop the workers."""

from __future__ import annotations

import os
import re
import signal
import socket
import sys
import threading
import time
from collections.abc import Iterator
from functools import partial
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from hapdata import __version__, executor
from hapdata.command_report import Failure, Report
from hapdata.errors import ConfigError, MissingDependencyError
from hapdata.executor import BatchReport, Done, Failed, iter_batch, run_batch
from tests import executor_jobs as jobs

N_ITEMS = 40


def _normalised(report: BatchReport[Any, Any]) -> list[tuple[Any, ...]]:
    """Outcomes without what differs between runs (timings, traceback text)."""
    rows: list[tuple[Any, ...]] = []
    for o in report.outcomes:
        if isinstance(o, Done):
            rows.append(("done", o.index, o.item, o.value))
        else:
            rows.append(("failed", o.index, o.item, o.error_type, o.message, o.expected))
    return rows


def _expected_fail_some(n: int) -> list[tuple[Any, ...]]:
    """What ``jobs.fail_some`` gives for ``range(n)``, computed in this process."""
    return _normalised(run_batch(jobs.fail_some, range(n), workers=1, progress="never"))


def _wait_dead(pids: list[int], timeout_s: float = 10.0) -> list[int]:
    """The pids still alive after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    alive = pids
    while alive and time.monotonic() < deadline:
        alive = [p for p in alive if _alive(p)]
        time.sleep(0.05)
    return alive


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


# --------------------------------------------------------------------------------------------
# Local: in-process and pool


@pytest.mark.parametrize("workers", [1, 2])
def test_results_in_input_order(workers: int) -> None:
    # shuffled_square finishes items out of order in a pool
    report = run_batch(jobs.shuffled_square, range(N_ITEMS), workers=workers, progress="never")
    assert report.done == [x * x for x in range(N_ITEMS)]
    assert [o.index for o in report.outcomes] == list(range(N_ITEMS))
    assert [o.item for o in report.outcomes] == list(range(N_ITEMS))
    assert (report.n_done, report.n_failed, len(report)) == (N_ITEMS, 0, N_ITEMS)
    assert report.wall_s > 0
    assert report.summary().startswith(f"{N_ITEMS} done, 0 failed in ")


@pytest.mark.parametrize("chunksize", [1, 3, 64])
def test_chunks_give_the_same_outcomes(chunksize: int) -> None:
    report = run_batch(jobs.fail_some, range(N_ITEMS), workers=2, chunksize=chunksize,
                       progress="never")
    assert _normalised(report) == _expected_fail_some(N_ITEMS)


def test_workers_1_runs_in_this_process_and_workers_2_does_not() -> None:
    assert set(run_batch(jobs.pid, range(4), workers=1, progress="never").done) == {os.getpid()}
    pool_pids = set(run_batch(jobs.pid, range(8), workers=2, progress="never").done)
    assert os.getpid() not in pool_pids
    assert 1 <= len(pool_pids) <= 2


def test_default_workers_on_one_cpu_run_in_this_process(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(executor, "default_workers", lambda: 1)
    assert set(run_batch(jobs.pid, range(3), progress="never").done) == {os.getpid()}


def test_pool_workers_limit_numeric_threads() -> None:
    # The forkserver's environment is this process's when it started: unchanged in tests.
    expected = os.environ.get("OMP_NUM_THREADS", "1")
    assert run_batch(jobs.thread_env, range(2), workers=2, progress="never").done == [expected] * 2


@pytest.mark.parametrize("workers", [1, 2])
def test_failures_are_collected_and_the_rest_kept(workers: int) -> None:
    report = run_batch(jobs.fail_some, range(N_ITEMS), workers=workers, progress="never")
    by_index = {o.index: o for o in report.outcomes}
    assert len(by_index) == N_ITEMS

    ingest = by_index[3]
    assert isinstance(ingest, Failed)
    assert (ingest.error_type, ingest.expected, ingest.traceback) == ("IngestError", True, None)
    assert (ingest.message, ingest.path) == ("item3.bag: truncated before the footer",
                                             "item3.bag")
    # the message names the file: the item (here an int) is not repeated
    assert ingest.describe() == "item3.bag: truncated before the footer (IngestError)"

    missing = by_index[4]
    assert isinstance(missing, Failed)
    assert (missing.error_type, missing.expected) == ("FileNotFoundError", True)

    bug = by_index[6]
    assert isinstance(bug, Failed)
    assert (bug.error_type, bug.expected) == ("ZeroDivisionError", False)
    assert bug.traceback is not None
    assert "fail_some" in bug.traceback
    assert "ZeroDivisionError" in bug.traceback
    assert bug.path is None
    assert bug.describe() == "6: integer division or modulo by zero (ZeroDivisionError)"

    multiline = by_index[10]
    assert isinstance(multiline, Failed)
    assert (multiline.error_type, multiline.message) == ("ValueError", "bad value on line 10")

    failed = {i for i in range(N_ITEMS) if i % 5 == 3 or i == 4 or i % 7 == 6 or i % 11 == 10}
    assert [f.index for f in report.failed] == sorted(failed)
    assert report.done == [i * i for i in range(N_ITEMS) if i not in failed]
    assert report.n_failed == len(failed)

    summary = report.summary(max_failures=2)
    assert summary.startswith(f"{N_ITEMS - len(failed)} done, {len(failed)} failed in ")
    assert " s: item3.bag: truncated before the footer (IngestError); " in summary
    assert f"and {len(failed) - 2} more." in summary
    assert "unexpected" in summary


@pytest.mark.parametrize("chunksize", [1, 4])
def test_a_dead_worker_fails_only_its_item(chunksize: int) -> None:
    # the pool breaks for every chunk in it; those items are rerun alone to find the culprit
    report = run_batch(jobs.crash_on_three, range(12), workers=2, chunksize=chunksize,
                       progress="never")
    assert [f.index for f in report.failed] == [3]
    crash = report.failed[0]
    assert (crash.error_type, crash.expected) == ("BrokenProcessPool", False)
    assert "worker process died" in crash.message
    assert report.done == [x for x in range(12) if x != 3]


def test_a_value_that_cannot_travel_back_fails_its_item() -> None:
    report = run_batch(jobs.unpicklable_on_two, range(5), workers=2, progress="never")
    assert [f.index for f in report.failed] == [2]
    assert report.failed[0].expected is False
    assert report.done == [0, 1, 3, 4]


def test_an_item_that_cannot_be_sent_fails_alone() -> None:
    report = run_batch(jobs.echo, [1, threading.Lock(), 3], workers=2, progress="never")
    assert [f.index for f in report.failed] == [1]
    assert report.failed[0].expected is False
    assert report.done == [1, 3]


def test_fn_that_cannot_be_pickled_is_refused_before_any_work() -> None:
    with pytest.raises(ConfigError, match="top-level function"):
        run_batch(lambda x: x, range(3), workers=2)
    # in this process anything callable goes, and a partial of a top-level function anywhere
    assert run_batch(lambda x: x + 1, range(3), workers=1, progress="never").done == [1, 2, 3]
    assert run_batch(partial(divmod, 7), [2, 3], workers=2, progress="never").done == [(3, 1),
                                                                                     (2, 1)]


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"workers": 0}, "workers"),
        ({"chunksize": 0}, "chunksize"),
        ({"max_in_flight": 0}, "max_in_flight"),
        ({"executor": "dask"}, "executor"),
        ({"address": "auto"}, "address"),
        ({"progress": "sometimes"}, "progress"),
    ],
)
def test_invalid_options_are_config_errors(options: dict[str, Any], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        run_batch(jobs.square, range(3), **options)


def test_no_items_starts_nothing() -> None:
    report: BatchReport[int, int] = run_batch(jobs.square, [], workers=2, progress="always")
    assert (len(report), report.done, report.failed) == (0, [], [])
    assert report.summary().startswith("0 done, 0 failed")


def _counting(n: int, consumed: list[int], ahead: list[int]) -> Iterator[int]:
    """Items 0..n-1; notes, at each pull, how many items are pulled but not yet consumed."""
    for i in range(n):
        ahead.append(i - len(consumed))
        yield i


@pytest.mark.parametrize(("workers", "chunksize", "max_in_flight", "n"),
                         [(1, 1, None, 10_000), (2, 1, 3, 300), (2, 4, 2, 300)])
def test_in_flight_is_bounded(workers: int, chunksize: int, max_in_flight: int | None,
                              n: int) -> None:
    consumed: list[int] = []
    ahead: list[int] = []
    outcomes = iter_batch(jobs.square, _counting(n, consumed, ahead), workers=workers,
                          chunksize=chunksize, max_in_flight=max_in_flight, progress="never")
    for outcome in outcomes:
        assert isinstance(outcome, Done)
        assert outcome.index == len(consumed)
        consumed.append(outcome.value)
    assert consumed == [i * i for i in range(n)]
    window = chunksize * (max_in_flight or 1)  # in this process: one item at a time
    assert max(ahead) < window
    assert max(ahead) >= window - chunksize  # and the window is used


def test_a_slow_first_item_does_not_let_the_pool_run_away() -> None:
    consumed: list[int] = []
    ahead: list[int] = []
    items = ((0.5 if i == 0 else 0.0, i) for i in _counting(50, consumed, ahead))
    for outcome in iter_batch(jobs.sleep_then_echo, items, workers=2, max_in_flight=4,
                              progress="never"):
        assert outcome.index == len(consumed)
        consumed.append(outcome.index)
    assert consumed == list(range(50))
    assert max(ahead) < 4


def test_closing_the_iterator_early_stops_the_workers(tmp_path: Path) -> None:
    outcomes = iter_batch(jobs.linger_unless_first, ((tmp_path, i) for i in range(20)),
                          workers=2, progress="never")
    first = next(outcomes)
    assert isinstance(first, Done)
    pids = _pids_when_lingering(tmp_path, 2)
    start = time.monotonic()
    outcomes.close()
    assert time.monotonic() - start < executor.INTERRUPT_GRACE_S + 3
    assert _wait_dead(pids) == []


def _pids_when_lingering(folder: Path, n: int, timeout_s: float = 20.0) -> list[int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        pids = [int(p.stem) for p in folder.glob("*.pid")]
        if len(pids) >= n:
            return pids
        time.sleep(0.02)
    raise AssertionError(f"fewer than {n} workers started lingering in {timeout_s} s")


@pytest.fixture
def ctrl_c_interrupts() -> Iterator[None]:
    """SIGINT raises KeyboardInterrupt here, however pytest was launched: a background job
    of a non-interactive shell starts with SIGINT ignored, and Python keeps it ignored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.mark.usefixtures("ctrl_c_interrupts")
def test_ctrl_c_cancels_the_batch_and_stops_the_workers(tmp_path: Path) -> None:
    def interrupt_when_workers_linger() -> None:
        try:
            _pids_when_lingering(tmp_path, 2)
        finally:  # interrupt in any case: the batch would take 25 minutes
            os.kill(os.getpid(), signal.SIGINT)  # what Ctrl-C does to the parent

    timer = threading.Thread(target=interrupt_when_workers_linger, daemon=True)
    timer.start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_batch(jobs.linger, [(tmp_path, i) for i in range(100)], workers=2,
                  progress="never")
    assert time.monotonic() - start < 20  # the items sleep 30 s each
    timer.join(5)
    pids = [int(p.stem) for p in tmp_path.glob("*.pid")]
    assert len(pids) >= 2
    assert _wait_dead(pids) == []
    # SIGTERM unwound the items (their finally blocks ran) before any SIGKILL
    assert {int(p.name.split(".")[0]) for p in tmp_path.glob("*.cleaned")} >= set(pids)


def test_a_worker_pool_keeps_its_processes_across_batches() -> None:
    with executor.WorkerPool(2) as pool:
        first = run_batch(jobs.fail_some, range(N_ITEMS), pool=pool, progress="never")
        pids = [set(run_batch(jobs.pid, range(8), pool=pool, progress="never").done)
                for _ in range(3)]
    assert _normalised(first) == _expected_fail_some(N_ITEMS)
    served = set().union(*pids)
    assert os.getpid() not in served
    # The same two processes served every batch (which of them takes the tiny jobs of one
    # batch is up to the scheduler: a pool made anew per batch would show 3 pids or more).
    assert len(served) <= 2
    assert _wait_dead(sorted(served)) == []  # and stopped with the pool


def test_a_worker_pool_replaces_a_dead_worker_and_goes_on() -> None:
    with executor.WorkerPool(2) as pool:
        report = run_batch(jobs.crash_on_three, range(8), pool=pool, progress="never")
        after = run_batch(jobs.square, range(6), pool=pool, progress="never")
    assert [f.index for f in report.failed] == [3]
    assert after.done == [x * x for x in range(6)]


def test_a_worker_pool_of_one_runs_in_this_process() -> None:
    with executor.WorkerPool(1) as pool:
        assert set(run_batch(jobs.pid, range(3), pool=pool, progress="never").done) == \
            {os.getpid()}


def test_a_worker_pool_is_used_open_and_alone() -> None:
    pool = executor.WorkerPool(2)
    with pytest.raises(ConfigError, match="not open"):
        run_batch(jobs.square, range(2), pool=pool, progress="never")
    with pool, pytest.raises(ConfigError, match="leave executor, workers and address"):
        run_batch(jobs.square, range(2), pool=pool, workers=2, progress="never")
    with pytest.raises(ConfigError, match="address: only for"):
        executor.WorkerPool(2, address="auto")


def test_ctrl_c_in_this_process_propagates() -> None:
    with pytest.raises(KeyboardInterrupt):
        run_batch(jobs.interrupt_on_two, range(5), workers=1, progress="never")


def test_progress_is_drawn_on_stderr_when_asked(capsys: pytest.CaptureFixture[str]) -> None:
    run_batch(jobs.fail_some, range(10), workers=1, desc="ingest", progress="always")
    err = capsys.readouterr().err
    assert "ingest" in err
    assert "10/10" in err
    assert "4 failed" in err  # 3, 4, 6, 8


@pytest.mark.parametrize("progress", ["auto", "never", False, True])
def test_progress_is_silent_off_a_terminal(progress: Any,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    run_batch(jobs.square, range(10), workers=1, desc="ingest", progress=progress)
    assert capsys.readouterr().err == ""


def test_summary_of_a_constructed_report() -> None:
    outcomes: tuple[Done[str, int] | Failed[str], ...] = (
        Done(0, "a.bag", 1, 0.1),
        Failed(1, "b.bag", "IngestError", "b.bag: no /tf topic", True),
        Failed(2, "c.bag", "RuntimeError", "", False, "Traceback ..."),
        Failed(3, "d.bag", "OSError", "x" * 1000, True),
    )
    report = BatchReport(outcomes, wall_s=2.04)
    assert report.summary() == (
        "1 done, 3 failed in 2.0 s: b.bag: no /tf topic (IngestError); c.bag: RuntimeError; "
        f"d.bag: {'x' * 297}... (OSError). 1 of them unexpected (a bug, or a worker process "
        "that died); their tracebacks are in the report."
    )
    assert "(IngestError); and 2 more. 1 of them" in report.summary(max_failures=1)
    by_path = Failed(4, ("e", 3), "IngestError", "/data/e.bag: bad", True, path="/data/e.bag")
    assert by_path.describe() == "/data/e.bag: bad (IngestError)"
    assert by_path.describe(max_chars=10) == "('e', 3): /data/e... (IngestError)"
    no_failure = BatchReport((Done(0, "a", 1, 0.0),), wall_s=0.25)
    assert no_failure.summary() == "1 done, 0 failed in 0.2 s."


def test_a_batch_report_is_a_report() -> None:
    outcomes: tuple[Done[str, int] | Failed[str], ...] = (
        Done(0, "a.bag", 1, 0.1),
        Failed(1, "b.bag", "IngestError", "b.bag: no /tf topic", True),
        Failed(2, "c.bag", "RuntimeError", "", False, "Traceback ..."),
    )
    report = BatchReport(outcomes, wall_s=2.04)
    assert isinstance(report, Report)
    assert report.ok is False
    assert (report.done, report.n_done, report.n_failed) == ([1], 1, 2)
    assert [f.index for f in report.failed] == [1, 2]
    assert report.failures == (Failure("b.bag", "b.bag: no /tf topic (IngestError)"),
                               Failure("c.bag", "c.bag: RuntimeError"))
    assert report.failed[0].failure("/data/b.bag").item == "/data/b.bag"
    assert report.summary_lines() == [report.summary()]
    empty: BatchReport[str, int] = BatchReport((), wall_s=0.0)
    assert empty.ok
    assert empty.failures == ()


def test_missing_ray_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # what an environment without Ray looks like
    with pytest.raises(MissingDependencyError, match=r"pip install 'hapdata\[ray\]'") as info:
        iter_batch(jobs.square, range(3), executor="ray")  # before any work starts
    assert info.value.package == "ray"


# --------------------------------------------------------------------------------------------
# Ray (one local Ray for the module)


@pytest.fixture(scope="module")
def ray_session() -> Iterator[ModuleType]:
    """A local Ray with 2 CPUs, started the way ``executor="ray"`` starts one."""
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'hapdata[ray]')")
    if ray.is_initialized():
        ray.shutdown()
    assert executor._connect_ray(ray, workers=2, address=None)
    yield ray
    ray.shutdown()


def test_ray_gives_the_local_outcomes(ray_session: ModuleType) -> None:
    report = run_batch(jobs.shuffled_square, range(N_ITEMS), executor="ray", progress="never")
    assert report.done == [x * x for x in range(N_ITEMS)]
    failing = run_batch(jobs.fail_some, range(N_ITEMS), executor="ray", workers=2,
                        chunksize=3, progress="never")
    assert _normalised(failing) == _expected_fail_some(N_ITEMS)
    bug = failing.outcomes[6]
    assert isinstance(bug, Failed)
    assert bug.traceback is not None
    assert "ZeroDivisionError" in bug.traceback
    assert ray_session.is_initialized()  # a Ray that was running is left running


def test_ray_item_that_cannot_be_sent_fails_alone(ray_session: ModuleType) -> None:
    report = run_batch(jobs.echo, [1, threading.Lock(), 3], executor="ray", progress="never")
    assert [f.index for f in report.failed] == [1]
    assert report.done == [1, 3]


def test_ray_worker_pool_uses_the_running_ray(ray_session: ModuleType) -> None:
    with executor.WorkerPool(executor="ray") as pool:
        a = run_batch(jobs.square, range(10), pool=pool, progress="never")
        b = run_batch(jobs.square, range(10), pool=pool, progress="never")
    assert a.done == b.done == [x * x for x in range(10)]
    assert ray_session.is_initialized()  # the pool did not start it, so it leaves it up


def test_ray_in_flight_is_bounded(ray_session: ModuleType) -> None:
    consumed: list[int] = []
    ahead: list[int] = []
    for outcome in iter_batch(jobs.square, _counting(60, consumed, ahead), executor="ray",
                              workers=2, max_in_flight=3, progress="never"):
        assert isinstance(outcome, Done)
        consumed.append(outcome.value)
    assert consumed == [i * i for i in range(60)]
    assert max(ahead) < 3


def test_ray_tasks_run_in_the_drivers_folder_and_name_their_node(
        ray_session: ModuleType, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out").mkdir()
    report = run_batch(jobs.working_folder, range(3), executor="ray", progress="never",
                       shared_dir="out")
    assert report.done == [str(tmp_path)] * 3
    assert not list((tmp_path / "out").iterdir())  # the probe is gone with the batch
    node = ray_session.get_runtime_context().get_node_id()
    assert {o.node for o in report.outcomes} == {node}
    assert {o.node for o in run_batch(jobs.square, range(3), progress="never").outcomes} \
        == {None}


@pytest.mark.parametrize(("driver", "message"), [
    (executor._Driver("/no/such/folder", __version__, "out/.hapdata-probe-1"),
     r"node .* does not see the folder out as the driver does \(the file the driver put "
     r"there is missing; nor has it the driver's working folder /no/such/folder\): outputs "
     r"must be on storage every node mounts at the same path"),
    (executor._Driver("/", __version__, "/no/such/folder/.hapdata-probe-1"),
     r"does not see the folder /no/such/folder as the driver does \(the file the driver put "
     r"there is missing\): outputs must be on storage"),
    (executor._Driver("/", "0.0.0-other"),
     rf"runs hapdata {__version__}, the driver 0.0.0-other: install the same "
     r"hapdata on every node"),
])
def test_a_node_that_cannot_run_the_drivers_work_fails_its_items_saying_why(
        ray_session: ModuleType, driver: Any, message: str) -> None:
    task = ray_session.remote(executor._run_ray_chunk)
    records = ray_session.get(task.remote(driver, jobs.square, [1, 2]))
    assert len(records) == 2
    for record in records:
        assert record.error_type == "ConfigError"
        assert record.expected
        assert re.search(message, record.message), record.message


def test_a_ray_address_nobody_listens_on_fails_at_once() -> None:
    # What _connect_ray checks before ray.init, which would retry such an address for
    # minutes (a Ray already initialised here, as in this module, is used as it is).
    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.monotonic()
    with pytest.raises(ConfigError, match=rf"could not connect to Ray at '127.0.0.1:{port}': "
                                          r".*\(is its head node up, on that port\?\)"):
        executor._check_reachable(f"127.0.0.1:{port}")
    assert time.monotonic() - start < executor.CONNECT_TIMEOUT_S
    for resolved_by_ray in ("auto", "ray://head:10001", "local", ""):
        executor._check_reachable(resolved_by_ray)
