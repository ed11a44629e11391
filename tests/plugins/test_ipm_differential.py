"""Differential tests of ``ipm``: generated feasible, infeasible and unbounded LP/SDP problems
whose answers are known by construction, every answer of ``ipm`` checked from the data alone
(KKT residuals, eigenvalues of the cone variables, Farkas certificates and rays; numpy only,
:func:`tcscframe.testing.cone_programs.check_answer`) and compared with Clarabel's and SCS's.

Problems: random cone programs (orthant and PSD blocks) solved by the core method (also with
``c`` or ``h`` badly scaled) and posed through cvxpy; standard-form SDPs with equality
constraints (through cvxpy, the equalities kept in ipm's KKT system); and control LMIs of
random systems posed as ``LmiProblem`` (the structured path):
Lyapunov, Riccati as an LMI, the bounded-real lemma and regional pole placement. The
references are called through cvxpy's own interfaces to them (``problem.solve(solver=
"CLARABEL")``), so that no code of this project stands between them and the problem. Examples
are derandomised and bounded so the file runs in seconds.
"""

from __future__ import annotations

import importlib.util
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tcscframe.registry import get_registry
from tcscframe.testing import cone_programs as programs
from tcscframe.types import SolverStatus
from tcscframe_solvers.cones import ConeDims
from tcscframe_solvers.cvxpy_adapter import solve_cvxpy
from tcscframe_solvers.statuses import CVXPY_STATUS
from tcscframe_solvers.ipm import IpmOptions, conic_ipm
from tcscframe_solvers.ipm_front import DenseSchur, solve_lmi_ipm

SUITE = settings(max_examples=30, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow])
CONTROL = settings(SUITE, max_examples=30)
CORE = settings(SUITE, max_examples=120)  # the core method alone: about 25 ms an example

REGISTRY = get_registry()
OPTIONS = IpmOptions()  # the backend's defaults: feastol 1e-6, gap 1e-7 (fallback 1e-5)
#: Reference solvers at tolerances where they are accurate on these small problems (SCS is
#: first order: at 1e-7 it reaches about 1e-6 relative here; its value is compared at 1e-4).
REFERENCES = {"clarabel": ({"max_threads": 1}, 1e-5), "scs": ({"eps_abs": 1e-7, "eps_rel": 1e-7}, 1e-4)}
if importlib.util.find_spec("cvxopt") is not None:  # the GPL extra: one more reference
    REFERENCES["cvxopt"] = ({}, 1e-4)
#: Statuses of a reference solver that decide a problem (an inaccurate answer decides too).
DECIDED = {SolverStatus.OPTIMAL: "optimal", SolverStatus.OPTIMAL_INACCURATE: "optimal",
           SolverStatus.INFEASIBLE: "infeasible",
           SolverStatus.INFEASIBLE_INACCURATE: "infeasible",
           SolverStatus.UNBOUNDED: "unbounded", SolverStatus.UNBOUNDED_INACCURATE: "unbounded"}

cones = st.tuples(st.integers(0, 6), st.lists(st.integers(1, 5), max_size=3).map(tuple)) \
    .filter(lambda cone: programs.symmetric_dimension(*cone) >= 2)
kinds = st.sampled_from(sorted(programs.GENERATORS))
seeds = st.integers(0, 2 ** 32 - 1)


def assert_answer_holds(c, G, h, orthant, blocks, result, options=OPTIONS):
    """``ipm``'s answer checked from the data: the bounds its stopping rule implies.

    Optimal: ``h - G x`` has no eigenvalue below ``-feastol max(1, ||h||)`` (the residual
    bound, Weyl), ``||G^T z + c|| <= feastol max(1, ||c||)``, ``z`` in the cone, and the
    objectives ``c^T x`` and ``-h^T z`` differ by the complementarity bound plus what the
    residuals allow. Infeasible: ``z`` in the cone, ``h^T z < 0`` and ``||G^T z|| <= feastol
    max(1, ||c||) |h^T z|``. Unbounded: ``c^T d < 0`` and ``G d`` in the negative cone within
    ``feastol``."""
    status = result.status.value
    check = programs.check_answer(c, G, h, orthant, blocks, status, result.x, result.z)
    tolerance = 1.01 * options.feastol
    if status == "optimal":
        assert check["primal_infeasibility"] <= tolerance, check
        assert check["dual_residual"] <= tolerance, check
        assert check["dual_infeasibility"] <= 1e-12, check
        value = abs(check["value"])
        x_norm, z_norm = np.linalg.norm(result.x), np.linalg.norm(result.z)
        slack = (options.feastol * (max(1.0, np.linalg.norm(c)) * x_norm +
                                    max(1.0, np.linalg.norm(h)) * z_norm))
        # an optimal answer meets the gap target or, stopped short of it, the fallback
        complementarity = max(max(options.abstol, options.fallback_abstol),
                              max(options.reltol, options.fallback_reltol) * value)
        assert check["complementarity"] * max(1.0, value) <= complementarity + slack, check
        assert check["gap"] * max(1.0, value) <= 2 * (complementarity + slack), check
    elif status == "infeasible":
        assert check["farkas_infeasibility"] <= 1e-12, check
        assert check["farkas_residual"] <= tolerance * max(1.0, np.linalg.norm(c)), check
    elif status == "unbounded":
        assert check["ray_violation"] <= tolerance, check
    else:
        pytest.fail(f"ipm gave no answer: {result.status.value}: {result.message}")
    return check


def solve_direct(instance: programs.ConicInstance):
    dims = ConeDims(instance.orthant, instance.blocks)
    G = sp.csr_matrix(instance.G)
    return conic_ipm(instance.c, G, instance.h, dims, DenseSchur(G, dims), OPTIONS)


def value_tolerance(instance_value, relative):
    return relative * max(1.0, abs(instance_value))


# --------------------------------------------------------------------------------------------
@CORE
@given(kind=kinds, seed=seeds, cone=cones)
def test_random_cone_programs_answer_and_certificates_hold(kind, seed, cone):
    """The core method on LP/SDP programs of every kind: the status the construction implies,
    the answer's KKT residuals (or certificate) within the tolerances, the constructed
    optimal value reached."""
    instance = programs.GENERATORS[kind](seed, *cone)
    result = solve_direct(instance)
    assert result.status.value == instance.expected, result.message
    check = assert_answer_holds(instance.c, instance.G, instance.h, instance.orthant,
                                instance.blocks, result)
    if instance.optimum is not None:
        assert check["value"] == pytest.approx(instance.optimum,
                                               abs=value_tolerance(instance.optimum, 1e-4))


@SUITE
@given(kind=kinds, seed=seeds, cone=cones, scaled=st.sampled_from(["c", "h"]),
       exponent=st.sampled_from([-3, 3, 6]))
def test_badly_scaled_programs_keep_their_status(kind, seed, cone, scaled, exponent):
    """``c`` or ``h`` times ``10^exponent`` (the same feasible set, or the same optimum up to
    the factor): the status is unchanged and the answer still holds. With ``c`` or ``h`` times
    1e6 the starting point of a feasible, bounded problem used to pass the certificate test
    (relative to ``||c||``, as in CVXOPT) and came back ``infeasible`` or ``unbounded``."""
    instance = programs.GENERATORS[kind](seed, *cone)
    factor = 10.0 ** exponent
    c = instance.c * factor if scaled == "c" else instance.c
    h = instance.h * factor if scaled == "h" else instance.h
    scaled_instance = programs.ConicInstance(instance.name, c, instance.G, h,
                                             instance.orthant, instance.blocks,
                                             instance.expected)
    result = solve_direct(scaled_instance)
    assert result.status.value == instance.expected, result.message
    check = assert_answer_holds(c, instance.G, h, instance.orthant, instance.blocks, result)
    if instance.optimum is not None:
        assert check["value"] == pytest.approx(instance.optimum * factor, abs=value_tolerance(
            instance.optimum * factor, 1e-4))


def _solve_with(name, build, parameters=None):
    """``ipm`` (or another registered backend) on a cvxpy problem, through the contract."""
    backend = REGISTRY.create("solver backend", name, parameters or {})
    problem, *rest = build()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cvxpy's notes on inaccurate or failed solves
        report = solve_cvxpy(problem, backend)
    return report, rest


def _solve_reference(name, build, parameters):
    """``(status, objective)`` of a reference solver through cvxpy's own interface to it."""
    import cvxpy as cp

    problem, *_rest = build()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            problem.solve(solver=name.upper(), **parameters)
        except cp.error.SolverError:
            return SolverStatus.SOLVER_ERROR, None
    status = CVXPY_STATUS.get(problem.status, SolverStatus.SOLVER_ERROR)
    return status, (float(problem.value) if status.solved else None)


def _agree_with_references(build, expected, optimum, ipm_report):
    """``ipm``'s status and value through cvxpy against the references': every reference
    that decides the problem decides it as the construction does, and values agree."""
    assert ipm_report.status.value == expected, ipm_report.message
    if optimum is not None:
        assert ipm_report.objective == pytest.approx(optimum,
                                                     abs=value_tolerance(optimum, 1e-4))
    decided = 0
    for name, (parameters, relative) in REFERENCES.items():
        status, objective = _solve_reference(name, build, parameters)
        if status not in DECIDED:  # Clarabel fails on a few infeasible ones
            continue
        decided += 1
        assert DECIDED[status] == expected, (name, status)
        if optimum is not None and status.solved:
            assert objective == pytest.approx(optimum, abs=value_tolerance(optimum, relative))
            assert ipm_report.objective == pytest.approx(
                objective, abs=value_tolerance(optimum, relative + 1e-4))
    assert decided, "no reference solver decided the problem"


@SUITE
@given(kind=kinds, seed=seeds, cone=cones)
def test_random_cone_programs_through_cvxpy_agree_with_clarabel_and_scs(kind, seed, cone):
    instance = programs.GENERATORS[kind](seed, *cone)
    build = lambda: programs.to_cvxpy(instance)  # noqa: E731 (a fresh problem per solver)
    report, (x,) = _solve_with("ipm", build)
    _agree_with_references(build, instance.expected, instance.optimum, report)
    if report.status is SolverStatus.OPTIMAL:  # the point cvxpy hands back is feasible
        check = programs.check_answer(instance.c, instance.G, instance.h, instance.orthant,
                                      instance.blocks, "optimal", x.value,
                                      np.zeros(instance.size))
        assert check["primal_infeasibility"] <= 1.01 * OPTIONS.feastol


@SUITE
@given(seed=seeds, n=st.integers(2, 6), feasible=st.booleans())
def test_standard_form_sdps_with_equalities(seed, n, feasible):
    """``min tr(C X) s.t. tr(A_i X) = b_i, X >= 0`` through cvxpy (the equalities kept in
    ipm's KKT system): status and value as constructed and as the references find; at an
    optimum ``X`` and the dual matrix ``S`` are PSD by eigenvalues, ``tr(X S) ~ 0``, the
    equalities hold and ``C - S`` lies in the span of the ``A_i``."""
    sdp = programs.standard_sdp(seed, n, feasible)
    build = lambda: programs.standard_sdp_to_cvxpy(sdp)  # noqa: E731
    report, (X, psd) = _solve_with("ipm", build)
    _agree_with_references(build, sdp.expected, sdp.optimum, report)
    if report.status is not SolverStatus.OPTIMAL:
        return
    X, S = X.value, psd.dual_value
    scale = max(1.0, abs(sdp.optimum))
    assert np.linalg.eigvalsh(X)[0] >= -1e-6 * max(1.0, np.linalg.norm(X))
    assert np.linalg.eigvalsh(S)[0] >= -1e-9 * max(1.0, np.linalg.norm(S))
    assert abs(np.trace(X @ S)) <= 1e-4 * scale
    residual = np.array([np.trace(Ai @ X) for Ai in sdp.A]) - sdp.b
    assert np.linalg.norm(residual) <= 1e-6 * max(1.0, np.linalg.norm(sdp.b))
    basis = np.column_stack([Ai.ravel() for Ai in sdp.A])
    y = np.linalg.lstsq(basis, (sdp.C - S).ravel(), rcond=None)[0]
    assert np.linalg.norm(basis @ y - (sdp.C - S).ravel()) <= 1e-5 * max(
        1.0, np.linalg.norm(sdp.C))


# --------------------------------------------------------------------------------------------
# Control LMIs of random systems (the structured path of LmiProblem)
# --------------------------------------------------------------------------------------------
@st.composite
def control_lmis(draw):
    seed = draw(seeds)
    family = draw(st.sampled_from(["lyapunov", "unstable-lyapunov", "riccati",
                                   "bounded-real", "d-stable", "not-d-stable"]))
    if family in ("lyapunov", "unstable-lyapunov"):
        return programs.lyapunov_lmi(seed, draw(st.integers(2, 6)), family == "lyapunov")
    if family == "riccati":
        return programs.riccati_lmi(seed, draw(st.integers(2, 5)), draw(st.integers(1, 2)))
    if family == "bounded-real":
        return programs.bounded_real_lmi(seed, draw(st.integers(2, 5)),
                                         draw(st.integers(1, 2)), draw(st.integers(1, 2)))
    return programs.d_stability_lmi(seed, draw(st.integers(1, 3)),
                                    draw(st.floats(0.05, 0.9)), family == "d-stable")


def _lmi_builder(case):
    return lambda: case.problem.to_cvxpy()


@CONTROL
@given(case=control_lmis())
def test_control_lmis_of_random_systems(case):
    """Status, KKT residuals (or Farkas certificate) from the data, the optimum from a second
    method (Lyapunov or Riccati equation, Hamiltonian test of the H-infinity norm, 0 for a
    feasible pole-placement problem), the references' status and value."""
    result = solve_lmi_ipm(case.problem, OPTIONS)
    assert result.status.value == case.expected, (case.name, result.message)
    c, G, h, orthant, blocks = programs.lmi_cone_data(case.problem)
    check = assert_answer_holds(c, G, h, orthant, blocks, result)
    if case.optimum is not None:
        assert check["value"] == pytest.approx(case.optimum,
                                               abs=value_tolerance(case.optimum, 1e-4))
    report = REGISTRY.create_backend("ipm").solve_lmi(case.problem)[1]
    _agree_with_references(_lmi_builder(case), case.expected, case.optimum, report)

