"""Where studies and maps run: in this process, on a local process pool, or on Dask.

All three take the same module-level functions and arguments (so they can be shipped by
reference) and return the same results: only the wall time differs. The interface is the small
part of :class:`concurrent.futures.Executor` the study and the maps need (``submit`` returning
a future with ``done()`` and ``result()``, and an ordered ``map``), so Dask's futures fit as they
are.

- ``inprocess`` — the default; nothing is shipped anywhere.
- ``process`` — :class:`concurrent.futures.ProcessPoolExecutor` with ``spawn`` workers (fresh
  interpreters: no state forked from a parent that may hold threads of BLAS or of a solver).
- ``dask`` — :class:`distributed.Client` on a :class:`distributed.LocalCluster` of ``workers``
  single-threaded worker processes, or on a running scheduler (``--scheduler tcp://host:8786``).
  A study's combinations write their folders from the workers, so a remote cluster needs the
  output folder on a shared file system. Dask is the optional extra ``tcscframe[dask]``.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import contextvars
import multiprocessing
from typing import Callable, Iterable

from tcscframe.errors import ConfigurationError

EXECUTORS = ("inprocess", "process", "dask")


class InProcessExecutor:
    """Runs each task at once, in this process."""

    name = "inprocess"

    def __init__(self, workers: int = 1):
        self.workers = 1

    def submit(self, fn: Callable, *args):
        future = concurrent.futures.Future()
        try:
            future.set_result(fn(*args))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller through the future
            if isinstance(exc, KeyboardInterrupt):
                raise
            future.set_exception(exc)
        return future

    def map(self, fn: Callable, items: Iterable) -> list:
        return [fn(*args) for args in items]

    def close(self) -> None:
        pass


class ProcessExecutor:
    """A local pool of ``workers`` processes."""

    name = "process"

    def __init__(self, workers: int = 2):
        self.workers = max(1, int(workers))
        self._pool = concurrent.futures.ProcessPoolExecutor(
            self.workers, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, fn: Callable, *args):
        return self._pool.submit(fn, *args)

    def map(self, fn: Callable, items: Iterable) -> list:
        futures = [self._pool.submit(fn, *args) for args in items]
        return [f.result() for f in futures]

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor:
    """A Dask distributed client: a fresh LocalCluster, or the scheduler at ``address``."""

    name = "dask"

    def __init__(self, workers: int = 2, address: str | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ConfigurationError([("--executor", None, "dask", (
                "the Dask executor needs the optional extra: pip install 'tcscframe[dask]'"))]
            ) from None
        self._cluster = None
        if address is None:
            # one thread per worker: the work is numpy/LAPACK-bound and holds the GIL in
            # between, so processes, not threads, give parallelism
            self._cluster = LocalCluster(n_workers=max(1, int(workers)), threads_per_worker=1,
                                         processes=True, dashboard_address=None,
                                         preload=[__name__])  # dask_setup: no SIGINT
            self._client = Client(self._cluster)
        else:
            self._client = _connect(Client, address)
        self.workers = max(1, sum(w.get("nthreads", 1) for w in
                                  self._client.scheduler_info()["workers"].values()))

    def submit(self, fn: Callable, *args):
        return self._client.submit(fn, *args, pure=False)

    def map(self, fn: Callable, items: Iterable) -> list:
        futures = [self._client.submit(fn, *args, pure=False) for args in items]
        return self._client.gather(futures)

    def stop(self, run: str, signum: int) -> None:
        """The study run ``run`` was interrupted: every worker stops the combinations of it
        that run in child interpreters (:func:`tcscframe.study.runner.stop_children`), which
        remove their staging folders, before the cluster closes. Dask's own warnings about
        the tasks it then cancels are not the user's business: they are silenced."""
        import logging

        for name in ("distributed", "tornado"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        with contextlib.suppress(Exception):  # a worker already gone has nothing to stop
            self._client.run(_quiet_stop_children, run, int(signum))

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def _quiet_stop_children(run: str, signum: int) -> int:
    """On a worker: stop the run's child interpreters, and silence the worker's warnings
    about the tasks that the closing client cancels."""
    import logging

    from .children import stop_children

    for name in ("distributed", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    return stop_children(run, signum)


def dask_setup(worker) -> None:
    """Dask's preload hook, run in each worker process of a LocalCluster as it starts: ignore
    SIGINT there. A Ctrl-C at the terminal reaches the whole process group; the study alone
    must handle it (it stops the workers' combinations and closes the cluster), instead of
    each worker printing its own ``KeyboardInterrupt`` traceback and dying under a running
    combination."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


#: Seconds to wait for a scheduler given with ``--scheduler`` before giving up.
CONNECT_TIMEOUT_S = 5


def _connect(client_class, address: str):
    """A client of the scheduler at ``address``, or one line saying why there is none: an
    address that does not parse, a refused or unreachable host (after
    :data:`CONNECT_TIMEOUT_S`), a service that does not speak Dask's protocol."""

    def refuse(why: str):
        return ConfigurationError([("--scheduler", None, address, why)])

    from distributed.comm import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address, strict=True)
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise refuse(f"not a scheduler address ({exc}); e.g. tcp://host:8786") from None
    try:
        return client_class(address, timeout=f"{CONNECT_TIMEOUT_S}s")
    except MemoryError:  # a service of another protocol: Dask read a garbage length
        raise refuse("the service at this address does not speak Dask's protocol") from None
    except Exception as exc:  # noqa: BLE001 - any failure to connect is the address's
        detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise refuse(f"cannot connect to the scheduler within {CONNECT_TIMEOUT_S} s: "
                     f"{detail[:200]}") from None


def make_executor(name: str = "inprocess", workers: int = 1, address: str | None = None):
    """The executor called ``name`` (one of :data:`EXECUTORS`)."""
    if name == "inprocess":
        return InProcessExecutor()
    if name == "process":
        return ProcessExecutor(workers)
    if name == "dask":
        return DaskExecutor(workers, address)
    raise ConfigurationError([("--executor", None, name,
                               f"unknown executor; one of {', '.join(EXECUTORS)}")])


_CURRENT = contextvars.ContextVar("tcscframe_executor", default=None)


def current_executor():
    """The executor that maps inside a pipeline use (in-process unless :func:`use_executor`)."""
    return _CURRENT.get() or InProcessExecutor()


@contextlib.contextmanager
def use_executor(executor):
    """Make ``executor`` the current one for the block."""
    token = _CURRENT.set(executor)
    try:
        yield executor
    finally:
        _CURRENT.reset(token)
