"""Lead-lag export, discrete-time version and deployability checks of a controller.

The reference controllers are built from known block parameters by multiplying polynomials
(scipy.signal.tf2ss) and hidden behind a random similarity transformation, so that the
factorisation has to find the blocks from the state space alone."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from tcscframe.analysis.deployability import check_deployability
from tcscframe.lti.discrete import comparison_frequencies, discretise, tustin_prewarped
from tcscframe.lti.leadlag import (BAND_HZ, NotLeadLag, band_frequencies, fit_pst_structure,
                                   leadlag_chain, relative_error, siso_response)
from tcscframe.lti.pss_formats import (ieeest_parameters, ieeest_response, pss_con_row,
                                       pst_parameters, pst_response)
from tcscframe.types import LinearModel

P = np.polynomial.polynomial


def _model(numerator_low_first, denominator_low_first, seed=0) -> LinearModel:
    """A SISO model of ``N(s)/D(s)`` (coefficients lowest power first), in scrambled
    coordinates."""
    A, B, C, D = scipy.signal.tf2ss(np.asarray(numerator_low_first)[::-1],
                                    np.asarray(denominator_low_first)[::-1])
    T = np.random.default_rng(seed).normal(size=A.shape) + 3 * np.eye(A.shape[0])
    Ti = np.linalg.inv(T)
    return LinearModel(Ti @ A @ T, Ti @ B, C @ T, D, input_names=("w",),
                       output_names=("vref",))


def _pst_controller(K, tw, t1, t2, t3, t4, seed=0):
    """``K s T_w/(1 + s T_w) (1 + s T1)/(1 + s T2) (1 + s T3)/(1 + s T4)``."""
    num = K * P.polymul(P.polymul([0, tw], [1, t1]), [1, t3])
    den = P.polymul(P.polymul([1, tw], [1, t2]), [1, t4])
    return _model(num, den, seed)


PST = {"K": 20.0, "T_w": 10.0, "T1": 0.5, "T2": 0.05, "T3": 0.3, "T4": 0.02}


def test_pst_structured_controller_gives_its_own_parameters_back():
    controller = _pst_controller(*PST.values())
    chain = leadlag_chain(controller)
    assert chain.exact and chain.max_relative_error < 1e-9
    parameters = pst_parameters(chain)
    for key, value in PST.items():
        assert parameters[key] == pytest.approx(value, rel=1e-9), key
    f = band_frequencies()
    reference = siso_response(controller, f)
    # PST's own block equations and IEEE 421.5's IEEEST formula, evaluated independently
    assert np.max(np.abs(pst_response(parameters, f) - reference)) <= \
        1e-9 * np.max(np.abs(reference))
    ieeest = ieeest_parameters(chain)
    assert np.max(np.abs(ieeest_response(ieeest, f) - reference)) <= \
        1e-9 * np.max(np.abs(reference))
    row = pss_con_row(parameters, 1, 9).split()
    assert row[:2] == ["1", "9"] and float(row[2]) == pytest.approx(20.0, rel=1e-12)
    assert row[-2:] == ["Inf", "-Inf"]


def test_complex_poles_go_to_ieeest_filter_and_pst_refuses():
    # washout, one lead-lag stage, and a resonant pair at 2 Hz (zeta 0.3) over a real pair
    wn, zeta = 2 * np.pi * 2.0, 0.3
    num = 5.0 * P.polymul(P.polymul([0, 10.0], [1, 0.4]), [1, 0.1, 0.002])
    den = P.polymul(P.polymul([1, 10.0], [1, 0.04]), [1, 2 * zeta / wn, 1 / wn ** 2])
    controller = _model(num, den, seed=3)
    chain = leadlag_chain(controller)
    assert chain.sections and chain.max_relative_error < 1e-9
    with pytest.raises(NotLeadLag, match="second-order sections"):
        pst_parameters(chain)
    ieeest = ieeest_parameters(chain)
    f = band_frequencies()
    reference = siso_response(controller, f)
    assert np.max(np.abs(ieeest_response(ieeest, f) - reference)) <= \
        1e-9 * np.max(np.abs(reference))


def test_fit_recovers_a_pst_block_and_reports_its_own_error():
    controller = _pst_controller(*PST.values(), seed=5)
    fitted = fit_pst_structure(controller)  # a fit where an exact answer exists
    assert not fitted.exact and fitted.max_relative_error < 1e-6
    # a controller outside the structure: fourth order, complex poles at 2.5 Hz (zeta 0.7)
    wn = 2 * np.pi * 2.5
    num = P.polymul([0, 10.0], P.polymul([1, 0.3], [1, 0.2, 0.01]))
    den = P.polymul(P.polymul([1, 10.0], [1, 0.05]),
                    P.polymul([1, 1.4 / wn, 1 / wn ** 2], [1, 0.01]))
    controller = _model(num, den, seed=7)
    fitted = fit_pst_structure(controller)
    parameters = pst_parameters(fitted)
    f = band_frequencies()
    reference = siso_response(controller, f)
    measured = np.max(np.abs(pst_response(parameters, f) - reference)) / \
        np.max(np.abs(reference))
    assert measured == pytest.approx(fitted.max_relative_error, rel=1e-9, abs=1e-12)
    assert measured == pytest.approx(relative_error(fitted, controller), rel=1e-9)
    assert 0.01 < measured < 0.2  # not exact, yet close: 0.14 with these blocks


def test_unstable_or_mimo_controller_is_refused_with_the_reason():
    unstable = _model([0, 1.0], [-0.5, 1.0])  # s / (s - 0.5)
    with pytest.raises(NotLeadLag, match="not stable"):
        leadlag_chain(unstable)
    mimo = LinearModel(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(NotLeadLag, match="not SISO"):
        fit_pst_structure(mimo)


def test_tustin_prewarped_equals_python_controls_sample_system():
    """The hand-written transformation against python-control's (a MIMO model, 2 x 3)."""
    control = pytest.importorskip("control")
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6)) - 4 * np.eye(6)
    model = LinearModel(A, rng.normal(size=(6, 3)), rng.normal(size=(2, 6)),
                        rng.normal(size=(2, 3)))
    dt, w = 0.02, 2 * np.pi * 0.7
    reference = control.sample_system(control.ss(model.A, model.B, model.C, model.D), dt,
                                      method="bilinear", prewarp_frequency=w)
    for mine, theirs in zip(tustin_prewarped(model, dt, w),
                            (reference.A, reference.B, reference.C, reference.D)):
        np.testing.assert_allclose(mine, np.asarray(theirs), rtol=1e-12, atol=1e-14)


def test_tustin_prewarped_is_exact_at_the_mode_and_close_below_a_fifth_of_nyquist():
    controller = _pst_controller(*PST.values())
    fs, fp = 100.0, 0.6
    d = discretise(controller, fs, fp)
    dt = 1 / fs
    # scipy's discrete frequency response, independent of the module's own evaluation
    num, den = scipy.signal.ss2tf(d.A, d.B, d.C, d.D)
    _, h = scipy.signal.freqz(num[0], den, worN=2 * np.pi * np.array([fp]) * dt)
    exact = siso_response(controller, [fp])
    assert abs(h[0] - exact[0]) <= 1e-9 * abs(exact[0])
    # Tustin maps f to the warped frequency tan(pi f dt) / tan(pi fp dt) * fp exactly
    f = comparison_frequencies(fs)
    warped = np.tan(np.pi * f * dt) / np.tan(np.pi * fp * dt) * fp
    np.testing.assert_allclose(d.response(f)[:, 0, 0], siso_response(controller, warped),
                               rtol=1e-8)
    # the stated error below 0.2 x Nyquist: measured, and small at 100 Hz for this block
    scale = np.max(np.abs(siso_response(controller, f)))
    measured = np.max(np.abs(d.response(f)[:, 0, 0] - siso_response(controller, f))) / scale
    assert measured == pytest.approx(d.max_relative_error, rel=1e-9)
    assert d.max_relative_error < 0.05 and f[-1] == pytest.approx(0.2 * fs / 2)
    with pytest.raises(ValueError, match="Nyquist"):
        discretise(controller, fs, 60.0)


def test_deployability_checks_on_analytic_controllers():
    lag = _model([3.0], [2.0, 1.0])  # 3 / (s + 2): DC gain 1.5, no washout
    check = check_deployability(lag)
    assert check.dc_gain == pytest.approx(1.5) and not check.has_washout and check.stable
    assert check.peak_gain == pytest.approx(abs(3 / (2 + 0.2j * np.pi)), rel=1e-12)  # 0.1 Hz
    assert any("no washout" in p for p in check.problems)
    pss = check_deployability(_pst_controller(*PST.values()))
    assert pss.has_washout and pss.stable and not pss.problems
    s = 2j * np.pi * BAND_HZ[1]  # a lead controller's gain rises through the band
    expected = abs(PST["K"] * s * 10 / (1 + 10 * s) * (1 + 0.5 * s) / (1 + 0.05 * s)
                   * (1 + 0.3 * s) / (1 + 0.02 * s))
    assert pss.peak_gain == pytest.approx(expected, rel=1e-9)
    assert pss.peak_frequency_hz == pytest.approx(BAND_HZ[1])
    unstable = check_deployability(_model([0, 1.0], [-0.5, 1.0]))
    assert not unstable.stable and unstable.max_pole_real_part == pytest.approx(0.5)


def test_two_washouts_are_found_and_pst_says_it_has_one():
    # a PSS2A-like input path: two washouts in series, one lead-lag stage
    num = 8.0 * P.polymul(P.polymul([0, 10.0], [0, 2.0]), [1, 0.4])
    den = P.polymul(P.polymul([1, 10.0], [1, 2.0]), [1, 0.05])
    chain = leadlag_chain(_model(num, den, seed=2))
    assert sorted(chain.washouts) == pytest.approx([2.0, 10.0], rel=1e-9)
    assert chain.stages == (pytest.approx((0.4, 0.05), rel=1e-9),)
    assert chain.gain == pytest.approx(8.0, rel=1e-9) and chain.max_relative_error < 1e-9
    with pytest.raises(NotLeadLag, match="one washout; the controller has 2"):
        pst_parameters(chain)


def test_a_poor_fit_is_offered_as_no_pst_row():
    from tcscframe.run.deploy import MAX_FIT_ERROR, leadlag_export, pss_con_text

    # a resonant pair at 2.5 Hz (zeta 0.16) that two lead-lag stages cannot follow
    wn = 2 * np.pi * 2.5
    num = P.polymul([0, 10.0], P.polymul([1, 0.3], [1, 0.2, 0.01]))
    den = P.polymul(P.polymul([1, 10.0], [1, 0.05]),
                    P.polymul([1, 0.32 / wn, 1 / wn ** 2], [1, 0.01]))
    export = leadlag_export(_model(num, den, seed=7))
    pst = export["pst"]
    assert not pst["exact"] and pst["max_relative_error"] > MAX_FIT_ERROR
    assert pst["accepted"] is False and export["ieeest"]["exact"] is True
    rows = [line for line in pss_con_text(export, "full").splitlines()
            if not line.startswith("%")]
    assert rows == []
    good = leadlag_export(_pst_controller(*PST.values()))
    rows = [line for line in pss_con_text(good, "full").splitlines() if not line.startswith("%")]
    assert len(rows) == 1 and rows[0].startswith("1 0 20")


def test_a_degenerate_controller_is_refused_with_the_reason_not_a_crash():
    """A controller with no gain at all (B = 0, seen as the order-1 controller of a mapped
    statespace run) has no lead-lag form and no fit: the export says why, the run goes on."""
    from tcscframe.run.deploy import leadlag_export

    controller = LinearModel(np.array([[-1.0]]), np.zeros((1, 1)), np.ones((1, 1)),
                             np.zeros((1, 1)), input_names=("y",), output_names=("u",))
    export = leadlag_export(controller)
    for key in ("pst", "ieeest"):
        assert export[key]["parameters"] is None and export[key]["reason"]
