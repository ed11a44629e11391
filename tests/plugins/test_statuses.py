"""The shared status rules of the solver backends (tcscframe_solvers.statuses), value by value.

Each rule is checked at its documented boundary: CVXOPT's and SDPA's words onto ours, the
inaccurate-point rule at exactly :data:`RESCUE_RESIDUAL`, and the regularised Cholesky factor
against ``numpy.linalg.cholesky`` of the shifted matrix.
"""

import numpy as np
import pytest

from tcscframe.types import SolverStatus
from tcscframe_solvers.statuses import (CHOLESKY_SHIFTS, RESCUE_RESIDUAL, cvxopt_status,
                                        regularised_cholesky, sdpa_status, stopped_status)


def test_an_unknown_sdpa_phase_is_a_solver_error():
    assert sdpa_status("nonsense", has_objective=True) is SolverStatus.SOLVER_ERROR
    assert sdpa_status("nonsense", has_objective=False) is SolverStatus.SOLVER_ERROR
    assert sdpa_status("pFEAS", has_objective=True) is SolverStatus.OPTIMAL_INACCURATE


def test_the_rescue_residual_is_strict():
    limit = SolverStatus.ITERATION_LIMIT
    assert stopped_status(RESCUE_RESIDUAL, 1e-9, limit) is limit
    assert stopped_status(1e-9, RESCUE_RESIDUAL, limit) is limit
    assert stopped_status(0.999 * RESCUE_RESIDUAL, 1e-9, limit) is \
        SolverStatus.OPTIMAL_INACCURATE
    assert stopped_status(np.nan, 1e-9, limit) is limit
    assert stopped_status(1e-9, np.inf, limit) is limit


def test_cvxopt_words_and_message():
    result = {"status": "unknown", "primal infeasibility": 2e-6,
              "dual infeasibility": 3e-2, "relative gap": 0.5, "iterations": 7}
    status, message = cvxopt_status(result, 100)
    assert status is SolverStatus.SOLVER_ERROR
    assert message == ("cvxopt status unknown; primal infeasibility 2e-06, dual infeasibility "
                       "0.03, relative gap 0.5")
    assert cvxopt_status(dict(result, status="primal infeasible"), 100)[0] is \
        SolverStatus.INFEASIBLE
    assert cvxopt_status(dict(result, status="dual infeasible"), 100)[0] is \
        SolverStatus.UNBOUNDED
    assert cvxopt_status(dict(result, iterations=100), 100)[0] is SolverStatus.ITERATION_LIMIT
    # no iteration count: not at the limit, even with a limit of one iteration
    no_count = {k: v for k, v in result.items() if k != "iterations"}
    assert cvxopt_status(no_count, 1)[0] is SolverStatus.SOLVER_ERROR
    assert cvxopt_status(no_count, 0)[0] is SolverStatus.ITERATION_LIMIT


def test_the_cholesky_factor_is_of_the_first_shift_that_factors():
    rng = np.random.default_rng(0)
    M = rng.standard_normal((4, 4))
    spd = M @ M.T + 4 * np.eye(4)
    lower, shift = regularised_cholesky(spd)
    assert shift == 0.0
    np.testing.assert_allclose(np.tril(lower), np.linalg.cholesky(spd), rtol=1e-12)
    # a singular matrix (rank 2) in Fortran order, so that LAPACK could work in place: the
    # shifted retry factors the caller's matrix plus the shift, and the matrix is unchanged
    v = rng.standard_normal((4, 2))
    singular = np.asfortranarray(v @ v.T)
    kept = singular.copy()
    lower, shift = regularised_cholesky(singular, (0.0, 1e-8, 1e-4))
    assert shift in (1e-8, 1e-4)
    np.testing.assert_array_equal(singular, kept)
    np.testing.assert_allclose(np.tril(lower) @ np.tril(lower).T,
                               kept + shift * np.eye(4), atol=1e-12)
    negative = -np.eye(3)
    with pytest.raises(ArithmeticError, match=r"^Schur complement not positive definite "
                                              r"\(dpotrf info 1 with a relative shift "
                                              r"1e-08\)$"):
        regularised_cholesky(negative, (0.0, 1e-12, 1e-8))
    assert CHOLESKY_SHIFTS[0] == 0.0


def test_clarabel_words_and_its_stops():
    """Clarabel's status names (its documentation's ``SolverStatus``); a stop short of them is
    rescued by the residuals alone."""
    from tcscframe_solvers.statuses import clarabel_status

    assert clarabel_status("Solved", None, None) is SolverStatus.OPTIMAL
    assert clarabel_status("PrimalInfeasible", 1.0, 1.0) is SolverStatus.INFEASIBLE
    assert clarabel_status("AlmostDualInfeasible", 1.0, 1.0) is \
        SolverStatus.UNBOUNDED_INACCURATE
    for stop, status in (("MaxIterations", SolverStatus.ITERATION_LIMIT),
                         ("MaxTime", SolverStatus.ITERATION_LIMIT),
                         ("NumericalError", SolverStatus.SOLVER_ERROR),
                         ("InsufficientProgress", SolverStatus.SOLVER_ERROR)):
        assert clarabel_status(stop, 1e-2, 1e-9) is status
        assert clarabel_status(stop, 1e-6, 1e-9) is SolverStatus.OPTIMAL_INACCURATE


def test_scs_values_and_its_iteration_limit():
    """SCS's ``status_val`` (1 solved, 2 solved inaccurate, -2 infeasible, ...): "solved
    inaccurate" at the iteration limit is a stop, decided by the residuals."""
    from tcscframe_solvers.statuses import scs_status

    assert scs_status(1, 10, 100, None, None) is SolverStatus.OPTIMAL
    assert scs_status(-2, 10, 100, 1.0, 1.0) is SolverStatus.INFEASIBLE
    assert scs_status(-6, 10, 100, 1.0, 1.0) is SolverStatus.UNBOUNDED_INACCURATE
    assert scs_status(2, 99, 100, 1.0, 1.0) is SolverStatus.OPTIMAL_INACCURATE
    assert scs_status(2, 100, 100, 1.0, 1.0) is SolverStatus.ITERATION_LIMIT
    assert scs_status(2, 100, 100, 1e-6, 1e-6) is SolverStatus.OPTIMAL_INACCURATE
    assert scs_status(-4, 10, 100, 1.0, 1.0) is SolverStatus.SOLVER_ERROR
    assert scs_status(-4, 10, 100, 1e-6, 1e-6) is SolverStatus.OPTIMAL_INACCURATE


def test_the_shift_budget_counts_only_shifted_factorisations():
    from tcscframe_solvers.statuses import ShiftBudget

    rng = np.random.default_rng(1)
    v = rng.standard_normal((4, 2))
    singular, spd = v @ v.T, v @ v.T + np.eye(4)
    budget = ShiftBudget(2)
    assert budget.count == budget.remaining == 2
    assert budget.cholesky(spd)[1] is True and budget.remaining == 2
    budget.cholesky(singular)
    assert budget.remaining == 1
    budget.cholesky(singular)
    with pytest.raises(ArithmeticError, match=r"^singular KKT matrix \(after 2 shifted "
                                              r"factorisations\): Schur complement not "
                                              r"positive definite \(dpotrf info \d+ with a "
                                              r"relative shift 0\.0\)$"):
        budget.cholesky(singular)
