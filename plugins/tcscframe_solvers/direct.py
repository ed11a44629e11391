"""CVXOPT's and SDPA's adapters: a :class:`tcscframe.lmi.cone.ConeProgram` passed to
``cvxopt.solvers.conelp`` and to ``sdpap.solve`` (their native interfaces).

Both take PSD blocks as full column-major ``vec`` (:func:`tcscframe.lmi.cone.cone_to_vec`
expands ``svec``; its transpose brings the duals back). Nothing is densified: the solvers
exploit the sparsity of each unknown's coefficient matrix when they form the Schur
complement, which is where their time goes. A program with a factored form and PSD blocks
only goes to CVXOPT with the structured ``kktsolver`` (:mod:`.cvxopt_kkt`), ``G`` and ``h``
taken exactly from the blocks' ``vec`` form.
"""

from __future__ import annotations

import io
import sys
import time
import warnings
from contextlib import redirect_stdout

import numpy as np
import scipy.sparse as sp

from tcscframe.lmi.cone import (ConeCertificate, ConeProgram, ConeSolution, cone_to_vec,
                                finished_solution)
from tcscframe.types import SolverStatus

from .limits import WallTimeExceeded, blas_limit, call_with_wall_time
from .statuses import cvxopt_status, sdpa_status


def solve_sdpa_direct(program: ConeProgram, options: dict, verbose: bool) -> ConeSolution:
    """Solve with ``sdpap.solve`` in its CLP form: ``[A; -G] x - [b; -h] in J`` (``J``: the
    zero cone for the equalities, then the orthant and PSD blocks), ``x`` free. sdpap's dual
    ``y`` is ``(-y, z)`` of the contract."""
    import sdpap

    start = time.perf_counter()
    if program.dims.q:
        return ConeSolution(SolverStatus.SOLVER_ERROR, message="sdpa: second-order cones are "
                            "not passed to SDPA (orthant and PSD cones only)")
    to_vec = cone_to_vec(program.dims)
    p = program.b.size
    A = sp.vstack([program.A, -(to_vec @ program.G)], format="csc")
    b = np.concatenate([program.b, -(to_vec @ program.h)])
    K = sdpap.SymCone(f=program.n)
    J = sdpap.SymCone(f=p, l=program.dims.l, s=tuple(program.dims.s))
    option = {k: v for k, v in options.items()
              if k not in ("blas_threads", "max_wall_time", "progress_interval")}
    option["print"] = "display" if verbose else "no"
    built = time.perf_counter() - start
    start = time.perf_counter()
    try:
        # sdpap's residual check calls ARPACK on tiny blocks and warns; that is its business
        with redirect_stdout(io.StringIO()) as captured, warnings.catch_warnings(), \
                blas_limit(options.get("blas_threads")):
            warnings.simplefilter("ignore", RuntimeWarning)
            x, y, info, _timeinfo, sdpainfo = call_with_wall_time(
                sdpap.solve, options.get("max_wall_time"), A, b,
                sp.csc_matrix(program.c.reshape(-1, 1)), K, J, option)
    except WallTimeExceeded as exc:
        return ConeSolution(SolverStatus.ITERATION_LIMIT, setup_time_s=built,
                            solve_time_s=time.perf_counter() - start, message=f"sdpa: {exc}")
    except Exception as exc:  # sdpap raises bare exceptions on malformed data
        return ConeSolution(SolverStatus.SOLVER_ERROR, setup_time_s=built,
                            solve_time_s=time.perf_counter() - start, message=f"sdpap: {exc}")
    elapsed = time.perf_counter() - start
    if verbose:
        print(captured.getvalue())
    phase = info.get("phasevalue", "noINFO")
    status = sdpa_status(phase, has_objective=program.has_objective)
    message = (f"sdpa phase {phase}; primal error {sdpainfo.get('primalError', np.nan):.2e}, "
               f"dual error {sdpainfo.get('dualError', np.nan):.2e}, "
               f"relative gap {sdpainfo.get('relativeGap', np.nan):.2e}")
    if status is SolverStatus.OPTIMAL and phase != "pdOPT":
        message += " (no objective: a feasible point is optimal)"
    point = None if x is None else np.asarray(x.toarray()).ravel()
    duals = None if y is None else np.asarray(y.toarray()).ravel()
    z = None if duals is None else to_vec.T @ duals[p:]
    y_eq = None if duals is None else -duals[:p]
    certificate = None
    if status is SolverStatus.INFEASIBLE and z is not None:
        decrease = -(float(program.h @ z) + float(program.b @ y_eq))
        if decrease > 0:
            certificate = ConeCertificate("infeasible", z=z / decrease, y=y_eq / decrease)
    elif status is SolverStatus.UNBOUNDED and point is not None and program.c @ point < 0:
        certificate = ConeCertificate("unbounded", x=point / -float(program.c @ point))
    return finished_solution(program, status, point, None, z, y_eq, certificate,
                             iterations=sdpainfo.get("iteration"), setup_time_s=built,
                             solve_time_s=elapsed, message=message)


def _cvxopt_sparse(matrix):
    import cvxopt

    coo = sp.coo_matrix(matrix)
    # cvxopt matrices, not Python lists: from lists this took 13 s for the 23-state stage 2
    return cvxopt.spmatrix(cvxopt.matrix(coo.data.astype(float)),
                           cvxopt.matrix(coo.row.astype(int)),
                           cvxopt.matrix(coo.col.astype(int)), coo.shape)


def _lower_symmetrised(z, sizes, orthant=0):
    """CVXOPT stores 's' components full but reads only their lower triangle."""
    out = np.array(z, dtype=float).ravel()
    offset = orthant
    for k in sizes:
        block = out[offset:offset + k * k].reshape(k, k, order="F")
        out[offset:offset + k * k] = (np.tril(block) + np.tril(block, -1).T).ravel(order="F")
        offset += k * k
    return out


def _operator(F_stack, sizes, orthant):
    """``G`` as a function for ``conelp`` (scipy sparse products): building a cvxopt
    ``spmatrix`` of the 23-state stage 2 (2 million entries) took 4 to 12 s by itself.
    ``orthant`` rows come before the PSD blocks."""
    import cvxopt

    F_transpose = F_stack.T.tocsr()

    def G(x, y, alpha=1.0, beta=0.0, trans="N"):
        if trans == "N":
            value = F_stack @ np.array(x, dtype=float).ravel()
        else:
            value = F_transpose @ _lower_symmetrised(x, sizes, orthant)
        y[:] = cvxopt.matrix(alpha * value + beta * np.array(y, dtype=float).ravel())

    return G


def _limited(factor_maker, max_wall_time, progress_interval, label, start=None):
    """A ``kktsolver`` for ``conelp`` that first checks the wall-time limit (CVXOPT calls it
    once per iteration: the only hook into its loop) and writes a progress line to stderr
    every ``progress_interval`` seconds."""
    start = time.perf_counter() if start is None else start
    state = {"iteration": 0, "printed": time.perf_counter()}

    def kktsolver(W):
        now = time.perf_counter()
        state["iteration"] += 1
        if max_wall_time is not None and now - start > max_wall_time:
            raise WallTimeExceeded(f"wall-time limit {max_wall_time} s "
                                   f"({now - start:.1f} s, {state['iteration']} iterations)")
        if progress_interval is not None and now - state["printed"] >= progress_interval:
            state["printed"] = now
            print(f"{label}: iteration {state['iteration']}, {now - start:.1f} s",
                  file=sys.stderr, flush=True)
        return factor_maker(W)

    return kktsolver


def solve_cvxopt_direct(program: ConeProgram, options: dict, verbose: bool) -> ConeSolution:
    """Solve with CVXOPT's ``conelp``: ``G x + s = h``, ``s`` in the orthant, second-order and
    PSD cones (full ``vec``), ``A x = b``.

    A program with a factored form and PSD blocks only, with ``options["kkt"] ==
    "structured"``, uses the Kronecker Schur-complement ``kktsolver`` of :mod:`.cvxopt_kkt`;
    otherwise CVXOPT's own (``misc.kkt_chol``). Both go through :func:`_limited` (wall-time
    limit, progress).
    """
    import cvxopt
    from cvxopt import misc, solvers

    from .cvxopt_kkt import structured_kktsolver
    from .schur import StructuredSchur

    start = time.perf_counter()
    dims_native = program.dims
    solver_options = {"show_progress": bool(verbose), "abstol": options["abstol"],
                      "reltol": options["reltol"], "feastol": options["feastol"],
                      "maxiters": options["max_iters"]}
    structured = (options.get("kkt", "structured") == "structured" and
                  program.factored is not None and dims_native.l == 0 and
                  not dims_native.q and not program.b.size)
    to_vec = cone_to_vec(dims_native)
    sizes = list(dims_native.s)
    dims = {"l": int(dims_native.l), "q": [int(q) for q in dims_native.q], "s": sizes}
    p = program.b.size
    A = _cvxopt_sparse(program.A) if p else cvxopt.spmatrix([], [], [], (0, program.n))
    b = cvxopt.matrix(program.b.reshape(-1, 1)) if p else cvxopt.matrix(0.0, (0, 1))
    if structured:
        blocks = program.factored.blocks
        F_stack = sp.vstack([block.coefficients for block in blocks], format="csr")
        h = cvxopt.matrix(np.concatenate([block.constant for block in blocks]))
        G = _operator(F_stack, sizes, 0)
        schur = StructuredSchur(program.factored)
    else:
        G_full = to_vec @ program.G
        h = cvxopt.matrix(to_vec @ program.h)
        G = _cvxopt_sparse(G_full)
        default_factor = misc.kkt_chol(G, dims, A)
    built = time.perf_counter() - start
    start = time.perf_counter()
    # iterative refinement repairs the accuracy the normal equations lose near the optimum:
    # few steps first (fast), more only when that ended in an error or short of tolerances
    schedule = [options.get("refinement", 2)] if structured else [options.get("refinement", 1)]
    retry = options.get("retry_refinement")
    if structured and retry is not None and retry > schedule[0]:
        schedule.append(retry)
    max_wall_time = options.get("max_wall_time")
    notes = []
    for refinement in schedule:
        factor_maker = structured_kktsolver(schur, F_stack, sizes) if structured \
            else default_factor
        kktsolver = _limited(factor_maker, max_wall_time, options.get("progress_interval"),
                             "cvxopt", start)
        try:
            with blas_limit(options.get("blas_threads")):
                result = solvers.conelp(cvxopt.matrix(program.c), G, h, dims, A, b,
                                        kktsolver=kktsolver,
                                        options=dict(solver_options, refinement=refinement))
            status, message = cvxopt_status(result, options["max_iters"])
        except WallTimeExceeded as exc:
            result, status, message = None, SolverStatus.ITERATION_LIMIT, f"cvxopt: {exc}"
            break
        except (ValueError, ArithmeticError) as exc:
            result, status, message = None, SolverStatus.SOLVER_ERROR, f"cvxopt: {exc}"
        if status in (SolverStatus.SOLVER_ERROR, SolverStatus.OPTIMAL_INACCURATE) and \
                refinement != schedule[-1]:
            notes.append(f"with {refinement} refinement steps: {status.value}")
            continue
        break
    elapsed = time.perf_counter() - start
    if notes:
        message += f" (after a solve {'; '.join(notes)})"
    if result is None:
        return ConeSolution(status, setup_time_s=built, solve_time_s=elapsed, message=message)

    def vector(key):
        value = result.get(key)
        return None if value is None else np.asarray(value).ravel()

    x, z, y = vector("x"), vector("z"), vector("y")
    z = None if z is None else to_vec.T @ z
    certificate = None
    if status is SolverStatus.INFEASIBLE and z is not None:
        certificate = ConeCertificate("infeasible", z=z, y=y)  # h^T z + b^T y = -1 (CVXOPT)
    elif status is SolverStatus.UNBOUNDED and x is not None:
        certificate = ConeCertificate("unbounded", x=x)  # c^T x = -1 (CVXOPT)
    return finished_solution(program, status, x, None, z, y, certificate,
                             iterations=result.get("iterations"), setup_time_s=built,
                             solve_time_s=elapsed, message=message)
