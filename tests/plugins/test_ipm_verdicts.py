"""ipm's verdict and certificate checks (tcscframe_solvers.ipm) on a one-variable LP whose
answers are known by hand.

The constraints ``x <= -1`` and ``-x <= -1`` (``G = [[1], [-1]]``, ``h = [-1, -1]``, the
orthant of dimension 2) have no solution: ``z = (1, 1)`` is a Farkas certificate with ``G^T z
= 0`` and ``h^T z = -2`` (no ``x`` at all, exclusion radius infinite); ``z = (1, 1/2)`` has
``G^T z = 1/2``, ``h^T z = -3/2``, so it excludes ``|x| < 3``. For ``min c x`` with ``c = 1``
and the single constraint ``x <= 0``, ``d = -1`` is a ray (``G d = -1 <= 0``, ``c d = -1``).
"""

import numpy as np
import pytest

import scipy.sparse as sp

from tcscframe.types import SolverStatus
from tcscframe_solvers.cones import ConeDims
from tcscframe_solvers.ipm import (IpmOptions, _accepted, _certifies, _Data, _verdict,
                                   check_infeasibility, check_unboundedness, linear_map)

ORTHANT2 = ConeDims(2, ())
G_PAIR = np.array([[1.0], [-1.0]])
H_PAIR = np.array([-1.0, -1.0])


def test_the_farkas_check_of_the_infeasible_pair():
    exact = check_infeasibility(G_PAIR, H_PAIR, ORTHANT2, np.array([1.0, 1.0]))
    assert exact == {"exclusion_radius": np.inf, "certificate_hz": -2.0,
                     "certificate_min_eigenvalue": 1.0}
    partial = check_infeasibility(G_PAIR, H_PAIR, ORTHANT2, np.array([1.0, 0.5]))
    assert partial["exclusion_radius"] == pytest.approx(3.0)
    assert partial["certificate_hz"] == pytest.approx(-1.5)
    # a z outside the cone is projected first (-1 -> 0); its own eigenvalue is reported
    projected = check_infeasibility(G_PAIR, H_PAIR, ORTHANT2, np.array([1.0, -1.0]))
    assert projected["exclusion_radius"] == pytest.approx(1.0)
    assert projected["certificate_hz"] == pytest.approx(-1.0)
    assert projected["certificate_min_eigenvalue"] == -1.0
    # no certificate at all: h^T z >= 0 after projection
    assert check_infeasibility(G_PAIR, H_PAIR, ORTHANT2, np.array([-1.0, -1.0])) == \
        {"exclusion_radius": 0.0, "certificate_hz": 0.0}
    assert check_infeasibility(G_PAIR, np.array([1.0, 1.0]), ORTHANT2,
                               np.array([1.0, 1.0]))["exclusion_radius"] == 0.0


def test_the_ray_check():
    G, c = np.array([[1.0]]), np.array([1.0])
    ray = check_unboundedness(G, c, ConeDims(1, ()), np.array([-2.0]))
    assert ray == {"ray_violation": -2.0, "ray_cx": -2.0}
    wrong = check_unboundedness(G, c, ConeDims(1, ()), np.array([0.5]))
    assert wrong == {"ray_violation": 0.5, "ray_cx": 0.5}


def test_both_certificate_tests_and_their_boundaries():
    # residual / cvxopt_scale <= feastol * decrease and residual * data <= feastol |G| decrease
    assert _certifies(1.0, 4.0, 2.0, 0.5, 1.0, 0.125)             # 0.5 <= 0.5 and 0.5 <= 0.5
    assert not _certifies(1.0, 4.0, 2.0, 1.0, 1.0, 0.125)         # 1 > 0.5
    assert not _certifies(1.0, 4.0, 1.9, 0.5, 1.0, 0.125)         # 0.526 > 0.5
    assert not _certifies(1.0, 4.0, 2.0, 0.51, 1.0, 0.125)        # 0.51 > 0.5
    assert _certifies(1.0, 4.0, 2.0, 1.0, 2.0, 0.125)             # |G| = 2: 1 <= 1
    assert not _certifies(1.0, 4.0, 2.0, 1.0, 1.9, 0.125)         # 1 > 0.95


def _metrics(**values):
    base = {"pres": 1.0, "dres": 1.0, "gap": 1.0, "relgap": 1.0, "cx": 0.0, "hz": 0.0}
    return dict(base, **values)


def _data(G, c, h, dims):
    """The program's data as ipm holds it, without equalities."""
    return _Data(c, linear_map(G), h, dims, sp.csr_matrix((0, c.size)), np.zeros(0))


NO_Y = np.zeros(0)


def test_the_verdict_of_a_point():
    options = IpmOptions()
    data = _data(G_PAIR, np.array([1.0]), H_PAIR, ORTHANT2)
    x, s, z, tau = np.array([2.0]), np.array([4.0, 6.0]), np.array([1.0, 1.0]), 2.0
    scales = (1.0, float(np.linalg.norm(H_PAIR)), float(np.linalg.norm(G_PAIR)))

    def verdict(metrics):
        return _verdict(data, x, NO_Y, s, z, tau, metrics, options, scales, 7)

    optimal = verdict(_metrics(pres=options.feastol, dres=options.feastol,
                               gap=options.abstol))
    assert optimal.status is SolverStatus.OPTIMAL and optimal.iterations == 7
    assert optimal.residuals["pres"] == options.feastol
    np.testing.assert_array_equal(optimal.x, x / tau)
    np.testing.assert_array_equal(optimal.s, s / tau)
    np.testing.assert_array_equal(optimal.z, z / tau)
    assert optimal.message.startswith("tcscframe-ipm optimal; primal residual 1.00e-06")
    assert verdict(_metrics(pres=options.feastol, dres=options.feastol, gap=1.0,
                            relgap=options.reltol)).status is SolverStatus.OPTIMAL
    assert verdict(_metrics(pres=2 * options.feastol, dres=options.feastol,
                            gap=0.0)) is None
    assert verdict(_metrics(pres=options.feastol, dres=2 * options.feastol,
                            gap=0.0)) is None
    assert verdict(_metrics(pres=options.feastol, dres=options.feastol, gap=2 * options.abstol,
                            relgap=2 * options.reltol)) is None
    # z = (1, 1): G^T z = 0 with h^T z = -2 < 0 is a certificate, scaled to h^T z = -1
    infeasible = verdict(_metrics(hz=-2.0, cx=-5.0))
    assert infeasible.status is SolverStatus.INFEASIBLE and infeasible.x is None
    np.testing.assert_allclose(infeasible.z, [0.5, 0.5])
    assert infeasible.residuals["exclusion_radius"] == np.inf
    assert infeasible.residuals["certificate_hz"] == pytest.approx(-1.0)
    assert infeasible.iterations == 7
    assert "Farkas certificate checked: no x with ||x|| < inf" in infeasible.message
    assert "tcscframe-ipm primal infeasible;" in infeasible.message
    assert verdict(_metrics(hz=0.0)) is None
    # a ray: x = -2 with G x + s = 0 (s = (2, -2) is not in the cone, but the test is on the
    # residual), c^T x = -2, scaled to c^T d = -1
    ray_x, ray_s = np.array([-2.0]), np.array([2.0, -2.0])
    unbounded = _verdict(data, ray_x, NO_Y, ray_s, z, tau, _metrics(cx=-2.0), options,
                         scales, 3)
    assert unbounded.status is SolverStatus.UNBOUNDED and unbounded.z is None
    assert unbounded.iterations == 3
    np.testing.assert_allclose(unbounded.x, [-1.0])
    np.testing.assert_allclose(unbounded.s, [1.0, -1.0])
    assert unbounded.residuals["ray_cx"] == pytest.approx(-1.0)
    assert "ray checked: c^T d = -1" in unbounded.message
    assert "tcscframe-ipm dual infeasible;" in unbounded.message
    # c^T x = 0 (no decrease) or > 0 is no ray, whatever the residual
    for cx in (0.0, 0.5):
        assert _verdict(data, ray_x, NO_Y, ray_s, z, tau, _metrics(cx=cx), options, scales,
                        3) is None


def test_a_point_is_accepted_only_strictly_inside_and_when_the_caller_agrees():
    # one constraint x <= 1 (G = 1, h = 1): x / tau = 0.5 leaves slack 0.5
    data = _data(np.array([[1.0]]), np.array([1.0]), np.array([1.0]), ConeDims(1, ()))
    options = IpmOptions()
    x, z, tau = np.array([1.0]), np.array([4.0]), 2.0
    metrics = _metrics(pres=0.1, dres=0.2, gap=0.3)

    def _accept(x, accept, feasibility):
        return _accepted(data, x, NO_Y, z, tau, accept, feasibility, 5, metrics, options)

    accepted = _accept(x, lambda p: True, False)
    assert accepted.status is SolverStatus.ACCEPTED and accepted.iterations == 5
    np.testing.assert_array_equal(accepted.x, [0.5])
    np.testing.assert_array_equal(accepted.s, [0.5])
    np.testing.assert_array_equal(accepted.z, [2.0])
    assert accepted.residuals == metrics
    assert accepted.message == (
        "tcscframe-ipm stopped early at a strictly feasible point that passes the caller's "
        "acceptance test (not an optimum); primal residual 1.00e-01, dual residual 2.00e-01, "
        "gap 3.00e-01")
    feasibility = _accept(x, lambda p: True, True)
    assert feasibility.status is SolverStatus.OPTIMAL
    assert "(every feasible point is optimal)" in feasibility.message
    seen = []
    assert _accept(x, lambda p: seen.append(p) or False, False) is None
    np.testing.assert_array_equal(seen[0], [0.5])
    # on the boundary (slack 0) or outside: not accepted, whatever the caller says
    assert _accept(np.array([2.0]), lambda p: True, False) is None
    assert _accept(np.array([3.0]), lambda p: True, False) is None


def _with_equality(G, c, h, dims, A, b):
    return _Data(c, linear_map(G), h, dims, sp.csr_matrix(A), np.asarray(b, float))


def test_a_farkas_certificate_with_an_equality_multiplier():
    """``x <= 1`` and ``x = 2``: ``z = 1``, ``y = -1`` give ``G^T z + A^T y = 0`` and ``h^T z
    + b^T y = 1 - 2 = -1``, an exact certificate (no ``x`` at all); ``y = +1`` is none
    (``G^T z + A^T y = 2``)."""
    G, h, A, b = np.array([[1.0]]), np.array([1.0]), np.array([[1.0]]), np.array([2.0])
    exact = check_infeasibility(G, h, ConeDims(1, ()), np.array([1.0]), sp.csr_matrix(A), b,
                                np.array([-1.0]))
    assert exact == {"exclusion_radius": np.inf, "certificate_hz": -1.0,
                     "certificate_min_eigenvalue": 1.0}
    # y = -1/2: G^T z + A^T y = 1/2, h^T z + b^T y = 0: no certificate
    assert check_infeasibility(G, h, ConeDims(1, ()), np.array([1.0]), sp.csr_matrix(A), b,
                               np.array([-0.5])) == {"exclusion_radius": 0.0,
                                                     "certificate_hz": 0.0}
    data = _with_equality(G, np.array([1.0]), h, ConeDims(1, ()), A, b)
    options = IpmOptions()
    scales = (1.0, float(np.hypot(1.0, 2.0)), 1.0)
    z, tau = np.array([2.0]), 1.0
    infeasible = _verdict(data, np.array([0.0]), np.array([-2.0]), np.array([1.0]), z, tau,
                          _metrics(hz=-2.0), options, scales, 4)
    assert infeasible.status is SolverStatus.INFEASIBLE
    np.testing.assert_allclose(infeasible.z, [1.0])
    np.testing.assert_allclose(infeasible.y, [-1.0])
    assert infeasible.residuals["certificate_hz"] == pytest.approx(-1.0)
    assert infeasible.residuals["exclusion_radius"] == np.inf
    assert _verdict(data, np.array([0.0]), np.array([2.0]), np.array([1.0]), z, tau,
                    _metrics(hz=-2.0), options, scales, 4) is None
    # an optimal point returns its multipliers scaled like the others
    optimal = _verdict(data, np.array([2.0]), np.array([-3.0]), np.array([1.0]), z, 2.0,
                       _metrics(pres=0.0, dres=0.0, gap=0.0), options, scales, 4)
    assert optimal.status is SolverStatus.OPTIMAL
    np.testing.assert_allclose(optimal.y, [-1.5])


def test_an_accepted_point_must_meet_the_equalities():
    """``x <= 10`` and ``x = b``: the equality residual is held to ``feastol max(1, |b|)``."""
    options = IpmOptions()
    tol = options.feastol

    def accept(point, b, tau=1.0):
        data = _with_equality(np.array([[1.0]]), np.array([1.0]), np.array([10.0]),
                              ConeDims(1, ()), np.array([[1.0]]), np.array([b]))
        return _accepted(data, np.array([point]) * tau, np.array([3.0]), np.array([1.0]),
                         tau, lambda p: True, False, 2, _metrics(), options)

    inside = accept(1.0, 1.0, tau=2.0)
    assert inside.status is SolverStatus.ACCEPTED
    np.testing.assert_allclose(inside.y, [1.5])
    assert accept(tol, 0.0) is not None                       # residual feastol: accepted
    assert accept(2 * tol, 0.0) is None
    assert accept(4.0 + 3 * tol, 4.0) is not None             # within 4 feastol (|b| = 4)
    assert accept(4.0 + 5 * tol, 4.0) is None
    assert accept(1.5 + 1.8 * tol, 1.5) is None               # beyond 1.5 feastol (|b| = 1.5)
    assert accept(1.5 + 1.2 * tol, 1.5) is not None
