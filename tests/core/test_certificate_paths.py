"""The pieces of tcscframe.analysis.certificates around the LMIs, on analytic cases.

- The characteristic matrices ``(R11, R12)`` of each region piece define ``D = {s : R11 +
  R12 s + R12^T conj(s) < 0}`` (Chilali & Gahinet 1996, Definition 2.1): membership is checked
  on points whose position (angle, real part, modulus) is known.
- The bisection on a check whose threshold is known.
- The largest certified damping of one normal 2 x 2 block: quadratic D-stability of one model
  is exact, so the bisection must end within its tolerance below the block's own damping.
"""

import numpy as np
import pytest

from tcscframe.analysis.certificates import (bisect_damping, certified_damping, check_matrices,
                                             closed_loop_matrices, named_matrices,
                                             region_characteristics)
from tcscframe.errors import ConfigurationError, ModelError, NumericalError
from tcscframe.registry import get_registry
from tcscframe.types import LinearModel, Specification


def _inside(R11, R12, s) -> bool:
    value = R11 + R12 * s + R12.T * np.conj(s)
    return bool(np.linalg.eigvalsh(0.5 * (value + value.conj().T))[-1] < 0)


@pytest.mark.parametrize("zeta0", [0.0, 0.05, 0.3, 0.7])
def test_the_sector_is_the_cone_of_damping_above_zeta0(zeta0):
    R11, R12 = region_characteristics(Specification(zeta0))["sector"]
    for zeta in (zeta0 + 0.02, min(zeta0 + 0.2, 0.99), 0.999):
        for magnitude in (0.1, 3.0):
            s = magnitude * (-zeta + 1j * np.sqrt(1 - zeta ** 2))
            assert _inside(R11, R12, s) and _inside(R11, R12, np.conj(s))
    for zeta in (zeta0 - 0.02, -0.3):
        s = 2.0 * (-zeta + 1j * np.sqrt(1 - zeta ** 2))
        assert not _inside(R11, R12, s)


@pytest.mark.parametrize("scale", [1.0, 4.0])
def test_the_strip_and_the_disk_scale_with_the_time_scale(scale):
    """With a time scale ``w`` the region is that of the scaled poles ``s / w``."""
    spec = Specification(0.0, min_decay_rate=0.8, max_pole_magnitude=6.0)
    pieces = region_characteristics(spec, scale)
    assert list(pieces) == ["sector", "strip", "disk"]
    R11, R12 = pieces["strip"]
    assert _inside(R11, R12, (-0.85 + 2j) / scale)
    assert not _inside(R11, R12, (-0.75 + 2j) / scale)
    R11, R12 = pieces["disk"]
    assert _inside(R11, R12, (-1.0 + 5.8j) / scale)
    assert not _inside(R11, R12, (-1.0 + 6.1j) / scale)
    # the cone does not change under a time scaling
    np.testing.assert_array_equal(pieces["sector"][1], region_characteristics(spec)["sector"][1])
    assert list(region_characteristics(Specification(0.1))) == ["sector"]
    assert "strip" in region_characteristics(Specification(0.1, min_decay_rate=0.0))


def test_check_matrices_names_what_is_wrong():
    with pytest.raises(ModelError, match="^verification: no closed-loop models$"):
        check_matrices({})
    for bad in ({"a": np.zeros((2, 3))}, {"a": np.zeros((2, 2)), "b": np.zeros((3, 3))},
                {"a": np.zeros(3)}, {"a": np.zeros((2, 2, 2))}):
        with pytest.raises(ModelError, match="must be square and of one size, got shapes"):
            check_matrices(bad)
    with pytest.raises(NumericalError, match="^verification: model 'b' has non-finite"):
        check_matrices({"a": -np.eye(2), "b": np.array([[-1.0, np.inf], [0.0, -1.0]])})
    check_matrices({"a": -np.eye(2), "b": -2 * np.eye(2)})


def test_unnamed_and_repeated_models_get_distinct_names():
    def model(name):
        return LinearModel(-np.eye(1), np.zeros((1, 1)), np.zeros((1, 1)), name=name)
    names = list(named_matrices([model(""), model("a"), model("a"), model("")]))
    assert names == ["vertex-1", "a", "a#3", "vertex-4"]
    assert list(closed_loop_matrices(None, [model("p"), model("q")])) == ["p", "q"]
    with pytest.raises(ModelError, match="no models to verify"):
        closed_loop_matrices(None, [])


def test_bisection_evaluations_and_its_limits():
    threshold = 0.237
    result = bisect_damping(lambda z: z <= threshold, 0.0, 0.5, tol=1e-3)
    assert result.bracket[0] <= threshold < result.bracket[1]
    assert result.bracket[1] - result.bracket[0] <= 1e-3
    assert result.zeta == result.bracket[0]
    assert result.evaluations[:2] == ((0.0, True), (0.5, False))
    assert result.evaluations[2] == (0.25, False)
    # 0.5 / 2^k <= 1e-3 after k = 9 halvings: 2 + 9 evaluations
    assert len(result.evaluations) == 11
    assert result.best is True and result.wall_time_s >= 0
    # the evaluation budget stops the bisection with the bracket it has
    capped = bisect_damping(lambda z: z <= threshold, 0.0, 0.5, tol=1e-9, max_evaluations=5)
    assert len(capped.evaluations) == 5
    assert capped.bracket[0] <= threshold < capped.bracket[1]
    # failure at the lower end: nothing certified, the bracket is (lo, lo)
    failed = bisect_damping(lambda z: False, 0.1, 0.5)
    assert failed.zeta is None and failed.bracket == (0.1, 0.1)
    assert failed.evaluations == ((0.1, False),) and failed.best is False
    # an object with `feasible` is a check outcome too; its value is kept as `best`
    class Outcome:
        def __init__(self, feasible):
            self.feasible = feasible
    kept = bisect_damping(lambda z: Outcome(z <= 0.2), 0.0, 0.4, tol=0.05)
    assert kept.best.feasible and kept.zeta <= 0.2
    assert bisect_damping(lambda z: np.bool_(z <= 0.2), 0.0, 0.4, tol=0.05).zeta <= 0.2
    assert bisect_damping(lambda z: object(), 0.0, 0.4).zeta is None
    for lo, hi in ((0.5, 0.2), (-0.1, 0.5), (0.0, 1.0), (0.3, 0.3)):
        with pytest.raises(ConfigurationError, match="need 0 <= lo < hi < 1"):
            bisect_damping(lambda z: True, lo, hi)
    for tol in (0.0, -1e-3):
        with pytest.raises(ConfigurationError, match="tol must be > 0"):
            bisect_damping(lambda z: True, 0.0, 0.5, tol=tol)


@pytest.mark.parametrize("condition", ["quadratic", "quadratic-d-stability"])
def test_the_certified_damping_of_one_normal_block_is_its_own(condition):
    """One model: the quadratic test is exact (X = I for a normal block), so the bisection
    ends within its tolerance below the block's damping 0.3 and never above it."""
    backend = get_registry().create_backend("auto")
    zeta = 0.3
    sigma, omega = -zeta * 2.0, 2.0 * np.sqrt(1 - zeta ** 2)
    block = {"m": np.array([[sigma, omega], [-omega, sigma]])}
    result = certified_damping(block, backend, condition, tol=4e-3)
    assert result.zeta is not None
    assert zeta - 4e-3 <= result.zeta < zeta
    assert result.bracket[1] <= zeta
    # an unstable or undamped model: nothing to certify, no solve
    assert certified_damping({"m": np.array([[0.1, 1.0], [-1.0, 0.1]])}, backend,
                             condition).zeta is None
    assert certified_damping({"m": np.array([[0.0, 1.0], [-1.0, 0.0]])}, backend,
                             condition).bracket == (0.0, 0.0)


def test_the_extended_block_with_unknowns_evaluates_to_the_numeric_one():
    """Built with the Lyapunov matrix and the slacks as unknowns (as the vertex-dependent LMI
    poses it), the block evaluated at a point equals the block built from the numbers."""
    from tcscframe.analysis.certificates import extended_region_block
    from tcscframe.lmi.problem import LmiProblem

    rng = np.random.default_rng(5)
    n = 2
    M = rng.standard_normal((n, n))
    spec = Specification(0.2, min_decay_rate=0.3, max_pole_magnitude=4.0)
    for piece, (R11, R12) in region_characteristics(spec).items():
        problem = LmiProblem("extended")
        P = problem.symmetric("P", n)
        F, G = problem.matrix("F", n, n), problem.matrix("G", n, n)
        F1 = problem.matrix("F1", n, n) if R11.shape[0] > 1 else None
        block = extended_region_block(P, F, G, M, R11, R12, F1)
        x = rng.standard_normal(problem.n_unknowns)
        numeric = extended_region_block(
            P.value(x), F.value(x), G.value(x), M, R11, R12,
            None if F1 is None else F1.value(x))
        np.testing.assert_allclose(block.value(x), numeric, atol=1e-12, err_msg=piece)
    # a product of two unknowns is refused, with the reason
    problem = LmiProblem("bilinear")
    F, M_unknown = problem.matrix("F", 2, 2), problem.matrix("M", 2, 2)
    R11, R12 = region_characteristics(Specification(0.1))["sector"]
    with pytest.raises(ValueError, match=r"^extended block: the slack and the dynamics cannot "
                                         r"both be unknown \(the product would be bilinear\)$"):
        extended_region_block(np.eye(2), F, F, M_unknown, R11, R12)


def test_closed_loop_matrices_of_a_polytope_and_of_a_controller():
    from support.independent import closed_loop_matrix
    from tcscframe.lti.polytope import VertexPolytope

    class Hull(VertexPolytope):
        name = "hull"

    def plant(a, name):
        return LinearModel([[a, 1.0], [-1.0, a]], [[0.0], [1.0]], [[1.0, 0.0]], name=name,
                           input_names=("u",), output_names=("y",))
    plants = [plant(-0.2, "p"), plant(-0.3, "q")]
    matrices = closed_loop_matrices(None, Hull(models=plants))
    assert list(matrices) == ["p", "q"]
    np.testing.assert_array_equal(matrices["q"], plants[1].A)
    assert matrices["q"].dtype == float
    controller = LinearModel([[-5.0]], [[1.0]], [[2.0]], input_names=("y",),
                             output_names=("u",))
    closed = closed_loop_matrices(controller, plants)
    for p in plants:
        np.testing.assert_allclose(closed[p.name], closed_loop_matrix(p, controller),
                                   atol=1e-14)
    with pytest.raises(ModelError, match=r"^verification: no models to verify$"):
        closed_loop_matrices(None, [])


def test_bisection_defaults_the_exact_stop_and_the_wall_time():
    # defaults: 0 .. 0.5 with tol 2e-3: eight halvings (0.5 / 2^8 < 2e-3 <= 0.5 / 2^7)
    result = bisect_damping(lambda z: z <= 0.3)
    assert result.evaluations[0][0] == 0.0 and result.evaluations[1][0] == 0.5
    assert len(result.evaluations) == 10
    assert 0 <= result.wall_time_s < 60
    # the stop is at a bracket of exactly tol: 0.5, 0.25, 0.125 -> four evaluations
    exact = bisect_damping(lambda z: z <= 0.3, 0.0, 0.5, tol=0.125)
    assert len(exact.evaluations) == 4 and exact.bracket == (0.25, 0.375)
    # the budget of 30 evaluations by default
    assert len(bisect_damping(lambda z: z <= 0.3, tol=1e-15).evaluations) == 30
    # every exit says what it kept and how long it took
    everywhere = bisect_damping(lambda z: True, 0.1, 0.5)
    assert everywhere.best is True and 0 <= everywhere.wall_time_s < 60
    nowhere = bisect_damping(lambda z: 0, 0.1, 0.5)
    assert nowhere.best == 0 and 0 <= nowhere.wall_time_s < 60
    with pytest.raises(ConfigurationError, match=r"^bisection: need 0 <= lo < hi < 1, got "
                                                 r"lo=0.5, hi=0.2$"):
        bisect_damping(lambda z: True, 0.5, 0.2)
    with pytest.raises(ConfigurationError, match=r"^bisection: tol must be > 0$"):
        bisect_damping(lambda z: True, 0.0, 0.5, tol=0)


def test_certified_damping_defaults_and_its_upper_end():
    backend = get_registry().create_backend("auto")
    zeta = 0.3
    sigma, omega = -zeta * 2.0, 2.0 * np.sqrt(1 - zeta ** 2)
    block = {"m": np.array([[sigma, omega], [-omega, sigma]])}
    default = certified_damping(block, backend, "quadratic")
    assert zeta - 2e-3 <= default.zeta < zeta
    # real poles only (damping 1): the bisection's upper end is 0.999, certified there
    real = certified_damping({"m": np.diag([-1.0, -2.0])}, backend, "quadratic")
    assert real.zeta == pytest.approx(0.999 * (1 - 1e-6), rel=1e-12)
    with pytest.raises(ConfigurationError, match=r"^verification: unknown condition 'cubic'"):
        certified_damping(block, backend, "cubic")
