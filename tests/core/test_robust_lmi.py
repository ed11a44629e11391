"""The vertex-dependent (extended, slack-variable) D-stability test and the damping bisection.

Every number checked here comes from eigenvalues (of single models, of vertices, of densely
sampled hull points) or from an algebraic identity, never from the LMI under test itself.
"""

import numpy as np
import pytest

from tcscframe.errors import ConfigurationError, ModelError, NumericalError
from tcscframe.lmi.regions import region_blocks
from tcscframe.registry import get_registry
from tcscframe.analysis.certificates import (bisect_damping, certified_damping,
                                             closed_loop_matrices, extended_region_block,
                                             max_certified_damping, quadratic_certificate,
                                             region_characteristics, verify_less_conservative,
                                             verify_quadratic, verify_vertex_dependent,
                                             vertex_dependent_certificate)
from tcscframe.types import LinearModel, Specification, damping_ratio


@pytest.fixture(scope="module")
def backend():
    # the default backend: tcscframe's own interior-point method (no GPL extra needed; SDPA
    # printed Cholesky failures on the 2-state cases, see the report of that work)
    return get_registry().create_backend("auto")


from support.robust import hull_min_damping as _hull_min_damping
from support.robust import stable as _stable
from support.robust import two_vertex_family as _two_vertex_family


# ------------------------------------------------------------------------------ algebra ----
def test_extended_block_projects_onto_quadratic_block():
    """Fact 1: W^T E W = Q(P, M) for W = [I; I (x) M], any P, slacks and every region."""
    rng = np.random.default_rng(3)
    n = 3
    M = rng.standard_normal((n, n))
    P = rng.standard_normal((n, n))
    P = P @ P.T + np.eye(n)
    F, F1, G = (rng.standard_normal((n, n)) for _ in range(3))
    spec = Specification(0.2, min_decay_rate=0.3, max_pole_magnitude=4.0)
    quadratic = region_blocks(P @ M, P, 0.2, 0.3, 4.0)
    for piece, (R11, R12) in region_characteristics(spec).items():
        d = R11.shape[0]
        block = extended_region_block(P, F, G, M, R11, R12, F1 if d > 1 else None)
        W = np.vstack([np.eye(d * n), np.kron(np.eye(d), M)])
        np.testing.assert_allclose(W.T @ block @ W, quadratic[piece], atol=1e-10)


def test_quadratic_certificate_embeds_in_extended_block():
    """Fact 3: a common P gives the slack F1 = P, F = 0, G = eps P for small eps."""
    rng = np.random.default_rng(4)
    n = 3
    M = _stable(rng, n, shift=1.0)
    zeta = 0.5 * max(damping_ratio(np.linalg.eigvals(M)).min(), 0.0)
    R11, R12 = region_characteristics(Specification(zeta))["sector"]
    # a P that satisfies the quadratic sector block, from a Lyapunov equation of the sector
    import scipy.linalg
    P = scipy.linalg.solve_continuous_lyapunov(M.T, -np.eye(n))
    Q = region_blocks(P @ M, P, zeta)["sector"]
    if np.linalg.eigvalsh(Q)[-1] >= 0:
        pytest.skip("the Lyapunov-equation P does not satisfy this sector")
    block = extended_region_block(P, np.zeros((n, n)), 1e-3 * P, M, R11, R12, P)
    assert np.linalg.eigvalsh(0.5 * (block + block.T))[-1] < 0


# --------------------------------------------------------------------- single models ------
@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow),
                                  pytest.param(2, marks=pytest.mark.slow)])
def test_single_model_certified_iff_in_region(backend, seed):
    """(a) For one model the extended test is exact: certified just inside, not outside."""
    rng = np.random.default_rng(seed)
    sigma, omega = -rng.uniform(0.2, 1.0), rng.uniform(1.0, 3.0)
    modal = np.array([[sigma, omega, 0.0], [-omega, sigma, 0.0], [0.0, 0.0, -rng.uniform(0.5, 5)]])
    T = rng.standard_normal((3, 3))
    M = T @ modal @ np.linalg.inv(T)
    eig = np.linalg.eigvals(M)
    zeta = float(damping_ratio(eig).min())
    decay = float(np.min(-eig.real))
    radius = float(np.max(np.abs(eig)))
    cases = [(Specification(max(zeta - 0.03, 0.0)), True),
             (Specification(min(zeta + 0.03, 0.99)), False),
             (Specification(0.0, min_decay_rate=0.9 * decay), True),
             (Specification(0.0, min_decay_rate=1.1 * decay), False),
             (Specification(0.0, max_pole_magnitude=1.1 * radius), True),
             (Specification(0.0, max_pole_magnitude=0.9 * radius), False)]
    for spec, expected in cases:
        certificate = vertex_dependent_certificate({"m": M}, spec, backend)
        assert certificate.feasible is expected, (spec, certificate.message)
        assert certificate.condition == "vertex-dependent"


def test_certificate_matrices_satisfy_the_blocks(backend):
    """The returned P_i, F, F1, G (original coordinates) make every sector block negative."""
    family = _two_vertex_family()
    spec = Specification(0.15)
    certificate = vertex_dependent_certificate(family, spec, backend)
    assert certificate.feasible, certificate.message
    R11, R12 = region_characteristics(spec)["sector"]
    L = certificate.lyapunov
    for name, M in family.items():
        block = extended_region_block(L[f"P[{name}]"], L["F"], L["G"], M, R11, R12, L["F1"])
        assert np.linalg.eigvalsh(0.5 * (block + block.T))[-1] < 0
        assert np.linalg.eigvalsh(L[f"P[{name}]"])[0] > 0
    assert all(v < 0 for v in certificate.margins.values())


# ------------------------------------------------------------------------ polytopes -------
@pytest.mark.parametrize("seed, spread", [(1, 1.0), pytest.param(1, 0.5, marks=pytest.mark.slow),
                                          pytest.param(6, 0.5, marks=pytest.mark.slow)])
def test_vertex_dependent_certifies_at_least_the_quadratic_and_only_true_damping(backend, seed,
                                                                                 spread):
    """(b) and (c): the extended test certifies at least what the quadratic one does, and
    nothing that a dense sampling of the hull contradicts."""
    family = _two_vertex_family(seed=seed, spread=spread)
    hull = _hull_min_damping(family)
    assert hull > 0, "test family must be stable"
    quadratic = certified_damping(family, backend, "quadratic", tol=2e-3)
    extended = certified_damping(family, backend, "vertex-dependent", tol=2e-3)
    assert quadratic.zeta is not None and extended.zeta is not None
    assert extended.zeta >= quadratic.zeta - 2e-3
    assert extended.zeta <= hull + 1e-9
    assert quadratic.zeta <= hull + 1e-9


def test_vertex_dependent_certifies_where_quadratic_fails(backend):
    """(c) A seeded hull whose true minimum damping (sampled) is about 0.25 while the
    quadratic test stops below 0.1: at zeta = 0.2 only the extended test certifies."""
    family = _two_vertex_family(seed=1)
    hull = _hull_min_damping(family, count=5000)
    spec = Specification(0.2)
    assert hull > 0.2
    quadratic = quadratic_certificate(family, spec, backend)
    extended = vertex_dependent_certificate(family, spec, backend)
    assert not quadratic.feasible
    assert extended.feasible, extended.message


def test_verify_controller_which_only_vertex_dependent_test_certifies(backend):
    """A fixed controller on a plant polytope: the less conservative verification certifies
    it and says which test did; the sampled hull of closed loops confirms the property."""
    family = _two_vertex_family(seed=1)
    B = np.array([[1.0], [0.0], [0.0]])
    C = np.array([[0.0, 1.0, 0.0]])
    plants = [LinearModel(A, B, C, name=name) for name, A in family.items()]
    controller = LinearModel([[-5.0]], [[0.2]], [[0.3]], input_names=("y0",),
                             output_names=("u0",), name="K")
    closed = closed_loop_matrices(controller, plants)
    hull = _hull_min_damping(closed, count=3000)
    quadratic = certified_damping(closed, backend, "quadratic", tol=5e-3)
    zeta = 0.5 * (quadratic.bracket[1] + hull)
    assert zeta > quadratic.bracket[1] + 0.02, "family not separating the tests"
    spec = Specification(zeta)
    assert not verify_quadratic(controller, plants, spec, backend).feasible
    certificate = verify_vertex_dependent(controller, plants, spec, backend)
    assert certificate.feasible, certificate.message
    combined = verify_less_conservative(controller, plants, spec, backend)
    assert combined.feasible and combined.condition == "vertex-dependent"


# ------------------------------------------------------------------------- bisection ------
def test_bisection_finds_threshold_of_a_monotone_check():
    zeta, bracket = max_certified_damping(lambda z: z <= 0.3141, 0.0, 0.9, tol=1e-4)
    assert bracket[0] <= 0.3141 < bracket[1]
    assert bracket[1] - bracket[0] <= 1e-4
    assert zeta == bracket[0]


def test_bisection_defaults_are_the_documented_range_and_tolerance():
    """Defaults ``lo = 0``, ``hi = 0.5``, ``tol = 2e-3``: a check passing everywhere returns
    ``hi`` itself, and halving [0, 0.5] stops at the first width not above 2e-3, which is
    0.5 / 2^8 (dyadic, so exact) with the threshold inside the bracket."""
    assert max_certified_damping(lambda z: True) == (0.5, (0.5, 0.5))
    zeta, bracket = max_certified_damping(lambda z: z <= 0.3141)
    assert bracket[1] - bracket[0] == 0.5 / 2 ** 8
    assert zeta == bracket[0] <= 0.3141 < bracket[1]


def test_bisection_reports_failure_at_lower_end_and_success_everywhere():
    assert max_certified_damping(lambda z: False, 0.0, 0.5)[0] is None
    result = bisect_damping(lambda z: True, 0.0, 0.5)
    assert result.zeta == 0.5 and len(result.evaluations) == 2


def test_bad_input_gives_clear_errors(backend):
    with pytest.raises(ConfigurationError, match="lo < hi"):
        max_certified_damping(lambda z: True, 0.5, 0.2)
    with pytest.raises(ModelError, match="square"):
        vertex_dependent_certificate({"a": np.zeros((2, 3))}, Specification(0.1), backend)
    with pytest.raises(NumericalError, match="non-finite"):
        vertex_dependent_certificate({"a": np.full((2, 2), np.nan)}, Specification(0.1), backend)
    with pytest.raises(ConfigurationError, match="unknown condition"):
        certified_damping({"a": -np.eye(2)}, backend, "cubic")


def test_verification_accepts_an_uncertainty_set(backend):
    """The API the pipeline calls: an UncertaintySet from the registry, open loop (None)."""
    family = _two_vertex_family(seed=1)
    B, C = np.ones((3, 1)), np.ones((1, 3))
    models = [LinearModel(A, B, C, name=name) for name, A in family.items()]
    uncertainty = get_registry().create("uncertainty set", "polytope", {}, models=models)
    certificate = verify_vertex_dependent(None, uncertainty, Specification(0.2), backend)
    assert certificate.feasible and certificate.condition == "vertex-dependent"
    assert not verify_vertex_dependent(None, uncertainty, Specification(0.3), backend).feasible
