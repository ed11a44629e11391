"""What every solver path shares: status mapping, the inaccurate-point rule, regularisation.

Every backend adapter (Clarabel, SCS, CVXOPT, SDPA, cvxpy's solvers, ``ipm``) maps its native
outcome onto :class:`tcscframe.types.SolverStatus` with the tables and functions here and
nowhere else, stops short by one rule (:func:`stopped_status`, applied to the residuals that
:meth:`tcscframe.lmi.cone.ConeProgram.residuals` recomputes for every backend) and shifts a
Schur complement that is not numerically positive definite by one table
(:data:`CHOLESKY_SHIFTS`, with a budget per solve: :class:`ShiftBudget`).

The status is the solver's word about its own tolerances; it never decides a certificate
(:func:`tcscframe.lmi.regions.certificate_check` does, by eigenvalues). That is why a stopped
solve returns its point whatever its residuals (:func:`stopped_status` only chooses the word).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg.lapack

from tcscframe.types import SolverStatus

#: cvxpy's status strings onto ours (cvxpy's own vocabulary is stable across its solvers).
CVXPY_STATUS = {
    "optimal": SolverStatus.OPTIMAL,
    "optimal_inaccurate": SolverStatus.OPTIMAL_INACCURATE,
    "infeasible": SolverStatus.INFEASIBLE,
    "infeasible_inaccurate": SolverStatus.INFEASIBLE_INACCURATE,
    "unbounded": SolverStatus.UNBOUNDED,
    "unbounded_inaccurate": SolverStatus.UNBOUNDED_INACCURATE,
    "user_limit": SolverStatus.ITERATION_LIMIT,
    "solver_error": SolverStatus.SOLVER_ERROR,
}

#: ours onto cvxpy's (for :class:`.ipm_front` as a cvxpy solver); an early stop at an accepted
#: point has no cvxpy word and never happens on that path (no acceptance test there).
TO_CVXPY_STATUS = {
    SolverStatus.OPTIMAL: "optimal",
    SolverStatus.ACCEPTED: "optimal_inaccurate",
    SolverStatus.OPTIMAL_INACCURATE: "optimal_inaccurate",
    SolverStatus.INFEASIBLE: "infeasible",
    SolverStatus.INFEASIBLE_INACCURATE: "infeasible_inaccurate",
    SolverStatus.UNBOUNDED: "unbounded",
    SolverStatus.UNBOUNDED_INACCURATE: "unbounded_inaccurate",
    SolverStatus.ITERATION_LIMIT: "user_limit",
    SolverStatus.SOLVER_ERROR: "solver_error",
}

#: sdpap phase values onto ours (the reading of cvxpy's ``SDPA.STATUS_MAP``: sdpap's primal is
#: our problem), except ``pdINF``: "primal and dual infeasible" certifies neither (SDPA said it
#: of ``min -x1 s.t. x1 = x2, x2 >= 0``, which is unbounded), so it is a failure.
SDPA_STATUS = {
    "pdOPT": SolverStatus.OPTIMAL,
    "pFEAS": SolverStatus.OPTIMAL_INACCURATE,
    "dFEAS": SolverStatus.OPTIMAL_INACCURATE,
    "pdFEAS": SolverStatus.OPTIMAL_INACCURATE,
    "pdINF": SolverStatus.SOLVER_ERROR,
    "pFEAS_dINF": SolverStatus.UNBOUNDED,
    "pINF_dFEAS": SolverStatus.INFEASIBLE,
    "pUNBD": SolverStatus.UNBOUNDED,
    "dUNBD": SolverStatus.INFEASIBLE,
    "noINFO": SolverStatus.SOLVER_ERROR,
}


#: Clarabel's ``SolverStatus`` names onto ours; a stop by a limit or on numerical trouble goes
#: through :func:`stopped_status` (see :func:`clarabel_status`).
CLARABEL_STATUS = {
    "Solved": SolverStatus.OPTIMAL,
    "AlmostSolved": SolverStatus.OPTIMAL_INACCURATE,
    "PrimalInfeasible": SolverStatus.INFEASIBLE,
    "AlmostPrimalInfeasible": SolverStatus.INFEASIBLE_INACCURATE,
    "DualInfeasible": SolverStatus.UNBOUNDED,
    "AlmostDualInfeasible": SolverStatus.UNBOUNDED_INACCURATE,
    "MaxIterations": SolverStatus.ITERATION_LIMIT,
    "MaxTime": SolverStatus.ITERATION_LIMIT,
}

#: SCS's ``status_val`` onto ours (SCS 3: ``scs.h``); 2 (solved inaccurate) is also what it
#: reports at its iteration limit, told apart by :func:`scs_status`.
SCS_STATUS = {
    1: SolverStatus.OPTIMAL,
    2: SolverStatus.OPTIMAL_INACCURATE,
    -1: SolverStatus.UNBOUNDED,
    -6: SolverStatus.UNBOUNDED_INACCURATE,
    -2: SolverStatus.INFEASIBLE,
    -7: SolverStatus.INFEASIBLE_INACCURATE,
}


def clarabel_status(name: str, primal_residual, dual_residual) -> SolverStatus:
    """Our status for a Clarabel status name: the table, or for a stop short of it
    (``MaxIterations``, ``MaxTime``, ``NumericalError``, ``InsufficientProgress``...) the one
    inaccurate-point rule."""
    status = CLARABEL_STATUS.get(name, SolverStatus.SOLVER_ERROR)
    if status in (SolverStatus.ITERATION_LIMIT, SolverStatus.SOLVER_ERROR):
        return stopped_status(primal_residual, dual_residual, status)
    return status


def scs_status(value: int, iterations: int, max_iterations: int, primal_residual,
               dual_residual) -> SolverStatus:
    """Our status for SCS's ``status_val``: at its iteration limit SCS says "solved
    inaccurate" whatever its residuals, so there the one inaccurate-point rule decides."""
    status = SCS_STATUS.get(value, SolverStatus.SOLVER_ERROR)
    if status is SolverStatus.OPTIMAL_INACCURATE and iterations >= max_iterations:
        status = SolverStatus.ITERATION_LIMIT
    if status in (SolverStatus.ITERATION_LIMIT, SolverStatus.SOLVER_ERROR):
        return stopped_status(primal_residual, dual_residual, status)
    return status


def sdpa_status(phase: str, has_objective: bool) -> SolverStatus:
    """Our status for an sdpap phase. Without an objective SDPA's relative gap is 0/0 and it
    ends ``pdFEAS`` (or ``pFEAS``) where it would end ``pdOPT``: a primal point feasible to its
    tolerance is then optimal by definition (measured: stage 1 of the 23-state stand-in, dual
    and primal errors below 1e-9, was reported inaccurate and gave no controller)."""
    if not has_objective and phase in ("pdFEAS", "pFEAS"):
        return SolverStatus.OPTIMAL
    return SDPA_STATUS.get(phase, SolverStatus.SOLVER_ERROR)


#: Relative primal and dual residual below which a solve stopped short (numerical trouble, a
#: stall, a limit) is called ``optimal_inaccurate``; above it the stop's own status stays. The
#: point comes back either way, for the caller to check.
RESCUE_RESIDUAL = 1e-3


def stopped_status(primal_residual, dual_residual, stop: SolverStatus) -> SolverStatus:
    """The one inaccurate-point rule: a solve stopped short with status ``stop``
    (``iteration_limit``, ``solver_error``) is ``optimal_inaccurate`` when both its relative
    residuals are below :data:`RESCUE_RESIDUAL` (nearly optimal), else ``stop``."""
    residuals = (primal_residual, dual_residual)
    if all(r is not None and np.isfinite(r) and r < RESCUE_RESIDUAL for r in residuals):
        return SolverStatus.OPTIMAL_INACCURATE
    return stop


def cvxopt_status(result: dict, max_iters: int) -> tuple[SolverStatus, str]:
    """Our status for a CVXOPT ``conelp`` result, and a message with its residuals."""
    native = result["status"]
    residuals = [result.get(key) for key in ("primal infeasibility", "dual infeasibility")]
    message = (f"cvxopt status {native}; primal infeasibility {residuals[0]}, dual "
               f"infeasibility {residuals[1]}, relative gap {result.get('relative gap')}")
    if native == "optimal":
        return SolverStatus.OPTIMAL, message
    if native == "primal infeasible":
        return SolverStatus.INFEASIBLE, message
    if native == "dual infeasible":
        return SolverStatus.UNBOUNDED, message
    stop = SolverStatus.ITERATION_LIMIT if result.get("iterations", 0) >= max_iters \
        else SolverStatus.SOLVER_ERROR
    return stopped_status(*residuals, stop), message


#: Relative diagonal shifts tried, in turn, when the Jacobi-equilibrated Schur complement
#: (unit diagonal) is not numerically positive definite. Near a degenerate optimum (a face of
#: optimal points) the normal equations lose definiteness in the last digits; a shift perturbs
#: only the search direction, which iterative refinement corrects, never the point or the
#: residuals that decide the stop (the static regularisation of interior-point solvers such as
#: Clarabel: Goulart & Chen, arXiv:2405.12762, 2024).
CHOLESKY_SHIFTS = (0.0, 1e-12, 1e-10, 1e-8)


def regularised_cholesky(matrix, shifts=CHOLESKY_SHIFTS):
    """``(lower factor, shift)`` of the first ``matrix + shift I`` that LAPACK factors, for
    ``shift`` in ``shifts``; :class:`ArithmeticError` when none does."""
    info = 0
    for shift in shifts:
        shifted = matrix if not shift else matrix + shift * np.eye(matrix.shape[0])
        factor, info = scipy.linalg.lapack.dpotrf(shifted, lower=1, clean=0, overwrite_a=0)
        if info == 0:
            return factor, shift
    raise ArithmeticError(f"Schur complement not positive definite (dpotrf info {info} with "
                          f"a relative shift {shifts[-1]})")


#: Shifted factorisations allowed per solve where the solver cannot stop itself (CVXOPT's
#: ``kktsolver``). On the 23-state stand-in a shifted CVXOPT did not recover but wandered
#: (primal residual growing) to its iteration limit, 4x the time of stopping: past this budget
#: the solve stops as singular, with its last point.
SHIFTED_FACTORISATIONS = 3


class ShiftBudget:
    """:func:`regularised_cholesky` with at most ``count`` shifted factorisations in all (on
    the paper's stage 2 with a trace objective CVXOPT stopped one iteration short of its
    tolerances, "singular KKT matrix", and, shifted, ended "optimal" one iteration later);
    past the budget only the unshifted factorisation is tried."""

    def __init__(self, count: int = SHIFTED_FACTORISATIONS):
        self.count = self.remaining = count

    def cholesky(self, matrix):
        """``(lower factor, True)`` for ``scipy.linalg.cho_solve``; :class:`ArithmeticError`
        ("singular KKT matrix") when no allowed shift makes ``matrix`` factor."""
        shifts = CHOLESKY_SHIFTS if self.remaining > 0 else CHOLESKY_SHIFTS[:1]
        try:
            factor, shift = regularised_cholesky(matrix, shifts)
        except ArithmeticError as exc:
            raise ArithmeticError(f"singular KKT matrix (after {self.count} shifted "
                                  f"factorisations): {exc}") from exc
        self.remaining -= 1 if shift else 0
        return factor, True


__all__ = ["CHOLESKY_SHIFTS", "CLARABEL_STATUS", "CVXPY_STATUS", "RESCUE_RESIDUAL",
           "SCS_STATUS", "SDPA_STATUS", "SHIFTED_FACTORISATIONS", "ShiftBudget",
           "TO_CVXPY_STATUS", "clarabel_status", "cvxopt_status", "regularised_cholesky",
           "scs_status", "sdpa_status", "stopped_status"]
