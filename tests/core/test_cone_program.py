"""The conic contract of the core (``tcscframe.lmi.cone``): the ``svec`` convention, the cone
program of an LMI problem, and the residual and certificate checks every backend's answer is
held to, on cases whose answers are known by hand."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from tcscframe.lmi import (ConeCertificate, ConeDimensions, ConeProgram, LmiProblem,
                           cone_min_eigenvalue, project, scalar_times, smat, svec, svec_to_vec)
from tcscframe.lmi.cone import finished_solution
from tcscframe.types import SolverStatus


@pytest.mark.parametrize("k", [1, 2, 5])
def test_svec_is_an_isometry_in_the_lower_triangle_by_columns(k):
    rng = np.random.default_rng(k)
    U, V = rng.standard_normal((2, k, k))
    U, V = U + U.T, V + V.T
    assert svec(U) @ svec(V) == pytest.approx(np.trace(U @ V))
    np.testing.assert_allclose(smat(svec(U), k), U)
    Q = svec_to_vec(k)
    np.testing.assert_allclose((Q.T @ Q).toarray(), np.eye(k * (k + 1) // 2), atol=1e-15)
    np.testing.assert_allclose(Q @ svec(U), U.ravel(order="F"))
    M = rng.standard_normal((k, k))  # any square matrix: Q^T vec(M) is svec of its symmetric part
    np.testing.assert_allclose(Q.T @ M.ravel(order="F"), svec(0.5 * (M + M.T)))
    if k == 2:  # the order: (0,0), (1,0), (1,1), off-diagonal times sqrt(2)
        np.testing.assert_allclose(svec(np.array([[1.0, 2.0], [2.0, 3.0]])),
                                   [1.0, 2.0 * np.sqrt(2.0), 3.0])


def test_cone_program_of_an_lmi_problem_holds_its_blocks():
    """``h - G x`` is the ``svec`` of ``-(block + margin I)`` for every block at any ``x``;
    the factored form's ``vec`` rows are the same map; the acceptance test is attached."""
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    problem = LmiProblem("lyapunov")
    X = problem.symmetric("X", 2)
    t = problem.scalar("t")
    problem.require_negative("lyapunov", A @ X + X @ A.T, margin=1e-3)
    problem.require_positive("X>=tI", X - scalar_times(t, np.eye(2)), margin=1.0)
    problem.minimise(X.trace())
    problem.accept_when(lambda values: True)
    program = problem.cone_program()
    assert program.dims == ConeDimensions(s=(2, 2))
    assert program.factored is not None and program.accept is not None
    x = np.random.default_rng(0).standard_normal(problem.n_unknowns)
    values = problem.values(x)
    expected = np.concatenate([svec(-(A @ values["X"] + values["X"] @ A.T) - 1e-3 * np.eye(2)),
                               svec(values["X"] - values["t"][0, 0] * np.eye(2) -
                                    np.eye(2))])
    np.testing.assert_allclose(program.slack(x), expected, atol=1e-14)
    full = sp.vstack([b.coefficients for b in program.factored.blocks]) @ x
    constant = np.concatenate([b.constant for b in program.factored.blocks])
    Q = sp.block_diag([svec_to_vec(2)] * 2)
    np.testing.assert_allclose(constant - full, Q @ expected, atol=1e-14)
    np.testing.assert_allclose(program.c, [1.0, 0.0, 1.0, 0.0])


def test_residuals_of_a_known_primal_dual_pair():
    """``min x1 + x2 s.t. x >= 0, x1 + x2 = 1``: ``x = (0.5, 0.5)``, ``z = 0``, ``y = -1``
    is optimal; its residuals are 0, and moving ``x`` off the equality shows in ``primal``."""
    program = ConeProgram([1.0, 1.0], -np.eye(2), np.zeros(2), ConeDimensions(l=2),
                          [[1.0, 1.0]], [1.0])
    found = program.residuals([0.5, 0.5], None, np.zeros(2), [-1.0])
    assert found["primal"] == 0 and found["dual"] == 0 and found["gap"] == 0
    assert found["primal_objective"] == found["dual_objective"] == 1.0
    off = program.residuals([1.0, 0.5], None, np.zeros(2), [-1.0])
    assert off["primal"] == pytest.approx(0.5)


def test_certificates_are_checked_from_the_data():
    """A Farkas pair for ``x >= 1, x <= -1`` proves infeasibility with an infinite exclusion
    radius; a wrong one (no decrease) proves nothing and its claim becomes a solver error; a
    claim without a certificate stands as the solver's word, said so."""
    program = ConeProgram([1.0], [[-1.0], [1.0]], [-1.0, -1.0], ConeDimensions(l=2))
    farkas = ConeCertificate("infeasible", z=np.array([0.5, 0.5]))
    assert program.certificate_residuals(farkas)["exclusion_radius"] == np.inf
    wrong = ConeCertificate("infeasible", z=np.array([-1.0, 0.0]))  # projected: no decrease
    assert program.certificate_residuals(wrong)["exclusion_radius"] == 0.0
    refused = finished_solution(program, SolverStatus.INFEASIBLE, certificate=wrong,
                                message="claimed")
    assert refused.status is SolverStatus.SOLVER_ERROR and "does not hold" in refused.message
    unproved = finished_solution(program, SolverStatus.INFEASIBLE, message="claimed")
    assert unproved.status is SolverStatus.INFEASIBLE and "no certificate" in unproved.message
    kept = finished_solution(program, SolverStatus.INFEASIBLE, certificate=farkas)
    assert kept.status is SolverStatus.INFEASIBLE and kept.x is None
    ray_program = ConeProgram([-1.0], [[-1.0]], [0.0], ConeDimensions(l=1))  # min -x, x >= 0
    ray = ConeCertificate("unbounded", x=np.array([1.0]))
    assert ray_program.certificate_residuals(ray)["ray_violation"] == 0.0


def test_cone_membership_and_projection():
    dims = ConeDimensions(l=1, q=(3,), s=(2,))
    inside = np.concatenate([[1.0], [2.0, 1.0, 1.0], svec(np.eye(2))])
    assert cone_min_eigenvalue(dims, inside) == pytest.approx(min(1.0, 2 - np.sqrt(2), 1.0))
    outside = np.concatenate([[-1.0], [0.0, 3.0, 4.0], svec(np.diag([1.0, -2.0]))])
    projected = project(dims, outside)
    assert cone_min_eigenvalue(dims, projected) >= -1e-12
    np.testing.assert_allclose(projected[1:4], [2.5, 1.5, 2.0])  # (t + |u|)/2 on the boundary
    np.testing.assert_allclose(smat(projected[4:], 2), np.diag([1.0, 0.0]))


def test_a_malformed_program_is_refused_with_its_sizes():
    with pytest.raises(ValueError, match="cone of size 3"):
        ConeProgram([1.0], [[1.0], [1.0]], [0.0, 0.0], ConeDimensions(s=(2,)))
