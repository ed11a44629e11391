"""Equilibrium of a PST-case plant: load flow, machines, exciters, stabilisers and
turbine-governors at rest."""

from __future__ import annotations

import numpy as np

from tcscframe.errors import ModelError
from tcscframe.grid.loads import ZipLoads, ZipShares
from tcscframe.types import Equilibrium

from .case import remove_lines
from .network import solve_load_flow


def load_fractions(plant) -> ZipShares:
    """Per bus ZIP shares of P and of Q: the constant-power and constant-current shares of
    ``load_con`` (or of the ``load_model`` override), the rest constant impedance (buses not
    listed are constant impedance, as in PST)."""
    case, n = plant.case, plant.case.n_buses
    shares = {key: np.zeros(n) for key in ("pp", "pi", "qp", "qi")}
    model = plant.parameters.overrides.load_model
    if model is not None:
        shares["pp"][:], shares["pi"][:] = model.p.power, model.p.current
        shares["qp"][:], shares["qi"][:] = model.q.power, model.q.current
        return ZipShares.with_impedance_rest(shares["pp"], shares["pi"], shares["qp"],
                                             shares["qi"])
    if len(case.load["bus"]):
        rows = case.bus_index(case.load["bus"])
        shares["pp"][rows], shares["pi"][rows] = case.load["p_power"], case.load["p_current"]
        shares["qp"][rows], shares["qi"][rows] = case.load["q_power"], case.load["q_current"]
    return ZipShares.with_impedance_rest(shares["pp"], shares["pi"], shares["qp"], shares["qi"])


def solve_equilibrium(plant, operating_point, op) -> Equilibrium:
    from .plant import Setpoints

    case, p, lay, ms = plant.case, plant.parameters, plant.layout, plant.machines
    bus = case.bus
    lines_out = list(p.overrides.lines_out) + list(op.lines_out)
    in_service = remove_lines(case.line, case.line_labels, lines_out, case.file)
    branches, ybus = plant.network(in_service)
    p_scale, q_scale = plant._load_scales(op)
    p_load = bus["p_load"] * p.overrides.load_scale * p_scale
    q_load = bus["q_load"] * p.overrides.load_scale * q_scale
    pv = bus["type"].astype(int) == 2
    p_gen = np.where(pv, bus["p_gen"] * op.generation_scale, bus["p_gen"])
    flow = solve_load_flow(case, ybus, p_gen, bus["q_gen"].copy(), p_load, q_load,
                           p.q_limits, p.power_flow_tolerance, p.power_flow_max_iterations)
    voltage = flow.voltage
    m_bus = plant.machine_bus
    s_machine = (flow.p_gen[m_bus] * case.machine["p_share"]
                 + 1j * flow.q_gen[m_bus] * case.machine["q_share"])
    vb = voltage[m_bus]
    current = np.conj(s_machine / vb) / ms.scale          # machine base
    rest = ms.initialise(vb, current)
    delta, i_d, i_q, s, te = rest.delta, rest.i_d, rest.i_q, rest.s, rest.torque
    # a mac_em machine's field input is its constant |E'|, PST's e0 (its E_fd is 0)
    classical = ms.field_gain > 0
    e0, efd = np.where(classical, rest.efd, 0.0), np.where(classical, 0.0, rest.efd)
    reference_angle = float(delta[plant.reference]) if plant.reference is not None else 0.0
    xc, vref = _controls_at_rest(plant, delta, s, i_d, i_q, vb, efd)
    # each governor's P_ref so that its mechanical power is the machine's (PST's tg_pot(:, 5))
    xg, pref = plant.governors.initialise(te)
    # Generation at a bus without a machine (datane.m's bus 29) is a negative load of the
    # bus's load model, so that the solved load flow is an equilibrium of the network.
    # An SVC bus's Q is the SVC's (PST svc.m: B_cv = Q_gen / V^2).
    orphan = np.ones(case.n_buses, bool)
    orphan[m_bus] = False
    orphan_q = orphan.copy()
    orphan_q[plant.svc_bus] = False
    p_load = np.where(orphan, p_load - flow.p_gen, p_load)
    q_load = np.where(orphan_q, q_load - flow.q_gen, q_load)
    svc = case.svc
    v_svc = np.abs(voltage[plant.svc_bus])
    b_svc = flow.q_gen[plant.svc_bus] / v_svc ** 2
    scale_svc = svc["base_mva"] / case.base_mva
    for k in range(len(b_svc)):
        low, high = svc["b_min"][k] * scale_svc[k], svc["b_max"][k] * scale_svc[k]
        if not low - 1e-9 <= b_svc[k] <= high + 1e-9:
            raise ModelError(f"svc_con row {k + 1}: initial susceptance {b_svc[k]:.4g} pu is "
                             f"outside [{low:g}, {high:g}] (PST's svc.m stops here too)")
    svc_vref = v_svc + b_svc / svc["gain"] if len(b_svc) else np.zeros(0)
    loads = ZipLoads.from_powers(np.arange(case.n_buses), p_load, q_load, np.abs(voltage),
                                 load_fractions(plant))
    setpoints = Setpoints(
        pm=te, vref=vref, efd=efd, e0=e0,
        load_z=loads.impedance, load_i=loads.current, load_p=loads.power,
        in_service=in_service, reference_angle=reference_angle, svc_vref=svc_vref, pref=pref)
    x = np.zeros(len(lay.state_names))
    has = lay.delta >= 0
    x[lay.delta[has]] = delta[has]
    x[lay.omega] = 1.0
    present = lay.flux >= 0
    x[lay.flux[present]] = s[present]
    x[lay.controls] = xc
    x[lay.governors] = xg
    x[lay.svc] = b_svc
    lead = lay.svc_lead >= 0
    x[lay.svc_lead[lead]] = (b_svc * (1 - plant.svc_ratio) / svc["gain"])[lead] \
        if len(b_svc) else []
    z = np.concatenate([i_d, i_q, voltage.real, voltage.imag])
    u = np.zeros(len(plant.input_names))
    bound = plant.at(Equilibrium(operating_point, x, z, u, np.zeros(len(plant.output_names)),
                                 {"setpoints": setpoints.as_dict()}))
    diagnostics = _diagnostics(plant, flow, s_machine, delta, efd, vref, pref, in_service,
                               lines_out)
    diagnostics["setpoints"] = setpoints.as_dict()
    return Equilibrium(operating_point, x, z, u, bound.h(x, z, u), diagnostics)


def _controls_at_rest(plant, delta, s, i_d, i_q, vb, efd):
    """States of the exciters and stabilisers, and the exciter references, at the machines'
    steady state (each library block's ``initialise``; errors name the ``exc_con`` row)."""
    c = plant.controls
    if not c.n_exciters:
        return np.zeros(0), np.zeros(0)
    sin, cos = np.sin(delta), np.cos(delta)
    v_d, v_q = vb.real * sin - vb.imag * cos, vb.real * cos + vb.imag * sin
    voltage = np.zeros(plant.case.n_buses, complex)
    voltage[plant.machine_bus] = vb
    q = dict(s=s, i_d=i_d, i_q=i_q, sin=sin, cos=cos, V=voltage, vt=np.abs(vb),
             omega=np.ones(len(delta)), pe_gen=v_d * i_d + v_q * i_q,
             vref=np.zeros(c.n_exciters))
    signals = plant.control_signals(q)
    xc, vref = c.initialise(signals, efd[c.machines])
    for e in np.flatnonzero(c.st3):
        # dEfd/dV_R is the rectifier voltage V_B = V_E F_EX(I_N)
        d = c.devices[e]
        inputs = c._inputs(d.exciter, signals, e)
        inputs[d.exciter.inputs.index("Vref")] = vref[e]
        v_b = d.exciter.jacobians(xc[d.exciter_states], inputs).hx[
            0, d.exciter.states.index("VR")]
        if v_b <= 0:
            raise ModelError(f"exc_con row {e + 1}: exc_st3 rectifier voltage V_B = {v_b:.4g} "
                             "<= 0 at initialisation (I_N too large: check K_C and the "
                             "potential source data)")
    return xc, vref


def _diagnostics(plant, flow, s_machine, delta, efd, vref, pref, in_service,
                 lines_out) -> dict:
    case = plant.case
    base = case.base_mva
    voltage = flow.voltage
    generators = {label: {"p_mw": float(s_machine[k].real * base),
                          "q_mvar": float(s_machine[k].imag * base),
                          "v_pu": float(abs(voltage[plant.machine_bus[k]])),
                          "rotor_angle_deg": float(np.rad2deg(delta[k])),
                          "efd_pu": float(efd[k]), "model": str(plant.machine_models[k])}
                  for k, label in enumerate(plant.labels)}
    return {
        "load_flow": {"iterations": flow.iterations, "mismatch_pu": flow.mismatch,
                      "q_limited_buses": [int(case.bus["number"][b]) for b in flow.limited]},
        "generators": generators,
        "lines_out": list(lines_out),
        "ignored_tables": list(case.ignored),
        "total_load_mw": float(np.sum(flow.p_gen) * base),
        "bus_voltages": {f"bus{int(n)}": {"v_pu": float(abs(voltage[k])),
                                          "angle_deg": float(np.rad2deg(np.angle(voltage[k])))}
                         for k, n in enumerate(case.bus["number"])},
        "exciter_references": {plant.labels[m]: float(vref[e])
                               for e, m in enumerate(plant.controls.machines)},
        "governor_references": {plant.labels[m]: float(pref[g])
                                for g, m in enumerate(plant.governors.machines)},
    }
