"""IEEE 421.5 PSS2A / PSS2B export of a single-input controller: the exported constants,
put through the standard's block diagram (tcscframe.lti.pss_formats.pss2_response, evaluated
directly), reproduce the state-space controller's frequency response; structures the blocks
cannot hold are refused with the reason."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.lti.leadlag import NotLeadLag, band_frequencies, leadlag_chain, siso_response
from tcscframe.lti.pss_formats import pss2_parameters, pss2_response

from test_leadlag import PST, P, _model, _pst_controller


def _close(parameters, controller, tolerance=1e-7, **kwargs):
    f = band_frequencies()
    reference = siso_response(controller, f)
    error = np.max(np.abs(pss2_response(parameters, f, **kwargs) - reference))
    return error <= tolerance * np.max(np.abs(reference))


def test_a_washout_and_two_lead_lags_are_a_speed_only_pss2a():
    controller = _pst_controller(*PST.values(), seed=2)
    parameters = pss2_parameters(leadlag_chain(controller))
    expected = {"K_S1": 20.0, "T_W1": 10.0, "T_W2": 0.0, "T6": 0.0, "T1": 0.5, "T2": 0.05,
                "T3": 0.3, "T4": 0.02}
    for key, value in expected.items():
        assert parameters[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
    # input 2 collapsed away, the ramp-tracking filter off
    assert parameters["K_S2"] == parameters["K_S3"] == 0.0
    assert parameters["M"] == parameters["N"] == 0
    assert _close(parameters, controller)
    # whatever reaches input 2, the output is input 1's: it is unused
    f = band_frequencies()
    assert _close(parameters, controller, input2=np.exp(1j * f))


def test_two_washouts_a_transducer_lag_and_three_stages_are_a_pss2b_not_a_pss2a():
    # K (s 10/(1+10 s)) (s 2/(1+2 s)) 1/(1+0.02 s) (1+0.4 s)/(1+0.04 s) (1+0.3 s)/(1+0.03 s)
    #   (1+0.2 s)/(1+0.1 s)
    num, den = [8.0], [1.0]
    for lead, lag in ((0.0, 0.02), (0.4, 0.04), (0.3, 0.03), (0.2, 0.1)):
        num, den = P.polymul(num, [1, lead]), P.polymul(den, [1, lag])
    for tw in (10.0, 2.0):
        num, den = P.polymul(num, [0, tw]), P.polymul(den, [1, tw])
    controller = _model(num, den, seed=4)
    chain = leadlag_chain(controller)
    with pytest.raises(NotLeadLag, match="PSS2A holds 2 lead-lag stages"):
        pss2_parameters(chain)
    parameters = pss2_parameters(chain, "PSS2B")
    assert sorted([parameters["T_W1"], parameters["T_W2"]]) == pytest.approx([2.0, 10.0])
    assert parameters["T6"] == pytest.approx(0.02)
    assert _close(parameters, controller)
    # a deliberately wrong constant does not reproduce it: the comparison can fail
    assert not _close({**parameters, "T6": 0.03}, controller, tolerance=1e-3)


def test_no_washout_or_complex_poles_are_refused_with_the_reason():
    lead_lag = _model([2.0, 1.0], [1.0, 0.1])            # 2 (1 + 0.5 s)/(1 + 0.1 s)
    with pytest.raises(NotLeadLag, match="washouts"):
        pss2_parameters(leadlag_chain(lead_lag))
    wn, zeta = 2 * np.pi * 2.0, 0.3
    num = 5.0 * P.polymul(P.polymul([0, 10.0], [1, 0.4]), [1, 0.1, 0.002])
    den = P.polymul(P.polymul([1, 10.0], [1, 0.04]), [1, 2 * zeta / wn, 1 / wn ** 2])
    with pytest.raises(NotLeadLag, match="second-order sections"):
        pss2_parameters(leadlag_chain(_model(num, den, seed=3)), "PSS2B")


def test_the_run_record_offers_pss2a_and_pss2b():
    from tcscframe.run.deploy import leadlag_export

    export = leadlag_export(_pst_controller(*PST.values()))
    for key in ("pss2a", "pss2b"):
        assert export[key]["exact"] is True
        assert export[key]["parameters"]["K_S1"] == pytest.approx(20.0)
