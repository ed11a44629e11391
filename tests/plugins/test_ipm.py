"""tcscframe's own interior-point method (``tcscframe_solvers.ipm``): optima known from an
independent source, certificates of infeasibility and unboundedness checked by eigenvalues,
limits, progress, and agreement with CVXOPT on the paper case's LMIs.

The backend conformance checks (``tcscframe.testing.backend_checks``) run it as ``ipm`` as well."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from tcscframe.lmi.problem import LmiProblem, bmat, scalar_times
from tcscframe.registry import get_registry
from tcscframe.types import SolverStatus
from tcscframe_solvers.cones import ConeDims, min_eigenvalue
from tcscframe_solvers.ipm import IpmOptions
from tcscframe.lmi.cone import ConeCertificate, cone_to_vec
from tcscframe_solvers.cvxpy_adapter import solve_cvxpy
from tcscframe_solvers.ipm_front import lmi_cone_form, solve_lmi_ipm


def test_maximal_riccati_solution_is_the_stabilising_are_solution():
    # max trace P s.t. [[A'P + PA + Q, PB], [B'P, R]] >= 0: the largest P is the stabilising
    # solution of A'P + PA - P B R^-1 B'P + Q = 0 (Willems 1971), computed by scipy's Schur
    # method; a matrix unknown in a 2 x 2 pattern exercises the structured Schur complement
    rng = np.random.default_rng(4)
    A = rng.standard_normal((4, 4))
    B = rng.standard_normal((4, 2))
    Q, R = np.eye(4), np.eye(2)
    expected = scipy.linalg.solve_continuous_are(A, B, Q, R)  # stabilising = maximal
    problem = LmiProblem("riccati")
    P = problem.symmetric("P", 4)
    problem.require_positive("riccati", bmat([[A.T @ P + P @ A + Q, P @ B], [B.T @ P, R]]))
    problem.minimise(-1.0 * P.trace())
    result = solve_lmi_ipm(problem, IpmOptions(abstol=1e-9, reltol=1e-9, feastol=1e-9))
    assert result.status is SolverStatus.OPTIMAL
    np.testing.assert_allclose(problem.values(result.x)["P"], expected,
                               atol=1e-5 * np.abs(expected).max())


def test_norm_minimisation_reaches_the_largest_singular_value():
    # min t s.t. [[t I, M], [M^T, t I]] >= 0: t* = sigma_max(M) (numpy's SVD)
    M = np.random.default_rng(5).standard_normal((3, 5))
    problem = LmiProblem("norm")
    t = problem.scalar("t")
    problem.require_positive("norm", bmat([[scalar_times(t, np.eye(3)), M],
                                           [M.T, scalar_times(t, np.eye(5))]]))
    problem.minimise(t)
    result = solve_lmi_ipm(problem, IpmOptions(abstol=1e-10, reltol=1e-10, feastol=1e-10))
    assert result.status is SolverStatus.OPTIMAL
    assert result.x[0] == pytest.approx(np.linalg.svd(M, compute_uv=False)[0], rel=1e-8)


def test_equality_constrained_cvxpy_problem_maxcut_triangle():
    # min <A, X> s.t. diag(X) = 1, X >= 0 for the triangle graph: >= 1'X1 - 3 >= -3, attained
    # by X = 1.5 I - 0.5 11' (analytic); posed in cvxpy, its equalities kept in ipm's KKT system
    import cvxpy as cp

    X = cp.Variable((3, 3), symmetric=True)
    adjacency = np.ones((3, 3)) - np.eye(3)
    problem = cp.Problem(cp.Minimize(cp.trace(adjacency @ X)), [cp.diag(X) == 1, X >> 0])
    tight = {"abstol": 1e-9, "reltol": 1e-9, "feastol": 1e-9}
    report = solve_cvxpy(problem, get_registry().create("solver backend", "ipm", tight))
    assert report.status is SolverStatus.OPTIMAL
    assert report.objective == pytest.approx(-3.0, abs=1e-5)
    np.testing.assert_allclose(X.value, 1.5 * np.eye(3) - 0.5, atol=1e-3)


def _farkas_holds(problem, z):
    """The Farkas alternative checked from the data, independently of the solver's word:
    ``z`` in the cone, ``h^T z = -1`` and ``G^T z`` small enough that no ``x`` of moderate
    norm can be feasible."""
    c, G, h, dims = lmi_cone_form(problem)
    assert min_eigenvalue(dims, z) >= -1e-9
    assert h @ z == pytest.approx(-1.0)
    return np.linalg.norm(G.T @ z)


def test_infeasible_pair_has_a_checked_certificate():
    problem = LmiProblem("infeasible")
    X = problem.symmetric("X", 2)
    problem.require_positive("X>=I", X, 1.0)
    problem.require_negative("X<=I/2", X - 0.5 * np.eye(2))
    result = solve_lmi_ipm(problem)
    assert result.status is SolverStatus.INFEASIBLE and result.x is None
    assert _farkas_holds(problem, result.z) < 1e-6
    assert result.residuals["exclusion_radius"] > 1e5
    assert "Farkas certificate checked" in result.message


def test_the_certificate_tolerance_is_separate_from_convergence():
    """``infeasibility_tolerance`` decides certificates only: tightened to 1e-10, the
    Lyapunov LMI of an unstable matrix takes more iterations and proves a larger exclusion
    radius (``>= 1e9``, recomputed from the data), while an optimal problem's answer is the
    same point in the same iterations; ``feastol`` tightened alone changes the optimal
    answer, not the certificate."""
    unstable = np.array([[0.5, 1.0, 0.0], [0.0, -1.0, 2.0], [0.0, 0.0, -2.0]])
    infeasible = LmiProblem("unstable")
    X = infeasible.symmetric("X", 3)
    infeasible.require_positive("X>=I", X, 1.0)
    infeasible.require_negative("lyapunov", unstable.T @ X + X @ unstable, margin=1e-3)
    loose, tight = solve_lmi_ipm(infeasible), solve_lmi_ipm(
        infeasible, IpmOptions(infeasibility_tolerance=1e-10))
    assert loose.status is tight.status is SolverStatus.INFEASIBLE
    assert tight.iterations > loose.iterations
    program = infeasible.cone_program()
    proof = program.certificate_residuals(ConeCertificate(
        "infeasible", z=cone_to_vec(program.dims).T @ tight.z))
    assert proof["exclusion_radius"] >= 1e9 > loose.residuals["exclusion_radius"]
    feastol_only = solve_lmi_ipm(infeasible, IpmOptions(feastol=1e-10))
    assert feastol_only.iterations == loose.iterations
    A = np.array([[-1.0, 4.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])
    optimal = LmiProblem("lyapunov")
    P = optimal.symmetric("P", 3)
    optimal.require_negative("lyapunov", A.T @ P + P @ A + np.eye(3))
    optimal.minimise(P.trace())
    first = solve_lmi_ipm(optimal)
    second = solve_lmi_ipm(optimal, IpmOptions(infeasibility_tolerance=1e-10))
    assert first.status is second.status is SolverStatus.OPTIMAL
    assert first.iterations == second.iterations
    np.testing.assert_array_equal(first.x, second.x)
    assert solve_lmi_ipm(optimal, IpmOptions(feastol=1e-10)).iterations > first.iterations


def test_lyapunov_lmi_of_an_unstable_matrix_is_infeasible():
    # A has the eigenvalue +0.5: no X > 0 with A'X + XA < 0 (Lyapunov's theorem)
    A = np.array([[0.5, 1.0, 0.0], [0.0, -1.0, 2.0], [0.0, 0.0, -2.0]])
    problem = LmiProblem("unstable")
    X = problem.symmetric("X", 3)
    problem.require_positive("X>=I", X, 1.0)
    problem.require_negative("lyapunov", A.T @ X + X @ A, margin=1e-3)
    result = solve_lmi_ipm(problem)
    assert result.status is SolverStatus.INFEASIBLE
    assert _farkas_holds(problem, result.z) < 1e-6


def test_unbounded_problem_has_a_checked_ray():
    # min -trace(X) + y s.t. X >= I, y >= 1: along d = (I, 0) the objective decreases without
    # bound and every point stays feasible
    problem = LmiProblem("unbounded")
    X = problem.symmetric("X", 2)
    y = problem.scalar("y")
    problem.require_positive("X>=I", X, 1.0)
    problem.require_positive("y>=1", y - 1.0)
    problem.minimise(-1.0 * X.trace() + y)
    result = solve_lmi_ipm(problem)
    assert result.status is SolverStatus.UNBOUNDED
    c, G, h, dims = lmi_cone_form(problem)
    assert c @ result.x == pytest.approx(-1.0)
    assert -min_eigenvalue(dims, -(G @ result.x)) <= 1e-8  # G d <= 0: a recession direction


def test_iteration_and_wall_time_limits_stop_and_say_so(capsys):
    A = np.array([[-1.0, 4.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])
    problem = LmiProblem("lyapunov")
    X = problem.symmetric("X", 3)
    problem.require_negative("lyapunov", A.T @ X + X @ A + np.eye(3))
    problem.minimise(X.trace())
    # one iteration leaves the primal residual at 1e-2: the iteration limit, with its point for
    # the caller to check; after two it is 1e-4, below the rescue threshold 1e-3, and the point
    # comes back as optimal_inaccurate
    limited = solve_lmi_ipm(problem, IpmOptions(max_iterations=1))
    assert limited.status is SolverStatus.ITERATION_LIMIT and limited.iterations == 1
    assert limited.x is not None and "iteration limit 1" in limited.message
    assert limited.residuals["pres"] > 1e-3
    rescued = solve_lmi_ipm(problem, IpmOptions(max_iterations=2))
    assert rescued.status is SolverStatus.OPTIMAL_INACCURATE and rescued.x is not None
    timed = solve_lmi_ipm(problem, IpmOptions(max_wall_time=1e-9))
    assert timed.status is SolverStatus.ITERATION_LIMIT and "wall-time limit" in timed.message
    solve_lmi_ipm(problem, IpmOptions(verbose=True))
    lines = [line for line in capsys.readouterr().err.splitlines() if "tcscframe-ipm" in line]
    assert len(lines) >= 3 and "pres" in lines[0]


def test_backend_limits_reach_the_report():
    backend = get_registry().create("solver backend", "ipm", {"max_iterations": 1})
    problem = LmiProblem("lambda-max")
    lam = problem.scalar("lambda")
    S = np.diag([1.0, 3.0, 2.0])
    problem.require_negative("S<=lambda I", S - scalar_times(lam, np.eye(3)))
    problem.minimise(lam)
    x, report = backend.solve_lmi(problem)
    assert report.status is SolverStatus.ITERATION_LIMIT and report.iterations == 1
    # the stopped iterate comes back for the caller's check, which must refuse it here:
    # lambda_max(S) = 3, so any lambda < 3 violates S <= lambda I
    assert x is not None and x[0] < 3.0


def test_cone_dims_layout():
    dims = ConeDims(2, (2, 3))
    assert dims.size == 2 + 4 + 9 and dims.degree == 7
    assert list(dims.offsets) == [2, 6, 15]


@pytest.mark.slow
def test_agrees_with_cvxopt_on_the_paper_case():
    """Both backends design the paper case with certified stages, the same minimum vertex
    damping to 1e-3 (0.1 points), and the same optimal best margin ``t*`` of the verification
    LMI (a unique optimal value) to 1e-4 relative."""
    pytest.importorskip("cvxopt")
    registry = get_registry()
    if "kundur-two-area" not in registry.names("plant"):
        pytest.skip("the Kundur plant is not registered")
    from pathlib import Path

    from tcscframe.lti.loops import closed_loop
    from tcscframe.pipeline import Pipeline
    from tcscframe.lti.polytope import VertexPolytope
    from tcscframe.schema import load_experiment
    from tcscframe.types import Specification
    from tcscframe.analysis.verification import quadratic_d_stability

    class Polytope(VertexPolytope):
        name = "paper"

    case = Path(__file__).resolve().parents[2] / "cases" / "kundur-tcsc-2007.yaml"
    models = Pipeline(load_experiment(case)).design_models()
    specification = Specification(0.05)
    results, margins = {}, {}
    for name in ("ipm", "cvxopt"):
        backend = registry.create_backend(name)
        synthesiser = registry.create("synthesiser", "dstab-lmi", {"diagnose": False})
        result = synthesiser.synthesise(Polytope(models=models), specification, backend)
        assert result.feasible, (name, result.message)
        assert all(s.solve.status is SolverStatus.OPTIMAL for s in result.stages)
        results[name] = min(result.diagnostics["vertex_min_damping_ratio"].values())
        loops = [closed_loop(m, result.controller) for m in models]
        certificate = quadratic_d_stability(loops, specification, backend)
        assert certificate.feasible, (name, certificate.message)
        margins[name] = certificate.solve.objective
    assert results["ipm"] == pytest.approx(results["cvxopt"], abs=1e-3)
    # the verification LMI of the *same* controller: both backends on the ipm design
    controller_loops = loops
    values = {}
    for name, options in (("ipm", {"early_termination": False}), ("cvxopt", None)):
        # t* is the optimum only when the solve runs to it: by default ipm stops at the
        # first iterate that certifies, whose objective is the margin there, not t*
        certificate = quadratic_d_stability(controller_loops, specification,
                                            registry.create_backend(name, options))
        values[name] = certificate.solve.objective
    assert values["ipm"] == pytest.approx(values["cvxopt"], rel=1e-4)


def _lyapunov_feasibility(objective: bool):
    """``A^T X + X A <= -1e-3 I``, ``I <= X <= 1e3 I`` (A stable: strictly feasible)."""
    A = np.array([[-1.0, 4.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])
    problem = LmiProblem("lyapunov")
    X = problem.symmetric("X", 3)
    problem.require_negative("lyapunov", A.T @ X + X @ A, margin=1e-3)
    problem.require_positive("X>=I", X, 1.0)
    problem.require_negative("X<=bound", X - 1e3 * np.eye(3))
    if objective:
        problem.minimise(X.trace())

    def lyapunov_holds(values):  # numpy's eigenvalues, independent of the solver
        X = values["X"]
        return np.linalg.eigvalsh(A.T @ X + X @ A)[-1] < 0 and np.linalg.eigvalsh(X)[0] > 0

    return problem, lyapunov_holds


@pytest.mark.parametrize("objective", [False, True])
def test_early_termination_stops_at_a_point_that_passes_the_check(objective):
    """With an acceptance test the solve stops at the first strictly feasible iterate that
    passes it: ``optimal`` without an objective, ``accepted`` with one (then its objective is
    above the optimum). A test that never passes leaves the solve exactly as without one."""
    problem, holds = _lyapunov_feasibility(objective)
    full = solve_lmi_ipm(problem, IpmOptions(early_termination=False))
    assert full.status is SolverStatus.OPTIMAL
    problem.accept_when(holds)
    early = solve_lmi_ipm(problem)
    assert early.status is (SolverStatus.ACCEPTED if objective else SolverStatus.OPTIMAL)
    assert early.iterations < full.iterations and holds(problem.values(early.x))
    assert "acceptance test" in early.message
    if objective:
        assert problem.values(early.x)["X"].trace() > problem.values(full.x)["X"].trace()
    never, _ = _lyapunov_feasibility(objective)
    never.accept_when(lambda values: False)
    unchanged = solve_lmi_ipm(never)
    assert unchanged.status is full.status and unchanged.iterations == full.iterations
    np.testing.assert_allclose(unchanged.x, full.x, rtol=1e-12)


def test_a_solve_stopped_short_of_the_gap_target_is_optimal_at_the_fallback():
    # min ||M|| as an LMI (t* = sigma_max(M), numpy's SVD): the looser gap 1e-5 is reached in
    # fewer iterations than the target 1e-7; stopped by the iteration limit in between, the
    # solve is optimal at the fallback (gap within 1e-5, value within the bound of its gap),
    # and without a fallback looser than the target the same stop is not optimal
    M = np.random.default_rng(8).standard_normal((3, 4))
    problem = LmiProblem("norm")
    t = problem.scalar("t")
    problem.require_positive("norm", bmat([[scalar_times(t, np.eye(3)), M],
                                           [M.T, scalar_times(t, np.eye(4))]]))
    problem.minimise(t)
    expected = np.linalg.svd(M, compute_uv=False)[0]
    loose = solve_lmi_ipm(problem, IpmOptions(abstol=1e-5, reltol=1e-5))
    tight = solve_lmi_ipm(problem, IpmOptions())
    assert loose.status is tight.status is SolverStatus.OPTIMAL
    assert tight.iterations > loose.iterations
    assert tight.residuals["relgap"] <= 1e-7 or tight.residuals["gap"] <= 1e-7
    assert abs(tight.x[0] - expected) <= 2e-7 * expected
    stopped = solve_lmi_ipm(problem, IpmOptions(max_iterations=loose.iterations))
    assert stopped.status is SolverStatus.OPTIMAL, stopped.message
    assert "fallback" in stopped.message
    assert min(stopped.residuals["gap"], stopped.residuals["relgap"]) <= 1e-5
    assert abs(stopped.x[0] - expected) <= 1e-5 * expected
    strict = solve_lmi_ipm(problem, IpmOptions(max_iterations=loose.iterations,
                                               fallback_abstol=1e-7, fallback_reltol=1e-7))
    assert strict.status is not SolverStatus.OPTIMAL


def test_ipm_backend_gap_defaults_differ_for_lmi_programs_and_others():
    backend = get_registry().create_backend("ipm")
    assert backend.options(lmi=False).abstol == backend.options(lmi=False).reltol == 1e-7
    assert backend.options(lmi=True).abstol == backend.options(lmi=True).reltol == 1e-5
    chosen = get_registry().create_backend("ipm", {"abstol": 1e-6, "reltol": 1e-6})
    assert chosen.options(lmi=True).abstol == chosen.options(lmi=False).reltol == 1e-6
