"""Remedies for the conservative two-stage LMI design: each turns an infeasible design into a
certified one on a seeded synthetic polytope, checked by closed-loop eigenvalues on the
vertices and on sampled interior points (never by the design's own LMI alone)."""

import numpy as np
import pytest

from tcscframe.errors import ConfigurationError, ModelError
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import convex_combination
from tcscframe.registry import get_registry
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.types import LinearModel, Specification, damping_ratio

SPEC = Specification(0.05)


@pytest.fixture(scope="module")
def backend():
    return get_registry().create_backend("auto")  # tcscframe's own IPM: no GPL extra


@pytest.fixture(scope="module")
def failing():
    """4 states, 5 vertices about 10 % apart, two of them unstable: stage 1 succeeds and
    stage 2 is infeasible by a wide margin (its best margin is about +4.9 in scaled
    coordinates; asserted in test_paper_two_stage_design_fails)."""
    return synthetic_polytope(4, 5, 0.1, seed=13, unstable=True)


def _design(name, parameters, models, backend, spec=SPEC):
    return get_registry().create("synthesiser", name, parameters).synthesise(models, spec,
                                                                            backend)


def _sampled_min_damping(models, controller, count=500):
    rng = np.random.default_rng(0)
    points = list(models) + [convex_combination(models, w, f"s{k}") for k, w in
                             enumerate(rng.dirichlet(np.ones(len(models)), size=count))]
    return min(float(damping_ratio(closed_loop(m, controller).poles()).min()) for m in points)


def _assert_meets(result, models, spec=SPEC):
    assert result.feasible, result.message
    assert result.controller is not None and result.certificate.feasible
    assert result.controller.input_names == models[0].output_names
    assert result.controller.output_names == models[0].input_names
    assert _sampled_min_damping(models, result.controller) >= spec.min_damping_ratio


def _assert_paper_design_fails(models, backend):
    result = _design("robust-dstab", {}, models, backend)
    assert result.status == "infeasible" and result.controller is None
    assert [s.name for s in result.stages][:2] == ["stage-1 (state-feedback)", "stage-2"]
    assert result.stages[0].certificate.feasible and not result.stages[1].certificate.feasible
    return result


def test_paper_two_stage_design_fails(failing, backend):
    _assert_paper_design_fails(failing, backend)


# Not here: {"stage1_min_damping_ratio": 0.1}. Its stage 2 on this polytope was feasible on
# main (e1a73b8..d0ac620) by a margin of -5.5e-7 only with ipm's exact rounding path of then:
# the same code with 3 or 4 refinement steps, and ipm with the factored products of #13, end
# infeasible with a checked Farkas certificate (no point with ||x|| < 2.5e6), and zeta_1 = 0.07,
# 0.08, 0.09, 0.12, 0.15, 0.2 are infeasible on both. A knife edge, not a remedy.
@pytest.mark.parametrize("name, parameters", [
    ("robust-dstab", {"stage1_objective": "min-gain"}),
    ("robust-dstab", {"stage1_max_pole_magnitude": 200.0}),
    ("dstab-lmi-dual", {}),
])
def test_two_stage_remedies_make_the_design_feasible(failing, backend, name, parameters):
    _assert_meets(_design(name, parameters, failing, backend), failing)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["dstab-lmi-alternating", "dstab-lmi-vertex"])
def test_alternating_refinement_rescues_failed_stage_2(failing, backend, name):
    result = _design(name, {}, failing, backend)
    _assert_meets(result, failing)
    assert result.diagnostics["two_stage_feasible"] is False


@pytest.mark.slow
def test_maximised_damping_is_monotone_and_true(failing, backend):
    result = _design("dstab-lmi-alternating", {"stage1_objective": "min-gain",
                                               "maximise_damping": True, "max_rounds": 4},
                     failing, backend)
    assert result.feasible, result.message
    history = result.diagnostics["alternation"]["target_history"]
    accepted = [h["target"] for h in history if h["certified"]]
    assert accepted == sorted(accepted)
    guaranteed = result.diagnostics["alternation"]["guaranteed_min_damping_ratio"]
    assert guaranteed >= SPEC.min_damping_ratio
    assert result.certificate.specification.min_damping_ratio == pytest.approx(guaranteed)
    assert _sampled_min_damping(failing, result.controller) >= guaranteed


def test_dual_plant_closed_loop_is_the_transpose():
    """The identity behind the dual ordering (analytic, any matrices)."""
    from tcscframe_dstab.dual import dual_models, transpose_controller

    rng = np.random.default_rng(2)
    plant = LinearModel(rng.standard_normal((3, 3)), rng.standard_normal((3, 2)),
                        rng.standard_normal((1, 3)), name="p")
    controller = LinearModel(rng.standard_normal((3, 3)), rng.standard_normal((3, 1)),
                             rng.standard_normal((2, 3)), input_names=plant.output_names,
                             output_names=plant.input_names)
    primal = closed_loop(plant, controller).A
    dual = closed_loop(dual_models([plant])[0], transpose_controller(controller, "k")).A
    np.testing.assert_allclose(dual, primal.T, atol=1e-12)


def test_bad_input_is_a_clear_error(backend):
    models = synthetic_polytope(3, 2, 0.02, seed=0)
    with_feedthrough = [m.replace(D=np.ones((1, 1))) for m in models]
    with pytest.raises(ModelError, match="D != 0"):
        _design("robust-dstab", {}, with_feedthrough, backend)
    with pytest.raises(ConfigurationError):
        get_registry().create("synthesiser", "robust-dstab", {"ordering": "sideways"})
    with pytest.raises(ConfigurationError):
        get_registry().create("synthesiser", "robust-dstab", {"stage1_min_damping_ratio": 1.5})
