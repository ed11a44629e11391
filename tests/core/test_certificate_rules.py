"""The one quadratic D-stability test, the one family scaling and the two block checks.

Every verdict here is decided by an independent fact: an analytic family whose common Lyapunov
matrix is known, the necessary condition that a certificate of the hull certifies its vertices,
or a congruence identity of the scaling.
"""

import numpy as np
import pytest

from tcscframe.analysis.certificates import (AnalysisOptions, quadratic_certificate,
                                             verify_less_conservative, verify_quadratic,
                                             vertex_dependent_certificate)
from tcscframe.analysis.verification import quadratic_d_stability
from tcscframe.errors import ModelError
from tcscframe.lmi.problem import LmiProblem
from tcscframe.lmi.regions import block_margins, region_blocks
from tcscframe.lti.scaling import scale_models, scale_state_matrices
from tcscframe.registry import get_registry
from tcscframe.types import LinearModel, Specification, damping_ratio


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
    assert below.message.startswith("certified; best margin reached -")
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


def test_both_tests_share_the_margin_rule(backend):
    """A margin larger than any reachable ``t*`` refuses what the eigenvalues would accept:
    the rule ``t* < -margin`` applies to the quadratic and the vertex-dependent test alike."""
    family, zeta, _ = _analytic_family(seed=2)
    spec = Specification(0.5 * zeta)
    # t* >= -bound (1e4, and 1e6 on the retry with a larger bound) always
    strict = AnalysisOptions(margin=1e9)
    for test in (quadratic_certificate, vertex_dependent_certificate):
        assert test(family, spec, backend).feasible
        refused = test(family, spec, backend, strict)
        assert not refused.feasible and "best margin reached -" in refused.message, \
            refused.message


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
