"""The library's PST exciters and stabiliser (tcscframe.grid.components) linearise as the PST
plugin's block system (plugins/tcscframe_pst/controls.py) does, at the same steady state: two
implementations of PST's smpexc, exc_dc12, exc_st3 and pss, written separately."""

from types import SimpleNamespace

import numpy as np
import pytest

from tcscframe.grid.components.pst_controls import (PSTDCExciter, PSTSimpleExciter,
                                                    PSTST3Exciter, PSTStabiliser,
                                                    pst_regulation)
from tcscframe_pst import st3
from tcscframe_pst.controls import build_controls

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


def _case(row, pss_row=None):
    exciter = {k: np.array([float(v)]) for k, v in zip(FIELDS, row)}
    exciter.update({k: np.zeros(1) for k in ("kj", "kp", "theta_p", "ki", "xl_st3", "kc",
                                              "kg")})
    pss = ({k: np.array([float(v)]) for k, v in zip(PSS_FIELDS, pss_row)} if pss_row
           else {k: np.zeros(0) for k in PSS_FIELDS})
    return SimpleNamespace(exciter=exciter, pss=pss, n_machines=1,
                           machine_index=lambda numbers: np.zeros(np.size(numbers), int))


def _library_exciter(row):
    kind, _, tr, ka, ta, tb, tc, vmax, vmin, ke, te, e1, se1, e2, se2, kf, tf = row
    if kind == 0:
        return PSTSimpleExciter("G1.exc", tr, ka, ta, tb, tc, vmax, vmin)
    return PSTDCExciter("G1.exc", kind, tr, ka, ta, tb, tc, vmax, vmin, ke, te, e1, se1, e2,
                        se2, kf, tf)


def _plugin_linearisation(controls, x):
    """A, B (columns Vt, omega, Pe, Vref, sig), C, D of the plugin's system at x."""
    a = controls.A.copy()
    if controls.sat_state.size:
        _, slope = controls.saturation(x)
        a[controls.sat_state, controls.sat_state] += slope
    columns = [controls.w_index(s, 0) for s in ("Vt", "omega", "Pe", "Vref", "sig")]
    return a, controls.B[:, columns], controls.C, controls.D[:, columns]


@pytest.mark.parametrize("pss_key", [None, "speed", "power"])
@pytest.mark.parametrize("key", sorted(ROWS))
def test_same_linearisation_as_the_pst_plugin(key, pss_key):
    row = ROWS[key]
    pss_row = PSS_ROWS.get(pss_key)
    controls = build_controls(_case(row, pss_row), ["G1"])
    exciter = _library_exciter(row)
    known = {"Efd": 2.1, "Vt": 1.03, "omega": 1.0, "Pe": 0.8}
    x_e, ports = exciter.initialise(known)
    u_e = np.array([known["Vt"], ports["Vref"], 0.0])
    je = exciter.jacobians(x_e, u_e)
    names = [f"G1.exc.{s}" for s in exciter.states]
    if pss_row:
        stabiliser = PSTStabiliser("G1.pss", *(pss_row[k] for k in (0, 2, 3, 4, 5, 6, 7, 8, 9)))
        x_p, _ = stabiliser.initialise(known)
        u_p = np.array([known[stabiliser.inputs[0]]])
        jp = stabiliser.jacobians(x_p, u_p)
        names += [f"G1.pss.{s}" for s in stabiliser.states]
    else:
        x_p, jp = np.zeros(0), None
    assert sorted(names) == sorted(controls.names)
    order = [names.index(n) for n in controls.names]

    # the library's two blocks joined (Vs of the stabiliser into the exciter) in the
    # plugin's state order; inputs Vt, omega, Pe, Vref, sig as the plugin's w columns
    ne, npss = x_e.size, x_p.size
    a = np.zeros((ne + npss, ne + npss))
    b = np.zeros((ne + npss, 5))
    a[:ne, :ne] = je.fx
    b[:ne, 0], b[:ne, 3], b[:ne, 4] = je.fu[:, 0], je.fu[:, 1], je.fu[:, 2]
    c = np.zeros((1, ne + npss))
    d = np.zeros((1, 5))
    c[:, :ne] = je.hx
    d[:, 0], d[:, 3], d[:, 4] = je.hu[:, 0], je.hu[:, 1], je.hu[:, 2]
    if jp is not None:
        column = 1 if stabiliser.inputs == ("omega",) else 2
        vs = je.fu[:, 2:3]
        a[:ne, ne:] = vs @ jp.hx
        a[ne:, ne:] = jp.fx
        b[:ne, column] += (vs @ jp.hu)[:, 0]
        b[ne:, column] = jp.fu[:, 0]
        c[:, ne:] = je.hu[:, 2:3] @ jp.hx
        d[:, column] += (je.hu[:, 2:3] @ jp.hu)[:, 0]
    a, b, c = a[np.ix_(order, order)], b[order], c[:, order]
    x = np.concatenate([x_e, x_p])[order]
    # the plugin's washout state is the speed itself (1 at rest), the library's the deviation
    if pss_row and stabiliser.inputs == ("omega",):
        x[controls.names.index("G1.pss.washout")] += 1.0
    pa, pb, pc, pd = _plugin_linearisation(controls, x)
    np.testing.assert_allclose(a, pa, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b, pb, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c, pc, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d, pd, rtol=1e-12, atol=1e-12)
    # and the library's steady state is the plugin's: its f vanishes there
    w = np.zeros(controls.B.shape[1])
    w[[controls.w_index(s, 0) for s in ("Vt", "omega", "Pe", "Vref")]] = (
        known["Vt"], known["omega"], known["Pe"], ports["Vref"])
    rate = controls.A @ x + controls.B @ w
    if controls.sat_state.size:
        rate[controls.sat_state] += controls.saturation(x)[0]
    np.testing.assert_allclose(rate, 0.0, atol=1e-10)
    np.testing.assert_allclose(controls.C @ x + controls.D @ w, known["Efd"], atol=1e-10)


def test_st3_against_the_pst_plugin():
    """exc_st3: the plugin's block system gives V_R with Efd fed back as an input and
    multiplies by V_B in the plant (st3.py); the library's block closes Efd = V_R V_B
    itself. Same F_EX, and the library's Jacobian is the plugin's with the feedback closed."""
    currents = np.array([0.1, 0.3, 0.5, 0.7, 0.8])
    f_plugin, _ = st3._regulation(currents)
    np.testing.assert_allclose([pst_regulation(i) for i in currents], f_plugin, rtol=1e-15)

    tr, ka, ta, tb, tc, kj, kp, theta, ki, xl, kc, kg = (0.0, 7.04, 0.4, 6.67, 1.0, 200, 4.37,
                                                        20, 4.83, 0.09, 1.1, 1.0)
    row = (3, 1, tr, ka, ta, tb, tc, 10, -10) + (0,) * 8
    case = _case(row)
    case.exciter.update(kj=np.array([kj]), kp=np.array([kp]), theta_p=np.array([theta]),
                        ki=np.array([ki]), xl_st3=np.array([xl]), kc=np.array([kc]),
                        kg=np.array([kg]))
    controls = build_controls(case, ["G1"])
    block = PSTST3Exciter("G1.exc", tr, ka, ta, tb, tc, kj, kp, theta, ki, xl, kc, kg)
    known = {"Efd": 2.1, "Vt": 1.03, "Ifd": 2.3, "V_re": 0.9, "V_im": 0.5014, "I_re": 0.7,
             "I_im": -0.2}
    x, ports = block.initialise(known)
    u = np.array([known.get(p, ports.get(p)) for p in block.inputs])
    j = block.jacobians(x, u)
    v = known["V_re"] + 1j * known["V_im"]
    i = known["I_re"] + 1j * known["I_im"]
    a = kp * np.exp(1j * np.deg2rad(theta))
    v_e = abs(a * v + 1j * (ki + a * xl) * i)
    v_b = v_e * st3._regulation(np.array([kc * known["Ifd"] / v_e]))[0][0]
    assert known["Efd"] == pytest.approx(x[block.states.index("VR")] * v_b, rel=1e-12)
    names = [f"G1.exc.{s}" for s in block.states]
    order = [names.index(n) for n in controls.names]
    efd_column = controls.B[:, controls.w_index("Efd", 0)]
    closed = controls.A + np.outer(efd_column, v_b * controls.C[0])
    np.testing.assert_allclose(j.fx[np.ix_(order, order)], closed, rtol=1e-12, atol=1e-12)
    for port, signal in (("Vref", "Vref"), ("Vs", "sig")):
        np.testing.assert_allclose(j.fu[order, block.inputs.index(port)],
                                   controls.B[:, controls.w_index(signal, 0)], rtol=1e-12)
    np.testing.assert_allclose(j.fu[order, block.inputs.index("Vt")],
                               controls.B[:, controls.w_index("Vt", 0)], rtol=1e-12, atol=1e-14)
