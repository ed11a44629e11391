"""The one quadratic D-stability test, the one family scaling and the two block checks.

Every verdict here is decided by an independent fact: an analytic family whose common Lyapunov
matrix is known, the necessary condition that a certificate of the hull certifies its vertices,
or a congruence identity of the scaling.
"""

import numpy as np
import pytest

from tcscframe.analysis.certificates import (AnalysisOptions, lmi_certificate,
                                             quadratic_certificate,
                                             verify_less_conservative, verify_quadratic,
                                             vertex_dependent_certificate)
from tcscframe.analysis.verification import quadratic_d_stability
from tcscframe.errors import ModelError
from tcscframe.lmi.problem import LmiProblem, LmiSolution
from tcscframe.lmi.regions import (block_margins, certificate_check, region_blocks,
                                   region_certificate_margins)
from tcscframe.lti.scaling import scale_models, scale_state_matrices
from tcscframe.registry import get_registry
from tcscframe.types import (LinearModel, SolveReport, SolverStatus, Specification,
                             damping_ratio)


@pytest.fixture(scope="module")
def backend():
    return get_registry().create_backend("auto")


def _analytic_family(seed=0):
    """Three vertices ``S blkdiag(sigma_i I + omega_i J, -r_i) S^-1`` sharing one similarity
    ``S`` (badly scaled on purpose, entries over four decades): the blocks commute and are
    normal in the coordinates of ``S``, so ``X = S S^T`` is a common Lyapunov matrix for every
    sector below the smallest vertex damping (the sector is convex, the hull's damping is the
    smallest vertex's)."""
    rng = np.random.default_rng(seed)
    S = rng.standard_normal((3, 3)) + 3 * np.eye(3)
    S = np.diag([1e-2, 1.0, 1e2]) @ S
    family = {}
    for k, (sigma, omega, r) in enumerate([(-0.3, 2.0, 1.0), (-0.5, 3.0, 4.0),
                                           (-0.2, 1.5, 0.5)]):
        modal = np.array([[sigma, omega, 0.0], [-omega, sigma, 0.0], [0.0, 0.0, -r]])
        family[f"v{k}"] = S @ modal @ np.linalg.inv(S)
    zeta = min(float(np.min(damping_ratio(np.linalg.eigvals(A)))) for A in family.values())
    return family, zeta, S


def test_quadratic_test_certifies_below_and_refuses_above_the_vertex_damping(backend):
    family, zeta, S = _analytic_family()
    # the analytic Lyapunov matrix really is one (so the LMI is feasible below zeta)
    X = S @ S.T
    for A in family.values():
        block = region_blocks(A @ X, X, 0.95 * zeta)["sector"]
        assert np.linalg.eigvalsh(0.5 * (block + block.T))[-1] < 0
    below = quadratic_certificate(family, Specification(0.95 * zeta), backend)
    assert below.feasible, below.message
    # ipm stops at the first point that passes the check (early termination); the others
    # run to the best margin
    assert below.message.startswith(("certified; best margin reached -",
                                     "certified; stopped early at the first point")), \
        below.message
    # the returned X (original coordinates) satisfies every block by eigenvalues
    X = below.lyapunov["X"]
    for A in family.values():
        block = region_blocks(A @ X, X, 0.95 * zeta)["sector"]
        assert np.linalg.eigvalsh(0.5 * (block + block.T))[-1] < 0
    # necessary: a certificate of the hull certifies each vertex, whose damping is zeta
    above = quadratic_certificate(family, Specification(min(1.02 * zeta, 0.99)), backend)
    assert not above.feasible
    assert "numerical failure" not in above.message, above.message
    assert "best margin reached" in above.message


def test_every_caller_gets_the_same_quadratic_test(backend):
    """The pipeline's path (quadratic_d_stability), the API's (verify_quadratic) and the
    quadratic step of verify_less_conservative are one test: identical certificates."""
    family, zeta, _ = _analytic_family(seed=1)
    spec = Specification(0.9 * zeta)
    B, C = np.zeros((3, 1)), np.zeros((1, 3))
    plants = [LinearModel(A, B, C, name=name) for name, A in family.items()]
    direct = quadratic_certificate(family, spec, backend)
    pipeline = quadratic_d_stability(plants, spec, backend, method="balanced")
    api = verify_quadratic(None, plants, spec, backend)
    combined = verify_less_conservative(None, plants, spec, backend)
    for other in (pipeline, api, combined):
        assert other.condition == direct.condition == "quadratic-d-stability"
        assert other.feasible and other.message == direct.message
        assert other.margins == pytest.approx(direct.margins)


def _holds_by_numpy(family, X, zeta):
    """Independent of the code under test: X > 0 and every vertex's sector block negative
    definite, by numpy's eigenvalues of the raw blocks."""
    sector = lambda N: region_blocks(N, X, zeta)["sector"]  # noqa: E731
    return np.linalg.eigvalsh(X)[0] > 0 and all(
        np.linalg.eigvalsh(0.5 * (B + B.T))[-1] < 0 for B in
        (sector(A @ X) for A in family.values()))


@pytest.mark.parametrize("iterations", [1, 3, 7])
def test_a_certificate_is_decided_by_eigenvalues_whatever_the_solver_status(iterations):
    """ipm stopped at 1, 3 and 7 iterations (no early termination): the returned point
    certifies exactly when its blocks are negative definite by numpy's eigenvalues, whether
    the solve ended at its iteration limit, inaccurate or optimal. At 1 iteration the point
    misses (a near-miss the status would not reveal), from 3 on it holds."""
    family, zeta, _ = _analytic_family(seed=2)
    spec = Specification(0.5 * zeta)
    stopped = get_registry().create("solver backend", "ipm",
                                    {"max_iterations": iterations, "early_termination": False})
    certificate = quadratic_certificate(family, spec, stopped)
    assert certificate.solve.status is not SolverStatus.OPTIMAL
    X = certificate.lyapunov["X"]
    assert certificate.feasible == _holds_by_numpy(family, X, spec.min_damping_ratio)
    assert certificate.feasible == (iterations >= 3), certificate.message
    assert "the solver's status plays no part" in certificate.checked_by
    if certificate.feasible:
        assert f"ended {certificate.solve.status.value}" in certificate.message


def test_a_near_miss_reported_optimal_does_not_certify():
    """The rule itself (certificate_check): margins just inside the tolerance certify, a
    block at -1e-10 (inside round-off of the stated margin -1e-9) or non-finite does not, and
    lmi_certificate refuses such matrices even from an ``optimal`` solve claiming ``t* < 0``,
    while it accepts good matrices from an iteration-limited one."""
    assert certificate_check({"a": -1e-3, "b": -2e-9}).holds
    assert not certificate_check({"a": -1e-3, "b": -1e-10}).holds
    assert not certificate_check({"a": -1e-3, "b": np.nan}).holds
    assert not certificate_check({}).holds
    near = certificate_check({"a": -1e-3, "b": -1e-10})
    assert near.worst_block == "b" and near.blocks == 2 and near.tolerance == -1e-9
    family, zeta, S = _analytic_family()
    X = S @ S.T  # the analytic common Lyapunov matrix: certifies below zeta, not at it
    at_boundary = region_certificate_margins(family, X, Specification(zeta), form="X")
    below = region_certificate_margins(family, X, Specification(0.95 * zeta), form="X")
    assert max(at_boundary.values()) > -1e-9 > max(below.values())

    def verdict(margins, status):
        report = SolveReport("test", status)
        solution = LmiSolution(np.zeros(1), {}, report)
        return lmi_certificate("quadratic-d-stability", Specification(zeta), solution, -1.0,
                               margins, {}, {"X": X}, margin=1e-6, label="test LMI",
                               meaning="none")

    assert not verdict(at_boundary, SolverStatus.OPTIMAL).feasible
    assert verdict(below, SolverStatus.ITERATION_LIMIT).feasible


# ------------------------------------------------------------------------------ scaling ----
def test_family_scaling_round_trips():
    """``A_s = T^-1 A T / w`` keeps the spectrum (times ``w``), and both unscalings map the
    scaled region blocks onto the original ones by a congruence."""
    family, zeta, _ = _analytic_family()
    scaling, scaled = scale_state_matrices(family)
    rng = np.random.default_rng(7)
    Y = rng.standard_normal((3, 3))
    X_s = Y @ Y.T + np.eye(3)
    T = np.diag(scaling.state)
    w = scaling.frequency
    assert w != 1.0 and not np.allclose(scaling.state, 1.0)  # the test scales something
    X, P = scaling.unscale_right(X_s), scaling.unscale_left(X_s)
    for name, A in family.items():
        A_s = scaled[name]
        np.testing.assert_allclose(np.sort_complex(w * np.linalg.eigvals(A_s)),
                                   np.sort_complex(np.linalg.eigvals(A)), rtol=1e-9)
        np.testing.assert_allclose(A @ X, w * T @ (A_s @ X_s) @ T, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(P @ A, np.linalg.inv(T) @ (X_s @ A_s) @ np.linalg.inv(T),
                                   rtol=1e-9, atol=1e-12)
    # no balancing is the identity
    identity, same = scale_state_matrices(family, balance=False)
    assert identity.frequency == 1.0 and np.all(identity.state == 1.0)
    for name in family:
        np.testing.assert_array_equal(same[name], family[name])


def test_model_scaling_checks_the_models_once():
    """``scale_models`` takes what a synthesiser takes (one check, ``check_design_models``):
    a direct feedthrough is a ModelError, also without balancing."""
    A = np.array([[-1.0, 2.0], [-2.0, -1.0]])
    proper = LinearModel(A, np.ones((2, 1)), np.ones((1, 2)), name="p")
    improper = LinearModel(A, np.ones((2, 1)), np.ones((1, 2)), [[0.5]], name="d")
    scaling, matrices = scale_models([proper], balance=False)
    assert scaling.frequency == 1.0 and np.all(scaling.state == 1.0)
    assert np.all(scaling.input == 1.0) and np.all(scaling.output == 1.0)
    np.testing.assert_array_equal(matrices[0][0], A)
    for balance in (True, False):
        with pytest.raises(ModelError, match="feedthrough"):
            scale_models([improper], balance=balance)


# --------------------------------------------------------------------------- block checks --
def test_solver_point_and_certificate_margins_agree_in_sign():
    """``LmiProblem.max_eigenvalues`` (raw, at the solver's point) and
    ``regions.block_margins`` (Jacobi-scaled, a congruence) must give the same sign."""
    problem = LmiProblem("check")
    X = problem.symmetric("X", 2)
    A = np.array([[-1.0, 30.0], [0.0, -2.0]])
    problem.require_negative("lyapunov", A @ X + X @ A.T)
    for x in ([1.0, 0.0, 1.0], [1.0, 0.0, 1e-3], [5.0, -3.0, 20.0]):
        value = problem.blocks[0].expression.value(np.asarray(x))
        raw = problem.max_eigenvalues(np.asarray(x))["lyapunov"]
        scaled = block_margins({"lyapunov": value})["lyapunov"]
        assert raw == pytest.approx(np.linalg.eigvalsh(value)[-1])
        assert np.sign(raw) == np.sign(scaled)


def test_an_empty_family_is_a_model_error(backend):
    """No vertices is a problem of the models (ModelError), not of the configuration."""
    for verify in (verify_quadratic, verify_less_conservative):
        with pytest.raises(ModelError, match="no models"):
            verify(None, [], Specification(0.1), backend)
    with pytest.raises(ModelError, match="no closed-loop models"):
        quadratic_certificate({}, Specification(0.1), backend)


@pytest.mark.parametrize("test", [quadratic_certificate, vertex_dependent_certificate])
def test_strip_and_disk_are_certified_inside_and_refused_outside_the_vertices_bounds(backend,
                                                                                      test):
    """The analytic family's ``X = S S^T`` holds for the strip ``Re s <= -alpha`` below the
    slowest vertex real part (0.2) and the disk beyond the largest vertex modulus (4.0): the
    blocks commute and are normal in the coordinates of ``S``, strip and disk are convex. The
    strip and disk blocks are therefore posed (certified just inside), and a vertex outside
    refuses (necessary). Bounds computed here by numpy's eigenvalues."""
    family, _, S = _analytic_family()
    poles = np.concatenate([np.linalg.eigvals(A) for A in family.values()])
    slowest, fastest = float(-poles.real.max()), float(np.abs(poles).max())
    assert slowest == pytest.approx(0.2) and fastest == pytest.approx(4.0)
    inside = Specification(0.0, 0.95 * slowest, 1.05 * fastest)
    X = S @ S.T  # the analytic certificate really is one for the inside region
    assert certificate_check(region_certificate_margins(family, X, inside, form="X")).holds
    certified = test(family, inside, backend)
    assert certified.feasible, certified.message
    for name, outside in {"strip": Specification(0.0, 1.05 * slowest, 1.05 * fastest),
                          "disk": Specification(0.0, 0.95 * slowest, 0.95 * fastest)}.items():
        refused = test(family, outside, backend)
        assert not refused.feasible, (name, refused.message)
        if test is quadratic_certificate:  # the extended LMI ends inaccurate out there
            assert "numerical failure" not in refused.message, (name, refused.message)


def test_the_certificates_record_their_matrices_conditions_and_messages(backend):
    """What each certificate records, checked against numpy on its own matrices: the
    specification asked, the 2-norm condition numbers (largest over smallest eigenvalue) of
    the returned Lyapunov matrices, the scaled ``X`` within ``I <= X_s <= bound I`` (so its
    condition at most the bound), the positivity margins of every vertex's ``P``, ipm's early
    stop at the first point that passes the eigenvalue check, and what a refusal says."""
    family, zeta, _ = _analytic_family()
    spec, options = Specification(0.95 * zeta), AnalysisOptions()
    assert backend.name == "ipm"
    quadratic = quadratic_certificate(family, spec, backend, options)
    assert quadratic.feasible and quadratic.specification == spec
    assert quadratic.message.startswith("certified; stopped early at the first point that "
                                        "passes the eigenvalue check"), quadratic.message
    X = quadratic.lyapunov["X"]
    eig = np.linalg.eigvalsh(X)
    assert set(quadratic.condition_numbers) == {"X", "X (scaled)"}
    assert quadratic.condition_numbers["X"] == pytest.approx(eig[-1] / eig[0], rel=1e-9)
    assert 1.0 <= quadratic.condition_numbers["X (scaled)"] <= options.lyapunov_bound * 1.001
    refused = quadratic_certificate(family, Specification(min(1.02 * zeta, 0.99)), backend)
    assert refused.message.startswith("verification LMI not certified: solver ipm"), \
        refused.message
    assert refused.message.endswith("means no common Lyapunov matrix)"), refused.message

    extended = vertex_dependent_certificate(family, spec, backend, options)
    assert extended.feasible and extended.specification == spec
    assert extended.message.startswith("certified; stopped early"), extended.message
    assert set(extended.condition_numbers) == {f"P[{name}]" for name in family}
    for name in family:
        P = extended.lyapunov[f"P[{name}]"]
        eig = np.linalg.eigvalsh(P)
        assert extended.condition_numbers[f"P[{name}]"] == pytest.approx(eig[-1] / eig[0],
                                                                          rel=1e-9)
        # the positivity margin of P: minus the smallest eigenvalue of its Jacobi scaling
        jacobi = P / np.sqrt(np.outer(np.diag(P), np.diag(P)))
        assert extended.margins[f"{name}:P[sector]>0"] == pytest.approx(
            -np.linalg.eigvalsh(jacobi)[0], rel=1e-9)
        assert extended.margins[f"{name}:P[sector]>0"] < 0
    refused = vertex_dependent_certificate(family, Specification(min(1.02 * zeta, 0.99)),
                                           backend)
    assert not refused.feasible and "vertex-dependent LMI not certified" in refused.message
    assert refused.message.endswith("means no vertex-dependent Lyapunov matrices)"), \
        refused.message


# ------------------------------------------------------------------- the API's entry points --
def _shear_plant(a):
    """``M = -I + a N`` (``N`` the 2 x 2 shift) as an open-loop plant: a diagonal ``P >= I``
    with ``P M + M^T P < 0`` needs ``p22 > a^2 p11 / 4`` (the 2 x 2 determinant), so at
    ``a = 200`` every Lyapunov matrix of either test has an eigenvalue above 1e4, unbalanced."""
    return LinearModel(np.array([[-1.0, a], [0.0, -1.0]]), np.zeros((2, 1)), np.zeros((1, 2)),
                       name="shear")


@pytest.mark.parametrize("verify, condition", [
    (verify_quadratic, "quadratic-d-stability"),
    ("vertex-dependent", "vertex-dependent"),
    (verify_less_conservative, "vertex-dependent")])
def test_the_entry_points_pass_the_analysis_options_on(backend, verify, condition):
    """Unbalanced and bounded by 10 (the retry at 1000), the shear at a = 200 has no
    certificate within the bounds (``_shear_plant``); balanced with the default bound it is
    certified. So each entry point refuses with these options and certifies without them
    (``verify_less_conservative`` tries the vertex-dependent test last, and says so)."""
    from tcscframe.analysis.certificates import verify_vertex_dependent

    verify = verify_vertex_dependent if verify == "vertex-dependent" else verify
    options = AnalysisOptions(lyapunov_bound=10.0, balance=False)
    plants = [_shear_plant(200.0)]
    bounded = verify(None, plants, Specification(0.0), backend, options)
    assert not bounded.feasible and bounded.condition == condition, bounded.message
    assert "numerical failure" not in bounded.message, bounded.message
    assert verify(None, plants, Specification(0.0), backend).feasible


@pytest.mark.parametrize("verify", [verify_quadratic, "vertex-dependent",
                                    verify_less_conservative])
def test_the_entry_points_close_the_loop_with_the_controller(backend, verify):
    """The undamped oscillator ``x1' = x2, x2' = -x1 + u`` with velocity feedback ``u = -y``
    (``y = x2``, a static controller, positive-feedback convention) closes to
    ``s^2 + s + 1``: damping 0.5, so a sector of 0.45 is certified for one model (every test is
    exact for one model); the open loop (damping 0) is refused."""
    from tcscframe.analysis.certificates import verify_vertex_dependent

    verify = verify_vertex_dependent if verify == "vertex-dependent" else verify
    plant = LinearModel(np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]),
                        np.array([[0.0, 1.0]]), name="oscillator")
    controller = LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[-1.0]],
                             input_names=plant.output_names, output_names=plant.input_names,
                             name="K")
    closed = verify(controller, [plant], Specification(0.45), backend)
    assert closed.feasible, closed.message
    assert not verify(None, [plant], Specification(0.45), backend).feasible
