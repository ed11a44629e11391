"""Exciters, stabilisers and governors of tcscframe.grid.components: Jacobians against central
differences at a steady state and off it, f = 0 after initialise, steady-state gains and
frequency responses against the transfer functions written by hand, zero time constants,
limits, DYR records."""

import cmath
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tcscframe.errors import ModelError
from tcscframe.grid.components import Block
from tcscframe.grid.components import exciters as ex
from tcscframe.grid.components import governors as gov
from tcscframe.grid.components import stabilisers as pss
from tcscframe.grid.components.control import ParameterError
from tcscframe.grid.components.pst_controls import (PSTDCExciter, PSTSimpleExciter,
                                                    PSTST3Exciter, PSTStabiliser,
                                                    PSTHydroGovernor, PSTTurbineGovernor)
from tcscframe.grid.dyr import read_dyr
from tcscframe.testing.components import check_block_jacobians

#: A machine's steady state (generator exporting, lagging): Efd, Vt and field current on the
#: machine base, network phasors, speed and powers.
MACHINE = dict(Efd=2.1, Vt=1.03, Ifd=2.3, V_re=0.9, V_im=0.5014, I_re=0.7, I_im=-0.2,
               omega=1.0, Pe=0.8, Pm=0.7)

EXCITERS = {
    "SEXS": ex.SEXS("G1.SEXS", 0.1, 10.0, 100.0, 0.05, -5, 5),
    "IEEEX1": ex.DCExciter("G1.IEEEX1", 0.02, 40, 0.04, 1.0, 0.5, 7.3, -7.3, 1.0, 0.8, 0.03,
                           1.0, 0, 2.4, 0.03, 5.0, 0.5),
    "EXDC2": ex.DCExciter("G1.EXDC2", 0.02, 40, 0.04, 0, 0, 7.3, -7.3, -0.05, 0.8, 0.03, 1.0,
                          0, 2.4, 0.03, 5.0, 0.5, bus_fed=True),
    "EXST1": ex.EXST1("G1.EXST1", 0.02, 0.2, -0.2, 1.0, 10.0, 200, 0.02, 6, -6, 0.05, 0.02,
                      1.0),
    "ESST1A": ex.ESST1A("G1.ESST1A", 1, 1, 0.02, 0.2, -0.2, 1.0, 10.0, 0.5, 2.0, 200, 0.02,
                        8, -8, 6, -6, 0.05, 0.02, 1.0, 4.5, 3.0),
    "ESST3A": ex.ESST3A("G1.ESST3A", 0.02, 0.2, -0.2, 7.9, 1.0, 6.0, 20, 0.02, 10, -10, 1.0,
                        3.67, 0.435, 6.9, 0.2, 0.1, 5.8, 20, 0.4, 1, 0, current_scale=1.5),
    "smpexc": PSTSimpleExciter("G1.smpexc", 0.01, 200, 0.02, 10, 1, 6, -6),
    "DC1": PSTDCExciter("G1.DC1", 1, 0.0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07,
                        5.2356, 0.91, 0.03, 1.0),
    "ST3": PSTST3Exciter("G1.ST3", 0.0, 7.04, 0.4, 6.67, 1.0, 200, 4.37, 20, 4.83, 0.09, 1.1,
                         1.0, current_scale=2.0),
}
STABILISERS = {
    "IEEEST": pss.IEEEST("G1.IEEEST", 1, 0, 0.1, 0.01, 0.2, 0.02, 0.05, 0.001, 0.3, 0.075,
                         0.3, 0.075, 3, 3, 10, 0.1, -0.1, 0, 0),
    "IEEEST-Pe": pss.IEEEST("G1.IEEEST", 3, 0, 0, 0, 0, 0, 0, 0, 0.3, 0.075, 0, 0, 2, 2, 1,
                            0.1, -0.1, 0, 0),
    "STAB1": pss.STAB1("G1.STAB1", 5.0, 10.0, 3.0, 0.05, 2.0, 0.1, 0.1),
    "ST2CUT": pss.ST2CUT("G1.ST2CUT", 1, 0, 3, 0, 10, -0.5, 0.01, 0.02, 3, 3, 0.3, 0.05, 0.2,
                         0.04, 0.1, 0.03, 0.1, -0.1, 0, 0),
    "PSS2A": pss.PSS2A("G1.PSS2A", 1, 0, 3, 0, 5, 1, 10, 10, 0, 10, 0, 10, 1.13, 1, 0.3,
                       0.15, 20, 0.16, 0.02, 0.16, 0.02, 0.1, -0.1),
    "PSS2B": pss.PSS2B("G1.PSS2B", 1, 0, 3, 0, 5, 1, 10, 10, 0, 10, 0, 10, 1.13, 1, 0.3,
                       0.15, 20, 0.16, 0.02, 0.16, 0.02, 0.3, 0.1, 0.2, -0.2, 1.25, -0.2,
                       0.1, -0.1),
    "pss": PSTStabiliser("G1.pss", 1, 200.0, 10.0, 0.05, 0.01, 0.08, 0.02, 0.2, -0.2),
}
GOVERNORS = {
    "TGOV1": gov.TGOV1("G1.TGOV1", 0.05, 0.5, 1.2, 0.0, 2.1, 7.0, 0.02),
    "IEEEG1": gov.IEEEG1("G1.IEEEG1", 0, 0, 20, 0.1, 0.05, 0.2, 0.5, -0.5, 1.2, 0, 0.3, 0.3,
                         0, 7, 0.4, 0, 0.5, 0.3, 0, 0.05, 0, 0),
    "HYGOV": gov.HYGOV("G1.HYGOV", 0.05, 0.38, 5.0, 0.05, 0.5, 0.2, 1.0, 0.0, 1.2, 1.2, 0.5,
                       0.08),
    # tg_con row of PST's d2asbeg.m (w_f 1, 1/R 25, T_max 1, T_s 0.1, T_c 0.5, T_3 0,
    # T_4 1.25, T_5 5), with a transient gain T_3 = 0.2 s so that every stage is exercised
    "tg": PSTTurbineGovernor("G1.tg", 1.0, 25.0, 1.0, 0.1, 0.5, 0.2, 1.25, 5.0),
    # w_f, R_p, R_t, T_max, rate limits, T_s, K_s, T_g, T_r, T_w (a tg_hydro.m row)
    "tg_hydro": PSTHydroGovernor("G1.tg_hydro", 1.0, 0.05, 0.38, 1.2, 0.1, -0.1, 0.05, 5.0,
                                 0.2, 5.0, 1.0),
}
ALL = {**EXCITERS, **STABILISERS, **GOVERNORS}


def steady(block):
    x0, ports = block.initialise(MACHINE)
    u0 = np.array([MACHINE[p] if p in MACHINE else ports[p] for p in block.inputs])
    return x0, u0, ports


def linear(block, x0, u0):
    j = block.jacobians(x0, u0)
    return j.fx, j.fu, j.hx, j.hu


def response(block, x0, u0, s, output, port):
    """``dy/du`` of the linearisation at complex frequency ``s``."""
    a, b, c, d = linear(block, x0, u0)
    i, k = block.outputs.index(output), block.inputs.index(port)
    n = a.shape[0]
    middle = np.linalg.solve(s * np.eye(n) - a, b[:, k]) if n else np.zeros(0)
    return complex(c[i] @ middle + d[i, k])


@pytest.mark.parametrize("key", sorted(ALL))
def test_steady_state_and_jacobians(key):
    block = ALL[key]
    assert isinstance(block, Block)
    x0, u0, ports = steady(block)
    np.testing.assert_allclose(block.f(x0, u0), 0.0, atol=1e-10)
    y0 = block.h(x0, u0)
    if block.target:
        assert y0[block.outputs.index(block.target)] == pytest.approx(MACHINE[block.target],
                                                                        abs=1e-10)
    else:
        np.testing.assert_allclose(y0, 0.0, atol=1e-12)        # a stabiliser at rest
    check_block_jacobians(block, x0, u0)
    rng = np.random.default_rng(7)
    off = x0 + 1e-2 * rng.standard_normal(x0.size) * np.maximum(1.0, np.abs(x0))
    check_block_jacobians(block, off, u0 * (1 + 1e-2 * rng.standard_normal(u0.size)))


def quadratic_slope(block, efd):
    """d(S_E(E) E)/dE of PSS/E's saturation through the block's two points, solved here from
    the two points directly (B (E_i - A)^2 = S_E(E_i) E_i)."""
    r = math.sqrt(block.se1 * block.e1 / (block.se2 * block.e2))
    a = (block.e1 - r * block.e2) / (1 - r)
    b = block.se2 * block.e2 / (block.e2 - a) ** 2
    assert b * (block.e1 - a) ** 2 == pytest.approx(block.se1 * block.e1)
    return 2 * b * (efd - a) if efd > a else 0.0


def rectifier_voltage(block, slope=0.577):
    """V_B of ESST3A (PST's ST3: ``slope`` 0.5771) from complex phasors (IEEE 421.5 Fig.
    7-4, Annex D)."""
    theta = block.thetap if hasattr(block, "thetap") else block.theta_p
    kp = block.kp * cmath.exp(1j * math.radians(theta))
    v = MACHINE["V_re"] + 1j * MACHINE["V_im"]
    i = (MACHINE["I_re"] + 1j * MACHINE["I_im"]) * block.current_scale
    ve = abs(kp * v + 1j * (block.ki + kp * block.xl) * i)
    current = block.kc * MACHINE["Ifd"] / ve
    assert 0 < current <= 0.75
    fex = 1 - slope * current if current <= 0.433 else math.sqrt(0.75 - current ** 2)
    return ve * fex


def exciter_gain(key):
    """dEfd/dVref at zero frequency, from each model's block diagram by hand."""
    b, efd = EXCITERS[key], MACHINE["Efd"]
    if key == "SEXS":
        return b.k
    if key in ("IEEEX1", "EXDC2"):
        return b.ka / (b.ke + quadratic_slope(b, efd))
    if key in ("EXST1", "ESST1A", "smpexc"):
        return b.ka
    if key == "ESST3A":
        vb = rectifier_voltage(b)
        return vb * b.km * b.ka / (1 + vb * b.km * b.kg)
    if key == "ST3":
        vb = rectifier_voltage(b, 0.5771)
        return vb * b.ka * b.kj / (1 + vb * b.ka * b.kg)
    if key == "DC1":
        a, bb = b.saturation_constants
        return b.ka / (b.ke + a * math.exp(bb * efd) * (1 + bb * efd))
    raise KeyError(key)


@pytest.mark.parametrize("key", sorted(EXCITERS))
def test_exciter_steady_state_gain(key):
    block = EXCITERS[key]
    x0, u0, _ = steady(block)
    gain = response(block, x0, u0, 0.0, "Efd", "Vref")
    assert gain.real == pytest.approx(exciter_gain(key), rel=1e-9)
    # the terminal voltage enters with the opposite sign (and through V_B for ESST3A)
    if key not in ("ESST3A", "ST3") and not getattr(block, "bus_fed", False):
        assert response(block, x0, u0, 0.0, "Efd", "Vt").real == pytest.approx(-gain.real)


def governor_gains(key):
    """(dPm/domega, dPm/dPref) at zero frequency, by hand."""
    b = GOVERNORS[key]
    if key == "TGOV1":
        return -(1 / b.r + b.dt), 1.0
    if key == "IEEEG1":
        share = b.k1 + b.k3 + b.k5 + b.k7
        return -b.k * share, share
    if key == "tg":
        return -b.gain, 1.0
    if key == "tg_hydro":
        return -1 / b.rp, 1 / b.rp
    gate = MACHINE["Pm"] / b.at + b.qnl
    return -b.at / b.r - b.dturb * gate, b.at / b.r


@pytest.mark.parametrize("key", sorted(GOVERNORS))
def test_governor_steady_state_gain(key):
    block = GOVERNORS[key]
    x0, u0, ports = steady(block)
    speed, reference = governor_gains(key)
    assert response(block, x0, u0, 0.0, "Pm", "omega").real == pytest.approx(speed, rel=1e-9)
    assert response(block, x0, u0, 0.0, "Pm", "Pref").real == pytest.approx(reference,
                                                                             rel=1e-9)


def lead_lag(s, lead, lag):
    return (1 + s * lead) / (1 + s * lag)


def pst_tg(x, omega, pref, wf, gain, t_max, ts, tc, t3, t4, t5):
    """PST's tg.m written out: (dtg1, dtg2, dtg3), pmech."""
    tg1, tg2, tg3 = x
    demand = min(max(pref + (wf - omega) * gain, 0.0), t_max)
    dtg1 = (demand - tg1) / ts
    dtg2 = ((1 - t3 / tc) * tg1 - tg2) / tc
    dtg3 = ((1 - t4 / t5) * (tg2 + t3 / tc * tg1) - tg3) / t5
    return np.array([dtg1, dtg2, dtg3]), tg3 + t4 / t5 * (tg2 + t3 / tc * tg1)


TG_PARAMETERS = ("speed_setpoint", "gain", "t_max", "ts", "tc", "t3", "t4", "t5")


@given(x=st.lists(st.floats(-0.5, 1.5), min_size=3, max_size=3),
       omega=st.floats(0.95, 1.05), pref=st.floats(-0.2, 1.3))
@settings(max_examples=60, deadline=None)
def test_pst_turbine_governor_is_tg_m(x, omega, pref):
    """PSTTurbineGovernor's f and h are PST tg.m's equations (written out above) anywhere,
    the demand's clip to [0, T_max] included."""
    block = GOVERNORS["tg"]
    p = [getattr(block, name) for name in TG_PARAMETERS]
    rates, pm = pst_tg(x, omega, pref, *p)
    np.testing.assert_allclose(block.f(x, [omega, pref]), rates, rtol=1e-12, atol=1e-12)
    assert block.h(x, [omega, pref])[0] == pytest.approx(pm, rel=1e-12, abs=1e-12)


def test_pst_turbine_governor_rest_and_response():
    """At rest every state is PST's initial value (tg1 = P_m, tg2 = (1 - T_3/T_c) P_m,
    tg3 = (1 - T_4/T_5) P_m) and P_ref = P_m at w_f = 1; the response from the speed is
    -(1/R) / (1 + s T_s) (1 + s T_3)/(1 + s T_c) (1 + s T_4)/(1 + s T_5)."""
    block = GOVERNORS["tg"]
    x0, u0, ports = steady(block)
    pm = MACHINE["Pm"]
    np.testing.assert_allclose(x0, [pm, (1 - 0.2 / 0.5) * pm, (1 - 1.25 / 5.0) * pm],
                               rtol=1e-12)
    assert ports["Pref"] == pytest.approx(pm, rel=1e-12)
    for hz in (0.0, 0.02, 0.1, 0.5, 2.0):
        s = 2j * math.pi * hz
        expected = -25.0 / (1 + s * 0.1) * lead_lag(s, 0.2, 0.5) * lead_lag(s, 1.25, 5.0)
        assert response(block, x0, u0, s, "Pm", "omega") == pytest.approx(expected, rel=1e-9)
    # a speed set point other than 1 moves the reference, not the state
    shifted = PSTTurbineGovernor("G1.tg", 1.01, 25.0, 1.0, 0.1, 0.5, 0.2, 1.25, 5.0)
    x1, ports1 = shifted.initialise(MACHINE)
    np.testing.assert_allclose(x1, x0, rtol=1e-12)
    assert ports1["Pref"] == pytest.approx(pm - 0.01 * 25.0, rel=1e-12)


def pst_tg_hydro(x, omega, pref, wf, rp, rt, t_max, rate_max, rate_min, ts, ks, tg, tr, tw):
    """PST's tg_hydro.m written out: (dtg1 ... dtg5), pmech (its rate limit on dtg1, its
    non-windup gate limits [0, T_max] on tg2)."""
    tg1, tg2, tg3, tg4, tg5 = x
    demand = (wf - omega) + pref
    dtg1 = ks * (demand - tg1 - (rp + rt) * tg2 + rt * tg3) / ts
    dtg1 = min(max(dtg1, rate_min), rate_max)
    dtg2 = tg1
    if (tg2 >= t_max and dtg2 > 0) or (tg2 <= 0 and dtg2 < 0):
        dtg2 = 0.0
    return (np.array([dtg1, dtg2, (tg2 - tg3) / tr, (tg2 - tg4) / tg, 2 * (3 * tg4 - tg5) / tw]),
            tg5 - 2 * tg4)


HYDRO_PARAMETERS = ("speed_setpoint", "rp", "rt", "t_max", "rate_max", "rate_min", "ts", "ks",
                    "tg", "tr", "tw")


@given(x=st.lists(st.floats(-0.3, 1.5), min_size=5, max_size=5),
       omega=st.floats(0.95, 1.05), pref=st.floats(-0.2, 0.2))
@settings(max_examples=60, deadline=None)
def test_pst_hydro_governor_is_tg_hydro_m(x, omega, pref):
    """PSTHydroGovernor's f and h are PST tg_hydro.m's equations (written out above)
    anywhere, the rate limit and the gate's non-windup limits included."""
    block = GOVERNORS["tg_hydro"]
    rates, pm = pst_tg_hydro(x, omega, pref, *(getattr(block, n) for n in HYDRO_PARAMETERS))
    np.testing.assert_allclose(block.f(x, [omega, pref]), rates, rtol=1e-12, atol=1e-12)
    assert block.h(x, [omega, pref])[0] == pytest.approx(pm, rel=1e-12, abs=1e-12)


def test_pst_hydro_governor_rest_and_response():
    """At rest PST's initial values (tg1 = 0, tg2 = tg3 = tg4 = P_m, tg5 = 3 P_m, P_ref =
    R_p P_m); from the speed P_m = -G(s) (1 - s T_w)/(1 + s T_w/2) / (1 + s T_g), the gate
    G(s) = 1 / (s^2 T_s/K_s + s + R_p + R_t s T_r/(1 + s T_r))."""
    b = GOVERNORS["tg_hydro"]
    x0, u0, ports = steady(b)
    pm = MACHINE["Pm"]
    np.testing.assert_allclose(x0, [0.0, pm, pm, pm, 3 * pm], atol=1e-12)
    assert ports["Pref"] == pytest.approx(b.rp * pm, rel=1e-12)
    for hz in (0.0, 0.01, 0.05, 0.2, 1.0):
        s = 2j * math.pi * hz
        gate = 1 / (s * s * b.ts / b.ks + s + b.rp + b.rt * s * b.tr / (1 + s * b.tr))
        expected = -gate / (1 + s * b.tg) * (1 - s * b.tw) / (1 + s * b.tw / 2)
        assert response(b, x0, u0, s, "Pm", "omega") == pytest.approx(expected, rel=1e-9)
    with pytest.raises(ModelError, match=r"G1.tg_hydro: .*gate = 1.3 at its upper limit 1.2"):
        b.initialise(dict(MACHINE, Pm=1.3))
    with pytest.raises(ParameterError, match=r"G1.tg_hydro: TW: must be > 0"):
        PSTHydroGovernor("G1.tg_hydro", 1.0, 0.05, 0.38, 1.2, 0.1, -0.1, 0.05, 5.0, 0.2, 5.0,
                         0.0)


def test_pst_turbine_governor_refusals():
    with pytest.raises(ModelError, match=r"G1.tg: .*demand = 1.1 at its upper limit 1"):
        PSTTurbineGovernor("G1.tg", 1.0, 25.0, 1.0, 0.1, 0.5, 0.0, 1.25, 5.0).initialise(
            dict(MACHINE, Pm=1.1))
    with pytest.raises(ModelError, match=r"G1.tg: .*at its lower limit 0"):
        PSTTurbineGovernor("G1.tg", 1.0, 25.0, 1.0, 0.1, 0.5, 0.0, 1.25, 5.0).initialise(
            dict(MACHINE, Pm=-0.1))
    for k, label in ((3, "TS"), (4, "TC"), (7, "T5")):
        values = [1.0, 25.0, 1.0, 0.1, 0.5, 0.0, 1.25, 5.0]
        values[k] = 0.0
        with pytest.raises(ParameterError, match=rf"G1.tg: {label}: must be > 0"):
            PSTTurbineGovernor("G1.tg", *values)


def stabiliser_transfer(key, s):
    """Each stabiliser's transfer function from its first input, written from its diagram."""
    b = STABILISERS[key]
    if key.startswith("IEEEST"):
        f = (1 + b.a5 * s + b.a6 * s ** 2) / ((1 + b.a1 * s + b.a2 * s ** 2)
                                              * (1 + b.a3 * s + b.a4 * s ** 2))
        return (f * lead_lag(s, b.t1, b.t2) * lead_lag(s, b.t3, b.t4)
                * b.ks * s * b.t5 / (1 + s * b.t6))
    if key == "STAB1":
        return (b.k_t * b.t * s / (1 + s * b.t) * lead_lag(s, b.t1_t3 * b.t3, b.t3)
                * lead_lag(s, b.t2_t4 * b.t4, b.t4))
    if key == "ST2CUT":
        return (b.k1 / (1 + s * b.t1) * s * b.t3 / (1 + s * b.t4) * lead_lag(s, b.t5, b.t6)
                * lead_lag(s, b.t7, b.t8) * lead_lag(s, b.t9, b.t10))
    if key in ("PSS2A", "PSS2B"):
        washouts = s * b.tw1 / (1 + s * b.tw1) * s * b.tw2 / (1 + s * b.tw2)
        ramp = ((1 + s * b.t8) / (1 + s * b.t9) ** b.m) ** b.n
        third = lead_lag(s, b.t10, b.t11) if key == "PSS2B" else 1.0
        return (washouts / (1 + s * b.t6) * ramp * b.ks1 * lead_lag(s, b.t1, b.t2)
                * lead_lag(s, b.t3, b.t4) * third)
    if key == "pss":
        return (b.gain_tw * s * b.tw / (1 + s * b.tw) * lead_lag(s, b.t1, b.t2)
                * lead_lag(s, b.t3, b.t4))
    raise KeyError(key)


def pss2a_second_input(s):
    """PSS2A from input 2 (electrical power): washouts TW3 (TW4 = 0: bypassed), KS2/(1 + s
    T7), then (KS3 ramp - 1) KS1 and the lead-lags."""
    b = STABILISERS["PSS2A"]
    v2 = s * b.tw3 / (1 + s * b.tw3) * b.ks2 / (1 + s * b.t7)
    ramp = ((1 + s * b.t8) / (1 + s * b.t9) ** b.m) ** b.n
    return v2 * (b.ks3 * ramp - 1) * b.ks1 * lead_lag(s, b.t1, b.t2) * lead_lag(s, b.t3, b.t4)


@pytest.mark.parametrize("key", sorted(STABILISERS))
def test_stabiliser_frequency_response(key):
    block = STABILISERS[key]
    x0, u0, _ = steady(block)
    port = block.inputs[0]
    assert abs(response(block, x0, u0, 0.0, "Vs", port)) < 1e-12      # washout: no DC gain
    for hz in (0.1, 0.5, 1.0, 2.0, 10.0):
        s = 2j * math.pi * hz
        expected = stabiliser_transfer(key, s)
        assert response(block, x0, u0, s, "Vs", port) == pytest.approx(expected, rel=1e-9)
    if key == "PSS2A":
        for hz in (0.2, 1.0, 3.0):
            s = 2j * math.pi * hz
            assert response(block, x0, u0, s, "Vs", "Pe") == pytest.approx(
                pss2a_second_input(s), rel=1e-9)


def test_zero_time_constants_remove_states():
    sexs = ex.SEXS("G1.SEXS", 0.0, 0.0, 50.0, 0.0, -5, 5)
    assert sexs.states == ()
    dc = ex.DCExciter("G1.IEEEX1", 0.0, 40, 0.0, 0.0, 0.0, 7.3, -7.3, 1.0, 0.8, 0.0, 0.0, 0,
                      2.4, 0.03, 5.0, 0.5)
    assert dc.states == ("Efd",)
    tgov = gov.TGOV1("G1.TGOV1", 0.05, 0.5, 1.2, 0.0, 0.0, 7.0, 0.0)
    ieeeg1 = gov.IEEEG1("G1.IEEEG1", 0, 0, 20, 0.0, 0.0, 0.2, 0.5, -0.5, 1.2, 0, 0.0, 1.0, 0,
                        0.0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert ieeeg1.states == ("GV",)
    for block, gain in ((sexs, 50.0), (dc, 40 / (1.0 + quadratic_slope(dc, 2.1)))):
        x0, u0, _ = steady(block)
        np.testing.assert_allclose(block.f(x0, u0), 0.0, atol=1e-10)
        check_block_jacobians(block, x0, u0)
        assert response(block, x0, u0, 0.0, "Efd", "Vref").real == pytest.approx(gain)
    for block in (tgov, ieeeg1):
        x0, u0, _ = steady(block)
        check_block_jacobians(block, x0, u0)


def test_a_steady_state_on_a_limit_is_refused_by_name():
    with pytest.raises(ModelError, match=r"G1.SEXS: .*Efd = 2.1 at its upper limit 2"):
        ex.SEXS("G1.SEXS", 0.1, 10.0, 100.0, 0.05, -5, 2.0).initialise(MACHINE)
    with pytest.raises(ModelError, match=r"G1.TGOV1: .*V = 0.7 at its upper limit 0.7"):
        gov.TGOV1("G1.TGOV1", 0.05, 0.5, 0.7, 0.0, 2.1, 7.0, 0.0).initialise(MACHINE)
    with pytest.raises(ModelError, match=r"G1.ESST1A: .*field current limiter"):
        ex.ESST1A("G1.ESST1A", 1, 1, 0.02, 0.2, -0.2, 1.0, 10.0, 0.5, 2.0, 200, 0.02, 8, -8,
                  6, -6, 0.05, 0.02, 1.0, 4.5, 2.0).initialise(MACHINE)


def test_non_windup_limit_holds_the_state():
    block = ex.SEXS("G1.SEXS", 0.1, 10.0, 100.0, 0.05, -5, 2.0)
    x = np.array([0.05, 2.0])                         # Efd at E_MAX, input pushing it up
    assert block.f(x, np.array([1.0, 1.1, 0.0]))[1] == 0.0
    assert block.f(x, np.array([1.0, 0.5, 0.0]))[1] < 0.0    # and it leaves downwards


DYR_TEXT = """\
 1 'SEXS' 1  0.1 10.0 100.0 0.05 -5.0 5.0 /
 1 'IEEEX1' 1 0.02 40 0.04 1.0 0.5 7.3 -7.3 1.0 0.8 0.03 1.0 0 2.4 0.03
    5.0 0.5 /  a record over two lines
 2 'ESST3A' 1 0.02 0.2 -0.2 7.9 1.0 6.0 20 0.02 10 -10 1.0 3.67 0.435 6.9 0.2 0.1 5.8 20
    0.4 1 0 /
 2 'ESST1A' 1 1 1 0.02 0.2 -0.2 1.0 10.0 0.5 2.0 200 0.02 8 -8 6 -6 0.05 0.02 1.0 4.5 3.0 /
 3 'EXST1' 1 0.02 0.2 -0.2 1.0 10.0 200 0.02 6 -6 0.05 0.02 1.0 /
 3 'ESDC2A' 1 0.02 40 0.04 0 0 7.3 -7.3 -0.05 0.8 0.03 1.0 0 2.4 0.03 5.0 0.5 /
 1 'IEEEST' 1 1 0 0.1 0.01 0.2 0.02 0.05 0.001 0.3 0.075 0.3 0.075 3 3 10 0.1 -0.1 0 0 /
 2 'PSS2A' 1 1 0 3 0 5 1 10 10 0 10 0 10 1.13 1 0.3 0.15 20 0.16 0.02 0.16 0.02 0.1 -0.1 /
 3 'STAB1' 1 5.0 10.0 3.0 0.05 2.0 0.1 0.1 /
 3 'PSS2B' 1 1 0 3 0 5 1 10 10 0 10 0 10 1.13 1 0.3 0.15 20 0.16 0.02 0.16 0.02 0.3 0.1
   0.2 -0.2 1.25 -0.2 0.1 -0.1 /
 3 'ST2CUT' 1 1 0 3 0 10 -0.5 0.01 0.02 3 3 0.3 0.05 0.2 0.04 0.1 0.03 0.1 -0.1 0 0 /
 1 'TGOV1' 1 0.05 0.5 1.2 0.0 2.1 7.0 0.02 /
 2 'IEEEG1' 1 0 0 20 0.1 0.05 0.2 0.5 -0.5 1.2 0 0.3 0.3 0 7 0.4 0 0.5 0.3 0 0.05 0 0 /
 3 'HYGOV' 1 0.05 0.38 5.0 0.05 0.5 0.2 1.0 0.0 1.2 1.2 0.5 0.08 /
"""


def _models():
    return {**ex.DYR_MODELS, **pss.DYR_MODELS, **gov.DYR_MODELS}


def test_dyr_records_build_blocks(tmp_path):
    path = tmp_path / "case.dyr"
    path.write_text(DYR_TEXT)
    models = _models()
    blocks = [models[r.model](r, f"G{r.bus}.{r.model}", 200.0) for r in read_dyr(path)]
    assert [type(b).__name__ for b in blocks] == [
        "SEXS", "DCExciter", "ESST3A", "ESST1A", "EXST1", "DCExciter", "IEEEST", "PSS2A",
        "STAB1", "PSS2B", "ST2CUT", "TGOV1", "IEEEG1", "HYGOV"]
    assert blocks[9] == dataclasses.replace(STABILISERS["PSS2B"], name="G3.PSS2B")
    assert blocks[1] == EXCITERS["IEEEX1"]              # same name (G1.IEEEX1) and values
    assert blocks[5].bus_fed and not blocks[1].bus_fed
    assert blocks[2].current_scale == pytest.approx(100.0 / 200.0)
    assert blocks[7].inputs == ("omega", "Pe")
    for block in blocks:
        x0, u0, _ = steady(block)
        np.testing.assert_allclose(block.f(x0, u0), 0.0, atol=1e-10)


@pytest.mark.parametrize("text, message", [
    (" 1 'SEXS' 1  0.1 10.0 100.0 0.05 -5.0 /\n",
     r"case.dyr:1: SEXS has 5 parameters, expected 6 \(TA/TB TB K TE EMIN EMAX\)"),
    ("\n 1 'SEXS' 1  0.1 10.0 100.0 -0.05 -5.0 5.0 /\n",
     r"case.dyr:2: SEXS TE = -0.05: must be >= 0"),
    (" 1 'IEEEX1' 1 0.02 40 0.04 1.0 0.5 7.3 -7.3 0 0.8 0.03 1.0 0 2.4 0.03 5.0 0.5 /\n",
     r"case.dyr:1: IEEEX1 KE = 0: .*give KE"),
    (" 1 'IEEEST' 1 2 0 0 0 0 0 0 0 0 0 0 0 3 3 10 0.1 -0.1 0 0 /\n",
     r"case.dyr:1: IEEEST MODE = 2: input signal code 2 is not supported"),
    (" 1 'IEEEG1' 1 5 1 20 0.1 0.05 0.2 0.5 -0.5 1.2 0 0.3 0.3 0 7 0.4 0 0.5 0.3 0 0.05 0 0 /\n",
     r"case.dyr:1: IEEEG1 IBUS2 = 5: a cross-compound"),
    (" 1 'TGOV1' 1 0.05 0.5 1.2 1.3 2.1 7.0 0.02 /\n",
     r"case.dyr:1: TGOV1 VMAX = 1.2: must exceed"),
])
def test_malformed_dyr_record_is_refused_with_its_line(tmp_path, text, message):
    path = tmp_path / "case.dyr"
    path.write_text(text)
    (record,) = read_dyr(path)
    with pytest.raises(ModelError, match=message):
        _models()[record.model](record, "G1", 100.0)


def test_windup_limiter_clips_the_signal_not_the_state():
    """EXST1's error limiter V_I is windup: beyond V_IMAX the lead-lag sees V_IMAX, so its
    rate no longer depends on Vref; inside, it does."""
    block = EXCITERS["EXST1"]
    x0, u0, _ = steady(block)
    k_ref, k_ll = block.inputs.index("Vref"), block.states.index("LL")
    assert block.jacobians(x0, u0).fu[k_ll, k_ref] != 0.0
    beyond = u0.copy()
    beyond[k_ref] += 1.0                                     # error far above V_IMAX = 0.2
    assert block.jacobians(x0, beyond).fu[k_ll, k_ref] == 0.0
    expected = (block.vimax - x0[k_ll]) / block.tb
    assert block.f(x0, beyond)[k_ll] == pytest.approx(expected)


time_constant = st.one_of(st.just(0.0), st.floats(0.01, 10.0))


@settings(max_examples=40, deadline=None)
@given(tr=time_constant, ta=time_constant, tb=time_constant, tc=st.floats(0.0, 5.0),
       ka=st.floats(1.0, 400.0), ke=st.floats(-0.2, 1.5).filter(lambda k: abs(k) > 0.01),
       te=st.floats(0.05, 2.0), kf=st.one_of(st.just(0.0), st.floats(0.01, 0.2)),
       tf=st.floats(0.1, 3.0), efd=st.floats(0.5, 3.0), bus_fed=st.booleans())
def test_dc_exciter_for_any_time_constants(tr, ta, tb, tc, ka, ke, te, kf, tf, efd, bus_fed):
    """Any DC1A/DC2A parameter set (zero time constants included): f = 0 after initialise,
    the Jacobians of the chain, and the gain K_A / (K_E + d(S_E E)/dE)."""
    block = ex.DCExciter("G1.DC", tr, ka, ta, tb, tc if tb > 0 else 0.0, 99.0, -99.0, ke,
                         te, kf, tf, 0, 2.4, 0.03, 5.0, 0.5, bus_fed=bus_fed)
    slope = ke + quadratic_slope(block, efd)
    assume(slope > 0.05)                     # a stable exciter field with a steady state
    known = dict(MACHINE, Efd=efd)
    x0, ports = block.initialise(known)
    u0 = np.array([known["Vt"], ports["Vref"], 0.0])
    np.testing.assert_allclose(block.f(x0, u0), 0.0, atol=1e-9)
    check_block_jacobians(block, x0, u0)
    assert response(block, x0, u0, 0.0, "Efd", "Vref").real == pytest.approx(ka / slope,
                                                                              rel=1e-8)
