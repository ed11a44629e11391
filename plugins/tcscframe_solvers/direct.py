"""Direct (cvxpy-free) paths from an :class:`tcscframe.lmi.problem.LmiProblem` to CVXOPT and SDPA.

Both take the problem ``min c^T x  s.t.  F0_k + F_k x <= 0`` in the LMI ("inequality") form
they are built around, with one sparse column per scalar unknown. Nothing is densified: the
solvers exploit the sparsity of each unknown's coefficient matrix when they form the Schur
complement, which is where their time goes.
"""

from __future__ import annotations

import io
import sys
import time
import warnings
from contextlib import redirect_stdout

import numpy as np
import scipy.sparse as sp

from tcscframe.types import SolveReport, SolverStatus

from .limits import WallTimeExceeded, blas_limit, call_with_wall_time
from .statuses import cvxopt_status, sdpa_status


def solve_sdpa_direct(problem, backend_name: str, options: dict, verbose: bool):
    """Solve with ``sdpap.solve`` in its CLP form: ``A x - b in J`` (PSD blocks), ``x`` free."""
    import sdpap

    start = time.perf_counter()
    c, blocks = problem.standard_form()
    A = sp.vstack([-F for _name, _k, F, _F0 in blocks], format="csc")
    b = np.concatenate([F0 for _name, _k, _F, F0 in blocks])
    K = sdpap.SymCone(f=problem.n_unknowns)
    J = sdpap.SymCone(s=tuple(k for _name, k, _F, _F0 in blocks))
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
            x, _y, info, _timeinfo, sdpainfo = call_with_wall_time(
                sdpap.solve, options.get("max_wall_time"), A, b,
                sp.csc_matrix(c.reshape(-1, 1)), K, J, option)
    except WallTimeExceeded as exc:
        return None, SolveReport(backend_name, SolverStatus.ITERATION_LIMIT, built,
                                 time.perf_counter() - start, message=f"sdpa: {exc}")
    except Exception as exc:  # sdpap raises bare exceptions on malformed data
        return None, SolveReport(backend_name, SolverStatus.SOLVER_ERROR, built,
                                 time.perf_counter() - start, message=f"sdpap: {exc}")
    elapsed = time.perf_counter() - start
    if verbose:
        print(captured.getvalue())
    phase = info.get("phasevalue", "noINFO")
    status = sdpa_status(phase, has_objective=bool(np.any(c)))
    message = (f"sdpa phase {phase}; primal error {sdpainfo.get('primalError', np.nan):.2e}, "
               f"dual error {sdpainfo.get('dualError', np.nan):.2e}, "
               f"relative gap {sdpainfo.get('relativeGap', np.nan):.2e}")
    if status is SolverStatus.OPTIMAL and phase != "pdOPT":
        message += " (no objective: a feasible point is optimal)"
    objective = float(info.get("primalObj", np.nan)) if status.solved else None
    point = None if status.proves_emptiness or x is None else np.asarray(x.toarray()).ravel()
    return point, SolveReport(backend_name, status, built, elapsed,
                              iterations=sdpainfo.get("iteration"), objective=objective,
                              message=message)


def _cvxopt_sparse(matrix):
    import cvxopt

    coo = sp.coo_matrix(matrix)
    # cvxopt matrices, not Python lists: from lists this took 13 s for the 23-state stage 2
    return cvxopt.spmatrix(cvxopt.matrix(coo.data.astype(float)),
                           cvxopt.matrix(coo.row.astype(int)),
                           cvxopt.matrix(coo.col.astype(int)), coo.shape)


def _lower_symmetrised(z, sizes):
    """CVXOPT stores 's' components full but reads only their lower triangle."""
    out = np.array(z, dtype=float).ravel()
    offset = 0
    for k in sizes:
        block = out[offset:offset + k * k].reshape(k, k, order="F")
        out[offset:offset + k * k] = (np.tril(block) + np.tril(block, -1).T).ravel(order="F")
        offset += k * k
    return out


def _operator(F_stack, sizes):
    """``G`` as a function for ``conelp`` (scipy sparse products): building a cvxopt
    ``spmatrix`` of the 23-state stage 2 (2 million entries) took 4 to 12 s by itself."""
    import cvxopt

    F_transpose = F_stack.T.tocsr()

    def G(x, y, alpha=1.0, beta=0.0, trans="N"):
        if trans == "N":
            value = F_stack @ np.array(x, dtype=float).ravel()
        else:
            value = F_transpose @ _lower_symmetrised(x, sizes)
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


def solve_cvxopt_direct(problem, backend_name: str, options: dict, verbose: bool):
    """Solve with CVXOPT's ``conelp``: ``sum_j x_j G_kj <= h_k`` for every block.

    ``options["kkt"] == "structured"`` uses the Kronecker Schur-complement KKT solver of
    :mod:`.structured`; ``"default"`` CVXOPT's own (``misc.kkt_chol``, what ``solvers.sdp``
    picks). Both go through :func:`_limited` (wall-time limit, progress).
    """
    import cvxopt
    from cvxopt import misc, solvers

    from .structured import StructuredSchur, structured_kktsolver

    start = time.perf_counter()
    c, blocks = problem.standard_form()
    solver_options = {"show_progress": bool(verbose), "abstol": options["abstol"],
                      "reltol": options["reltol"], "feastol": options["feastol"],
                      "maxiters": options["max_iters"]}
    structured = options.get("kkt", "structured") == "structured"
    sizes = [k for _name, k, _F, _F0 in blocks]
    dims = {"l": 0, "q": [], "s": sizes}
    h = cvxopt.matrix(-np.concatenate([F0 for _name, _k, _F, F0 in blocks]))
    if structured:
        F_stack = sp.vstack([F for _name, _k, F, _F0 in blocks], format="csr")
        G = _operator(F_stack, sizes)
        schur = StructuredSchur(problem)
    else:
        G = cvxopt.sparse([_cvxopt_sparse(F) for _name, _k, F, _F0 in blocks])
        default_factor = misc.kkt_chol(G, dims, cvxopt.spmatrix([], [], [], (0, c.size)))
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
                             backend_name, start)
        try:
            with blas_limit(options.get("blas_threads")):
                result = solvers.conelp(cvxopt.matrix(c), G, h, dims, kktsolver=kktsolver,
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
        return None, SolveReport(backend_name, status, built, elapsed, message=message)
    point = None if status.proves_emptiness or result.get("x") is None else \
        np.asarray(result["x"]).ravel()
    objective = float(result["primal objective"]) if status.solved else None
    return point, SolveReport(backend_name, status, built, elapsed,
                              iterations=result.get("iterations"), objective=objective,
                              message=message)
