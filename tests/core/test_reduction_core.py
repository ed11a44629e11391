"""The generic reduction helpers of tcscframe.reduction.core, against analytic cases."""

from __future__ import annotations

import sys
import types
import warnings

import numpy as np
import pytest

import tcscframe
from tcscframe.errors import ReductionError
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.norms import frequency_response, hinf_norm, transfer_function_at
from tcscframe.report.figures import bode_comparison_figure, frequency_response_comparison
from tcscframe.reduction.core import (ReducedControllerWarning, check_order,
                                      closed_loop_min_damping, select_order,
                                      stable_unstable_split, verify_reduction)
from tcscframe.registry import get_registry
from tcscframe.types import (LinearModel, PointCheck, Specification, VerificationResult,
                             damping_ratio)
from tcscframe.testing.systems import random_stable, small_gain_plants, with_unstable_part


# ---------------------------------------------------------------------------- hinf_norm ----
def test_hinf_first_order():
    norm, frequency = hinf_norm(([[-2.0]], [[1.0]], [[3.0]], [[0.0]]), return_frequency=True)
    assert norm == pytest.approx(1.5, rel=1e-10)
    assert frequency == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("zeta", [0.01, 0.05, 0.3])
def test_hinf_resonance(zeta):
    wn = 3.0
    model = ([[0, 1], [-wn ** 2, -2 * zeta * wn]], [[0], [wn ** 2]], [[1, 0]], [[0]])
    norm, frequency = hinf_norm(model, return_frequency=True)
    # |G| peaks at w = wn sqrt(1 - 2 zeta^2) with value 1 / (2 zeta sqrt(1 - zeta^2))
    assert norm == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta ** 2)), rel=1e-8)
    assert frequency == pytest.approx(wn * np.sqrt(1 - 2 * zeta ** 2), rel=1e-4)


def test_hinf_all_pass_with_feedthrough():
    # (s - 1)/(s + 1) = 1 - 2/(s + 1): magnitude 1 at every frequency
    assert hinf_norm(([[-1.0]], [[1.0]], [[-2.0]], [[1.0]])) == pytest.approx(1.0, rel=1e-9)


def test_hinf_mimo_diagonal_and_static():
    model = (np.diag([-1.0, -10.0]), np.eye(2), np.diag([2.0, 50.0]), np.zeros((2, 2)))
    assert hinf_norm(model) == pytest.approx(5.0, rel=1e-9)  # max(2/1, 50/10)
    static = LinearModel(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[3.0, 4.0]])
    assert hinf_norm(static) == pytest.approx(5.0)


def test_hinf_unstable_and_imaginary_axis():
    assert hinf_norm(([[2.0]], [[1.0]], [[1.0]], [[0.0]])) == pytest.approx(0.5)  # L-inf
    oscillator = ([[0.0, 1.0], [-4.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    norm, frequency = hinf_norm(oscillator, return_frequency=True)
    assert norm == np.inf and frequency == pytest.approx(2.0)


@pytest.mark.parametrize("seed", range(6))
def test_hinf_bounds_a_dense_sweep(seed):
    model = random_stable(3 + 2 * seed, 1 + seed % 2, 1 + seed // 3, 100 + seed)
    near_poles = [abs(p.imag) * (1 + np.linspace(-0.03, 0.03, 3001)) for p in model.poles()]
    frequencies = np.concatenate([np.logspace(-4, 4, 40000), *near_poles]) / (2 * np.pi)
    sweep = np.max(np.linalg.norm(frequency_response(model, frequencies), 2, axis=(1, 2)))
    norm, peak = hinf_norm(model, return_frequency=True)
    assert sweep * (1 - 1e-9) <= norm <= sweep * (1 + 1e-6)
    # the value is attained at the reported frequency
    attained = np.linalg.norm(frequency_response(model, [peak / (2 * np.pi)])[0], 2)
    assert attained == pytest.approx(norm, rel=1e-12)


# ---------------------------------------------------------------------------- split -------
@pytest.mark.parametrize("poles", [[], [0.5], [0.0], [0.2 + 1.0j, 0.0 + 3.0j]])
def test_split_reconstructs_and_partitions(poles):
    stable = random_stable(6, 2, 1, 7)
    model = with_unstable_part(stable, [complex(p) for p in poles], 1) if poles else stable
    split = stable_unstable_split(model)
    assert np.all(damping_ratio(split.stable.poles()) > 1e-6)
    assert split.kept_order == sum(2 if complex(p).imag else 1 for p in poles)
    assert np.all(split.kept.D == 0)
    s = np.array([0.3j, 1.7 + 2.0j, -0.4 + 5.0j])  # away from every pole
    total = transfer_function_at(split.stable, s) + transfer_function_at(split.kept, s)
    assert np.allclose(total, transfer_function_at(model, s), rtol=1e-9)


def test_split_tolerance_moves_lightly_damped_poles_to_the_kept_part():
    # poles -1e-4 +- 1j: damping ratio 1e-4
    lightly = ([[-1e-4, 1.0], [-1.0, -1e-4]], [[1.0], [0.0]], [[1.0, 1.0]], [[0.0]])
    model = LinearModel(*lightly)
    assert stable_unstable_split(model, axis_tolerance=1e-6).kept_order == 0
    assert stable_unstable_split(model, axis_tolerance=1e-3).kept_order == 2


@pytest.mark.parametrize("order", [0, 5, -2, 1.0, None])
def test_check_order(order):
    with pytest.raises(ReductionError, match="order"):
        check_order(random_stable(4, 1, 1, 0), order)


# ------------------------------------------------------------------ frequency comparison ----
def test_frequency_response_comparison_values():
    full = LinearModel([[-1.0]], [[1.0]], [[1.0]])  # 1/(s+1)
    reduced = LinearModel([[-1.0]], [[1.0]], [[2.0]])
    f = np.array([0.0, 1 / (2 * np.pi), 100.0])
    data = frequency_response_comparison(full, reduced, f)
    assert data["magnitude_db_full"].shape == (3, 1, 1)
    assert data["magnitude_db_full"][0, 0, 0] == pytest.approx(0.0, abs=1e-12)
    assert data["magnitude_db_full"][1, 0, 0] == pytest.approx(-10 * np.log10(2))
    assert data["phase_deg_full"][1, 0, 0] == pytest.approx(-45.0)
    assert data["magnitude_db_reduced"][0, 0, 0] == pytest.approx(20 * np.log10(2))
    assert np.allclose(data["relative_error"], 1.0)
    with pytest.raises(ReductionError):
        frequency_response_comparison(full, reduced, [])


def test_bode_figure_is_written(tmp_path):
    full = random_stable(8, 1, 1, 3)
    reduced = {f"balanced truncation, order {k}":
               get_registry().create("reducer", "balanced-truncation").reduce(full, k).controller
               for k in (2, 4)}
    path = tmp_path / "bode.png"
    data = bode_comparison_figure(full, reduced, path, title="full vs reduced")
    assert path.stat().st_size > 10_000
    assert set(data) == set(reduced)
    assert data["balanced truncation, order 4"]["phase_deg_reduced"].shape[0] == 600


# ------------------------------------------------------------------------ order selection ----
def test_select_order_by_error_bound():
    controller = random_stable(10, 1, 1, 9)
    reducer = get_registry().create("reducer", "balanced-truncation")
    sigma = reducer.reduce(controller, 9).hankel_singular_values
    tolerance = 2 * sigma[5:].sum() * 1.0001  # order 5 is the first that meets it
    selection = select_order(reducer, controller, range(1, 10), tolerance)
    assert selection.order == 5
    assert [c.passed for c in selection.candidates] == [False] * 4 + [True]
    assert selection.result.error_bound <= tolerance
    reduction, trace = selection  # the pipeline's unpacking
    assert reduction is selection.result and trace["selected_order"] == 5


def test_select_order_by_callable_and_no_order_passing():
    controller = random_stable(8, 1, 1, 10)
    reducer = get_registry().create("reducer", "residualisation")
    plants = small_gain_plants(controller, 2)
    target = closed_loop_min_damping(controller, plants) - 1e-3

    def keeps_damping(candidate):
        return closed_loop_min_damping(candidate, plants) >= target

    selection = select_order(reducer, controller, [2, 3, 4, 5, 6, 7], keeps_damping)
    assert selection.order is not None
    for candidate in selection.candidates:
        assert candidate.passed == keeps_damping(candidate.result.controller)
    with pytest.warns(ReducedControllerWarning, match="NO ORDER"):
        failed = select_order(reducer, controller, [1, 2], lambda candidate: False)
    assert failed.result is None and failed.fallback.order == 2
    with pytest.raises(ReductionError, match="bool"):
        select_order(reducer, controller, [2], lambda candidate: "yes")


def test_select_order_records_refused_orders():
    controller = with_unstable_part(random_stable(6, 1, 1, 2), [0.3 + 1.0j], 2)
    reducer = get_registry().create("reducer", "balanced-truncation")
    selection = select_order(reducer, controller, [1, 2, 3], 1e6)
    assert selection.candidates[0].result is None and "kept unchanged" in \
        selection.candidates[0].message
    assert selection.order == 2


def test_closed_loop_min_damping_matches_eigenvalues():
    controller = random_stable(4, 1, 1, 5)
    plants = small_gain_plants(controller, 2)
    expected = min(damping_ratio(np.linalg.eigvals(closed_loop(p, controller).A)).min()
                   for p in plants)
    assert closed_loop_min_damping(controller, plants) == pytest.approx(expected)


# ------------------------------------------------------------- a posteriori verification ----
def _fake_verification(monkeypatch, min_damping):
    """Stand in for the core verification (its own tests are elsewhere): these tests check the
    wiring and the loud failure path only."""

    def verify(controller, uncertainty, specification, backend, interior_samples=0, **options):
        zeta = min_damping
        point = PointCheck("vertex-1", "vertex", [-zeta + 1j * np.sqrt(1 - zeta ** 2)], zeta,
                           zeta >= specification.min_damping_ratio)
        return VerificationResult(None, (point,), specification)

    module = sys.modules.get("tcscframe.analysis.verification")
    if module is None:
        module = types.ModuleType("tcscframe.analysis.verification")
        monkeypatch.setitem(sys.modules, "tcscframe.analysis.verification", module)
        monkeypatch.setattr(tcscframe, "verification", module, raising=False)
    monkeypatch.setattr(module, "verify", verify, raising=False)


def test_verify_reduction_is_loud_when_the_specification_breaks(monkeypatch):
    reduction = get_registry().create("reducer", "balanced-truncation").reduce(
        random_stable(6, 1, 1, 1), 2)
    _fake_verification(monkeypatch, 0.02)
    with pytest.warns(ReducedControllerWarning, match="BREAKS THE SPECIFICATION"):
        check = verify_reduction(reduction, None, Specification(0.05), None)
    assert not check.meets_specification
    assert check.message.startswith("REDUCTION BREAKS THE SPECIFICATION")
    _fake_verification(monkeypatch, 0.08)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check = verify_reduction(reduction, None, Specification(0.05), None)
    assert check.meets_specification and "meets" in check.message
