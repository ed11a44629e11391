"""Order selection and reducer comparison (tcscframe.reduction.core) with a reducer whose errors
are known in closed form.

The controller ``K(s) = sum_i r_i / (s + p_i)`` (``p_i > 0``, ``r_i > 0``) is diagonal; the
test reducer keeps its first ``k`` terms (modal truncation), so the error ``K - K_k`` is the sum
of the dropped terms, a positive-real sum whose H-infinity norm is its value at ``s = 0``,
``sum r_i / p_i`` over the dropped terms. With ``r_i / p_i = 1/2, 1/4, 1/8, 1/16`` every error
is a dyadic number, exact in floating point, so the tolerances sit exactly on them. The
"bound" it reports is twice the error (a loose a priori bound, as balanced truncation's
``2 sum sigma``), so a selection by bound and one by measured error differ.
"""

import numpy as np
import pytest

from tcscframe.errors import ReductionError
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.reduction.core import (OrderSelection, ReducedControllerWarning,
                                      SpecificationKept, compare_reducers, select_order,
                                      verification_criterion)
from tcscframe.types import LinearModel, ReductionResult, Specification

POLES = np.array([1.0, 2.0, 4.0, 8.0])
RATIOS = np.array([0.5, 0.25, 0.125, 0.0625])          # r_i / p_i


def _controller():
    return LinearModel(np.diag(-POLES), (RATIOS * POLES)[:, None], np.ones((1, 4)),
                       input_names=("y",), output_names=("u",), name="K")


def _error(order):
    return float(RATIOS[order:].sum())


class ModalTruncation:
    """Keeps the first ``order`` terms; refuses the orders in ``refuse``; records the plants
    it was given (a loop-aware reducer's ``reduce_in_loop``)."""

    name = "modal-truncation"

    def __init__(self, refuse=(), bound=True):
        self.refuse, self.bound, self.plants = set(refuse), bound, []

    def reduce(self, controller, order):
        if order in self.refuse:
            raise ReductionError(f"order {order} refused")
        kept = slice(0, order)
        reduced = LinearModel(controller.A[kept, kept], controller.B[kept],
                              controller.C[:, kept], input_names=controller.input_names,
                              output_names=controller.output_names)
        error = _error(order)
        return ReductionResult(self.name, reduced, controller.n_states, order,
                               np.zeros(order), 2 * error if self.bound else None, error,
                               notes=f"kept {order} terms")

    def reduce_in_loop(self, controller, order, plant_models):
        self.plants.append(plant_models)
        return self.reduce(controller, order)


def test_the_error_bound_criterion_takes_the_smallest_order_at_the_tolerance():
    reducer = ModalTruncation()
    tolerance = 2 * _error(2)                           # 0.375: order 2's bound exactly
    selection = select_order(reducer, _controller(), [3, 1, 2, 2], tolerance)
    assert selection.order == 2 and selection.result.order == 2
    assert [c.order for c in selection.candidates] == [1, 2]
    assert [c.passed for c in selection.candidates] == [False, True]
    assert selection.candidates[0].check == 2 * _error(1)
    assert selection.message == "order 2 is the smallest that meets error bound <= 0.375"
    assert selection.trace() == {
        "criterion": "error bound <= 0.375", "selected_order": 2,
        "message": "order 2 is the smallest that meets error bound <= 0.375",
        "candidates": [
            {"order": 1, "passed": False, "message": "", "hinf_error": _error(1),
             "error_bound": 2 * _error(1)},
            {"order": 2, "passed": True, "message": "", "hinf_error": _error(2),
             "error_bound": 2 * _error(2)}]}
    reduction, trace = selection
    assert reduction is selection.result and trace == selection.trace()
    # every order tried when asked
    every = select_order(reducer, _controller(), [1, 2, 3], tolerance, stop_at_first=False)
    assert [c.passed for c in every.candidates] == [False, True, True] and every.order == 2
    reduction, _ = every                                # the selected one, not the largest
    assert reduction.order == 2 and every.fallback.order == 3


def test_without_a_bound_the_measured_error_is_the_criterion():
    tolerance = _error(2)                               # 0.1875: order 2's error exactly
    assert select_order(ModalTruncation(bound=False), _controller(), [1, 2, 3],
                        tolerance).order == 2
    assert select_order(ModalTruncation(), _controller(), [1, 2, 3], tolerance).order == 3


def test_refused_orders_are_recorded_and_the_plants_passed_on():
    reducer = ModalTruncation(refuse={1})
    plants = [LinearModel([[-1.0]], [[0.0]], [[0.0]], input_names=("u",),
                          output_names=("y",))]
    selection = select_order(reducer, _controller(), [1, 2], 1.0, plant_models=plants)
    refused, accepted = selection.candidates
    assert refused.order == 1 and refused.passed is False and refused.result is None
    assert refused.message == "order 1 refused" and refused.check is None
    assert accepted.passed is True and selection.order == 2
    assert selection.trace()["candidates"][0] == {"order": 1, "passed": False,
                                                 "message": "order 1 refused"}
    assert reducer.plants == [tuple(plants)] * 2          # the refused order was asked too


def test_no_order_passing_returns_the_fallback_loudly():
    reducer = ModalTruncation(refuse={3})
    with pytest.warns(ReducedControllerWarning) as warned:
        selection = select_order(reducer, _controller(), [1, 2, 3], 1e-9)
    expected = ("NO ORDER in [1, 2, 3] met the criterion (error bound <= 1e-09) with reducer "
                "'modal-truncation'; the largest order tried is returned as the fallback and "
                "does not meet it")
    assert selection.message == expected and str(warned[0].message) == expected
    assert selection.result is None and selection.order is None
    assert selection.fallback.order == 2
    reduction, trace = selection
    assert reduction is selection.fallback and trace["selected_order"] is None
    # a reducer without a name is quoted by its repr
    class Unnamed:
        def reduce(self, controller, order):
            return ModalTruncation().reduce(controller, order)

        def __repr__(self):
            return "<unnamed>"

    with pytest.warns(ReducedControllerWarning, match="with reducer <unnamed>; the largest"):
        select_order(Unnamed(), _controller(), [1], 1e-9)
    # every order refused: no fallback, nothing said about a loss
    with pytest.warns(ReducedControllerWarning) as warned:
        refused = select_order(ModalTruncation(refuse={1, 2}), _controller(), [1, 2], 1.0)
    assert refused.fallback is None and "; at order" not in str(warned[0].message)


class _Verdict:
    def __init__(self, point, zeta, required):
        self.point, self.role, self.kind, self.frequency_hz = point, "target", "inter-area", 0.5
        self.closed_loop_damping, self.required = zeta, required
        self.passed = zeta >= required


class _Check:
    def __init__(self, *verdicts):
        self.verdicts = verdicts
        self.passed = all(v.passed for v in verdicts)


def test_a_specification_criterion_that_loses_a_mode_says_which():
    def keeps_the_mode(controller):
        zeta = 0.02 * controller.n_states                      # 2 % per kept state
        return SpecificationKept(_Check(_Verdict("v0", zeta, 0.05), _Verdict("v1", 0.2, 0.05)))

    with pytest.warns(ReducedControllerWarning) as warned:
        selection = select_order(ModalTruncation(), _controller(), [1, 2], keeps_the_mode)
    assert selection.message.endswith(
        "; at order 2 it loses v0: target 0.500 Hz at 4.00% (required 5.00%, 1.00 points "
        "short)")
    assert selection.message.startswith("NO ORDER in [1, 2] met the criterion "
                                        "(verification (keeps_the_mode)) with reducer ")
    assert str(warned[0].message) == selection.message
    row = selection.trace()["candidates"][1]
    assert row["min_damping_ratio"] == pytest.approx(0.04)
    assert row["lost"] == [{"point": "v0", "role": "target", "kind": "inter-area",
                            "frequency_hz": 0.5, "damping_ratio": 0.04,
                            "required_damping_ratio": 0.05,
                            "short_by_points": pytest.approx(1.0)}]
    passed = select_order(ModalTruncation(), _controller(), [1, 2, 3], keeps_the_mode)
    assert passed.order == 3 and passed.selected.check.meets_specification


def test_criteria_named_and_refused():
    class Judge:
        def __call__(self, controller):
            return True

    selection = select_order(ModalTruncation(), _controller(), [1], Judge())
    assert selection.criterion == "verification (Judge)"
    assert selection.message == "order 1 is the smallest that meets verification (Judge)"
    with pytest.raises(ReductionError, match=r"^an order-selection criterion must return a bool "
                                             r"or an object with 'meets_specification', got "
                                             r"str$"):
        select_order(ModalTruncation(), _controller(), [1], lambda controller: "yes")
    with pytest.raises(ReductionError, match=r"^an error-bound tolerance must be > 0, got 0\.0$"):
        select_order(ModalTruncation(), _controller(), [1], 0.0)
    with pytest.raises(ReductionError, match=r"^select_order needs at least one candidate "
                                             r"order$"):
        select_order(ModalTruncation(), _controller(), [], 1.0)
    assert OrderSelection("c").fallback is None


def _block(zeta, omega):
    sigma, wd = -zeta * omega, omega * np.sqrt(1 - zeta ** 2)
    return np.array([[sigma, wd], [-wd, sigma]])


def _detached(zeta, name):
    """A plant that neither reaches nor sees the controller: the closed loop's damping is the
    smaller of its block's (``zeta``) and the controller's real poles' (1)."""
    return LinearModel(_block(zeta, 2.0), np.zeros((2, 1)), np.zeros((1, 2)), name=name,
                       input_names=("u",), output_names=("y",))


def test_compare_reducers_judges_on_the_check_models():
    plants = [_detached(0.3, "p")]
    reducer = ModalTruncation(refuse={1})
    rows = compare_reducers({"modal": reducer}, _controller(), [1, 2], plants)
    assert [r["min_damping_ratio"] for r in rows[::2]] == pytest.approx([0.3, 0.3])
    full, refused, second = rows
    assert full == {"method": "full", "order": 4, "min_damping_ratio": pytest.approx(0.3),
                    "hinf_error": 0.0, "error_bound": 0.0, "unstable_order": 0, "message": ""}
    assert set(refused) == set(full) and refused["method"] == "modal"
    assert np.isnan(refused["min_damping_ratio"]) and np.isnan(refused["hinf_error"])
    assert {k: refused[k] for k in ("order", "error_bound", "unstable_order", "message")} == \
        {"order": 1, "error_bound": None, "unstable_order": 0, "message": "order 1 refused"}
    assert second == {"method": "modal", "order": 2, "min_damping_ratio": pytest.approx(0.3),
                      "hinf_error": _error(2), "error_bound": 2 * _error(2),
                      "unstable_order": 0, "message": "kept 2 terms"}
    assert reducer.plants == [tuple(plants)] * 2
    checked = compare_reducers({"modal": ModalTruncation()}, _controller(), [2], plants,
                               check_models=[_detached(0.1, "c")])
    assert [r["min_damping_ratio"] for r in checked] == pytest.approx([0.1, 0.1])


class Hull(VertexPolytope):
    name = "hull"


def test_the_verification_criterion_passes_its_settings_on():
    hull = Hull(models=[_detached(0.3, "v0"), _detached(0.3, "v1")])
    spec = Specification(0.2)
    default = verification_criterion(hull, spec, None)(_controller())
    assert len(default.points) == 2 + 20 and default.certificate is None
    assert default.meets_specification
    few = verification_criterion(hull, spec, "auto", interior_samples=3,
                                 extra_models=[_detached(0.1, "x")])(_controller())
    assert len(few.points) == 2 + 3 + 1 and few.certificate is not None
    assert not few.meets_specification


def test_the_lost_modes_are_described_five_at_most():
    kept = SpecificationKept(_Check(*[_Verdict(f"v{k}", 0.01, 0.05) for k in range(7)],
                                    _Verdict("fine", 0.2, 0.05)))
    assert not kept.meets_specification and kept.min_damping_ratio == pytest.approx(0.01)
    assert [row["point"] for row in kept.lost()] == [f"v{k}" for k in range(7)]
    one = "target 0.500 Hz at 1.00% (required 5.00%, 4.00 points short)"
    assert kept.describe_lost() == "; ".join(f"v{k}: {one}" for k in range(5)) + " and 2 more"
    assert kept.describe_lost(limit=7) == "; ".join(f"v{k}: {one}" for k in range(7))
    assert SpecificationKept(_Check()).min_damping_ratio is None
