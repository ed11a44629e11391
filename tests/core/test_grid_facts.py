"""FACTS blocks of tcscframe.grid.components.facts: Jacobians against central differences at a
steady state and off it (limits active), the currents and set points against hand
computations, limits refused by name, CSVGN1 DYR records read with their line."""

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.grid.components import Block
from tcscframe.grid.components.assembly import dyr_models
from tcscframe.grid.components.facts import CSVGN1, TCSC, susceptance_range
from tcscframe.grid.dyr import read_dyr
from tcscframe.testing.components import check_block_jacobians

#: K T1 T2 T3 T4 T5 RMIN VMAX VMIN CBASE, MBASE, SBASE: a 200 Mvar capacitor, a 300 Mvar reactor
SVC = CSVGN1("SVC1", 50.0, 0.1, 0.05, 0.5, 0.2, 0.02, 0.0, 1.0, 0.0, 200.0, 300.0, 100.0)
TCSC1 = TCSC("TCSC1", 0.02, 0.005, 0.05, 0.0, 0.04)
V1, V2 = 1.02 + 0.15j, 0.97 - 0.08j


def _svc_at(b):
    x, ports = SVC.initialise({"V_re": V1.real, "V_im": V1.imag, "B": b})
    return x, np.array([V1.real, V1.imag, ports["Vref"], ports["Vs"]]), ports


def test_blocks_fulfil_the_contract():
    assert isinstance(SVC, Block) and isinstance(TCSC1, Block)
    assert SVC.states == ("LL1", "LL2", "R") and TCSC1.states == ("X",)
    # a lossless 1 pu branch: the names come from placeholder values, not a singular branch
    assert TCSC("TCSC2", 0.02, 0.0, 1.0).states == ("X",)
    u = np.array([1.0, 0.0, 0.9, 0.0, 1.0])
    with pytest.raises(ModelError, match="TCSC2: its reactance 1 cancels the branch"):
        TCSC("TCSC2", 0.02, 0.0, 1.0).f(np.array([1.0]), u)


def test_svc_steady_state_by_hand():
    """At rest every lag passes its input: the reactor share r = K (|V| - Vref) and
    B = (CBASE - MBASE r)/SBASE, so Vref = |V| - (CBASE - B SBASE)/(MBASE K); the current
    injected is -j B V and the reactive power generated B |V|^2."""
    b = 0.5
    x, u, ports = _svc_at(b)
    share = (200.0 - b * 100.0) / 300.0
    assert x == pytest.approx([share] * 3, abs=1e-12)
    assert ports["Vref"] == pytest.approx(abs(V1) - share / 50.0, abs=1e-12)
    assert np.max(np.abs(SVC.f(x, u))) < 1e-12
    i_re, i_im, out_b, q, v = SVC.h(x, u)
    assert v == pytest.approx(abs(V1), abs=1e-15)
    assert complex(i_re, i_im) == pytest.approx(-1j * b * V1, abs=1e-12)
    assert out_b == pytest.approx(b) and q == pytest.approx(b * abs(V1) ** 2)
    assert susceptance_range(SVC) == (-1.0, 2.0)


def test_tcsc_current_by_hand():
    """The branch impedance r + j x with the TCSC's -jX in series: the current
    (V1 - V2)/(r + j(x - X)) leaves bus 1 and enters bus 2, P = Re(V1 conj(I))."""
    x, ports = TCSC1.initialise({"V_re": V1.real, "V_im": V1.imag, "V2_re": V2.real,
                                 "V2_im": V2.imag, "X": 0.02})
    u = np.array([V1.real, V1.imag, V2.real, V2.imag, ports["Xref"]])
    assert x == pytest.approx([0.02]) and ports["Xref"] == pytest.approx(0.02)
    current = (V1 - V2) / (0.005 + 0.03j)
    i1r, i1i, i2r, i2i, reactance, p = TCSC1.h(x, u)
    assert complex(i1r, i1i) == pytest.approx(-current, rel=1e-12)
    assert complex(i2r, i2i) == pytest.approx(current, rel=1e-12)
    assert reactance == 0.02 and p == pytest.approx((V1 * np.conj(current)).real, rel=1e-12)
    assert TCSC1.f(x, u + [0, 0, 0, 0, 0.01]) == pytest.approx([0.01 / 0.02])


@pytest.mark.parametrize("offset", [0.0, 0.013])
def test_svc_jacobians(offset):
    x, u, _ = _svc_at(0.5)
    check_block_jacobians(SVC, x + offset, u + offset)


@pytest.mark.parametrize("offset", [0.0, 0.007])
def test_tcsc_jacobians(offset):
    u = np.array([V1.real, V1.imag, V2.real, V2.imag, 0.02])
    check_block_jacobians(TCSC1, np.array([0.02 + offset]), u + offset)


def test_non_windup_limits_hold_the_state():
    """On its limit with the input pushing outwards the state stops (IEEE 421.5 Annex E):
    the SVC's reactor share at 1, the TCSC's reactance at X_max."""
    x = np.array([1.2, 1.2, 1.0])
    u = np.array([V1.real, V1.imag, 0.9, 0.0])
    assert SVC.f(x, u)[2] == 0.0
    u_t = np.array([V1.real, V1.imag, V2.real, V2.imag, 0.05])
    assert TCSC1.f(np.array([0.04]), u_t) == [0.0]
    assert TCSC1.f(np.array([0.04]), u_t - [0, 0, 0, 0, 0.02]) == pytest.approx([-0.5])


def test_a_steady_state_on_a_limit_is_refused_by_name():
    with pytest.raises(ModelError, match=r"SVC1: the steady state is on a limit: .*R = 1 at "
                                         r"its upper limit 1"):
        SVC.initialise({"V_re": 1.0, "V_im": 0.0, "B": -1.0})
    with pytest.raises(ModelError, match="TCSC1: the steady state is on a limit: X = 0.04"):
        TCSC1.initialise({"V_re": 1.0, "V_im": 0.0, "V2_re": 1.0, "V2_im": 0.0, "X": 0.04})


def test_csvgn1_records_are_read_with_their_line(tmp_path):
    path = tmp_path / "svc.dyr"
    path.write_text("8 'CSVGN1' 1  50 0.1 0.05 0.5 0.2 0.02 0 1 0 200 /\n"
                    "9 'CSVGN1' 1  50 0.1 0.05 0.5 0.2 0.0 0 1 0 200 /\n"
                    "9 'CSVGN1' 1  50 0.1 0.05 0.5 0.2 /\n")
    first, bad_t5, short = read_dyr(path)
    kind, factory = dyr_models()["CSVGN1"]
    block = factory(first, "SVC1", 300.0, system_base_mva=100.0)
    assert kind == "facts" and block == SVC
    with pytest.raises(ModelError, match=r"svc.dyr:2: CSVGN1 T5 = 0: must be > 0"):
        factory(bad_t5, "SVC2", 300.0, system_base_mva=100.0)
    with pytest.raises(ModelError, match=r"svc.dyr:3: CSVGN1 has 5 parameters, expected 10"):
        factory(short, "SVC2", 300.0, system_base_mva=100.0)


def test_improper_lead_and_bad_ranges_are_refused():
    with pytest.raises(ModelError, match="T1: a lead with T3 = 0 is not proper"):
        CSVGN1("SVC1", 50.0, 0.1, 0.0, 0.0, 0.0, 0.02, 0.0, 1.0, 0.0, 200.0, 300.0)
    with pytest.raises(ModelError, match="RMIN"):
        CSVGN1("SVC1", 50.0, 0.0, 0.0, 0.0, 0.0, 0.02, 300.0, 1.0, 0.0, 200.0, 300.0)
    with pytest.raises(ModelError, match="x_max: must exceed x_min"):
        TCSC("TCSC1", 0.02, 0.0, 0.05, 0.04, 0.0)
