"""Limits on a solve: BLAS threads (threadpoolctl) and a wall-time limit for solvers that have
none and cannot be interrupted from Python.

BLAS threads: numpy, scipy, CVXOPT, SCS and SDPA may each load their own BLAS (OpenBLAS, MKL,
BLIS). On a machine whose cores are busy with other jobs, BLAS threads fight them: the 221 x 221
Cholesky of a 10-state stage 2 took 0.23 s with default threading and well under a millisecond
single-threaded, and small GEMMs were 10-14 times slower. :func:`blas_limit` limits every BLAS
loaded in the process through threadpoolctl, so each solve enters it *after* importing its
solver (a library loaded later is not limited).

SDPA runs its whole interior-point loop in C++ (``sdpap.solve``): no option bounds its time and
no Python signal handler runs until it returns. :func:`call_with_wall_time` therefore runs the
call in a forked child process, which shares the parent's memory copy-on-write (no pickling of
the problem), sends the result back through a pipe, and is killed at the limit.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import sys
import time

#: ``(len(sys.modules), ThreadpoolController)`` of the last scan (:func:`_controller`).
_SCAN = None


def _controller():
    """A ``threadpoolctl.ThreadpoolController`` of the libraries loaded now. Its scan of the
    process's shared libraries took 3-4 ms, as much as a small solve's whole interior-point
    loop (SDPLIB control1: 17 ms), so it is kept and redone only when modules were imported
    since (a solver's lazy import is what loads another BLAS)."""
    global _SCAN
    from threadpoolctl import ThreadpoolController

    if _SCAN is None or _SCAN[0] != len(sys.modules):
        _SCAN = (len(sys.modules), ThreadpoolController())
    return _SCAN[1]


def blas_limit(threads: int | None):
    """Context manager: every BLAS loaded so far uses ``threads`` threads while it is
    entered (``None``: unchanged); the previous counts come back on exit. Enter it after the
    solver's (lazy) import."""
    if threads is None:
        return contextlib.nullcontext()
    return _controller().limit(limits=int(threads), user_api="blas")


class WallTimeExceeded(Exception):
    """A solve passed its ``max_wall_time``; the message says how long it ran."""


def call_with_wall_time(function, seconds: float | None, *args):
    """``function(*args)``, or :class:`WallTimeExceeded` after ``seconds`` (``None``: no
    limit, called in this process). Exceptions in the child come back as ``RuntimeError``
    with their text; the result must be picklable."""
    if seconds is None:
        return function(*args)
    context = multiprocessing.get_context("fork")
    receiver, sender = context.Pipe(duplex=False)

    def target():
        try:
            sender.send(("ok", function(*args)))
        except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent
            sender.send(("error", f"{type(exc).__name__}: {exc}"))

    start = time.perf_counter()
    child = context.Process(target=target, daemon=True)
    child.start()
    sender.close()
    try:
        if not receiver.poll(seconds):
            raise WallTimeExceeded(f"wall-time limit {seconds} s "
                                   f"({time.perf_counter() - start:.1f} s), solver stopped")
        kind, value = receiver.recv()
    except EOFError:
        kind, value = "error", f"the solver process ended with code {child.exitcode}"
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        receiver.close()
    if kind == "error":
        raise RuntimeError(value)
    return value
