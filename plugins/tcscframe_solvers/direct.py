"""Direct (cvxpy-free) paths from an :class:`tcscframe.lmi.LmiProblem` to CVXOPT and SDPA.

Both take the problem ``min c^T x  s.t.  F0_k + F_k x <= 0`` in the LMI ("inequality") form
they are built around, with one sparse column per scalar unknown. Nothing is densified: the
solvers exploit the sparsity of each unknown's coefficient matrix when they form the Schur
complement, which is where their time goes.
"""

from __future__ import annotations

import io
import time
import warnings
from contextlib import redirect_stdout

import numpy as np
import scipy.sparse as sp

from tcscframe.types import SolveReport, SolverStatus

#: sdpap phase values onto ours (the same reading as cvxpy's ``SDPA.STATUS_MAP``: sdpap's
#: primal is our problem).
SDPA_STATUS = {
    "pdOPT": SolverStatus.OPTIMAL,
    "pFEAS": SolverStatus.OPTIMAL_INACCURATE,
    "dFEAS": SolverStatus.OPTIMAL_INACCURATE,
    "pdFEAS": SolverStatus.OPTIMAL_INACCURATE,
    "pdINF": SolverStatus.INFEASIBLE,
    "pFEAS_dINF": SolverStatus.UNBOUNDED,
    "pINF_dFEAS": SolverStatus.INFEASIBLE,
    "pUNBD": SolverStatus.UNBOUNDED,
    "dUNBD": SolverStatus.INFEASIBLE,
    "noINFO": SolverStatus.SOLVER_ERROR,
}

#: CVXOPT's residuals below which an 'unknown' exit (typically "singular KKT matrix" after
#: convergence) still returns the point, as inaccurate, for the caller to check.
CVXOPT_RESCUE_RESIDUAL = 1e-5


def solve_sdpa_direct(problem, backend_name: str, options: dict, verbose: bool):
    """Solve with ``sdpap.solve`` in its CLP form: ``A x - b in J`` (PSD blocks), ``x`` free."""
    import sdpap

    start = time.perf_counter()
    c, blocks = problem.standard_form()
    A = sp.vstack([-F for _name, _k, F, _F0 in blocks], format="csc")
    b = np.concatenate([F0 for _name, _k, _F, F0 in blocks])
    K = sdpap.SymCone(f=problem.n_unknowns)
    J = sdpap.SymCone(s=tuple(k for _name, k, _F, _F0 in blocks))
    option = dict(options)
    option["print"] = "display" if verbose else "no"
    built = time.perf_counter() - start
    start = time.perf_counter()
    try:
        # sdpap's residual check calls ARPACK on tiny blocks and warns; that is its business
        with redirect_stdout(io.StringIO()) as captured, warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            x, _y, info, _timeinfo, sdpainfo = sdpap.solve(
                A, b, sp.csc_matrix(c.reshape(-1, 1)), K, J, option)
    except Exception as exc:  # sdpap raises bare exceptions on malformed data
        return None, SolveReport(backend_name, SolverStatus.SOLVER_ERROR, built,
                                 time.perf_counter() - start, message=f"sdpap: {exc}")
    elapsed = time.perf_counter() - start
    if verbose:
        print(captured.getvalue())
    phase = info.get("phasevalue", "noINFO")
    status = SDPA_STATUS.get(phase, SolverStatus.SOLVER_ERROR)
    message = (f"sdpa phase {phase}; primal error {sdpainfo.get('primalError', np.nan):.2e}, "
               f"dual error {sdpainfo.get('dualError', np.nan):.2e}, "
               f"relative gap {sdpainfo.get('relativeGap', np.nan):.2e}")
    objective = float(info.get("primalObj", np.nan)) if status.solved else None
    point = np.asarray(x.toarray()).ravel() if status.solved else None
    return point, SolveReport(backend_name, status, built, elapsed,
                              iterations=sdpainfo.get("iteration"), objective=objective,
                              message=message)


def _cvxopt_sparse(matrix):
    import cvxopt

    coo = sp.coo_matrix(matrix)
    return cvxopt.spmatrix(coo.data.tolist(), coo.row.tolist(), coo.col.tolist(), coo.shape)


def solve_cvxopt_direct(problem, backend_name: str, options: dict, verbose: bool):
    """Solve with ``cvxopt.solvers.sdp``: ``sum_j x_j G_kj <= h_k`` for every block."""
    import cvxopt
    from cvxopt import solvers

    start = time.perf_counter()
    c, blocks = problem.standard_form()
    Gs = [_cvxopt_sparse(F) for _name, _k, F, _F0 in blocks]
    hs = [cvxopt.matrix(-F0.reshape(k, k, order="F")) for _name, k, _F, F0 in blocks]
    solver_options = {"show_progress": bool(verbose), "abstol": options["abstol"],
                      "reltol": options["reltol"], "feastol": options["feastol"],
                      "maxiters": options["max_iters"]}
    built = time.perf_counter() - start
    start = time.perf_counter()
    try:
        result = solvers.sdp(cvxopt.matrix(c), Gs=Gs, hs=hs, options=solver_options)
    except (ValueError, ArithmeticError) as exc:
        return None, SolveReport(backend_name, SolverStatus.SOLVER_ERROR, built,
                                 time.perf_counter() - start, message=f"cvxopt: {exc}")
    elapsed = time.perf_counter() - start
    native = result["status"]
    residuals = [result.get(key) for key in ("primal infeasibility", "dual infeasibility")]
    message = (f"cvxopt status {native}; primal infeasibility {residuals[0]}, dual "
               f"infeasibility {residuals[1]}, relative gap {result.get('relative gap')}")
    if native == "optimal":
        status = SolverStatus.OPTIMAL
    elif native == "primal infeasible":
        status = SolverStatus.INFEASIBLE
    elif native == "dual infeasible":
        status = SolverStatus.UNBOUNDED
    elif result.get("x") is not None and all(
            r is not None and r < CVXOPT_RESCUE_RESIDUAL for r in residuals):
        status = SolverStatus.OPTIMAL_INACCURATE
    elif result.get("iterations", 0) >= options["max_iters"]:
        status = SolverStatus.ITERATION_LIMIT
    else:
        status = SolverStatus.SOLVER_ERROR
    point = np.asarray(result["x"]).ravel() if status.solved else None
    objective = float(result["primal objective"]) if status.solved else None
    return point, SolveReport(backend_name, status, built, elapsed,
                              iterations=result.get("iterations"), objective=objective,
                              message=message)
