"""Method-specific checks of the reducer plugins, against independent references:
SLICOT (through slycot and python-control's ``balred``) and quadrature of the Gramian
integrals; the ``unstable_part: error`` option of this package's reducers. (The properties
every reducer must have, residualisation's DC gain included, are the conformance checks,
:mod:`tcscframe.testing.reducer_checks`.)"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad_vec

from tcscframe.errors import ConfigurationError, ReductionError
from tcscframe.lti.norms import difference_norm, frequency_response, hinf_norm
from tcscframe.reduction.core import reduce_controller
from tcscframe.registry import get_registry
from tcscframe.types import LinearModel
from tcscframe.testing.systems import (dc_gain, random_stable, small_gain_plants,
                                       with_unstable_part)

from tcscframe_reduction import balancing
from tcscframe_reduction.reducers import closed_loop_weights, input_weighted_gramian, \
    output_weighted_gramian


def create(name, **parameters):
    return get_registry().create("reducer", name, parameters)


SYSTEMS = [(6, 1, 1, 30), (9, 2, 2, 31), (12, 1, 2, 32)]


@pytest.mark.parametrize("n,m,p,seed", SYSTEMS)
def test_variants_have_the_same_transfer_function(n, m, p, seed):
    controller = random_stable(n, m, p, seed)
    free = create("balanced-truncation", variant="balancing-free").reduce(controller, n // 2)
    root = create("balanced-truncation", variant="square-root").reduce(controller, n // 2)
    assert difference_norm(free.controller, root.controller) <= 1e-8 * hinf_norm(controller)


@pytest.mark.parametrize("n,m,p,seed", SYSTEMS)
@pytest.mark.parametrize("method", ["truncate", "matchdc"])
def test_agrees_with_python_control_balred(n, m, p, seed, method):
    control = pytest.importorskip("control")
    pytest.importorskip("slycot")
    controller = random_stable(n, m, p, seed)
    ours = create("balanced-truncation" if method == "truncate" else "residualisation")
    scale = hinf_norm(controller)
    hsv = control.hsvd(controller.to_statespace())
    for order in (2, n // 2, n - 1):
        result = ours.reduce(controller, order)
        reference = control.balred(controller.to_statespace(), order, method=method)
        assert difference_norm(result.controller, (reference.A, reference.B, reference.C,
                                                   reference.D)) <= 1e-6 * scale
        assert np.allclose(result.hankel_singular_values, hsv, rtol=1e-5, atol=1e-9 * hsv[0])


@pytest.mark.parametrize("poles", [[0.4], [0.3 + 2.0j, 1.5]], ids=["real", "complex+real"])
def test_unstable_split_agrees_with_balred(poles):
    control = pytest.importorskip("control")
    pytest.importorskip("slycot")
    controller = with_unstable_part(random_stable(8, 1, 1, 40), [complex(p) for p in poles],
                                    7)
    kept = sum(2 if complex(p).imag else 1 for p in poles)
    order = kept + 3
    result = create("balanced-truncation").reduce(controller, order)
    # balred splits with SLICOT's own AB09MD (alpha = 0): an independent decomposition
    reference = control.balred(controller.to_statespace(), order)
    # the difference has the (identical) unstable parts of both: compare on the axis
    frequencies = np.logspace(-3, 2, 400)
    ours = frequency_response(result.controller, frequencies)
    theirs = frequency_response((reference.A, reference.B, reference.C, reference.D),
                                frequencies)
    assert np.max(np.abs(ours - theirs)) <= 1e-6 * np.max(np.abs(ours))


@pytest.mark.parametrize("n,m,p,seed", SYSTEMS)
def test_slicot_plugin_agrees_with_scipy_plugin(n, m, p, seed):
    entry = get_registry().entry("reducer", "slicot-balanced-truncation")
    if not entry.available:
        pytest.skip("slycot is not installed")
    controller = with_unstable_part(random_stable(n, m, p, seed), [0.7], seed)
    scale = hinf_norm(random_stable(n, m, p, seed))
    for order in (2, n // 2, n):
        ours = create("balanced-truncation").reduce(controller, order)
        theirs = create("slicot-balanced-truncation").reduce(controller, order)
        sigma = ours.hankel_singular_values
        assert np.allclose(sigma, theirs.hankel_singular_values, rtol=1e-5,
                           atol=1e-9 * sigma[0])
        assert ours.error_bound == pytest.approx(theirs.error_bound, rel=1e-5, abs=1e-9)
        assert ours.hinf_error == pytest.approx(theirs.hinf_error, rel=1e-5, abs=1e-9 * scale)
        frequencies = np.logspace(-3, 2, 300)
        assert np.allclose(frequency_response(ours.controller, frequencies),
                           frequency_response(theirs.controller, frequencies),
                           rtol=1e-6, atol=1e-8 * scale)


def test_truncation_does_not_keep_the_dc_gain():
    # the contrast that makes the conformance check of residualisation (dc_gain, for reducers
    # declaring preserves_dc_gain) meaningful
    controller = random_stable(8, 1, 1, 50)
    result = create("balanced-truncation").reduce(controller, 2)
    assert not np.allclose(dc_gain(result.controller), dc_gain(controller), rtol=1e-3)


def test_order_above_the_minimal_order_is_a_clear_error():
    stable = random_stable(4, 1, 1, 60)
    # two uncontrollable states: minimal order 4 of a 6-state realisation
    A = np.block([[stable.A, np.zeros((4, 2))], [np.zeros((2, 4)), -np.diag([1.0, 3.0])]])
    B = np.vstack([stable.B, np.zeros((2, 1))])
    C = np.hstack([stable.C, np.ones((1, 2))])
    controller = LinearModel(A, B, C, stable.D)
    for name in ("balanced-truncation", "residualisation"):
        assert create(name).reduce(controller, 4).hinf_error <= 1e-8 * hinf_norm(stable)
        assert create(name).reduce(controller, 6).hinf_error <= 1e-12 * hinf_norm(stable)
        with pytest.raises(ReductionError, match="numerical order 4"):
            create(name).reduce(controller, 5)


def _quadrature_gramian(integrand, low, high):
    return 2 * quad_vec(integrand, low, high, epsabs=1e-12, epsrel=1e-10)[0] / (2 * np.pi)


def test_frequency_limited_gramians_match_quadrature():
    model = random_stable(6, 1, 2, 70)
    A, B, C = model.A, model.B, model.C
    low, high = 0.5, 3.0
    P, Q = balancing.frequency_limited_gramians(A, B, C, (low, high))
    eye = np.eye(6)

    def controllability(w):
        H = np.linalg.solve(1j * w * eye - A, B)
        return (H @ H.conj().T).real

    def observability(w):
        H = np.linalg.solve((1j * w * eye - A).T, C.T).T
        return (H.conj().T @ H).real

    assert np.allclose(P, _quadrature_gramian(controllability, low, high),
                       atol=1e-9 * np.abs(P).max())
    assert np.allclose(Q, _quadrature_gramian(observability, low, high),
                       atol=1e-9 * np.abs(Q).max())


def test_closed_loop_weighted_gramians_match_quadrature():
    controller = random_stable(5, 1, 1, 80)
    plant = small_gain_plants(controller, count=1)[0]
    weights = closed_loop_weights(plant, controller)
    A, B, C, D = controller.A, controller.B, controller.C, controller.D
    P = input_weighted_gramian(A, B, weights["input"])
    Q = output_weighted_gramian(A, C, D, weights["output"])
    eye = np.eye(5)

    def weight_response(weight, w):
        return frequency_response(weight, [w / (2 * np.pi)])[0]

    def controllability(w):
        H = np.linalg.solve(1j * w * eye - A, B) @ weight_response(weights["input"], w)
        return (H @ H.conj().T).real

    def observability(w):
        H = weight_response(weights["output"], w) @ C @ np.linalg.inv(1j * w * eye - A)
        return (H.conj().T @ H).real

    # the weights are the closed loop: compare with (I - K G)^-1 evaluated directly
    w = 1.3
    G = frequency_response(plant, [w / (2 * np.pi)])[0]
    K = frequency_response(controller, [w / (2 * np.pi)])[0]
    sensitivity = np.linalg.inv(np.eye(1) - K @ G)
    assert np.allclose(weight_response(weights["output"], w), sensitivity)
    assert np.allclose(weight_response(weights["input"], w), G @ sensitivity)
    assert np.allclose(P, _quadrature_gramian(controllability, 0, np.inf),
                       rtol=1e-6, atol=1e-8 * np.abs(P).max())
    assert np.allclose(Q, _quadrature_gramian(observability, 0, np.inf),
                       rtol=1e-6, atol=1e-8 * np.abs(Q).max())


def test_closed_loop_weighted_needs_the_plants():
    reducer = create("closed-loop-weighted")
    with pytest.raises(ReductionError, match="reduce_in_loop"):
        reducer.reduce(random_stable(6, 1, 1, 1), 3)
    with pytest.raises(ReductionError, match="at least one plant"):
        reducer.reduce_in_loop(random_stable(6, 1, 1, 1), 3, [])


def test_frequency_limited_band_is_validated():
    with pytest.raises(ConfigurationError, match="band_hz"):
        create("frequency-limited", band_hz=(2.0, 0.1))


def _reduced_is_stable(result) -> bool:
    return bool(np.all(result.controller.poles().real < 0))


def test_stability_preserving_gramians_give_stable_reductions():
    """Theorem (Gugercin & Antoulas 2004; Wang, Sreeram & Liu 1999): with a semidefinite
    forcing term every truncation is stable. The plain Gawronski-Juang Gramians, on the same
    systems, are not always (the contrast shows the check has teeth)."""
    plain_unstable = 0
    for n, m, p, seed in [(8, 2, 1, 1), (10, 1, 2, 2), (12, 2, 2, 3), (9, 1, 1, 4)]:
        controller = random_stable(n, m, p, seed)
        plants = small_gain_plants(controller, 2, seed)
        for order in range(1, n):
            assert _reduced_is_stable(create("frequency-limited").reduce(controller, order))
            assert _reduced_is_stable(create("closed-loop-weighted").reduce_in_loop(
                controller, order, plants))
            try:
                plain = create("frequency-limited", stability_preserving=False).reduce(
                    controller, order)
            except ReductionError:  # band Gramians of numerically lower rank than `order`
                continue
            plain_unstable += not _reduced_is_stable(plain)
    assert plain_unstable > 0


def test_stability_preserving_gramian_dominates_the_forcing():
    model = random_stable(6, 1, 1, 90)
    P, _ = balancing.frequency_limited_gramians(model.A, model.B, model.C, (0.5, 3.0))
    modified = balancing.stability_preserving_gramian(model.A, P)
    # |X| >= X, so the modified Gramian dominates the band Gramian: P~ - P >= 0
    assert np.linalg.eigvalsh(modified - P).min() >= -1e-10 * np.abs(P).max()


@pytest.mark.parametrize("name", [name for name in get_registry().names("reducer")
                                  if get_registry().entry("reducer", name).available
                                  and "unstable_part" in
                                  get_registry().get("reducer", name).Parameters.model_fields])
def test_unstable_part_refused_when_asked(name):
    reducer = create(name, unstable_part="error")
    controller = with_unstable_part(random_stable(6, 1, 1, 3), [0.0], 2)  # an integrator
    plants = small_gain_plants(controller) if reducer.needs_plants else None
    with pytest.raises(ReductionError, match="imaginary axis"):
        reduce_controller(reducer, controller, 3, plants)
