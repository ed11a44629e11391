"""Dynamic model of the Kundur two-area plant: initialisation, sizes, spectra against Kundur
(1994) and the paper (Kuiava et al. 2007)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tcscframe import OperatingPoint
from tcscframe.errors import ModelError
from tcscframe.analysis.modal import electromechanical_modes
from tcscframe.registry import get_registry
from tcscframe_kundur import data

PAPER_CASES = {
    "base": (1.0, 1.0), "case-2": (1.1, 1.1), "case-3": (0.9, 0.9),
    "case-4": (1.1, 0.9), "case-5": (0.9, 1.1),
}
#: Kundur (1994) Table E12.3 conditions: constant field voltage, P constant current, Q constant
#: impedance, no TCSC. ``mechanical_input="torque"`` is Kundur's linearisation (Delta Tm = 0).
KUNDUR_E12_3 = dict(variant="full", field_voltage="constant", tcsc_compensation=0.0,
                    mechanical_input="torque",
                    load_model={"p": {"impedance": 0.0, "current": 1.0}, "q": {"impedance": 1.0}})


def plant(**parameters):
    return get_registry().create("plant", "kundur-two-area", parameters)


def linearise(kundur, op):
    equilibrium = kundur.equilibrium(op)
    return get_registry().create("lineariser", "analytic").linearise(kundur, equilibrium)


def case(name):
    l7, l9 = PAPER_CASES[name]
    return OperatingPoint(name, {"loads": {"L7": {"p": l7, "q": l7}, "L9": {"p": l9, "q": l9}}})


def test_design_model_has_23_states_named_as_in_the_paper():
    kundur = plant()
    assert len(kundur.state_names) == 23  # 3 x (6 + AVR) + TCSC + washout
    assert not any(name.startswith("G3.") for name in kundur.state_names)
    assert kundur.input_names == ("Xsup",)
    assert kundur.output_names == ("Ptie_washout",)
    assert plant(washout=False).output_names == ("Ptie",)
    assert len(plant(field_voltage="constant").state_names) == 20


def test_design_and_full_share_inputs_and_outputs():
    design, full = plant(), plant(variant="full")
    assert (design.input_names, design.output_names) == (full.input_names, full.output_names)
    assert len(full.state_names) == 4 * 7 - 1 + 2  # reference machine's angle dropped
    assert "G3.delta" not in full.state_names and "G3.omega" in full.state_names


@pytest.mark.parametrize("parameters", [
    {}, {"variant": "full"}, {"field_voltage": "constant", "washout": False},
    {"load_model": {"p": {"impedance": 0.2, "current": 0.3, "power": 0.5},
                    "q": {"current": 1.0, "impedance": 0.0}}},
    {"infinite_bus": "G1", "inputs": ["Xsup", "Xref"], "outputs": ["Ptie", "Ptie_washout"]},
    {"variant": "full", "reference_machine": "G2", "mechanical_input": "torque"},
    {"tcsc_compensation": 0.0},
    {"exciter_gain": {"G1": 100.0}, "exciter_time_constant": {"G2": 0.05}},
])
@pytest.mark.parametrize("name", ["base", "case-5"])
def test_equilibrium_is_a_rest_point_to_machine_precision(parameters, name):
    kundur = plant(**parameters)
    eq = kundur.equilibrium(case(name))
    bound = kundur.at(eq)
    # f has terms up to Ke/Te = 2e4 times a voltage: rounding of 1e-16 relative gives ~1e-12.
    # g is the power flow's own current balance: it is as small as the power flow's tolerance
    # (1e-10 pu) lets it be.
    assert np.max(np.abs(bound.f(eq.x, eq.z, eq.u))) < 1e-15 * 2e4 * 100
    assert np.max(np.abs(bound.g(eq.x, eq.z, eq.u))) < 1e-10
    assert np.allclose(eq.y[[n == "Ptie_washout" for n in kundur.output_names]], 0.0)


def test_unbound_plant_says_how_to_bind():
    kundur = plant()
    with pytest.raises(ModelError, match=r"plant\.at"):
        kundur.f(np.zeros(23), np.zeros(26), np.zeros(1))


def test_unbound_plant_refuses_and_bound_ones_stay():
    kundur = plant()
    base = kundur.equilibrium(OperatingPoint("base"))
    stressed = kundur.equilibrium(case("case-2"))
    with pytest.raises(ModelError, match="not bound to an operating point"):
        kundur.g(base.x, base.z, base.u)
    bound_base, bound_stressed = kundur.at(base), kundur.at(stressed)
    assert np.max(np.abs(bound_stressed.g(stressed.x, stressed.z, stressed.u))) < 1e-10
    assert np.max(np.abs(bound_base.g(base.x, base.z, base.u))) < 1e-10
    # the base point is no rest point of the case-2 setpoints: binding matters
    assert np.max(np.abs(bound_stressed.g(base.x, base.z, base.u))) > 1e-3


def test_jacobians_follow_the_equilibrium_they_are_given():
    """The bound copy is kept between calls with one equilibrium's diagnostics; another
    equilibrium (or a perturbed plant) gets its own, as a fresh plant would."""
    kundur = plant(variant="full")
    base = kundur.equilibrium(OperatingPoint("base"))
    stressed = kundur.equilibrium(case("case-2"))
    assert kundur.at(base) is kundur.at(base)
    assert kundur.at(stressed) is not kundur.at(base)
    perturbed = kundur.at(base).perturbed({"loads": {"L7": {"p": 1.1}}})
    for point in (base, stressed, base):
        for model in (kundur, perturbed):
            reused = model.jacobians(point)
            fresh = plant(variant="full").jacobians(point)
            assert all(np.array_equal(reused[key], fresh[key]) for key in fresh)
    # the stressed setpoints' Jacobian is not the base one's
    assert not np.array_equal(kundur.jacobians(stressed)["gz"], kundur.jacobians(base)["gz"])


def test_full_model_has_no_zero_eigenvalue():
    model = linearise(plant(variant="full"), OperatingPoint("base"))
    eigenvalues = np.linalg.eigvals(model.A)
    assert np.min(np.abs(eigenvalues)) > 1e-2
    # With constant torque and no damping the uniform-speed mode is a true zero: the check
    # above is not vacuous.
    torque = linearise(plant(variant="full", mechanical_input="torque"), OperatingPoint("b"))
    assert np.min(np.abs(np.linalg.eigvals(torque.A))) < 1e-8


def test_open_loop_modes_match_kundur_table_e12_3():
    # Kundur (1994), Table E12.3: inter-area -0.111 +/- j3.43 (3.23 %), local -0.492 +/- j6.82
    # (7.19 %) and -0.506 +/- j7.02 (7.19 %). Ours: 3.58 %, 8.52 % and 8.41 %. The inter-area
    # mode (the one the design is about) is held to half a point of the book; the local modes'
    # damping is 1.2-1.3 points above the book's (neglected saturation, docs/kundur.md),
    # so they are held to 1.5 points, and every mode's damping and frequency are held to
    # 1e-9 of numpy's eigenvalues of A (a second computation of the same numbers).
    model = linearise(plant(**KUNDUR_E12_3), OperatingPoint("base"))
    modes = electromechanical_modes(model)
    assert [m.kind for m in modes].count("inter-area") == 1
    assert {m.kind for m in modes} == {"inter-area", "local-area-1", "local-area-2"}
    published = sorted([complex(-0.111, 3.43), complex(-0.492, 6.82), complex(-0.506, 7.02)],
                       key=lambda s: s.imag)
    assert len(modes) == 3
    eigenvalues = np.linalg.eigvals(np.asarray(model.A, float))
    for ours, book, tolerance in zip(modes, published, (0.005, 0.015, 0.015)):
        assert ours.imag == pytest.approx(book.imag, rel=0.02)
        assert ours.damping_ratio == pytest.approx(-book.real / abs(book), abs=tolerance)
        s = eigenvalues[np.argmin(np.abs(eigenvalues - complex(ours.real, ours.imag)))]
        assert ours.damping_ratio == pytest.approx(-s.real / abs(s), abs=1e-9)
        assert ours.frequency_hz == pytest.approx(abs(s.imag) / (2 * np.pi), abs=1e-9)
        assert abs(s - complex(ours.real, ours.imag)) < 1e-9
    assert modes[0].kind == "inter-area"


@pytest.mark.parametrize("name", list(PAPER_CASES))
def test_open_loop_pattern_of_the_paper(name):
    # Paper, Fig. 5: local modes damped > 5 % at every point; the inter-area mode is the
    # least damped (below 5 %). Checked on the full model (generator 3 modelled).
    modes = electromechanical_modes(linearise(plant(variant="full"), case(name)))
    kinds = [m.kind for m in modes]
    assert kinds.count("inter-area") == 1
    inter = modes[kinds.index("inter-area")]
    assert inter.damping_ratio < 0.05
    assert all(m.damping_ratio > 0.05 for m in modes if m.kind != "inter-area")
    assert 0.5 < inter.frequency_hz < 0.9


def test_design_model_modes_are_classified():
    modes = electromechanical_modes(linearise(plant(), OperatingPoint("base")))
    assert sorted(m.kind for m in modes) == ["inter-area", "local-area-1", "local-area-2"]


def test_perturbed_scales_the_loads_of_the_current_point():
    kundur = plant()
    eq = kundur.equilibrium(case("case-2"))
    bound = kundur.at(eq)
    stepped = bound.perturbed({"loads": {"L7": {"p": 1.1}}})
    assert stepped.setpoints.load_p[0] == pytest.approx(1.1 * 1.1 * 9.67)
    assert stepped.setpoints.load_p[1] == pytest.approx(bound.setpoints.load_p[1])
    # the old algebraic solution no longer balances bus 7's currents
    mismatch = stepped.g(eq.x, eq.z, eq.u)
    bus7 = [stepped.algebraic_names.index(n) for n in ("V7.re", "V7.im")]
    assert np.max(np.abs(mismatch[bus7])) > 0.5
    with pytest.raises(ModelError, match="invalid plant change"):
        bound.perturbed({"loads": {"L8": {"p": 1.1}}})


def test_tcsc_limits_clamp_with_anti_windup():
    kundur = plant(tcsc_limits=(0.9, 1.1))
    eq = kundur.equilibrium(OperatingPoint("base"))
    bound = kundur.at(eq)
    ix = kundur.state_names.index("TCSC.X")
    x = eq.x.copy()
    x[ix] = 1.1 * eq.x[ix]
    assert bound.f(x, eq.z, [0.5])[ix] == 0.0       # at the upper limit, pushed outwards
    assert bound.f(x, eq.z, [-0.5])[ix] < 0.0       # allowed back inside
    inside = bound.f(eq.x, eq.z, [0.001])[ix]
    assert inside == pytest.approx(0.001 / 0.01)


def test_supplementary_signal_raises_tie_line_flow_transiently():
    # More series capacitance (positive Xsup) lowers the corridor impedance: at fixed angles,
    # the flow through the TCSC increases (the sign the damping controller relies on).
    model = linearise(plant(washout=False), OperatingPoint("base"))
    ix = model.state_names.index("TCSC.X")
    assert model.C[0, ix] > 0.0
    assert model.B[ix, 0] == pytest.approx(100.0)


@settings(max_examples=12, deadline=None)
@given(l7=st.floats(0.85, 1.15), l9=st.floats(0.85, 1.15),
       p_shares=st.tuples(st.floats(0, 1), st.floats(0, 1)),
       variant=st.sampled_from(["design", "full"]))
def test_any_nearby_point_is_a_rest_point_and_jacobians_agree(l7, l9, p_shares, variant):
    impedance = p_shares[0]
    current = (1.0 - impedance) * p_shares[1]
    load_model = {"p": {"impedance": impedance, "current": current,
                        "power": 1.0 - impedance - current}}
    kundur = plant(variant=variant, load_model=load_model)
    op = OperatingPoint("p", {"loads": {"L7": {"p": l7, "q": l7}, "L9": {"p": l9, "q": l9}}})
    eq = kundur.equilibrium(op)
    bound = kundur.at(eq)
    assert np.max(np.abs(bound.f(eq.x, eq.z, eq.u))) < 2e-9
    assert np.max(np.abs(bound.g(eq.x, eq.z, eq.u))) < 1e-10
    analytic = get_registry().create("lineariser", "analytic").linearise(kundur, eq)
    numeric = get_registry().create("lineariser", "central-difference").linearise(kundur, eq)
    assert np.linalg.norm(analytic.A - numeric.A) < 1e-6 * np.linalg.norm(analytic.A)


def test_paper_operating_points_are_the_five_cases():
    from tcscframe_kundur.data import PAPER_OPERATING_POINTS

    assert set(PAPER_OPERATING_POINTS) == set(PAPER_CASES)
    for name, (l7, l9) in PAPER_CASES.items():
        loads = PAPER_OPERATING_POINTS[name]["loads"]
        assert (loads["L7"]["p"], loads["L9"]["q"]) == (l7, l9)


def _kuiava_flux_rates(m, eq, ed, eqs, eds, i_d, i_q, efd):
    """(E'q', E'd', E''q', E''d') as Kuiava et al. 2007 eqs. (2)-(9) write Sauer & Pai's
    sixth-order machine (docs/kundur.md section 3), term by term."""
    dl, ql = m.xd_transient - m.xl, m.xq_transient - m.xl
    deq = (-(m.xd - m.xl) / dl * eq + (m.xd - m.xd_transient) / dl * eqs
           - (m.xd - m.xd_transient) * (m.xd_subtransient - m.xl) / dl * i_d
           + efd) / m.td0_transient
    ded = (-(m.xq - m.xl) / ql * ed + (m.xq - m.xq_transient) / ql * eds
           + (m.xq - m.xq_transient) * (m.xq_subtransient - m.xl) / ql * i_q) / m.tq0_transient
    deqs = ((-eqs + eq - (m.xd_transient - m.xd_subtransient) * i_d) / m.td0_subtransient
            + (m.xd_subtransient - m.xl) / dl * deq)
    deds = ((-eds + ed + (m.xq_transient - m.xq_subtransient) * i_q) / m.tq0_subtransient
            + (m.xq_subtransient - m.xl) / ql * ded)
    return deq, ded, deqs, deds


def test_flux_matrices_are_the_written_equations():
    # The plant's machines are the library's Sauer & Pai machine in the paper's states; their
    # flux matrices must give Kuiava's equations written out, for any values (random, seeded,
    # non-default data with X''q != X''d).
    from tcscframe_kundur.data import MachineData
    from tcscframe_kundur.machines import machine_set

    machine = MachineData(xd_subtransient=0.23, xq_transient=0.6, td0_subtransient=0.04)
    ms = machine_set(["G1"], machine)
    values = np.random.default_rng(3).normal(size=(7, 5))
    matrix_form = (ms.M[0] @ values[:4] + ms.N[0] @ values[4:6]
                   + np.outer(ms.F[0], values[6]))
    written = np.vstack(_kuiava_flux_rates(machine, *values))
    assert np.allclose(matrix_form, written, rtol=1e-13, atol=1e-13)
    # E''d and E''q are states of their own, the stator reactances the data's
    assert ms.emf_slots() == (np.array([3]), np.array([2]))
    assert (ms.xd2[0], ms.xq2[0], ms.ra[0]) == (0.23, machine.xq_subtransient, machine.ra)


#: Kundur (1994), Example 12.6, written here from the book (not from the plugin's data): lines
#: (from, to, km, circuits) with r, x, b per km on 100 MVA; step-up transformers of 0.15 pu on
#: the 900 MVA machine rating; shunt capacitors at buses 7 and 9 (MVAr at 1 pu).
BOOK_LINES = ((5, 6, 25.0, 1), (6, 7, 10.0, 1), (7, 8, 110.0, 2), (8, 9, 110.0, 2),
              (9, 10, 10.0, 1), (10, 11, 25.0, 1))
BOOK_LINE_PER_KM = (0.0001, 0.001, 0.00175)
BOOK_TRANSFORMERS = ((1, 5), (2, 6), (3, 11), (4, 10))
BOOK_SHUNTS_MVAR = {7: 200.0, 9: 350.0}


def _book_admittance(x_tcsc):
    """The 11-bus admittance matrix (pi lines, parallel circuits combined), the TCSC's
    capacitive reactance ``x_tcsc`` in series with the bus 7-8 double circuit; and the series
    admittance of that compensated branch."""
    Y = np.zeros((11, 11), complex)

    def branch(a, b, series, charging=0.0):
        i, k = a - 1, b - 1
        Y[i, i] += series + 0.5j * charging
        Y[k, k] += series + 0.5j * charging
        Y[i, k] -= series
        Y[k, i] -= series

    for a, b in BOOK_TRANSFORMERS:
        branch(a, b, 1 / (1j * 0.15 * 100 / 900))
    r, x, b_c = BOOK_LINE_PER_KM
    compensated = None
    for a, b, km, circuits in BOOK_LINES:
        z = (r + 1j * x) * km / circuits
        if (a, b) == (7, 8):
            compensated = 1 / (z - 1j * x_tcsc)
            branch(a, b, compensated, b_c * km * circuits)
        else:
            branch(a, b, 1 / z, b_c * km * circuits)
    for bus, mvar in BOOK_SHUNTS_MVAR.items():
        Y[bus - 1, bus - 1] += 1j * mvar / 100
    return Y, compensated


def _sauer_pai_machine(m, delta, terminal, omega, eq, ed, eqs, eds, i_d, i_q, efd):
    """The two-axis subtransient machine as Sauer & Pai (1998) write it, section 6.6, with the
    damper fluxes psi1d, psi2q as states: the stator residuals, the air-gap torque and the
    derivatives of (E'q, E'd, E''q, E''d), E''q = psi''d and E''d = -psi''q (the plant's
    states) differentiated through psi''d, psi''q = the book's eqs. (6.114)-(6.115)."""
    xl = m.xl
    dd, dq = m.xd_transient - xl, m.xq_transient - xl
    # psi''d = (X''d - Xl)/(X'd - Xl) E'q + (X'd - X''d)/(X'd - Xl) psi1d, solved for psi1d
    psi1d = (eqs - (m.xd_subtransient - xl) / dd * eq) * dd / (m.xd_transient - m.xd_subtransient)
    # psi''q = -(X''q - Xl)/(X'q - Xl) E'd + (X'q - X''q)/(X'q - Xl) psi2q, psi''q = -E''d
    psi2q = (-eds + (m.xq_subtransient - xl) / dq * ed) * dq / (m.xq_transient - m.xq_subtransient)
    deq = (-eq - (m.xd - m.xd_transient) * (
        i_d - (m.xd_transient - m.xd_subtransient) / dd ** 2 * (psi1d + dd * i_d - eq))
        + efd) / m.td0_transient
    dpsi1d = (-psi1d + eq - dd * i_d) / m.td0_subtransient
    ded = (-ed + (m.xq - m.xq_transient) * (
        i_q - (m.xq_transient - m.xq_subtransient) / dq ** 2 * (psi2q + dq * i_q + ed))
        ) / m.tq0_transient
    dpsi2q = (-psi2q - ed - dq * i_q) / m.tq0_subtransient
    deqs = (m.xd_subtransient - xl) / dd * deq + (m.xd_transient - m.xd_subtransient) / dd * dpsi1d
    deds = -(-(m.xq_subtransient - xl) / dq * ded
             + (m.xq_transient - m.xq_subtransient) / dq * dpsi2q)
    # stator without transients, omega = 1 (6.116 with d/dt psi = 0): psi_d = -X''d Id +
    # psi''d, psi_q = -X''q Iq + psi''q; 0 = Rs Id + psi_q + Vd, 0 = Rs Iq - psi_d + Vq
    dq_voltage = terminal * np.exp(-1j * (delta - np.pi / 2))     # eq. (7.30)
    psi_d, psi_q = -m.xd_subtransient * i_d + eqs, -m.xq_subtransient * i_q - eds
    stator_d = m.ra * i_d + psi_q + dq_voltage.real
    stator_q = m.ra * i_q - psi_d + dq_voltage.imag
    torque = psi_d * i_q - psi_q * i_d
    return -stator_d, -stator_q, torque, (deq, ded, deqs, deds)


def _written_out(bound, x, z, u):
    """f, g, h of the Kundur plant from an independent formulation: the machines as Sauer &
    Pai write them (damper fluxes, :func:`_sauer_pai_machine`), the network's admittance
    matrix from the book's data (:func:`_book_admittance`), the ZIP loads from their
    definition ``S(V) = P0 (p_z v^2 + p_i v + p_p) + j Q0 (q_z v^2 + q_i v + q_p)``. Only the
    state layout (``unpack``, indices) and the operating point's setpoints come from the
    plant."""
    p, sp, m = bound.parameters, bound.setpoints, bound.parameters.machine
    s = bound.unpack(x, z, u)
    n, ix = len(bound.machines), bound.index
    stator_d, stator_q, torque_e, rates = _sauer_pai_machine(
        m, s["delta"], s["V"][bound.machine_bus], s["omega"], s["Eq_t"], s["Ed_t"],
        s["Eq_st"], s["Ed_st"], s["Id"], s["Iq"], s["Efd"])
    g = np.zeros(len(bound.algebraic_names))
    g[0:2 * n:2], g[1:2 * n:2] = stator_d, stator_q
    Y, compensated = _book_admittance(s["X_eff"])
    injection = -(Y @ s["V"])
    injection[bound.machine_bus] += (m.rating_mva / 100.0) * (s["Id"] + 1j * s["Iq"]) \
        * np.exp(1j * (s["delta"] - np.pi / 2))
    v = s["V"][bound.load_bus]
    ratio = np.abs(v) / sp.load_v0
    lm = p.load_model
    power = sp.load_p * (lm.p.impedance * ratio ** 2 + lm.p.current * ratio + lm.p.power) \
        + 1j * sp.load_q * (lm.q.impedance * ratio ** 2 + lm.q.current * ratio + lm.q.power)
    injection[bound.load_bus] -= np.conj(power / v)
    columns = bound.bus_column[bound.free_buses]
    g[columns], g[columns + 1] = (injection[bound.free_buses].real,
                                  injection[bound.free_buses].imag)
    f = np.zeros(len(bound.state_names))
    omega = s["omega"]
    frame = omega[bound.reference_index] if bound.reference_index is not None else 1.0
    f[ix["delta"][bound.has_delta]] = (2 * np.pi * 60 * (omega - frame))[bound.has_delta]
    torque_m = sp.mechanical / omega if p.mechanical_input == "power" else sp.mechanical
    inertia = np.array([data.GENERATORS[n]["inertia_s"] for n in bound.machines])
    f[ix["omega"]] = (torque_m - torque_e - m.damping * (omega - 1.0)) / (2 * inertia)
    for name, rate in zip(("Eq_t", "Ed_t", "Eq_st", "Ed_st"), rates):
        f[ix[name]] = rate
    if p.field_voltage == "exciter":
        f[ix["Efd"]] = (bound.exciter_gain * (sp.voltage_reference
                                              - np.abs(s["V"][bound.machine_bus]))
                        - s["Efd"]) / bound.exciter_time_constant
    f[bound.ix_tcsc] = (s["inputs"]["Xref"] + s["inputs"]["Xsup"] - s["X"]) \
        / p.tcsc_time_constant
    v7, v8 = s["V"][6], s["V"][7]
    p_tie = float((v7 * np.conj(compensated * (v7 - v8))).real)
    if bound.ix_washout is not None:
        f[bound.ix_washout] = (p_tie - x[bound.ix_washout]) / p.washout_time_constant
    h = [p_tie - x[bound.ix_washout] if name == "Ptie_washout" else p_tie
         for name in bound.output_names]
    return f, g, np.array(h)


@pytest.mark.parametrize("parameters", [
    {}, {"variant": "full", "inputs": ["Xsup", "Xref"], "outputs": ["Ptie_washout", "Ptie"]},
    {"variant": "full", "reference_machine": "G2", "field_voltage": "constant",
     "washout": False, "mechanical_input": "torque", "tcsc_limits": [0.5, 2.0],
     "machine": {"xd_subtransient": 0.23, "ra": 0.01},
     "load_model": {"p": {"impedance": 0.3, "current": 0.3, "power": 0.4},
                    "q": {"impedance": 0.0, "current": 1.0}}}])
def test_residuals_are_the_written_equations_away_from_equilibrium(parameters):
    kundur = plant(**parameters)
    eq = kundur.equilibrium(case("case-4"))
    bound = kundur.at(eq)
    rng = np.random.default_rng(11)
    for _ in range(4):
        # a few per cent off the rest point in every variable: no term vanishes there
        x = eq.x * (1 + 0.03 * rng.standard_normal(eq.x.size))
        z = eq.z * (1 + 0.03 * rng.standard_normal(eq.z.size))
        u = eq.u + 0.02 * rng.standard_normal(eq.u.size)
        for fast, written in zip((bound.f(x, z, u), bound.g(x, z, u), bound.h(x, z, u)),
                                 _written_out(bound, x, z, u)):
            assert fast.shape == written.shape
            assert np.allclose(fast, written, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("x_tcsc", [0.0, 0.044, -0.02])
def test_dense_admittance_matrix_is_the_sparse_one(x_tcsc):
    network = plant().network
    assert np.array_equal(network.dense_admittance_matrix(x_tcsc),
                          network.admittance_matrix(x_tcsc).toarray())
