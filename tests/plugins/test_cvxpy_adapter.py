"""cvxpy on both sides of the conic contract (``tcscframe_solvers.cvxpy_adapter``).

- ``solve_via_cvxpy`` (how the ``mosek`` backend solves, tested here with Clarabel by its cvxpy
  name since MOSEK needs a licence): the answer to a cone program posed directly, with its
  multipliers known by hand, and an LMI program against the Lyapunov equation;
- ``solve_cvxpy``: a cvxpy problem with an equality, a second-order cone and a PSD cone solved
  by every installed backend through the contract, against Clarabel through cvxpy's own
  interface; the backends without second-order cones refuse it with a status.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
import scipy.linalg

from tcscframe.lmi import ConeDimensions, ConeProgram, LmiProblem
from tcscframe.registry import get_registry
from tcscframe.types import SolverStatus
from tcscframe_solvers.cvxpy_adapter import solve_cvxpy, solve_via_cvxpy

CLARABEL = {"max_threads": 1}


def test_a_cone_program_through_a_cvxpy_solver_by_name():
    """``min x1 + x2 + 3 x3 s.t. x1 + x2 + x3 = 2, x1 = x2, x >= 0``: optimum 2 at (1, 1, 0),
    ``y = (-1, 0)``, ``z = (0, 0, 2)`` (``c + A^T y - z = 0``, by hand)."""
    program = ConeProgram([1.0, 1.0, 3.0], -np.eye(3), np.zeros(3), ConeDimensions(l=3),
                          [[1.0, 1.0, 1.0], [1.0, -1.0, 0.0]], [2.0, 0.0])
    solution = solve_via_cvxpy(program, "CLARABEL", CLARABEL, 1, False)
    assert solution.status is SolverStatus.OPTIMAL, solution.message
    np.testing.assert_allclose(solution.x, [1.0, 1.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(solution.y, [-1.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(solution.z, [0.0, 0.0, 2.0], atol=1e-7)
    assert solution.dual_residual <= 1e-7 and solution.primal_residual <= 1e-7


def test_an_lmi_program_through_a_cvxpy_solver_by_name():
    A = np.array([[-1.0, 4.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])
    expected = scipy.linalg.solve_continuous_lyapunov(A.T, -np.eye(3))
    problem = LmiProblem("lyapunov")
    X = problem.symmetric("X", 3)
    problem.require_negative("lyapunov", A.T @ X + X @ A + np.eye(3))
    problem.minimise(X.trace())
    program = problem.cone_program()
    solution = solve_via_cvxpy(program, "CLARABEL", CLARABEL, 1, False)
    assert solution.status is SolverStatus.OPTIMAL
    np.testing.assert_allclose(problem.values(solution.x)["X"], expected, atol=1e-6)
    found = program.residuals(solution.x, None, solution.z, solution.y)
    assert found["dual"] <= 1e-7 and found["dual_cone"] >= -1e-9  # the PSD dual is svec'd
    assert abs(found["primal_objective"] - found["dual_objective"]) <= 1e-6


def _mixed_problem():
    """``min t - X11 + X22 s.t. ||x|| <= t, x1 + x2 = 1, X >= 0, tr X <= 2 + x1, X12 = 0.5``:
    equalities, a second-order cone, an orthant row and a 2 x 2 PSD block."""
    import cvxpy as cp

    x = cp.Variable(2)
    t = cp.Variable()
    X = cp.Variable((2, 2), symmetric=True)
    constraints = [cp.SOC(t, x), cp.sum(x) == 1, X >> 0, cp.trace(X) <= 2 + x[0],
                   X[0, 1] == 0.5]
    return cp.Problem(cp.Minimize(t - X[0, 0] + X[1, 1]), constraints)


def _installed(name):
    cls = get_registry().get("solver backend", name)
    return all(importlib.util.find_spec(m) is not None for m in cls.requires)


@pytest.mark.parametrize("name", ["ipm", "clarabel", "scs", "cvxopt", "sdpa"])
def test_every_backend_solves_a_cvxpy_problem_through_the_contract(name):
    if not _installed(name):
        pytest.skip(f"{name} not installed")
    reference = _mixed_problem()
    reference.solve(solver="CLARABEL", **CLARABEL)
    backend = get_registry().create_backend(name)
    problem = _mixed_problem()
    report = solve_cvxpy(problem, backend)
    if "soc" not in type(backend).cones:
        assert report.status is SolverStatus.SOLVER_ERROR and "second-order" in report.message
        return
    assert report.status.solved, report.message
    tolerance = 1e-3 if name == "scs" else 1e-5
    assert report.objective == pytest.approx(reference.value, abs=tolerance)
    # the duals reach cvxpy's constraints: the equality's multiplier as Clarabel's
    assert problem.constraints[1].dual_value == pytest.approx(
        reference.constraints[1].dual_value, abs=100 * tolerance)


def test_certificates_come_back_through_cvxpy():
    """cvxpy hands the certificate of an infeasible program back in the duals: the adapter
    returns it normalised and it holds (``ConeProgram.certificate_residuals``). For an
    unbounded one cvxpy gives no ray: the status is the solver's word, said so."""
    infeasible = ConeProgram([1.0], [[-1.0], [1.0]], [-1.0, -1.0], ConeDimensions(l=2))
    solution = solve_via_cvxpy(infeasible, "CLARABEL", CLARABEL, 1, False)
    assert solution.status is SolverStatus.INFEASIBLE, solution.message
    assert infeasible.certificate_residuals(solution.certificate)["exclusion_radius"] > 1e6
    unbounded = ConeProgram([-1.0, 0.0], [[0.0, -1.0]], [0.0], ConeDimensions(l=1),
                            [[1.0, -1.0]], [0.0])
    solution = solve_via_cvxpy(unbounded, "CLARABEL", CLARABEL, 1, False)
    assert solution.status is SolverStatus.UNBOUNDED, solution.message
    assert solution.certificate is None and "no certificate" in solution.message
