"""Limit the threads of every OpenBLAS copy that the solvers load, while they run.

numpy, scipy, CVXOPT, SCS and SDPA each ship their own OpenBLAS. On a machine whose cores are
busy with other jobs, OpenBLAS threads fight them: the 221 x 221 Cholesky of a 10-state stage 2
took 0.23 s with default threading and well under a millisecond single-threaded, and small GEMMs
were 10-14 times slower. No public API reaches every copy (threadpoolctl would, but it is not a
dependency), so this uses each library's own ``*_set_num_threads`` through ctypes, and does
nothing for a library without the symbols.
"""

from __future__ import annotations

import ctypes
import glob
import os
import sysconfig

_SETTERS = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
            "openblas_set_num_threads")
_GETTERS = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads",
            "openblas_get_num_threads")
_CACHE: list | None = None


def _libraries():
    global _CACHE
    if _CACHE is None:
        found = []
        roots = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
        for root in roots:
            for path in sorted(glob.glob(os.path.join(root, "*.libs", "*openblas*.so*"))):
                try:
                    library = ctypes.CDLL(path)
                except OSError:
                    continue
                setter = next((getattr(library, n) for n in _SETTERS
                               if hasattr(library, n)), None)
                getter = next((getattr(library, n) for n in _GETTERS
                               if hasattr(library, n)), None)
                if setter is not None and getter is not None:
                    found.append((setter, getter))
        _CACHE = found
    return _CACHE


class blas_threads:
    """Context manager: every OpenBLAS found uses ``count`` threads (``None``: unchanged)."""

    def __init__(self, count: int | None):
        self.count = count
        self.previous: list[tuple] = []

    def __enter__(self):
        if self.count is None:
            return self
        for setter, getter in _libraries():
            self.previous.append((setter, int(getter())))
            setter(int(self.count))
        return self

    def __exit__(self, *exc):
        for setter, value in self.previous:
            setter(value)
        self.previous = []
        return False
