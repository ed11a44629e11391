"""Reduction judged in the loop: the damping a reduced controller keeps on an uncertainty set.

Two 20-state controllers: an observer-based LQG controller built with SciPy's Riccati solvers
(independent of the LMI synthesiser, so these tests never wait for it), and, when the
``dstab-lmi`` synthesiser is registered, an LMI design whose reduction to order 4 is verified
with the core verification.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from tcscframe.lti.norms import hinf_norm
from tcscframe.lti.polytope import convex_combination
from tcscframe.reduction.core import (ReducedControllerWarning, closed_loop_min_damping,
                                      compare_reducers, reduce_controller, select_order,
                                      verification_criterion, verify_reduction)
from tcscframe.registry import get_registry
from tcscframe.testing.synthetic import lqg_controller, synthetic_polytope
from tcscframe.types import Specification

from tcscframe_reduction.reducers import closed_loop_weights

from support.independent import loop_min_damping

ORDERS = range(2, 9)


@pytest.fixture(scope="module")
def lqg_case():
    vertices = synthetic_polytope(n_states=20, n_vertices=5, spread=0.02, seed=0)
    rng = np.random.default_rng(1)
    samples = tuple(convex_combination(vertices, w, f"interior-{k}")
                    for k, w in enumerate(rng.dirichlet(np.ones(len(vertices)), 10)))
    return vertices, samples, lqg_controller(vertices[0])


def available_reducers():
    registry = get_registry()
    return {name: registry.create("reducer", name) for name in registry.names("reducer")
            if registry.entry("reducer", name).available}


def test_comparison_table_covers_every_reducer_and_order(lqg_case):
    vertices, samples, controller = lqg_case
    reducers = available_reducers()
    rows = compare_reducers(reducers, controller, ORDERS, vertices, vertices + samples)
    assert rows[0]["method"] == "full" and rows[0]["order"] == 20
    assert rows[0]["min_damping_ratio"] == pytest.approx(
        closed_loop_min_damping(controller, vertices + samples))
    assert rows[0]["min_damping_ratio"] > 0.05  # the full controller is a good one
    table = {(r["method"], r["order"]): r for r in rows[1:]}
    assert set(table) == {(name, order) for name in reducers for order in ORDERS}
    for name in ("balanced-truncation", "residualisation", "closed-loop-weighted"):
        # at order 8 the Hankel tail is tiny: the loop keeps the full controller's damping
        assert table[name, 8]["min_damping_ratio"] == pytest.approx(
            rows[0]["min_damping_ratio"], abs=5e-3)


def test_small_gain_guarantee_holds(lqg_case):
    """If ``||K - Kr|| * ||G (I - K G)^-1|| < 1`` with ``K - Kr`` stable, ``Kr`` stabilises
    ``G`` (small-gain theorem, Zhou, Doyle & Glover 1996, thm 9.1): a property the measured
    H-infinity errors must satisfy at every vertex."""
    vertices, _, controller = lqg_case
    loop_gains = []
    for plant in vertices:
        A, B, C, D = closed_loop_weights(plant, controller)["input"]
        loop_gains.append(hinf_norm((A, B, C, D)))
    checked = 0
    for name, reducer in available_reducers().items():
        for order in ORDERS:
            result = reduce_controller(reducer, controller, order, vertices)
            if np.any(result.controller.poles().real >= 0):
                continue  # K - Kr is not stable: the theorem does not apply
            for plant, gain in zip(vertices, loop_gains):
                if result.hinf_error * gain < 1:
                    checked += 1
                    assert closed_loop_min_damping(result.controller, [plant]) > 0
    assert checked > 0


def test_order_selected_by_closed_loop_damping(lqg_case):
    vertices, samples, controller = lqg_case
    target = 0.05
    models = vertices + samples

    def keeps_five_percent(candidate):
        return closed_loop_min_damping(candidate, models) >= target

    reducer = get_registry().create("reducer", "balanced-truncation")
    selection = select_order(reducer, controller, range(1, 11), keeps_five_percent)
    assert selection.order is not None
    assert closed_loop_min_damping(selection.result.controller, models) >= target
    for candidate in selection.candidates[:-1]:
        assert not candidate.passed
        if candidate.result is not None:
            assert closed_loop_min_damping(candidate.result.controller, models) < target


def _polytope(vertices):
    registry = get_registry()
    if "polytope" not in registry.names("uncertainty set"):
        pytest.skip("the polytope uncertainty set is not registered yet")
    return registry.create("uncertainty set", "polytope", {}, models=vertices)


def test_order_selected_by_the_core_verification(lqg_case):
    """select_order with the core verification (eigenvalue part, LMI off to stay fast): the
    selected candidate's VerificationResult meets the specification, the smaller ones not."""
    vertices, _, controller = lqg_case
    uncertainty = _polytope(vertices)
    specification = Specification(min_damping_ratio=0.11)
    criterion = verification_criterion(uncertainty, specification, None,
                                       interior_samples=10)
    reducer = get_registry().create("reducer", "residualisation")
    selection = select_order(reducer, controller, range(2, 9), criterion)
    assert selection.order is not None
    assert selection.selected.check.meets_specification
    assert selection.selected.check.min_damping_ratio >= 0.11
    assert len(selection.candidates) > 1
    assert all(not c.check.meets_specification for c in selection.candidates[:-1])
    trace = selection.trace()
    assert trace["candidates"][-1]["min_damping_ratio"] == pytest.approx(
        selection.selected.check.min_damping_ratio)


def test_verify_reduction_with_the_core_verification(lqg_case):
    vertices, _, controller = lqg_case
    uncertainty = _polytope(vertices)
    specification = Specification(min_damping_ratio=0.09)
    reducer = get_registry().create("reducer", "balanced-truncation")
    good = verify_reduction(reducer.reduce(controller, 8), uncertainty, specification, None,
                            interior_samples=5)
    assert good.meets_specification, good.message
    bad_reduction = reducer.reduce(controller, 3)
    assert closed_loop_min_damping(bad_reduction.controller, vertices) < 0.09
    with pytest.warns(ReducedControllerWarning, match="BREAKS"):
        bad = verify_reduction(bad_reduction, uncertainty, specification, None,
                               interior_samples=5)
    assert not bad.meets_specification


# ------------------------------------------------------------- LMI design, order 20 -> 4 ----
@pytest.fixture(scope="module")
def lmi_design():
    registry = get_registry()
    if "dstab-lmi" not in registry.names("synthesiser"):
        pytest.skip("the dstab-lmi synthesiser is not registered yet")
    if "polytope" not in registry.names("uncertainty set"):
        pytest.skip("the polytope uncertainty set is not registered yet")
    vertices = synthetic_polytope(n_states=20, n_vertices=5, spread=0.02, seed=0)
    uncertainty = registry.create("uncertainty set", "polytope", {}, models=vertices)
    backend = registry.create_backend()
    specification = Specification(min_damping_ratio=0.05)
    design = registry.create("synthesiser", "dstab-lmi").synthesise(uncertainty,
                                                                    specification, backend)
    if not design.feasible:
        pytest.fail(f"the LMI design on the 20-state stand-in failed: {design.message}")
    return uncertainty, specification, backend, design.controller


@pytest.mark.slow
def test_lmi_controller_reduced_to_order_4_is_verified(lmi_design):
    from tcscframe.analysis.verification import verify

    uncertainty, specification, backend, controller = lmi_design
    assert controller.n_states >= 20
    # the full controller's damping, for the message (its LMI is the synthesiser's business)
    full = verify(controller, uncertainty, specification, None, interior_samples=10)
    reduction = get_registry().create("reducer", "balanced-truncation").reduce(controller, 4)
    assert reduction.order == 4 and reduction.original_order == controller.n_states
    with warnings.catch_warnings(record=True) as record:  # a broken spec must be loud
        warnings.simplefilter("always")
        check = verify_reduction(reduction, uncertainty, specification, backend,
                                 interior_samples=10, full_verification=full)
    points = check.verification.points
    assert len(points) == len(uncertainty.vertices()) + 10
    # the reported damping is the closed-loop eigenvalues', recomputed here from closed loops
    # built by the textbook formula (numpy): 8.65 % at the vertices, far above 5 %, with a
    # certificate, so the verdict is "meets" and nothing warns
    vertex_damping = loop_min_damping(uncertainty.vertices(), reduction.controller)
    assert min(p.min_damping_ratio for p in points if p.kind == "vertex") == pytest.approx(
        vertex_damping, rel=1e-9)
    assert vertex_damping > 0.08
    assert check.meets_specification and check.verification.certificate.feasible
    assert check.message.startswith("reduced controller meets")
    assert f"min damping {100 * check.verification.min_damping_ratio:.2f}%" in check.message
    assert not any("BREAKS" in str(w.message) for w in record)
    # the order chosen by verification (eigenvalues on vertices and samples) is the smallest
    # tried, 2: its reduction keeps 5 % on the vertices by numpy's eigenvalues
    selection = select_order(get_registry().create("reducer", "balanced-truncation"),
                             controller, range(2, 11),
                             verification_criterion(uncertainty, specification, None,
                                                    interior_samples=10))
    assert selection.order == 2
    assert loop_min_damping(uncertainty.vertices(), selection.result.controller) >= 0.05
