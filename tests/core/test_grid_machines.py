"""Machine blocks of tcscframe.grid.components.machines: analytic Jacobians against central
differences at loaded steady states, rest states, and each model against an independent
source (the Kundur plugin's Sauer-Pai equations, PST's mac_sub, GENROU's special cases, the
definition of S(1.0), S(1.2))."""

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.grid import DyrRecord
from tcscframe.grid.components import machines as mc
from tcscframe.grid.components.base import Block
from tcscframe.testing.components import check_block_jacobians

# Kundur 1994 Example 12.6 machine data (900 MVA), on a 100 MVA system.
KUNDUR = dict(h=6.5, d=0.5, xd=1.8, xq=1.7, xd_t=0.3, xq_t=0.55, xd_s=0.25, xl=0.2,
              td0_t=8.0, tq0_t=0.4, td0_s=0.03, tq0_s=0.05)
BASES = dict(machine_base_mva=900.0, system_base_mva=100.0)
# a loaded machine: 7 pu (system base) at 0.9 power factor lagging at 1.03 pu, 20 deg
VOLTAGE = 1.03 * np.exp(1j * np.radians(20.0))
CURRENT = np.conj((7.0 + 3.4j) / VOLTAGE)


def models():
    k = KUNDUR
    return {
        "GENCLS": mc.classical("G", k["h"], k["d"], 0.3, 0.002, **BASES),
        "two_axis": mc.two_axis("G", k["h"], k["d"], k["xd"], k["xq"], k["xd_t"], k["xq_t"],
                                k["td0_t"], k["tq0_t"], 0.0025, **BASES),
        "sauer_pai": mc.sauer_pai("G", k["h"], k["d"], k["xd"], k["xq"], k["xd_t"],
                                  k["xq_t"], k["xd_s"], 0.24, k["xl"], k["td0_t"],
                                  k["tq0_t"], k["td0_s"], k["tq0_s"], 0.0025, **BASES),
        "GENROU": mc.genrou("G", k["h"], k["d"], k["xd"], k["xq"], k["xd_t"], k["xq_t"],
                            k["xd_s"], k["xl"], k["td0_t"], k["tq0_t"], k["td0_s"],
                            k["tq0_s"], 0.1, 0.4, 0.0025, **BASES),
        "GENSAL": mc.gensal("G", k["h"], k["d"], k["xd"], 1.0, k["xd_t"], k["xd_s"], k["xl"],
                            k["td0_t"], k["td0_s"], k["tq0_s"], 0.1, 0.4, 0.0025, **BASES),
        "mac_sub": mc.mac_sub("G", k["h"], k["d"], k["xd"], k["xq"], k["xd_t"], k["xq_t"],
                              k["xd_s"], k["xl"], k["td0_t"], k["tq0_t"], k["td0_s"],
                              k["tq0_s"], 0.1, 0.4, 0.0025, **BASES),
    }


def rest(block):
    x, ports = block.initialise({"V_re": VOLTAGE.real, "V_im": VOLTAGE.imag,
                                 "I_re": CURRENT.real, "I_im": CURRENT.imag})
    u = np.array([VOLTAGE.real, VOLTAGE.imag, ports["Efd"], ports["Pm"]])
    return x, u, ports


@pytest.mark.parametrize("model", list(models()))
def test_rest_state_and_jacobians(model):
    block = models()[model]
    assert isinstance(block, Block)
    x, u, ports = rest(block)
    assert np.max(np.abs(block.f(x, u))) < 1e-10
    y = block.h(x, u)
    assert y[0] + 1j * y[1] == pytest.approx(CURRENT, abs=1e-10)
    # air-gap power = terminal power + R_a |I|^2 (machine base)
    terminal = (VOLTAGE * np.conj(CURRENT)).real * 100 / 900
    loss = block.ra * abs(CURRENT * 100 / 900) ** 2
    assert ports["Pe"] == pytest.approx(terminal + loss, rel=1e-10)
    assert ports["Qe"] == pytest.approx((VOLTAGE * np.conj(CURRENT)).imag / 9, rel=1e-10)
    assert ports["Efd"] > abs(VOLTAGE)           # a loaded, over-excited machine
    check_block_jacobians(block, x, u)
    # and off the rest state (saturation active, speed off 1)
    rng = np.random.default_rng(3)
    off_speed = np.zeros(x.size)
    off_speed[1] = 0.01
    check_block_jacobians(block, x * (1 + 0.05 * rng.standard_normal(x.size)) + off_speed,
                          u + 0.02 * rng.standard_normal(4))


def test_a_machine_in_other_flux_states_is_the_same_machine():
    """Sauer & Pai's machine rewritten in Kuiava et al.'s states (E'q, E'd, E''q, E''d), the
    Kundur plugin's: at random points the new states' rates are T times the old ones, and the
    currents and torque are unchanged (exact consequences of s_new = T s)."""
    block = models()["sauer_pai"]
    transform = np.vstack([np.eye(4)[0], np.eye(4)[2], block.aq, block.ad])
    other = block.in_coordinates(("Eq_t", "Ed_t", "Eq_st", "Ed_st"), transform)
    assert other.field_row == 0 and other.aq.tolist() == [0, 0, 1, 0]
    assert other.ad.tolist() == [0, 0, 0, 1]
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = np.concatenate([[rng.uniform(-1, 1), 1.0 + rng.uniform(-0.01, 0.01)],
                            rng.uniform(-1, 1.2, 4)])
        u = np.array([*rng.uniform(-1, 1, 2), rng.uniform(1, 3), 0.7])
        x_other = np.concatenate([x[:2], transform @ x[2:]])
        f, f_other = block.f(x, u), other.f(x_other, u)
        assert f_other[:2] == pytest.approx(f[:2], rel=1e-12, abs=1e-12)
        assert f_other[2:] == pytest.approx(transform @ f[2:], rel=1e-12, abs=1e-12)
        assert other.h(x_other, u) == pytest.approx(block.h(x, u), rel=1e-12, abs=1e-12)
    check_block_jacobians(other, x_other, u)
    with pytest.raises(ModelError, match="keep"):
        block.in_coordinates(("a", "b", "c", "d"), transform[[1, 0, 2, 3]] + 0.5)


def _pst_mac_sub_rates(k, s, i_d, i_q, efd, s10, s12):
    """PST's mac_sub.m written out with mac_pot's constants m6..m15 (x''q = x''d), states
    (E'q, psi_kd, E'd, psi_kq): the flux rates and psi''d, psi''q."""
    xd, xq, xdt, xqt, xdst, xl = k["xd"], k["xq"], k["xd_t"], k["xq_t"], k["xd_s"], k["xl"]
    xqst = xdst
    m8 = xdt - xl
    m9 = (xdst - xl) / m8
    m7 = (xd - xdt) * m9
    m10 = (xdt - xdst) / m8
    m6 = (xd - xdt) / m8 * m10
    m13 = xqt - xl
    m14 = (xqst - xl) / m13
    m12 = (xq - xqt) * m14
    m15 = (xqt - xqst) / m13
    m11 = (xq - xqt) / m13 * m15
    eq_t, psi_kd, ed_t, psi_kq = s
    # E_Isat through (0.8, 0.8), (1, 1 + S(1.0)), (1.2, 1.2 (1 + S(1.2))) above E'q = 0.8
    a, b, c = np.linalg.solve([[0.64, 0.8, 1], [1, 1, 1], [1.44, 1.2, 1]],
                              [0.8, 1 + s10, 1.2 * (1 + s12)])
    e_isat = a * eq_t ** 2 + b * eq_t + c if eq_t >= 0.8 else eq_t
    fldcur = e_isat + m6 * (eq_t - psi_kd) + m7 * i_d
    rates = np.array([(efd - fldcur) / k["td0_t"],
                      (-psi_kd + eq_t - m8 * i_d) / k["td0_s"],
                      (-ed_t - m11 * (ed_t - psi_kq) - m12 * i_q) / k["tq0_t"],
                      (ed_t - psi_kq - m13 * i_q) / k["tq0_s"]])
    return rates, m9 * eq_t + m10 * psi_kd, m14 * ed_t + m15 * psi_kq


def test_mac_sub_is_pst_mac_sub_written_out():
    k = KUNDUR
    block = models()["mac_sub"]
    rng = np.random.default_rng(11)
    for _ in range(5):
        s = rng.uniform(0.5, 1.3, 4)
        x = np.concatenate([[rng.uniform(-1, 1), 1.0], s])
        u = np.array([*rng.uniform(-1, 1, 2), rng.uniform(1, 3), 0.7])
        current = complex(*block.h(x, u)[:2]) * 100 / 900
        i = current * 1j * np.exp(-1j * x[0])
        rates, psi_d, psi_q = _pst_mac_sub_rates(k, s, i.real, i.imag, u[2], 0.1, 0.4)
        assert block.f(x, u)[2:] == pytest.approx(rates, rel=1e-12, abs=1e-12)
        # PST's swing: 2H omega' = P_m - T_e - D (omega - 1), T_e = psi''d iq - psi''q id
        x[1] = 1.01
        current = complex(*block.h(x, u)[:2]) * 100 / 900
        i = current * 1j * np.exp(-1j * x[0])
        te = psi_d * i.imag - psi_q * i.real
        assert block.f(x, u)[1] == pytest.approx((0.7 - te - 0.5 * 0.01) / 13.0, rel=1e-12)
        # PST's subtransient fluxes: psi''d = E''q, psi''q = -E''d
        assert block.aq @ s == pytest.approx(psi_d, rel=1e-12)
        assert -block.ad @ s == pytest.approx(psi_q, rel=1e-12)


def test_mac_tra_and_mac_em_are_pst_written_out():
    """PST's mac_tra.m: T'do E'q' = Efd - E_Isat(E'q) - (xd - x'd) id, T'qo E'd' = -E'd +
    (xq - x'q) iq with x'q = x'd, psi''d = E'q, psi''q = -E'd behind x'd; mac_em.m: |E'|
    behind x'd; both with PST's constant-torque swing."""
    k = KUNDUR
    tra = mc.mac_tra("G", k["h"], k["d"], k["xd"], k["xq"], k["xd_t"], k["td0_t"], 0.0,
                     0.1, 0.4, 0.0025, **BASES)
    assert (tra.xd2, tra.xq2, tra.swing) == (k["xd_t"], k["xd_t"], "torque")
    a, b, c = mc.pst_saturation(0.1, 0.4)
    rng = np.random.default_rng(13)
    for _ in range(3):
        s = rng.uniform(0.6, 1.3, 2)
        x = np.concatenate([[rng.uniform(-1, 1), 1.0], s])
        u = np.array([*rng.uniform(-1, 1, 2), rng.uniform(1, 3), 0.7])
        i = complex(*tra.h(x, u)[:2]) * 100 / 900 * 1j * np.exp(-1j * x[0])
        e_isat = a * s[0] ** 2 + b * s[0] + c if s[0] >= 0.8 else s[0]
        expected = [(u[2] - e_isat - (k["xd"] - k["xd_t"]) * i.real) / k["td0_t"],
                    (-s[1] + (k["xq"] - k["xd_t"]) * i.imag) / 999.0]
        assert tra.f(x, u)[2:] == pytest.approx(expected, rel=1e-12, abs=1e-12)
        te = s[0] * i.imag + s[1] * i.real          # psi''d iq - psi''q id
        assert tra.h(x, u)[4] == pytest.approx(te, rel=1e-12)
    em = mc.mac_em("G", k["h"], k["d"], k["xd_t"], 0.0025, **BASES)
    x, u, ports = rest(em)
    assert ports["Efd"] == pytest.approx(abs(VOLTAGE + (0.0025 + 0.3j) * CURRENT * 100 / 900),
                                         rel=1e-12)
    assert em.swing == "torque" and em.states == ("delta", "omega")


def test_genrou_saturation_through_its_two_points_at_open_circuit():
    """At open circuit psi'' = E'q = V and X_ad I_fd = E'q (1 + S_e(E'q)): the field voltage
    at rest is 1 + S(1.0) at 1 pu and 1.2 (1 + S(1.2)) at 1.2 pu (the definition)."""
    for name in ("GENROU", "GENSAL"):
        block = models()[name]
        for v, expected in ((1.0, 1.1), (1.2, 1.2 * 1.4)):
            _, ports = block.initialise({"V_re": v, "V_im": 0.0, "I_re": 0.0, "I_im": 0.0})
            assert ports["Efd"] == pytest.approx(expected, rel=1e-10)
            assert ports["Ifd"] == pytest.approx(expected, rel=1e-10)


def test_gensal_is_genrou_without_transient_q_axis():
    """GENROU with X'q = Xq has a q-axis transient EMF that decays alone (E'd' = -E'd/T'qo)
    and a subtransient EMF E''d = -k psi_2q obeying GENSAL's q-axis equation: at any point
    with E'd = 0 both give the same rates and currents."""
    k = KUNDUR
    sal = mc.gensal("G", 6.5, 0.5, k["xd"], 1.0, k["xd_t"], k["xd_s"], k["xl"], k["td0_t"],
                    k["td0_s"], k["tq0_s"], 0.0, 0.0, 0.0025, **BASES)
    rou = mc.genrou("G", 6.5, 0.5, k["xd"], 1.0, k["xd_t"], 1.0, k["xd_s"], k["xl"],
                    k["td0_t"], 0.7, k["td0_s"], k["tq0_s"], 0.0, 0.0, 0.0025, **BASES)
    rng = np.random.default_rng(5)
    for _ in range(5):
        eq, psi, eds = rng.uniform(0.3, 1.2, 3)
        psi_2q = -eds / -rou.ad[3]
        u = np.array([*rng.uniform(-1, 1, 2), 2.0, 0.7])
        x_sal = np.array([0.3, 1.0, eq, psi, eds])
        x_rou = np.array([0.3, 1.0, eq, psi, 0.0, psi_2q])
        assert rou.ad @ x_rou[2:] == pytest.approx(eds)
        assert sal.h(x_sal, u) == pytest.approx(rou.h(x_rou, u), rel=1e-12, abs=1e-12)
        f_sal, f_rou = sal.f(x_sal, u), rou.f(x_rou, u)
        assert f_sal[:4] == pytest.approx(f_rou[:4], rel=1e-12, abs=1e-12)
        assert f_sal[4] == pytest.approx(rou.ad @ f_rou[2:], rel=1e-12, abs=1e-12)


def test_classical_machine_is_a_constant_emf_behind_its_reactance():
    block = models()["GENCLS"]
    x, u, ports = rest(block)
    emf = VOLTAGE + (0.002 + 0.3j) * CURRENT * 100 / 900
    assert ports["Efd"] == pytest.approx(abs(emf), rel=1e-12)
    assert x[0] == pytest.approx(np.angle(emf), rel=1e-12)


def record(model, values, line=7):
    return DyrRecord("case.dyr", line, 1, model, "1", np.array(values, float))


GENROU_VALUES = [8.0, 0.03, 0.4, 0.05, 6.5, 0.0, 1.8, 1.7, 0.3, 0.55, 0.25, 0.2, 0.1, 0.4]


def test_dyr_records_build_the_models():
    block = mc.DYR_MODELS["GENROU"](record("GENROU", GENROU_VALUES), "G1", 900.0,
                                    source_impedance=0.0025 + 0.25j)
    reference = models()["GENROU"]
    x, u, _ = rest(reference)
    assert block.f(x, u) == pytest.approx(reference.f(x, u), rel=1e-14)
    sal = mc.DYR_MODELS["GENSAL"](record("GENSAL", [8.0, 0.03, 0.05, 6.5, 0.5, 1.8, 1.0, 0.3,
                                                    0.25, 0.2, 0.1, 0.4]), "G1", 900.0,
                                  source_impedance=0.0025 + 0.25j)
    assert sal.f(x[:5], u) == pytest.approx(models()["GENSAL"].f(x[:5], u), rel=1e-14)
    cls = mc.DYR_MODELS["GENCLS"](record("GENCLS", [6.5, 0.5]), "G1", 900.0,
                                  source_impedance=0.002 + 0.3j)
    assert cls.f(x[:2], u) == pytest.approx(models()["GENCLS"].f(x[:2], u), rel=1e-14)


@pytest.mark.parametrize("model, values, message", [
    ("GENROU", GENROU_VALUES[:-1], "takes 14 parameters"),
    ("GENROU", GENROU_VALUES[:4] + [0.0] + GENROU_VALUES[5:], "H = 0 must be > 0"),
    ("GENROU", GENROU_VALUES[:8] + [0.2] + GENROU_VALUES[9:], "X'd = 0.2 must exceed X''d"),
    ("GENROU", GENROU_VALUES[:12] + [0.3, 0.2], r"S\(1.2\) > 1.2 S\(1.0\)"),
    ("GENCLS", [5.0, -1.0], "D = -1 must be >= 0"),
])
def test_dyr_record_errors_name_file_line_and_parameter(model, values, message):
    with pytest.raises(ModelError, match=rf"^case\.dyr:7: {model} for G1.*{message}") as info:
        mc.DYR_MODELS[model](record(model, values), "G1", 900.0, source_impedance=0.3j)
    assert "\n" not in str(info.value)
