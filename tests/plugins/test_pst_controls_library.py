"""The PST plugin's exciters and stabilisers are the library's blocks
(tcscframe.grid.components.pst_controls) read from exc_con / pss_con rows and connected by
tcscframe_pst.controls: the connected subsystem's transfer functions from the exciter
reference and from the stabiliser's input to the field voltage against PST's block diagrams
written out by hand (smpexc.m, exc_dc12.m, pss.m), at its steady state."""

from types import SimpleNamespace

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe_pst.controls import SIGNALS, Controls

FIELDS = ("type", "machine", "tr", "ka", "ta", "tb", "tc", "vr_max", "vr_min", "ke", "te",
          "e1", "se1", "e2", "se2", "kf", "tf")
PSS_FIELDS = ("type", "machine", "gain_tw", "tw", "t1", "t2", "t3", "t4", "max", "min")

ROWS = {
    "smpexc": (0, 1, 0.01, 200, 0.02, 10, 1, 6, -6, 0, 0, 0, 0, 0, 0, 0, 0),
    "DC1": (1, 1, 0.0, 30, 0.02, 0.5, 0.2, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91,
            0.03, 1.0),
    "DC2-TE0": (2, 1, 0.01, 30, 0.05, 0, 0, 10, -10, 1, 0.0, 0, 0, 0, 0, 0.03, 1.0),
}
PSS_ROWS = {"speed": (1, 1, 200.0, 10.0, 0.05, 0.01, 0.08, 0.02, 0.2, -0.2),
            "power": (2, 1, 20.0, 5.0, 0.1, 0.02, 0.0, 0.0, 0.2, -0.2)}
REST = {"Vt": 1.03, "omega": 1.0, "Pe": 0.8}
EFD = 2.1


def _case(row, pss_row=None):
    exciter = {k: np.array([float(v)]) for k, v in zip(FIELDS, row)}
    exciter.update({k: np.zeros(1) for k in ("kj", "kp", "theta_p", "ki", "xl_st3", "kc",
                                              "kg")})
    pss = ({k: np.array([float(v)]) for k, v in zip(PSS_FIELDS, pss_row)} if pss_row
           else {k: np.zeros(0) for k in PSS_FIELDS})
    return SimpleNamespace(exciter=exciter, pss=pss, n_machines=1, file="test.m",
                           machine_index=lambda numbers: np.zeros(np.size(numbers), int))


def _lead_lag(s, lead, lag):
    return (1 + s * lead) / (1 + s * lag) if lag > 0 else 1.0


def _exciter_tf(row, s, saturation_slope):
    """PST's diagram from the summing junction (Vref + sig + pss) to Efd."""
    kind, _, tr, ka, ta, tb, tc, _, _, ke, te, _, _, _, _, kf, tf = row
    forward = ka / (1 + s * ta) * _lead_lag(s, tc, tb)
    if kind == 0:
        return forward
    # DC: Efd = V_R / (s T_E + K_E + d(S_E Efd)/dEfd), or V_R when T_E = 0; rate feedback
    # K_F s / (1 + s T_F) from Efd to the junction
    plant = forward / (s * te + ke + saturation_slope) if te > 0 else forward
    return plant / (1 + plant * kf * s / (1 + s * tf))


def _pss_tf(pss_row, s):
    _, _, gain_tw, tw, t1, t2, t3, t4, _, _ = pss_row
    return gain_tw * s * tw / (1 + s * tw) * _lead_lag(s, t1, t2) * _lead_lag(s, t3, t4)


def _saturation_slope(row):
    """d(A e^{B E} E)/dE at Efd with PST's A, B through (E_1, S_E1), (E_2, S_E2)."""
    _, _, _, _, _, _, _, _, _, _, te, e1, se1, e2, se2, _, _ = row
    if te == 0 or e2 == 0:
        return 0.0
    b = np.log(se2 * e2 / (e1 * se1)) / (e2 - e1)
    a = se1 / np.exp(b * e1)
    return a * np.exp(b * EFD) * (1 + b * EFD)


@pytest.mark.parametrize("pss_key", [None, "speed", "power"])
@pytest.mark.parametrize("key", sorted(ROWS))
def test_connected_blocks_are_the_pst_diagrams(key, pss_key):
    row, pss_row = ROWS[key], PSS_ROWS.get(pss_key)
    controls = Controls(_case(row, pss_row), ["G1"], np.ones(1))
    signals = np.zeros((len(SIGNALS), 1))
    for name, v in REST.items():
        signals[SIGNALS.index(name), 0] = v
    xc, vref = controls.initialise(signals, np.array([EFD]))
    signals[SIGNALS.index("Vref"), 0] = vref[0]
    rates, efd = controls.evaluate(xc, signals)
    np.testing.assert_allclose(rates, 0.0, atol=1e-9)
    np.testing.assert_allclose(efd, EFD, rtol=1e-12)
    A, B, C, D = controls.linearise(xc, signals)
    tr = row[2]
    for hz in (0.05, 0.3, 1.0, 3.0):
        s = 2j * np.pi * hz

        def tf(signal):
            col = controls.column(signal, 0)
            return (C @ np.linalg.solve(s * np.eye(len(xc)) - A, B[:, col]) + D[:, col])[0]

        exciter = _exciter_tf(row, s, _saturation_slope(row))
        assert tf("Vref") == pytest.approx(exciter, rel=1e-10)
        assert tf("Vt") == pytest.approx(-exciter / (1 + s * tr), rel=1e-10)
        if pss_row:
            source = "omega" if pss_row[0] == 1 else "Pe"
            assert tf(source) == pytest.approx(exciter * _pss_tf(pss_row, s), rel=1e-10)


def test_a_block_parameter_out_of_range_names_the_row():
    row = list(ROWS["DC1"])
    row[FIELDS.index("ke")] = 0.0
    with pytest.raises(ModelError, match=r"overrides.exc_con row 1: KE: K_E = 0"):
        Controls(_case(row), ["G1"], np.ones(1))


def test_a_steady_state_beyond_the_regulator_limit_is_refused():
    controls = Controls(_case(ROWS["DC1"]), ["G1"], np.ones(1))
    signals = np.zeros((len(SIGNALS), 1))
    signals[0, 0] = 1.0
    with pytest.raises(ModelError, match=r"exc_con row 1: G1.exc: .*VR = .* upper limit 10"):
        controls.initialise(signals, np.array([8.0]))
