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
