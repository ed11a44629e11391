"""The reduction's verdict lines and checks (tcscframe.reduction.core) on controllers whose
closed loops are known: a plant that neither reaches nor sees the controller closes a
block-diagonal loop, so its damping is that of the plant's own normal 2 x 2 block (0.3 here)
and of the controller's poles; the verdict follows from those numbers alone."""

import logging

import numpy as np
import pytest

from tcscframe.lti.polytope import VertexPolytope
from tcscframe.reduction.core import (FULL_FAILS_TOO, NOT_CERTIFIED, REDUCED_MEETS,
                                      REDUCTION_BREAKS, ReducedControllerWarning,
                                      check_order, is_kept_pole, reduction_verdict,
                                      stable_unstable_split, verify_reduction)
from tcscframe.errors import ReductionError
from tcscframe.types import LinearModel, ReductionResult, Specification


class Hull(VertexPolytope):
    name = "hull"


def _block(zeta, omega):
    sigma, wd = -zeta * omega, omega * np.sqrt(1 - zeta ** 2)
    return np.array([[sigma, wd], [-wd, sigma]])


PLANTS = Hull(models=[LinearModel(_block(0.3, 2.0), np.zeros((2, 1)), np.zeros((1, 2)),
                                  name=f"v{k}", input_names=("u",), output_names=("y",))
                      for k in range(2)])


def _reduction(controller_zeta):
    controller = LinearModel(_block(controller_zeta, 5.0), np.ones((2, 1)), np.ones((1, 2)),
                             input_names=("y",), output_names=("u",), name="K")
    return ReductionResult("balanced-truncation", controller, 4, 2, np.array([1.0, 0.5]),
                           0.1, 0.05)


def test_the_four_verdict_lines():
    assert reduction_verdict(True, "d") == f"{REDUCED_MEETS}: d"
    assert reduction_verdict(False, "d", points_in_region=True) == f"{NOT_CERTIFIED}: d"
    assert reduction_verdict(False, "d", False, full_meets_specification=False) == \
        f"reduced controller does not meet the specification; {FULL_FAILS_TOO}: d"
    assert reduction_verdict(False, "d", False, full_meets_specification=True) == \
        f"{REDUCTION_BREAKS}: d"
    assert reduction_verdict(False, "d") == f"{REDUCTION_BREAKS}: d"


def test_a_reduced_controller_that_keeps_the_damping_meets_the_specification():
    spec = Specification(0.2)
    check = verify_reduction(_reduction(0.5), PLANTS, spec, None, interior_samples=3)
    assert check.meets_specification and check.reduction.order == 2
    assert check.full_verification is None
    assert len(check.verification.points) == 2 + 3
    assert check.message == (
        f"{REDUCED_MEETS}: balanced-truncation order 2 (from 4): min damping 30.00% on 5 "
        "points (target 20.00%), LMI not run")
    certified = verify_reduction(_reduction(0.5), PLANTS, spec, "auto", interior_samples=0)
    assert certified.message.endswith("on 2 points (target 20.00%), LMI feasible")
    assert len(certified.verification.points) == 2
    # against the full controller's verification, whose damping is quoted
    full = verify_reduction(_reduction(0.6), PLANTS, spec, None, interior_samples=0)
    compared = verify_reduction(_reduction(0.5), PLANTS, spec, None, interior_samples=0,
                                full_verification=full.verification)
    assert compared.full_verification is full.verification
    assert compared.message.endswith("LMI not run; full controller: 30.00%")
    assert len(verify_reduction(_reduction(0.5), PLANTS, spec, None).verification.points) == 22


def test_a_reduced_controller_that_loses_the_damping_is_loud(caplog):
    spec = Specification(0.2)
    with pytest.warns(ReducedControllerWarning) as warned, \
            caplog.at_level(logging.ERROR, logger="tcscframe.reduction.core"):
        check = verify_reduction(_reduction(0.1), PLANTS, spec, "auto", interior_samples=0)
    assert not check.meets_specification
    assert check.message == (
        f"{REDUCTION_BREAKS}: balanced-truncation order 2 (from 4): min damping 10.00% on 2 "
        "points (target 20.00%), LMI infeasible")
    assert str(warned[0].message) == check.message
    assert [r.getMessage() for r in caplog.records] == [check.message]
    assert caplog.records[0].name == "tcscframe.reduction.core"
    # the full controller failing too is said so, and no warning when warn=False
    full = verify_reduction(_reduction(0.1), PLANTS, spec, None, interior_samples=0,
                            warn=False)
    again = verify_reduction(_reduction(0.1), PLANTS, spec, None, interior_samples=0,
                             warn=False, full_verification=full.verification)
    assert FULL_FAILS_TOO in again.message


def test_the_warning_points_at_the_caller():
    """``stacklevel=2``: the warning names the line that called ``verify_reduction``. (Left out
    of the mutation run: mutmut's trampoline adds a frame between the caller and the code.)"""
    with pytest.warns(ReducedControllerWarning) as warned:
        verify_reduction(_reduction(0.1), PLANTS, Specification(0.2), None, interior_samples=0)
    assert warned[0].filename == __file__


def test_orders_and_kept_poles_at_their_boundaries():
    first_order = LinearModel([[-1.0]], [[1.0]], [[1.0]])
    assert check_order(first_order, 1) == 1
    third = LinearModel(-np.eye(3), np.ones((3, 1)), np.ones((1, 3)), name="K3")
    assert check_order(third, 3) == 3
    with pytest.raises(ReductionError, match=r"^cannot reduce controller 'K3' of order 3 "):
        check_order(third, 4)
    static = LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]],
                         name="S")
    with pytest.raises(ReductionError, match=r"^controller 'S' has no states: nothing to "
                                             r"reduce$"):
        check_order(static, 1)
    # Re(s) >= -tol |s|: on the boundary kept; |s| <= 1e-12 scale: at the origin kept
    lam = complex(-1e-3, 1.0)
    tol = 1e-3 / abs(lam)
    assert is_kept_pole(lam, tol, 1.0) and not is_kept_pole(lam, 0.999 * tol, 1.0)
    assert is_kept_pole(complex(-1e-12, 0.0), 0.0, 1.0)
    assert not is_kept_pole(complex(-2e-12, 0.0), 0.0, 1.0)
    assert is_kept_pole(complex(-1e-9, 0.0), 0.0, 1e3)


def test_the_split_keeps_the_signals_and_names_its_parts():
    A = np.diag([-1.0, 0.5, -3.0])
    model = LinearModel(A, np.ones((3, 2)), np.ones((1, 3)), [[0.0, 0.7]], name="K",
                        input_names=("a", "b"), output_names=("u",))
    split = stable_unstable_split(model)
    assert split.kept_order == 1 and split.axis_tolerance == 1e-6
    for part in (split.stable, split.kept):
        assert part.input_names == ("a", "b") and part.output_names == ("u",)
    assert split.stable.name == "K:stable" and split.kept.name == "K:kept"
    assert split.stable.state_names == ("s0", "s1") and split.kept.state_names == ("u0",)
    np.testing.assert_array_equal(split.stable.D, model.D)
    np.testing.assert_array_equal(split.kept.D, np.zeros((1, 2)))
    # no states: the model itself is the stable part, an empty kept part with its signals
    static = LinearModel(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[1.0, 2.0]],
                         input_names=("a", "b"), output_names=("u",))
    empty = stable_unstable_split(static, axis_tolerance=0.01)
    assert empty.stable is static and empty.kept_order == 0
    assert empty.kept.B.shape == (0, 2) and empty.kept.C.shape == (1, 0)
    np.testing.assert_array_equal(empty.kept.D, np.zeros((1, 2)))
    assert empty.kept.input_names == ("a", "b") and empty.axis_tolerance == 0.01
    # one state (stable): no kept part
    one = stable_unstable_split(LinearModel([[-2.0]], [[1.0]], [[1.0]]))
    assert one.kept_order == 0 and one.stable.n_states == 1


def test_points_in_the_region_without_a_certificate_are_not_certified():
    """Each vertex ``[[-1, 4], [0, -1]]``, ``[[-1, 0], [4, -1]]`` (and the controller's poles)
    lies in the sector, but their midpoint ``[[-1, 2], [2, -1]]`` has the eigenvalue +1: no
    common Lyapunov matrix exists (it would certify the hull; Chilali & Gahinet 1996), so the
    LMI fails while every checked point (the vertices only) is in the region."""
    plants = Hull(models=[LinearModel(A, np.zeros((2, 1)), np.zeros((1, 2)), name=f"v{k}",
                                      input_names=("u",), output_names=("y",))
                          for k, A in enumerate(([[-1.0, 4.0], [0.0, -1.0]],
                                                 [[-1.0, 0.0], [4.0, -1.0]]))])
    with pytest.warns(ReducedControllerWarning):
        check = verify_reduction(_reduction(0.5), plants, Specification(0.2), "auto",
                                 interior_samples=0)
    assert check.verification.all_points_in_region and not check.meets_specification
    assert check.message.startswith(f"{NOT_CERTIFIED}: ") and "LMI infeasible" in check.message


def test_a_reduction_that_fails_where_the_full_controller_meets_breaks_it():
    spec = Specification(0.2)
    full = verify_reduction(_reduction(0.6), PLANTS, spec, None, interior_samples=0)
    assert full.meets_specification
    with pytest.warns(ReducedControllerWarning):
        broken = verify_reduction(_reduction(0.1), PLANTS, spec, None, interior_samples=0,
                                  full_verification=full.verification)
    assert broken.message.startswith(f"{REDUCTION_BREAKS}: ")
    assert broken.message.endswith("full controller: 30.00%")
    # the verification's options are passed on: an extra model is one more point
    extra = LinearModel(_block(0.1, 2.0), np.zeros((2, 1)), np.zeros((1, 2)), name="x",
                        input_names=("u",), output_names=("y",))
    with pytest.warns(ReducedControllerWarning):
        more = verify_reduction(_reduction(0.5), PLANTS, spec, None, interior_samples=0,
                                extra_models=[extra])
    assert len(more.verification.points) == 3 and not more.meets_specification


def test_parallel_adds_the_transfer_functions():
    from tcscframe.reduction.core import parallel

    first = LinearModel([[-1.0]], [[2.0]], [[3.0]], [[0.5]], input_names=("y",),
                        output_names=("u",))
    second = LinearModel([[-4.0, 0.0], [0.0, -5.0]], [[1.0], [1.0]], [[1.0, 2.0]], [[0.25]],
                         input_names=("y",), output_names=("u",))
    total = parallel(first, second, name="sum", metadata={"m": 1})
    s = 2.0j
    expected = 0.5 + 6 / (s + 1) + 0.25 + 1 / (s + 4) + 2 / (s + 5)
    value = (total.C @ np.linalg.solve(s * np.eye(3) - total.A, total.B) + total.D)[0, 0]
    assert value == pytest.approx(expected, rel=1e-12)
    assert total.state_names == ("xr0", "xr1", "xr2") and total.name == "sum"
    assert total.input_names == ("y",) and total.output_names == ("u",)
    assert total.metadata["m"] == 1
    assert parallel(first, second).name == ""


def test_the_split_of_one_stable_pole_coupled_to_an_unstable_one():
    """``A = [[-1, 5], [0, 2]]``: one stable pole coupled to the unstable one; the two parts
    add up to ``G(s) = C (sI - A)^-1 B + D``, computed here by hand at two points."""
    A = np.array([[-1.0, 5.0], [0.0, 2.0]])
    model = LinearModel(A, [[1.0], [1.0]], [[1.0, 1.0]], [[0.1]], name="K")
    split = stable_unstable_split(model)
    assert split.stable.n_states == 1 and split.kept_order == 1
    assert split.stable.A[0, 0] == pytest.approx(-1.0) and split.kept.A[0, 0] == pytest.approx(2.0)
    for s in (0.5j, 3.0):
        # (sI - A)^-1 B for upper-triangular A: x2 = 1/(s - 2), x1 = (1 + 5 x2)/(s + 1)
        x2 = 1 / (s - 2)
        expected = (1 + 5 * x2) / (s + 1) + x2 + 0.1
        value = sum((part.C @ np.linalg.solve(s * np.eye(part.n_states) - part.A, part.B)
                     + part.D)[0, 0] for part in (split.stable, split.kept))
        assert value == pytest.approx(expected, rel=1e-12)


def test_a_pole_negligible_against_the_spectrum_counts_as_on_the_axis():
    """``-1e-9`` beside ``-1e4``: below ``1e-12`` of the spectral scale (1e-8), so kept, while
    alone (its own scale) it is a stable real pole."""
    wide = stable_unstable_split(LinearModel(np.diag([-1e4, -1e-9]), np.ones((2, 1)),
                                             np.ones((1, 2))))
    assert wide.kept_order == 1 and wide.kept.A[0, 0] == pytest.approx(-1e-9)
    alone = stable_unstable_split(LinearModel([[-1e-9]], [[1.0]], [[1.0]]))
    assert alone.kept_order == 0
