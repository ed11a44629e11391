"""Clarabel's and SCS's adapters: a :class:`tcscframe.lmi.cone.ConeProgram` passed to their
native Python interfaces, which take exactly this form (``A x + s = b``, ``s`` in a product of
zero, nonnegative, second-order and PSD-triangle cones, ``svec`` scaled by ``sqrt(2)``).

The equalities become the zero cone in front of the inequality rows. SCS orders a PSD
triangle as :mod:`tcscframe.lmi.cone` does (lower triangle by columns); Clarabel by upper
columns, so its rows are permuted (:func:`clarabel_order`). Both return duals with ``A^T y +
c = 0`` over all rows: ``y`` is the equality part, ``z`` the rest, as in the contract.
Certificates come back scaled to ``h^T z + b^T y = -1`` (Farkas) or ``c^T x = -1`` (ray).

References
----------
P. Goulart, Y. Chen, "Clarabel: an interior-point solver for conic programs with quadratic
objectives", arXiv:2405.12762 (2024).
B. O'Donoghue, "Operator splitting for a homogeneous embedding of the linear complementarity
problem", SIAM J. Optim. 31 (2021) (SCS 3).
"""

from __future__ import annotations

import time
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from tcscframe.lmi.cone import ConeCertificate, ConeProgram, ConeSolution, finished_solution
from tcscframe.types import SolverStatus

from .limits import blas_limit
from .statuses import clarabel_status, scs_status


@lru_cache(maxsize=256)
def _upper_by_columns(k: int) -> np.ndarray:
    """For Clarabel's triangle entry ``i`` (upper triangle by columns) the index of the same
    entry in ``svec`` (lower triangle by columns)."""
    lower = {}
    for j in range(k):
        for i in range(j, k):
            lower[(i, j)] = len(lower)
    return np.array([lower[(j, i)] for j in range(k) for i in range(j + 1)], dtype=int)


def clarabel_order(program: ConeProgram) -> np.ndarray:
    """The permutation of the cone rows into Clarabel's order (``rows[clarabel_order]``)."""
    dims = program.dims
    pieces = [np.arange(dims.psd_offsets[0])]
    offsets = dims.psd_offsets
    for i, k in enumerate(dims.s):
        pieces.append(offsets[i] + _upper_by_columns(k))
    return np.concatenate(pieces).astype(int)


def _stacked(program: ConeProgram, order=None):
    """``(A, b)`` of the native form: equalities first, then the cone rows (permuted)."""
    G, h = program.G, program.h
    if order is not None:
        G, h = G[order], h[order]
    A = sp.vstack([program.A, G], format="csc")
    return A, np.concatenate([program.b, h])


def _certificate(program: ConeProgram, status: SolverStatus, x, duals):
    """The certificate of an infeasible or unbounded answer, normalised."""
    p = program.b.size
    if status.proves_emptiness and status.value.startswith("infeasible") and duals is not None:
        y, z = duals[:p], duals[p:]
        decrease = -(float(program.h @ z) + float(program.b @ y))
        if decrease > 0:
            return ConeCertificate("infeasible", z=z / decrease, y=y / decrease)
    if status.proves_emptiness and status.value.startswith("unbounded") and x is not None:
        slope = -float(program.c @ x)
        if slope > 0:
            return ConeCertificate("unbounded", x=x / slope)
    return None


def solve_clarabel(program: ConeProgram, settings: dict, threads, verbose: bool
                   ) -> ConeSolution:
    """``program`` with ``clarabel.DefaultSolver`` (no quadratic term); ``settings`` are
    Clarabel's ``DefaultSettings`` attributes."""
    import clarabel

    start = time.perf_counter()
    order = clarabel_order(program)
    A, b = _stacked(program, order)
    dims = program.dims
    cones = []
    if program.b.size:
        cones.append(clarabel.ZeroConeT(program.b.size))
    if dims.l:
        cones.append(clarabel.NonnegativeConeT(dims.l))
    cones += [clarabel.SecondOrderConeT(q) for q in dims.q]
    cones += [clarabel.PSDTriangleConeT(k) for k in dims.s]
    options = clarabel.DefaultSettings()
    for name, value in settings.items():
        setattr(options, name, value)
    options.verbose = bool(verbose)
    P = sp.csc_matrix((program.n, program.n))
    setup = time.perf_counter() - start
    start = time.perf_counter()
    try:
        with blas_limit(threads):
            solution = clarabel.DefaultSolver(P, program.c, A, b, cones, options).solve()
    except (ValueError, ArithmeticError, RuntimeError) as exc:
        return ConeSolution(SolverStatus.SOLVER_ERROR, setup_time_s=setup,
                            solve_time_s=time.perf_counter() - start,
                            message=f"clarabel: {type(exc).__name__}: {exc}")
    elapsed = time.perf_counter() - start
    inverse = np.empty_like(order)
    inverse[order] = np.arange(order.size)
    p = program.b.size
    duals = np.asarray(solution.z, float)
    duals = np.concatenate([duals[:p], duals[p:][inverse]])
    slack = np.asarray(solution.s, float)[p:][inverse]
    x = np.asarray(solution.x, float)
    name = str(solution.status)
    residuals = program.residuals(x, slack, duals[p:], duals[:p])
    status = clarabel_status(name, residuals["primal"], residuals["dual"])
    message = (f"clarabel status {name}; primal residual {residuals['primal']:.2e}, dual "
               f"residual {residuals['dual']:.2e}")
    finite = np.all(np.isfinite(x))
    return finished_solution(program, status, x if finite else None,
                             slack if finite else None, duals[p:], duals[:p],
                             _certificate(program, status, x, duals),
                             iterations=int(solution.iterations), setup_time_s=setup,
                             solve_time_s=elapsed, message=message)


def solve_scs(program: ConeProgram, settings: dict, threads, verbose: bool) -> ConeSolution:
    """``program`` with ``scs.SCS`` (SCS 3's object interface); ``settings`` its keyword
    settings (``max_iters``, ``eps_abs``...)."""
    import scs

    start = time.perf_counter()
    A, b = _stacked(program)
    dims = program.dims
    cone = {"z": int(program.b.size), "l": int(dims.l), "q": list(dims.q),
            "s": list(dims.s)}
    setup = time.perf_counter() - start
    start = time.perf_counter()
    try:
        with blas_limit(threads):
            solver = scs.SCS({"A": A, "b": b, "c": program.c}, cone, verbose=bool(verbose),
                             **settings)
            result = solver.solve()
    except (ValueError, ArithmeticError, RuntimeError) as exc:
        return ConeSolution(SolverStatus.SOLVER_ERROR, setup_time_s=setup,
                            solve_time_s=time.perf_counter() - start,
                            message=f"scs: {type(exc).__name__}: {exc}")
    elapsed = time.perf_counter() - start
    info = result["info"]
    p = program.b.size
    x, duals = np.asarray(result["x"], float), np.asarray(result["y"], float)
    slack = np.asarray(result["s"], float)[p:]
    finite = np.all(np.isfinite(x)) and np.all(np.isfinite(duals))
    residuals = program.residuals(x, slack, duals[p:], duals[:p]) if finite else \
        {"primal": np.nan, "dual": np.nan}
    status = scs_status(int(info["status_val"]), int(info["iter"]),
                        int(settings.get("max_iters", 100000)), residuals["primal"],
                        residuals["dual"])
    message = (f"scs status {info['status']}; primal residual {residuals['primal']:.2e}, "
               f"dual residual {residuals['dual']:.2e}")
    certificate = _certificate(program, status, x if np.all(np.isfinite(x)) else None,
                               duals if np.all(np.isfinite(duals)) else None)
    return finished_solution(program, status, x if finite else None,
                             slack if finite else None, duals[p:] if finite else None,
                             duals[:p] if finite else None, certificate,
                             iterations=int(info["iter"]), setup_time_s=setup,
                             solve_time_s=elapsed, message=message)
