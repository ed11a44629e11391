"""Independent tasks of a run, side by side on the machine's cores.

The verification of each controller, each nonlinear simulation, each controller's deployable
forms and each figure of the report depend on nothing but the earlier stages' outputs: on the
paper case about twenty tasks of 0.1-1 s. :class:`TaskPool` starts each in a forked worker
process the moment it is submitted (at most ``workers`` at a time), while this process goes
on (the runner submits the open-loop simulation before it solves the design); :func:`run_tasks`
runs a list of them and returns their results in order.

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


#: The handlers of SIGINT and SIGTERM that :func:`signals_deferred` replaced (signal number ->
#: handler) while its block runs: a child forked in the block finds them here
#: (:func:`resume_signals_in_child`).
_DEFERRED_HANDLERS: dict = {}


@contextlib.contextmanager
def signals_deferred():
    """Hold SIGINT and SIGTERM for the block (a fork): a signal arriving meanwhile is delivered
    when the block ends, in the parent, at a point where it unwinds the run. Delivered inside
    the fork it would be raised in an at-fork handler (logging's ``_releaseLock``), where
    Python only prints "Exception ignored" and the run goes on, or in ``Process.start`` after
    the fork, where the child is left running with no handle in this process.

    Two layers, because blocking the signals in this thread is not enough: a signal sent to
    the process goes to any thread that does not block it (the BLAS library's threads are
    alive at the first fork), whose C-level handler then has Python run this thread's
    handler at its next bytecode, inside the block. So for the block the Python-level
    handlers only note the signal; the first one noted is raised again at the end, once the
    handlers are back. A child forked in the block starts with the parent's handlers and the
    signals blocked: it calls :func:`resume_signals_in_child`."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    arrived: list[int] = []

    def note(signum, frame):
        arrived.append(signum)

    previous_mask = signal.pthread_sigmask(signal.SIG_BLOCK, INTERRUPTS)
    handlers: dict = {}
    error = None
    try:
        try:
            for signum in sorted(INTERRUPTS):
                handler = signal.getsignal(signum)
                if handler is not None:  # None: installed from C, which Python cannot restore
                    handlers[signum] = handler
                    signal.signal(signum, note)
            _DEFERRED_HANDLERS.update(handlers)
            yield
        finally:
            _DEFERRED_HANDLERS.clear()
            error = _restore_handlers(handlers)
    finally:
        # a signal blocked meanwhile is raised here, by its own handler; one noted, just after
        signal.pthread_sigmask(signal.SIG_SETMASK, previous_mask)
        if error is not None:
            raise error
        if arrived:
            signal.raise_signal(arrived[0])  # its own handler, back in place, decides


def _restore_handlers(handlers: dict):
    """Put ``handlers`` back, each one even when a signal's handler raises meanwhile
    (``signal.signal`` first runs the handlers of signals already arrived: a restored one may
    raise); returns that exception, or None."""
    error = None
    for signum, handler in handlers.items():
        while True:
            try:
                signal.signal(signum, handler)
                break
            except BaseException as exc:  # noqa: BLE001 - raised by the caller afterwards
                error = error or exc
    return error


def resume_signals_in_child() -> None:
    """In a child forked inside :func:`signals_deferred`: the parent's handlers of SIGINT and
    SIGTERM back, and the signals unblocked (one sent to the child meanwhile is raised now)."""
    for signum, handler in _DEFERRED_HANDLERS.items():
        signal.signal(signum, handler)
    _DEFERRED_HANDLERS.clear()
    signal.pthread_sigmask(signal.SIG_UNBLOCK, INTERRUPTS)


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
        resume_signals_in_child()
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
        # what is left is multiprocessing's exit (its finalizers, the flush of the standard
        # streams): the pool's SIGTERM there printed a traceback of its bootstrap; one that
        # arrives just before this is raised here, and _child ends quietly
        signal.pthread_sigmask(signal.SIG_BLOCK, INTERRUPTS)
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
    with TaskPool(workers if len(tasks) > 1 else 1) as pool:
        handles = [pool.submit(task) for task in tasks]
        results = [pool.result(handle) for handle in handles]
        return results, [pool.seconds(handle) for handle in handles]


class TaskPool:
    """Tasks started the moment they are submitted, each in a forked worker (at most
    ``workers`` at a time, the others queued in order), while this process goes on with its
    own work; :meth:`result` waits for one task's value.

    A run submits each task as soon as its inputs exist (the open-loop simulation before the
    design, the closed-loop ones after it), so the idle core works while this process solves
    the design's LMIs. The child is a copy of this process at the time of the fork: a task
    must read only what exists when it is submitted, and must not rely on side effects.
    Serial (``workers <= 1``, or where :func:`can_fork` is false): a task runs here, when its
    result is first asked for. A task whose child fails in any way is run again here by
    :meth:`result`, so that its error is raised exactly as in a serial run; SIGINT/SIGTERM in
    a worker stop the run (:func:`interruption`). Leaving the ``with`` block stops the tasks
    still running.
    """

    def __init__(self, workers: int | None = None):
        self.workers = default_workers() if workers is None else max(1, int(workers))
        self.forking = self.workers > 1 and can_fork()
        self._tasks: list = []
        self._results: list = []
        self._seconds: list[float] = []
        self._queued: list[int] = []
        self._running: dict = {}  # receiver -> (index, process)

    def __enter__(self) -> "TaskPool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def submit(self, task: Callable[[], object]) -> int:
        """Start ``task`` now if a worker is free (the results of the workers that finished
        are taken first), else queue it; returns its handle."""
        self._tasks.append(task)
        self._results.append(_Failed)
        self._seconds.append(0.0)
        index = len(self._tasks) - 1
        if self.forking:
            self._queued.append(index)
            # a worker that finished since the last collection still holds its slot until
            # its result is taken: take it now, or the task would wait for the next result()
            self.poll()
            self._start_queued()
        return index

    def result(self, handle: int):
        """The value of task ``handle`` (waits for its worker; runs it here when serial or
        when its worker failed)."""
        while handle in self._queued or any(i == handle for i, _ in self._running.values()):
            self._collect(block=True)
        if self._results[handle] is _Failed:
            started = time.perf_counter()
            self._results[handle] = self._tasks[handle]()
            self._seconds[handle] = time.perf_counter() - started
        self._tasks[handle] = None  # what it closed over may be freed
        return self._results[handle]

    def seconds(self, handle: int) -> float:
        """Wall seconds task ``handle`` took (in its worker or here)."""
        return self._seconds[handle]

    def poll(self) -> None:
        """Take the results of finished workers and start queued tasks (without waiting)."""
        if self._running:
            self._collect(block=False)

    def _start_queued(self) -> None:
        context = multiprocessing.get_context("fork")
        while self._queued and len(self._running) < self.workers:
            index = self._queued.pop(0)
            receiver, sender = context.Pipe(duplex=False)
            process = context.Process(target=_child, args=(self._tasks[index], sender,
                                                           os.getpid()), daemon=True)
            # registered before a signal held during the fork is raised: close() stops it
            with signals_deferred():
                process.start()
                sender.close()
                self._running[receiver] = (index, process)

    def _collect(self, block: bool) -> None:
        ready = multiprocessing.connection.wait(list(self._running),
                                                timeout=None if block else 0)
        for receiver in ready:
            index, process = self._running[receiver]
            try:
                ok, value, elapsed = receiver.recv()
            except (EOFError, OSError):  # the child died (killed, out of memory)
                ok, value, elapsed = False, None, 0.0
            process.join()
            # the pool's until here: a signal while its result is read (a large one, the
            # worker still writing) or while it exits leaves it to close(), which stops it
            del self._running[receiver]
            receiver.close()
            if ok == _INTERRUPTED:  # SIGINT/SIGTERM reached a worker: the run stops
                raise interruption(value)
            if process.exitcode in (-signal.SIGINT, -signal.SIGTERM):
                raise interruption(-process.exitcode)
            if ok:
                self._results[index], self._seconds[index] = value, elapsed
        self._start_queued()

    def close(self) -> None:
        """Stop the workers still running (an interrupted or failed run) and drop the queue."""
        self._queued.clear()
        running, self._running = self._running, {}
        for receiver, (_index, process) in running.items():
            process.terminate()
            process.join(timeout=_GRACE_S)
            if process.exitcode is None:  # inside compiled code: SIGTERM waits for Python
                process.kill()
                process.join()
            receiver.close()


__all__ = ["MAX_DEFAULT_WORKERS", "WORKERS_ENV", "TaskPool", "can_fork", "default_workers",
           "interruption", "resume_signals_in_child", "run_tasks", "signals_deferred"]
