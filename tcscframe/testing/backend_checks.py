"""Conformance checks of a solver backend, on LMI problems whose answers are known
independently of any solver:

- an LP whose optimum is read off its constraints;
- ``min lambda s.t. S <= lambda I``: the optimum is ``lambda_max(S)`` (numpy);
- ``min trace(X) s.t. A^T X + X A <= -I``: the optimum is the Lyapunov solution of
  ``A^T X + X A = -I`` (scipy), since every feasible ``X`` dominates it;
- a feasibility problem without objective, where every feasible point is optimal;
- the infeasible pair ``X >= I, X <= I/2``;
- cone programs posed directly (not from an LMI problem): an LP with equalities and an
  orthant whose optimum and multipliers are known by hand, a second-order cone program for
  backends that declare ``soc``, an infeasible and an unbounded one.

Each LMI runs through both ways a caller may take, ``solve_lmi`` and the contract itself,
``solve`` on :meth:`LmiProblem.cone_program`, whose :class:`tcscframe.lmi.cone.ConeSolution`
is checked from the data: the residuals, the gap and the cone membership of ``s`` and ``z``
recomputed here (:meth:`ConeProgram.residuals`), a certificate by
:meth:`ConeProgram.certificate_residuals`. Tolerances scale with the backend's declared
``accuracy``.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg

from ..lmi.cone import ConeDimensions, ConeProgram
from ..lmi.problem import LmiProblem, scalar_times, solve_lmi
from ..types import SolverStatus
from .common import CheckSkipped, check_declared_metadata

#: the cone families a backend may declare (``SolverBackend.cones``)
CONE_FAMILIES = frozenset({"lp", "soc", "psd", "qp"})
#: statuses of a solve stopped by a limit: never ``optimal``
STOPPED = (SolverStatus.ITERATION_LIMIT, SolverStatus.OPTIMAL_INACCURATE,
           SolverStatus.SOLVER_ERROR)
#: a stable A whose Lyapunov problem is the reference of several checks
LYAPUNOV_A = np.array([[-1.0, 4.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])


def _backends(name, registry, workdir, **options):
    cls = registry.get("solver backend", name)
    return [registry.create("solver backend", name, {**params, **options})
            for params in cls.conformance_examples(workdir)]


def _both_ways(problem, backend):
    """``[(path, status, objective, x)]`` from ``solve_lmi`` and from ``solve`` on the cone
    program (whose answer is checked from the data, :func:`_contract_holds`)."""
    direct = solve_lmi(problem, backend)
    program = problem.cone_program()
    solution = backend.solve(program)
    _contract_holds(program, solution, backend)
    return [("solve_lmi", direct.report.status, direct.report.objective, direct.x),
            ("solve", solution.status, solution.objective, solution.x)]


def _contract_holds(program, solution, backend):
    """What a :class:`~tcscframe.lmi.cone.ConeSolution` says, recomputed from the program:
    for ``optimal`` the residuals and gap within the backend's accuracy, ``s`` and ``z`` in
    the cone, the reported residuals and objective those of the point; for ``infeasible`` /
    ``unbounded`` a certificate that proves it and no point."""
    tol = 100 * _tolerance(backend)
    status = solution.status
    if status is SolverStatus.OPTIMAL:
        assert solution.x is not None and solution.z is not None, "optimal without a point"
        found = program.residuals(solution.x, solution.s, solution.z, solution.y)
        scale = max(1.0, abs(found["primal_objective"]))
        assert found["primal"] <= tol, f"primal residual {found['primal']}"
        assert found["dual"] <= tol, f"dual residual {found['dual']}"
        assert found["gap"] <= tol * scale, f"gap {found['gap']}"
        assert found["primal_cone"] >= -tol * scale, f"s leaves K: {found['primal_cone']}"
        assert found["dual_cone"] >= -tol * scale, f"z leaves K: {found['dual_cone']}"
        assert abs(found["primal_objective"] - found["dual_objective"]) <= tol * scale, found
        assert abs(solution.objective - found["primal_objective"]) <= 1e-9 * scale
        assert abs(solution.primal_residual - found["primal"]) <= 1e-9, "residual misreported"
    if status.proves_emptiness:
        assert solution.x is None and solution.z is None, "a point with a certificate"
        certificate = solution.certificate
        assert certificate is not None, f"{status.value} without a certificate"
        proof = program.certificate_residuals(certificate)
        if status.value.startswith("infeasible"):
            assert certificate.kind == "infeasible", certificate.kind
            assert proof["exclusion_radius"] >= 1.0 / tol, proof
        else:
            assert certificate.kind == "unbounded", certificate.kind
            assert proof["ray_violation"] <= tol, proof


def _tolerance(backend) -> float:
    return float(type(backend).accuracy)


def _lyapunov_problem(A, objective=True):
    problem = LmiProblem("lyapunov")
    X = problem.symmetric("X", A.shape[0])
    problem.require_negative("lyapunov", A.T @ X + X @ A + np.eye(A.shape[0]))
    if objective:
        problem.minimise(X.trace())
    return problem, X


def check_backend_metadata(name, registry, workdir):
    """A summary; a licence note when a required module is GPL; declared cones among
    ``lp, soc, psd, qp``, ``psd`` included (every LMI is a semidefinite program); a positive
    ``accuracy``."""
    check_declared_metadata(registry, "solver backend", name)
    cls = registry.get("solver backend", name)
    assert cls.cones and cls.cones <= CONE_FAMILIES, f"cones {sorted(cls.cones)}"
    assert "psd" in cls.cones, "a backend of tcscframe solves LMIs: declare 'psd'"
    assert 0 < cls.accuracy < 1, f"accuracy {cls.accuracy}"


def check_backend_lp_optimum(name, registry, workdir):
    """``min x1 + 2 x2`` with ``x1 >= 1, x2 >= 2, x1 + x2 <= 10``: optimum 5 at (1, 2)."""
    problem = LmiProblem("lp")
    x = problem.matrix("x", 2, 1)
    e1, e2 = np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]])
    problem.require_positive("x1>=1", e1 @ x - 1.0)
    problem.require_positive("x2>=2", e2 @ x - 2.0)
    problem.require_positive("x1+x2<=10", 10.0 - (e1 + e2) @ x)
    problem.minimise((e1 + 2 * e2) @ x)
    for backend in _backends(name, registry, workdir):
        tol = 10 * _tolerance(backend)
        for path, status, objective, point in _both_ways(problem, backend):
            assert status.solved, f"{path}: {status}"
            assert abs(objective - 5.0) <= tol, f"{path}: objective {objective}"
            np.testing.assert_allclose(point, [1.0, 2.0], atol=tol, err_msg=path)


def check_backend_largest_eigenvalue(name, registry, workdir):
    """``min lambda s.t. S <= lambda I`` gives ``lambda_max(S)`` (numpy)."""
    rng = np.random.default_rng(3)
    S = rng.standard_normal((5, 5))
    S = S + S.T
    problem = LmiProblem("lambda-max")
    lam = problem.scalar("lambda")
    problem.require_negative("S<=lambda I", S - scalar_times(lam, np.eye(5)))
    problem.minimise(lam)
    expected = float(np.linalg.eigvalsh(S)[-1])
    for backend in _backends(name, registry, workdir):
        for path, status, objective, _ in _both_ways(problem, backend):
            assert status.solved, f"{path}: {status}"
            assert abs(objective - expected) <= 10 * _tolerance(backend), (
                f"{path}: {objective} against lambda_max {expected}")


def check_backend_lyapunov_optimum(name, registry, workdir):
    """``min trace(X) s.t. A^T X + X A <= -I`` gives the Lyapunov solution (scipy), objective
    and point, by both paths."""
    expected = scipy.linalg.solve_continuous_lyapunov(LYAPUNOV_A.T, -np.eye(3))
    problem, _ = _lyapunov_problem(LYAPUNOV_A)
    for backend in _backends(name, registry, workdir):
        tol = _tolerance(backend)
        for path, status, objective, point in _both_ways(problem, backend):
            assert status.solved, f"{path}: {status}"
            assert abs(objective - np.trace(expected)) <= 20 * tol * np.trace(expected), path
            np.testing.assert_allclose(problem.values(point)["X"], expected,
                                       atol=100 * tol * np.abs(expected).max(), err_msg=path)


def check_backend_feasibility_is_optimal(name, registry, workdir):
    """Without an objective (how the D-stability stages are posed) a feasible problem ends
    ``optimal`` with a point that satisfies the LMIs (checked by eigenvalues)."""
    problem, X = _lyapunov_problem(LYAPUNOV_A, objective=False)
    problem.require_positive("X>=I", X, 1.0)
    problem.require_negative("X<=100 I", X - 100.0 * np.eye(3), kind="bound")
    for backend in _backends(name, registry, workdir):
        slack = 10 * _tolerance(backend)
        for path, status, _objective, point in _both_ways(problem, backend):
            assert status is SolverStatus.OPTIMAL, f"{path}: {status}"
            value = problem.values(point)["X"]
            assert np.linalg.eigvalsh(value)[0] >= 1.0 - slack, path
            lyapunov = LYAPUNOV_A.T @ value + value @ LYAPUNOV_A + np.eye(3)
            assert np.linalg.eigvalsh(lyapunov)[-1] <= slack, path


def check_backend_infeasible(name, registry, workdir):
    """``X >= I, X <= I/2`` is reported infeasible (or as a failure, never solved), with a
    message, and ``solve_lmi`` returns no point."""
    problem = LmiProblem("infeasible")
    X = problem.symmetric("X", 2)
    problem.require_positive("X>=I", X, 1.0)
    problem.require_negative("X<=I/2", X - 0.5 * np.eye(2))
    problem.minimise(X.trace())
    for backend in _backends(name, registry, workdir):
        solution = solve_lmi(problem, backend)
        assert solution.report.status in (SolverStatus.INFEASIBLE,
                                          SolverStatus.INFEASIBLE_INACCURATE), (
            solution.report.status)
        assert solution.x is None, "solve_lmi returned a point for an infeasible problem"
        assert solution.report.message, "no message"
        program = problem.cone_program()
        answer = backend.solve(program)
        assert answer.status in (SolverStatus.INFEASIBLE,
                                 SolverStatus.INFEASIBLE_INACCURATE), answer.status
        assert answer.objective is None, f"objective {answer.objective}"
        _contract_holds(program, answer, backend)


def _hard_problem():
    """An 8-state Lyapunov problem no interior-point method solves in one iteration."""
    A = np.random.default_rng(0).standard_normal((8, 8)) - 4.0 * np.eye(8)
    return _lyapunov_problem(A)[0]


def check_backend_wall_time_limit(name, registry, workdir):
    """``max_wall_time`` (s, a parameter every backend takes): a solve past it is stopped
    (within 10 s) and not reported ``optimal``."""
    fields = registry.get("solver backend", name).Parameters.model_fields
    assert "max_wall_time" in fields, "no max_wall_time parameter"
    for backend in _backends(name, registry, workdir, max_wall_time=1e-6):
        start = time.perf_counter()
        solution = solve_lmi(_hard_problem(), backend)
        assert time.perf_counter() - start < 10.0, "the solve was not stopped"
        assert solution.report.status in STOPPED[:2], solution.report


def check_backend_iteration_limit(name, registry, workdir):
    """The parameter named by ``iteration_limit_parameter`` set to 1: no solve, by either
    path, is reported ``optimal``; it ends at its limit or inaccurate, or says it failed."""
    cls = registry.get("solver backend", name)
    option = cls.iteration_limit_parameter
    if option is None:
        raise CheckSkipped("declares no iteration_limit_parameter")
    assert option in cls.Parameters.model_fields, f"no parameter {option!r}"
    for backend in _backends(name, registry, workdir, **{option: 1}):
        for path, status, _objective, _point in _both_ways(_hard_problem(), backend):
            assert status in STOPPED, f"{path}: {status} after one iteration"


def _equality_lp():
    """``min x1 + x2 + 3 x3 s.t. x1 + x2 + x3 = 2, x1 - x2 = 0, x >= 0``: optimum 2 at (1, 1,
    0), multipliers ``y = (-1, 0)``, ``z = (0, 0, 2)`` (by hand: ``c + A^T y - z = 0``)."""
    return ConeProgram(np.array([1.0, 1.0, 3.0]), -np.eye(3), np.zeros(3),
                       ConeDimensions(l=3), np.array([[1.0, 1.0, 1.0], [1.0, -1.0, 0.0]]),
                       np.array([2.0, 0.0]), name="equality LP")


def check_backend_cone_program_with_equalities(name, registry, workdir):
    """A cone program posed directly, with equalities and an orthant: the optimum, point and
    multipliers known by hand, every part of the answer checked from the data."""
    program = _equality_lp()
    for backend in _backends(name, registry, workdir):
        tol = 10 * _tolerance(backend)
        solution = backend.solve(program)
        assert solution.status.solved, f"{solution.status}: {solution.message}"
        _contract_holds(program, solution, backend)
        assert abs(solution.objective - 2.0) <= tol, solution.objective
        np.testing.assert_allclose(solution.x, [1.0, 1.0, 0.0], atol=tol)
        np.testing.assert_allclose(solution.y, [-1.0, 0.0], atol=tol)
        np.testing.assert_allclose(solution.z, [0.0, 0.0, 2.0], atol=tol)


def check_backend_cone_program_certificates(name, registry, workdir):
    """An infeasible program (``x >= 1``, ``x <= -1`` as an orthant) and an unbounded one
    (``min -x1 s.t. x1 - x2 = 0, x2 >= 0``): each answered with its status and a certificate
    that proves it (:meth:`ConeProgram.certificate_residuals`), never a point."""
    infeasible = ConeProgram(np.array([1.0]), np.array([[-1.0], [1.0]]),
                             np.array([-1.0, -1.0]), ConeDimensions(l=2), name="infeasible")
    unbounded = ConeProgram(np.array([-1.0, 0.0]), np.array([[0.0, -1.0]]), np.zeros(1),
                            ConeDimensions(l=1), np.array([[1.0, -1.0]]), np.zeros(1),
                            name="unbounded")
    for backend in _backends(name, registry, workdir):
        for program, kind in ((infeasible, "infeasible"), (unbounded, "unbounded")):
            solution = backend.solve(program)
            assert solution.status.value.startswith(kind), (kind, solution.status,
                                                             solution.message)
            _contract_holds(program, solution, backend)


def check_backend_second_order_cone(name, registry, workdir):
    """``min x1 + x2 s.t. ||(x1, x2)|| <= sqrt(2)``: optimum ``-2`` at ``(-1, -1)``, for
    backends that declare ``soc``; the others must refuse the cone with a status, not
    raise."""
    program = ConeProgram(np.array([1.0, 1.0]), np.array([[0.0, 0.0], [-1.0, 0.0],
                                                          [0.0, -1.0]]),
                          np.array([np.sqrt(2.0), 0.0, 0.0]), ConeDimensions(q=(3,)),
                          name="second-order cone")
    for backend in _backends(name, registry, workdir):
        solution = backend.solve(program)
        if "soc" not in type(backend).cones:
            assert not solution.status.solved, "solved a cone it does not declare"
            assert solution.message, "no message"
            continue
        tol = 10 * _tolerance(backend)
        assert solution.status.solved, f"{solution.status}: {solution.message}"
        _contract_holds(program, solution, backend)
        np.testing.assert_allclose(solution.x, [-1.0, -1.0], atol=tol)


#: The solver-backend checks under the names ``known_failures`` refers to.
BACKEND_CHECKS = {
    "metadata": check_backend_metadata,
    "lp_optimum": check_backend_lp_optimum,
    "largest_eigenvalue": check_backend_largest_eigenvalue,
    "lyapunov_optimum": check_backend_lyapunov_optimum,
    "feasibility_is_optimal": check_backend_feasibility_is_optimal,
    "infeasible": check_backend_infeasible,
    "wall_time_limit": check_backend_wall_time_limit,
    "iteration_limit": check_backend_iteration_limit,
    "cone_program_with_equalities": check_backend_cone_program_with_equalities,
    "cone_program_certificates": check_backend_cone_program_certificates,
    "second_order_cone": check_backend_second_order_cone,
}

__all__ = [
    "check_backend_metadata", "check_backend_lp_optimum", "check_backend_largest_eigenvalue",
    "check_backend_lyapunov_optimum", "check_backend_feasibility_is_optimal",
    "check_backend_infeasible", "check_backend_wall_time_limit",
    "check_backend_iteration_limit", "check_backend_cone_program_with_equalities",
    "check_backend_cone_program_certificates", "check_backend_second_order_cone",
    "BACKEND_CHECKS",
]
