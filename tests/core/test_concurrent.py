"""The concurrent tasks of a run (:mod:`tcscframe.run.concurrent`) and the types they return
across the process boundary."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

from tcscframe.errors import ConfigurationError
from tcscframe.run.concurrent import WORKERS_ENV, can_fork, default_workers, run_tasks
from tcscframe.types import Certificate, LinearModel, SimulationResult, Specification

needs_fork = pytest.mark.skipif(not can_fork(), reason="forking is not available here")


def _pid():
    return os.getpid()


def test_results_come_back_in_order_from_other_processes():
    tasks = [lambda k=k: (k, os.getpid()) for k in range(5)]
    results, seconds = run_tasks(tasks, workers=2)
    assert [k for k, _pid in results] == list(range(5))
    assert len(seconds) == 5 and all(s >= 0 for s in seconds)
    if can_fork():
        assert all(pid != os.getpid() for _k, pid in results)


def test_one_worker_runs_here_one_after_the_other():
    order = []
    results, _ = run_tasks([lambda k=k: order.append(k) or os.getpid() for k in range(3)],
                           workers=1)
    assert results == [os.getpid()] * 3 and order == [0, 1, 2]


@needs_fork
def test_a_failing_task_raises_its_own_error_here():
    def broken():
        raise KeyError("the task's own error")

    with pytest.raises(KeyError, match="the task's own error"):
        run_tasks([lambda: 1, broken, lambda: 3], workers=2)


@needs_fork
def test_a_result_that_does_not_pickle_is_computed_again_here():
    results, _ = run_tasks([lambda: threading.Lock(), _pid], workers=2)
    assert type(results[0]).__name__ == "lock"  # made in this process
    assert results[1] != os.getpid()


@needs_fork
def test_a_child_that_dies_is_replaced_by_a_run_here():
    parent = os.getpid()

    def dies_in_a_child():
        if os.getpid() != parent:
            os._exit(9)  # a crash: no result, no exception
        return "ran here"

    results, _ = run_tasks([dies_in_a_child, _pid], workers=2)
    assert results[0] == "ran here"


def test_workers_from_the_environment(monkeypatch):
    monkeypatch.setenv(WORKERS_ENV, "3")
    assert default_workers() == 3
    for bad in ("two", "0", "-1", "1.5"):
        monkeypatch.setenv(WORKERS_ENV, bad)
        with pytest.raises(ConfigurationError, match=WORKERS_ENV):
            default_workers()
    monkeypatch.delenv(WORKERS_ENV)
    assert 1 <= default_workers() <= 4


def test_the_types_of_a_run_survive_pickling():
    model = LinearModel(-np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)),
                        ("a", "b"), ("u",), ("y",), name="m", metadata={"speed_states": (0,)})
    copy = pickle.loads(pickle.dumps(model))
    assert copy.metadata == {"speed_states": (0,)} and np.array_equal(copy.A, model.A)
    with pytest.raises(TypeError):
        copy.metadata["speed_states"] = (1,)
    certificate = Certificate(True, "quadratic-d-stability", Specification(0.05),
                              {"b": -1.0}, {"P": 2.0}, {"P": np.eye(2)})
    again = pickle.loads(pickle.dumps(certificate))
    assert again.margins == {"b": -1.0} and np.array_equal(again.lyapunov["P"], np.eye(2))
    run = SimulationResult(np.zeros(2), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)),
                           np.zeros((2, 0)), ("x",), ("y",), ("u",), (), {"steps": 3})
    assert pickle.loads(pickle.dumps(run)).diagnostics == {"steps": 3}


@needs_fork
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_workers_die_with_a_killed_parent(tmp_path):
    """A parent killed outright (SIGKILL: no handler, no cleanup) leaves no worker behind."""
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent(f"""
        import os, time
        from tcscframe.run.concurrent import run_tasks

        def task():
            (__import__("pathlib").Path({str(tmp_path)!r}) / f"{{os.getpid()}}.pid").touch()
            time.sleep(60)

        run_tasks([task, task], workers=2)
    """))
    parent = subprocess.Popen([sys.executable, str(script)])
    deadline = time.monotonic() + 30
    while len(list(tmp_path.glob("*.pid"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = [int(p.stem) for p in tmp_path.glob("*.pid")]
    assert len(workers) == 2
    parent.kill()
    parent.wait()
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in workers)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie (exited, not yet reaped by init) is gone for our purpose
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def test_a_bad_worker_setting_is_one_line_before_any_work(tmp_path, monkeypatch, capsys):
    from pathlib import Path

    from tcscframe.cli import main

    case = Path(__file__).resolve().parents[2] / "cases" / "kundur-open-loop.yaml"
    monkeypatch.setenv(WORKERS_ENV, "two")
    assert main(["run", str(case), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and WORKERS_ENV in err[0] and "'two'" in err[0]
    assert not (tmp_path / "out").exists()


@needs_fork
def test_a_submitted_task_starts_at_once_while_this_process_goes_on(tmp_path):
    """TaskPool: the worker starts at ``submit``, not when its result is asked for (the
    runner's open-loop simulation runs during the design)."""
    from tcscframe.run.concurrent import TaskPool

    marker = tmp_path / "started"

    def task():
        marker.touch()
        return os.getpid()

    with TaskPool(workers=2) as pool:
        handle = pool.submit(task)
        deadline = time.monotonic() + 30
        while not marker.exists() and time.monotonic() < deadline:
            time.sleep(0.01)  # this process does its own work meanwhile
        assert marker.exists()
        assert pool.result(handle) != os.getpid()
        assert pool.seconds(handle) >= 0


@needs_fork
def test_a_finished_worker_frees_its_slot_for_the_next_submit(tmp_path):
    """TaskPool: a task submitted after the workers finished starts at once, although no
    result was asked for (the runner submits the full controller's tasks after the design,
    while the open-loop simulation's worker, done during it, waits to be collected)."""
    import multiprocessing.connection

    from tcscframe.run.concurrent import TaskPool

    with TaskPool(workers=2) as pool:
        first = [pool.submit(lambda k=k: k) for k in range(2)]
        # both workers have sent their results and exited; no result() taken yet
        sentinels = [process.sentinel for _index, process in pool._running.values()]
        deadline = time.monotonic() + 30
        while sentinels and time.monotonic() < deadline:
            ready = multiprocessing.connection.wait(sentinels, timeout=1)
            sentinels = [s for s in sentinels if s not in ready]
        assert not sentinels
        marker = tmp_path / "started"
        last = pool.submit(lambda: marker.touch() or os.getpid())
        while not marker.exists() and time.monotonic() < deadline:
            time.sleep(0.01)  # this process does its own work meanwhile
        assert marker.exists()
        assert [pool.result(h) for h in first] == [0, 1]
        assert pool.result(last) != os.getpid()


def test_a_serial_pool_runs_each_task_here_when_its_result_is_asked_for():
    from tcscframe.run.concurrent import TaskPool

    order = []
    with TaskPool(workers=1) as pool:
        first = pool.submit(lambda: order.append("first") or os.getpid())
        second = pool.submit(lambda: order.append("second") or 2)
        assert order == []  # nothing ran at submit
        assert pool.result(second) == 2 and order == ["second"]
        assert pool.result(first) == os.getpid() and order == ["second", "first"]


@needs_fork
def test_leaving_the_pool_stops_its_running_and_queued_tasks(tmp_path):
    from tcscframe.run.concurrent import TaskPool

    def sleeper():
        (tmp_path / f"{os.getpid()}.pid").touch()
        time.sleep(60)

    with TaskPool(workers=1 + 1) as pool:
        for _ in range(3):  # two start, the third waits in the queue
            pool.submit(sleeper)
        deadline = time.monotonic() + 30
        while len(list(tmp_path.glob("*.pid"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
    started = [int(p.stem) for p in tmp_path.glob("*.pid")]
    assert len(started) == 2  # the queued one never started
    assert not any(_alive(pid) for pid in started)


_SIGNAL_DURING_A_FORK = """
import multiprocessing, os, signal, sys, threading, time
from tcscframe.run.concurrent import TaskPool

folder, thread = sys.argv[1], sys.argv[2] == "thread"
if thread:  # alive and not blocking the signal, as the BLAS library's threads at a first fork
    threading.Thread(target=threading.Event().wait, daemon=True).start()
forks = [0]

def hook():
    forks[0] += 1
    if forks[0] == 2:  # while the second worker is forked
        os.kill(os.getpid(), signal.SIGINT)

os.register_at_fork(before=hook)

def task():
    open(os.path.join(folder, f"{os.getpid()}.pid"), "w").close()
    time.sleep(60)

try:
    with TaskPool(workers=2) as pool:
        pool.submit(task)
        pool.submit(task)
        pool.result(0)
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted;", len(multiprocessing.active_children()), "left")
"""


@needs_fork
@pytest.mark.parametrize("thread", ["thread", "no-thread"])
def test_a_signal_during_a_fork_stops_the_pool_with_every_worker(tmp_path, thread):
    """SIGINT while the pool forks its second worker: raised once the fork is done, after that
    worker is the pool's, so leaving the pool stops both. Also when another thread is alive
    (the signal goes to it, and Python would run the handler inside the fork, where it was
    printed as "Exception ignored" and the tasks went on)."""
    done = subprocess.run([sys.executable, "-c", _SIGNAL_DURING_A_FORK, str(tmp_path), thread],
                          capture_output=True, text=True, timeout=50)
    assert done.stdout.strip() == "interrupted; 0 left", done.stdout + done.stderr
    assert "Exception ignored" not in done.stderr, done.stderr
    started = [int(p.stem) for p in tmp_path.glob("*.pid")]
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in started) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in started)


_SIGNAL_WHILE_A_RESULT_IS_READ = """
import multiprocessing, multiprocessing.connection, os, sys
from tcscframe.run.concurrent import TaskPool

reads, receive = [0], multiprocessing.connection.Connection._recv

def interrupted_receive(self, size, *args):
    reads[0] += 1
    if reads[0] == 2:  # the header is read; the worker is still writing the rest
        raise KeyboardInterrupt
    return receive(self, size, *args)

multiprocessing.connection.Connection._recv = interrupted_receive
try:
    with TaskPool(workers=2) as pool:
        pool.result(pool.submit(lambda: b"x" * 50_000_000))  # far more than a pipe holds
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted;", len(multiprocessing.active_children()), "left")
"""


@needs_fork
def test_a_signal_while_a_result_is_read_stops_its_worker_too():
    """Ctrl-C while a large result is read: its worker, still writing, is stopped when the
    pool is left (it used to be dropped from the pool first, and left blocked on the pipe)."""
    done = subprocess.run([sys.executable, "-c", _SIGNAL_WHILE_A_RESULT_IS_READ],
                          capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "interrupted; 0 left", done.stdout + done.stderr


_SIGTERM_AS_A_WORKER_EXITS = """
import multiprocessing.util, os, signal
from tcscframe.run.concurrent import run_tasks

def terminated(signum, frame):  # as the command line's handler: SIGTERM unwinds
    raise KeyboardInterrupt("terminated")

signal.signal(signal.SIGTERM, terminated)
exit_function = multiprocessing.util._exit_function

def terminated_on_the_way_out(*args, **kwargs):  # in a worker, after its result was sent
    os.kill(os.getpid(), signal.SIGTERM)
    return exit_function(*args, **kwargs)

multiprocessing.util._exit_function = terminated_on_the_way_out  # what a worker's exit calls
print(run_tasks([lambda: 1, lambda: 2], workers=2)[0])
"""


@needs_fork
def test_a_sigterm_as_a_worker_exits_is_quiet():
    """The pool's SIGTERM reaching a worker that has sent its result and is exiting: no
    traceback of multiprocessing's bootstrap (seen in a loop of signals at phase boundaries:
    ``Process ForkProcess-1: Traceback ... _run_finalizers ... Terminated``)."""
    done = subprocess.run([sys.executable, "-c", _SIGTERM_AS_A_WORKER_EXITS],
                          capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "[1, 2]", done.stdout + done.stderr
    assert "Traceback" not in done.stderr, done.stderr
