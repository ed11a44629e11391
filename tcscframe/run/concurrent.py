"""Independent tasks of a run, side by side on the machine's cores.

After the reduction, the verification of each controller and each nonlinear simulation depend
on nothing but the earlier stages' outputs: on the paper case they are six tasks of 0.1-3 s.
:func:`run_tasks` runs such tasks in forked worker processes, at most ``workers`` at a time,
and returns their results in order.

Why not :class:`concurrent.futures.ProcessPoolExecutor`: it pickles the callables, and a task
here closes over the run's context (the experiment, the registry, plants with their cached
equilibria), which need not be picklable and would be rebuilt in every worker. A forked child
shares them as they are; only its result travels back, pickled, through a pipe. Forking is
available on POSIX only; elsewhere, in a daemonic process (a worker of a process pool, which
may not have children), for a single task or with ``workers <= 1`` the tasks run one after the
other in this process. A task whose child fails in any way (an exception, a result that does
not pickle, a crash) is run again here, so that its error is raised exactly as in a serial
run, with its traceback — except SIGINT and SIGTERM: a worker they reach stops the run as they
would stop this process, and a signal arriving during a fork is held until the fork is done
(:func:`signals_deferred`), never lost.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import threading
import time
from typing import Callable, Sequence

#: Environment variable that sets the number of worker processes (``1``: serial).
WORKERS_ENV = "TCSCFRAME_WORKERS"

#: Seconds a stopped worker gets to unwind before it is killed.
_GRACE_S = 2.0

#: Default cap on worker processes: the tasks of a run are few, and each holds a copy of the
#: run's memory.
MAX_DEFAULT_WORKERS = 4


def default_workers() -> int:
    """``TCSCFRAME_WORKERS`` if set, else the cores this process may use (at most
    :data:`MAX_DEFAULT_WORKERS`).

    Raises
    ------
    ConfigurationError
        ``TCSCFRAME_WORKERS`` is not a whole number >= 1.
    """
    value = os.environ.get(WORKERS_ENV, "").strip()
    if value:
        try:
            workers = int(value)
        except ValueError:
            workers = 0
        if workers < 1:
            from ..errors import ConfigurationError

            raise ConfigurationError([(WORKERS_ENV, None, "", f"must be a whole number >= 1 "
                                       f"(1: one task after the other), got {value!r}")])
        return workers
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(cores, MAX_DEFAULT_WORKERS))


def can_fork() -> bool:
    """True where :func:`run_tasks` may fork: a POSIX platform other than macOS (where
    forking a process that has used system frameworks is unsafe) and not a daemonic process."""
    return (sys.platform.startswith("linux") or sys.platform.startswith("freebsd")) and \
        not multiprocessing.current_process().daemon


def _die_with_parent():
    """Ask Linux to send SIGTERM to this worker when its parent dies (``prctl
    PR_SET_PDEATHSIG``): a parent killed outright (SIGKILL, or SIGTERM without a handler, as in
    a script calling :func:`tcscframe.pipeline.run_experiment`) then leaves no worker computing
    for nobody. Best effort: elsewhere the worker ends when it next writes to the closed pipe."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


#: Signals that interrupt a run (Ctrl-C; SIGTERM, raised as :class:`~tcscframe.errors.Terminated`).
INTERRUPTS = frozenset({signal.SIGINT, signal.SIGTERM})
_INTERRUPTED = "interrupted"


@contextlib.contextmanager
def signals_deferred():
    """Hold SIGINT and SIGTERM for the block (a fork): a signal arriving meanwhile is delivered
    when the block ends, in the parent, at a point where it unwinds the run. Delivered inside
    the fork it would be raised in an at-fork handler (logging's ``_releaseLock``), where
    Python only prints "Exception ignored" and the run goes on."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, INTERRUPTS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def interruption(signum: int) -> KeyboardInterrupt:
    """The exception that unwinds a run stopped by ``signum`` (SIGINT: Ctrl-C)."""
    from ..errors import Terminated

    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def _child(task, connection, parent: int):
    try:
        _child_work(task, connection, parent)
    except BaseException:  # noqa: BLE001 - a second signal while reporting the first: quiet
        os._exit(1)


def _child_work(task, connection, parent: int):
    try:
        # held during the fork (signals_deferred): from here on they interrupt the task
        signal.pthread_sigmask(signal.SIG_UNBLOCK, INTERRUPTS)
        _die_with_parent()
        if os.getppid() != parent:  # the parent died before the request took effect
            os._exit(1)
        started = time.perf_counter()
        value = task()
        connection.send((True, value, time.perf_counter() - started))
    except KeyboardInterrupt as exc:  # the run is being stopped: say so, no traceback
        signal.pthread_sigmask(signal.SIG_BLOCK, INTERRUPTS)  # the parent's SIGTERM may follow
        try:
            connection.send((_INTERRUPTED, getattr(exc, "signum", signal.SIGINT), 0.0))
        except Exception:  # noqa: BLE001 - a broken pipe: the parent is stopping already
            pass
    except BaseException:  # noqa: BLE001 - the parent re-runs the task to raise it properly
        try:
            connection.send((False, None, 0.0))
        except Exception:  # noqa: BLE001 - a broken pipe: the parent sees EOF
            pass
    finally:
        connection.close()


class _Failed:
    """Marks a task whose child did not deliver a result."""


def run_tasks(tasks: Sequence[Callable[[], object]], workers: int | None = None
              ) -> tuple[list, list[float]]:
    """Run zero-argument callables, at most ``workers`` at a time in forked processes.

    Parameters
    ----------
    tasks : sequence of callable
        Independent of each other: a task must not rely on another's side effects (each runs
        in its own copy of this process). Put the longest first: they start in order.
    workers : int, optional
        Default :func:`default_workers`.

    Returns
    -------
    (results, seconds)
        ``results[i] = tasks[i]()``; ``seconds[i]`` the wall time task ``i`` took in its worker
        (or here).
    """
    workers = default_workers() if workers is None else max(1, int(workers))
    results: list = [_Failed] * len(tasks)
    seconds = [0.0] * len(tasks)
    if workers > 1 and len(tasks) > 1 and can_fork():
        _run_forked(tasks, workers, results, seconds)
    for index, task in enumerate(tasks):
        if results[index] is _Failed:
            started = time.perf_counter()
            results[index] = task()
            seconds[index] = time.perf_counter() - started
    return results, seconds


def _run_forked(tasks, workers, results, seconds):
    context = multiprocessing.get_context("fork")
    pending = list(enumerate(tasks))
    running = {}
    try:
        while pending or running:
            while pending and len(running) < workers:
                index, task = pending.pop(0)
                receiver, sender = context.Pipe(duplex=False)
                process = context.Process(target=_child, args=(task, sender, os.getpid()),
                                          daemon=True)
                with signals_deferred():
                    process.start()
                sender.close()
                running[receiver] = (index, process)
            for receiver in multiprocessing.connection.wait(list(running)):
                index, process = running.pop(receiver)
                try:
                    ok, value, elapsed = receiver.recv()
                except (EOFError, OSError):  # the child died (killed, out of memory)
                    ok, value, elapsed = False, None, 0.0
                receiver.close()
                process.join()
                if ok == _INTERRUPTED:  # SIGINT/SIGTERM reached a worker: the run stops
                    raise interruption(value)
                if process.exitcode in (-signal.SIGINT, -signal.SIGTERM):
                    raise interruption(-process.exitcode)
                if ok:
                    results[index], seconds[index] = value, elapsed
    finally:
        for receiver, (_index, process) in running.items():  # interrupted: stop the rest
            process.terminate()
            process.join(timeout=_GRACE_S)
            if process.exitcode is None:  # inside compiled code: SIGTERM waits for Python
                process.kill()
                process.join()
            receiver.close()


__all__ = ["MAX_DEFAULT_WORKERS", "WORKERS_ENV", "can_fork", "default_workers", "interruption",
           "run_tasks", "signals_deferred"]
