"""The region blocks and the certificate rule of tcscframe.lmi.regions on analytic cases.

For a normal 2 x 2 block ``M = [[sigma, omega], [-omega, sigma]]`` (eigenvalues
``sigma +- j omega``) and ``X = I`` every region block has eigenvalues known in closed form
(Chilali & Gahinet 1996, the proof of Theorem 2.2 for a normal matrix), so each block's largest
eigenvalue is written here from the formula, never from the code under test:

- sector ``zeta >= zeta_0`` (``theta = arccos zeta_0``): ``2 (sigma sin theta + |omega| cos
  theta)``, negative exactly when the pole's damping exceeds ``zeta_0``;
- strip ``Re s <= -alpha``: ``2 (sigma + alpha)``;
- disk ``|s| <= r``: ``|lambda| - r`` (the block's eigenvalues are ``-r +- sigma_k(M)`` and a
  normal matrix's singular values are its eigenvalues' moduli).
"""

import warnings

import numpy as np
import pytest

from tcscframe.lmi.regions import (CERTIFICATE_TOLERANCE, block_margins, certificate_check,
                                   certified, condition_number, disk_block, region_blocks,
                                   region_certificate_margins, sector_block, strip_block)
from tcscframe.types import Specification


def _normal(sigma, omega):
    return np.array([[sigma, omega], [-omega, sigma]])


def _largest(block):
    block = np.asarray(block, float)
    return float(np.linalg.eigvalsh(0.5 * (block + block.T))[-1])


@pytest.mark.parametrize("sigma, omega, zeta0", [(-0.3, 2.0, 0.05), (-1.0, 1.0, 0.5),
                                                 (-0.1, 4.0, 0.2), (0.2, 1.0, 0.0)])
def test_sector_block_eigenvalue_is_the_analytic_one(sigma, omega, zeta0):
    theta = np.arccos(zeta0)
    expected = 2 * (sigma * np.sin(theta) + abs(omega) * np.cos(theta))
    block = sector_block(_normal(sigma, omega), zeta0)
    assert block.shape == (4, 4)
    # the block is symmetric by construction (no symmetric part taken by the formula)
    np.testing.assert_allclose(block, block.T, atol=1e-14)
    assert _largest(block) == pytest.approx(expected, abs=1e-12)
    # negative exactly when the pole's damping ratio -sigma/|lambda| exceeds zeta_0
    zeta = -sigma / np.hypot(sigma, omega)
    assert (_largest(block) < 0) == (zeta > zeta0)


def test_sector_block_entry_by_entry():
    """The off-diagonal blocks are ``cos(theta) (N - N^T)`` above and its negative below: the
    full 4 x 4 block, entry by entry, for ``N = M`` with ``zeta_0 = 0.6`` (sin 0.8, cos 0.6)."""
    sigma, omega = -0.5, 2.0
    block = sector_block(_normal(sigma, omega), 0.6)
    s, c = 0.8, 0.6
    skew = c * np.array([[0.0, 2 * omega], [-2 * omega, 0.0]])
    expected = np.block([[2 * sigma * s * np.eye(2), skew], [-skew, 2 * sigma * s * np.eye(2)]])
    np.testing.assert_allclose(block, expected, atol=1e-14)


@pytest.mark.parametrize("sigma, alpha", [(-0.5, 0.2), (-0.5, 0.7), (-2.0, 0.0)])
def test_strip_block_is_twice_the_distance_to_the_line(sigma, alpha):
    M = _normal(sigma, 3.0)
    X = 1.5 * np.eye(2)
    # N = M X: N + N^T + 2 alpha X = 3 sigma I + 3 alpha I
    block = strip_block(M @ X, X, alpha)
    np.testing.assert_allclose(block, 3 * (sigma + alpha) * np.eye(2), atol=1e-14)


@pytest.mark.parametrize("sigma, omega, radius", [(-0.3, 2.0, 3.0), (-1.0, 4.0, 2.0)])
def test_disk_block_eigenvalue_is_modulus_minus_radius(sigma, omega, radius):
    M = _normal(sigma, omega)
    block = disk_block(M, np.eye(2), radius)
    assert block.shape == (4, 4)
    np.testing.assert_allclose(block[:2, :2], -radius * np.eye(2))
    np.testing.assert_allclose(block[2:, 2:], -radius * np.eye(2))
    np.testing.assert_allclose(block[:2, 2:], M)
    np.testing.assert_allclose(block[2:, :2], M.T)
    assert _largest(block) == pytest.approx(np.hypot(sigma, omega) - radius, abs=1e-12)


def test_region_blocks_names_and_values_follow_the_specification():
    M, X = _normal(-0.5, 2.0), np.eye(2)
    only_sector = region_blocks(M @ X, X, 0.1, prefix="v:")
    assert list(only_sector) == ["v:sector"]
    every = region_blocks(M @ X, X, 0.1, 0.3, 5.0, prefix="v:")
    assert list(every) == ["v:sector", "v:strip", "v:disk"]
    np.testing.assert_allclose(every["v:sector"], sector_block(M, 0.1))
    np.testing.assert_allclose(every["v:strip"], 2 * (-0.5 + 0.3) * np.eye(2), atol=1e-14)
    assert _largest(every["v:disk"]) == pytest.approx(np.hypot(0.5, 2.0) - 5.0)
    # a zero decay rate is a strip all the same (0 is not "no strip")
    assert "strip" in region_blocks(M, X, 0.1, 0.0)


def test_block_margins_are_the_jacobi_scaled_extreme_eigenvalues():
    # diag(-2, -8): scaled to diag(-1, -1); with off-diagonal 2: [[-1, 0.5], [0.5, -1]]
    negative = {"n": np.array([[-2.0, 2.0], [2.0, -8.0]])}
    positive = {"p": np.array([[4.0, 1.0], [1.0, 1.0]])}  # scaled [[1, .5], [.5, 1]]
    margins = block_margins(negative, positive)
    assert margins["n"] == pytest.approx(-0.5, abs=1e-14)
    assert margins["p"] == pytest.approx(-0.5, abs=1e-14)
    # a positive-definite block that must be negative has a positive margin, and vice versa
    flipped = block_margins({"n": -negative["n"]}, {"p": -positive["p"]})
    assert flipped["n"] == pytest.approx(1.5, abs=1e-14)
    assert flipped["p"] == pytest.approx(1.5, abs=1e-14)
    # an asymmetric block is judged by its symmetric part
    assert block_margins({"a": np.array([[-1.0, 3.0], [-1.0, -1.0]])})["a"] == \
        pytest.approx(0.0, abs=1e-14)


def test_block_margins_of_a_zero_diagonal_stay_finite():
    """A zero diagonal entry is floored (no division by zero): [[0, 1], [1, -1]] keeps its
    inertia (one positive eigenvalue) under the scaling."""
    margins = block_margins({"z": np.array([[0.0, 1.0], [1.0, -1.0]])})
    assert np.isfinite(margins["z"]) and margins["z"] > 0


def test_the_certificate_rule_is_strict_finite_and_empty_certifies_nothing():
    empty = certificate_check({})
    assert empty.holds is False and empty.blocks == 0 and empty.worst_block is None
    assert np.isnan(empty.worst_margin) and empty.tolerance == CERTIFICATE_TOLERANCE
    assert certificate_check({}, -0.25).tolerance == -0.25
    assert empty.describe() == "not checked: no blocks to check (the solver returned no point)"
    good = certificate_check({"a": -0.5, "b": -1e-3})
    assert good.holds and good.blocks == 2
    assert good.worst_block == "b" and good.worst_margin == -1e-3
    assert good.tolerance == CERTIFICATE_TOLERANCE == -1e-9
    text = good.describe()
    assert "2 Jacobi-scaled blocks" in text and "'b'" in text and "-0.001" in text
    assert "-1e-09" in text and text.endswith("; the solver's status plays no part")
    # the tolerance is strict and is the stated one
    assert not certified({"a": -0.5, "b": CERTIFICATE_TOLERANCE})
    assert certified({"a": -0.5, "b": 1.01 * CERTIFICATE_TOLERANCE})
    assert not certified({"a": -0.5, "b": -1e-10})
    assert certified({"a": -0.5}, tolerance=-0.4) and not certified({"a": -0.5}, -0.6)
    # a non-finite margin never certifies and is reported as the worst
    for bad in (np.nan, np.inf, -np.inf):
        check = certificate_check({"a": -0.5, "bad": bad, "c": -0.1})
        assert not check.holds
        assert check.worst_block == "bad"
    assert certificate_check({"a": -0.5, "bad": np.nan}).holds is False


def test_region_certificate_margins_decide_like_the_eigenvalues():
    """Two normal vertices with damping 0.243 and 0.164 share ``X = I``: certified below the
    smaller damping, refused above it, with margins the Jacobi-scaled analytic values."""
    matrices = {"a": _normal(-0.5, 2.0), "b": _normal(-0.5, 3.0)}
    zeta_b = 0.5 / np.hypot(0.5, 3.0)
    below = region_certificate_margins(matrices, np.eye(2), Specification(0.9 * zeta_b))
    assert set(below) == {"a:sector", "b:sector", "lyapunov>0"}
    assert below["lyapunov>0"] == pytest.approx(-1.0)
    assert certified(below)
    above = region_certificate_margins(matrices, np.eye(2), Specification(1.1 * zeta_b))
    assert above["b:sector"] > 0 > above["a:sector"] and not certified(above)
    # the sector block of N = M has diagonal 2 sigma sin(theta): the scaled margin is the
    # analytic eigenvalue divided by its magnitude
    theta = np.arccos(0.9 * zeta_b)
    expected = (-0.5 * np.sin(theta) + 3.0 * np.cos(theta)) / (0.5 * np.sin(theta))
    assert below["b:sector"] == pytest.approx(expected, rel=1e-12)
    # strip and disk are checked too, with their own blocks
    spec = Specification(0.1, min_decay_rate=0.6, max_pole_magnitude=10.0)
    margins = region_certificate_margins(matrices, np.eye(2), spec)
    assert margins["a:strip"] > 0 and margins["b:disk"] < 0 and not certified(margins)
    assert certified(region_certificate_margins(
        matrices, np.eye(2), Specification(0.1, min_decay_rate=0.4, max_pole_magnitude=10.0)))
    assert not certified(region_certificate_margins(
        matrices, np.eye(2), Specification(0.1, max_pole_magnitude=2.5)))


def test_region_certificate_margins_use_the_form_asked_for():
    """For ``M = S Lambda S^-1`` (``Lambda`` normal) ``X = S S^T`` certifies ``M X`` and
    ``P = (S S^T)^-1`` certifies ``P M``; swapped, on a badly conditioned ``S``, they fail."""
    S = np.array([[1.0, 20.0], [0.0, 1.0]])
    M = S @ _normal(-0.5, 2.0) @ np.linalg.inv(S)
    X = S @ S.T
    spec = Specification(0.2)
    assert certified(region_certificate_margins({"m": M}, X, spec, form="X"))
    assert certified(region_certificate_margins({"m": M}, np.linalg.inv(X), spec, form="P"))
    assert not certified(region_certificate_margins({"m": M}, X, spec, form="P"))
    assert not certified(region_certificate_margins({"m": M}, np.linalg.inv(X), spec))
    with pytest.raises(ValueError, match=r"^form must be 'X' or 'P'$"):
        region_certificate_margins({"m": M}, X, spec, form="Q")
    # an indefinite Lyapunov matrix fails its positivity block whatever the region blocks
    margins = region_certificate_margins({"m": _normal(-0.5, 2.0)}, np.diag([1.0, -1.0]), spec)
    assert margins["lyapunov>0"] > 0


def test_condition_number_is_the_eigenvalue_ratio():
    assert condition_number(np.diag([2.0, 8.0, 4.0])) == pytest.approx(4.0)
    assert condition_number(np.array([[2.0, 1.0], [1.0, 2.0]])) == pytest.approx(3.0)
    assert condition_number([[5.0]]) == 1.0
    # a singular matrix is infinitely ill-conditioned, said without dividing by zero
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert condition_number(np.diag([0.0, 1.0])) == np.inf
        assert condition_number(np.zeros((1, 1))) == np.inf


def test_condition_number_of_definite_and_indefinite_matrices():
    from tcscframe.lmi.regions import condition_number

    assert condition_number(np.diag([2.0, 8.0])) == pytest.approx(4.0)
    # an indefinite matrix: |eigenvalues| 5, 0.1, 3 -> 50 (the sorted-by-sign ratio was 0.6)
    Q = np.linalg.qr(np.random.default_rng(0).standard_normal((3, 3)))[0]
    assert condition_number(Q @ np.diag([-5.0, 0.1, 3.0]) @ Q.T) == pytest.approx(50.0)
    assert condition_number(np.diag([1.0, 0.0])) == np.inf
    assert condition_number(np.zeros((0, 0))) == 1.0
