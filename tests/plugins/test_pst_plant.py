"""The pst-case plant: load flow, network conventions, Jacobians, named signals, modes, and
the equivalence with the Kundur plugin."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.types import OperatingPoint
from tcscframe_linearisers.linearise import central_difference_jacobians, eliminate_algebraic
from tcscframe_pst.case import load_case
from tcscframe_pst.network import admittance_matrix, solve_load_flow
from tcscframe_pst.params import Overrides
from tcscframe_pst.reader import CaseFileError
from tcscframe_pst.plant import PstCasePlant, dc1_exciters

IGNORE = {"ignore_tables": ["tg_con", "lmod_con", "rlmod_con"]}
SMALL_SIGNAL_68 = {"file": "data16m", "overrides": {"exc_con": dc1_exciters(range(1, 10), 30.0),
                                                   "pss_con": []}}
EVERY_OUTPUT_68 = ["G1.omega", "G13.delta", "G5.Pe", "G5.Qe", "bus20.V", "bus20.angle",
                   "line1-2.P", "line9-30/2.Q", "line8-9.P"]


def _plant(**params):
    return PstCasePlant(params)


def _equilibrium(plant, **op):
    return plant.equilibrium(OperatingPoint("op", op))


# -- load flow ---------------------------------------------------------------------------
def _load_flow(name, overrides=None):
    case = load_case(name, Overrides(**(overrides or {})))
    ybus = admittance_matrix(case, np.ones(len(case.line["r"]), bool))
    b = case.bus
    return case, solve_load_flow(case, ybus, b["p_gen"], b["q_gen"], b["p_load"], b["q_load"])


def test_load_flow_reproduces_the_solved_case_stored_in_d2asbegp():
    """d2asbegp.m carries a solved load flow (voltages to 4 digits, angles to 3 decimals);
    ours agrees to its rounding except bus 13, whose stored tap ratio is rounded to 4 digits
    from a 0.00625 tap step (1 - 5 x 0.00625 = 0.96875 stored as 0.9688)."""
    case, flow = _load_flow("d2asbegp", IGNORE)
    stored = case.bus["voltage"] * np.exp(1j * np.deg2rad(case.bus["angle"]))
    error = np.abs(flow.voltage - stored)
    assert flow.mismatch < 1e-10
    assert np.max(np.delete(error, 7)) < 5e-4          # all buses but 13
    assert error[7] < 4e-3
    # the swing generator's stored P and Q
    assert abs(flow.p_gen[0] - 7.2615) < 1e-3 and abs(flow.q_gen[0] - 1.274) < 4e-3


@pytest.mark.parametrize("name", ["data16m", "datane"])
def test_load_flow_agrees_with_pypower(name):
    """An independent Newton-Raphson (PYPOWER, BSD) on the same network: the files have no
    phase shifters, so PST's and MATPOWER's opposite phase-shift signs do not matter."""
    pypower = pytest.importorskip("pypower.api")
    case, flow = _load_flow(name)
    b, ln = case.bus, case.line
    n = case.n_buses
    bus = np.zeros((n, 13))
    bus[:, 0] = np.arange(1, n + 1)
    bus[:, 1] = 4 - b["type"].astype(int)       # MATPOWER: 3 reference, 2 PV, 1 PQ
    bus[:, 2], bus[:, 3] = b["p_load"] * 100, b["q_load"] * 100
    bus[:, 4], bus[:, 5] = b["g_shunt"] * 100, b["b_shunt"] * 100
    bus[:, 6], bus[:, 7], bus[:, 8] = 1, b["voltage"], b["angle"]
    bus[:, 9], bus[:, 11], bus[:, 12] = 100, 1.5, 0.5
    gens = np.flatnonzero(b["type"].astype(int) < 3)
    gen = np.zeros((len(gens), 21))
    gen[:, 0] = gens + 1
    gen[:, 1], gen[:, 5], gen[:, 6], gen[:, 7] = b["p_gen"][gens] * 100, b["voltage"][gens], 100, 1
    gen[:, 3], gen[:, 4], gen[:, 8] = 9999, -9999, 9999
    branch = np.zeros((len(ln["r"]), 13))
    branch[:, 0] = case.bus_index(ln["from_bus"]) + 1
    branch[:, 1] = case.bus_index(ln["to_bus"]) + 1
    branch[:, 2], branch[:, 3], branch[:, 4] = ln["r"], ln["x"], ln["b"]
    branch[:, 8], branch[:, 9], branch[:, 10] = ln["tap"], ln["phase"], 1
    result, success = pypower.runpf({"version": "2", "baseMVA": 100.0, "bus": bus, "gen": gen,
                                     "branch": branch},
                                    pypower.ppoption(VERBOSE=0, OUT_ALL=0, PF_TOL=1e-12))
    assert success
    theirs = result["bus"][:, 7] * np.exp(1j * np.deg2rad(result["bus"][:, 8]))
    np.testing.assert_allclose(flow.voltage, theirs, atol=1e-8)


def test_branch_model_follows_pst_tap_and_phase_convention(tmp_path):
    """Two buses, one transformer with tap t and phase phi: PST's y_sparse gives
    Yff = (y + jb/2)/t^2, Yft = -y e^{-j phi}/t, Ytf = -y e^{j phi}/t, Ytt = y + jb/2."""
    path = tmp_path / "two.m"
    path.write_text("bus = [1 1 0 0 0 0 0 0.01 0.02 1 0 0; 2 1 0 0 0 0.5 0.1 0 0 3 0 0];\n"
                    "line = [1 2 0.01 0.1 0.04 1.05 10];\n"
                    "mac_con = [1 1 100 0.1 0 1 0.3 0.2 5 0.05 0.9 0.5 0.2 1 0.05 3 0 0 1 0 0];")
    case = load_case(str(path))
    ybus = admittance_matrix(case, np.array([True]))
    y, t, phi = 1 / (0.01 + 0.1j), 1.05, np.deg2rad(10)
    expected = np.array([[(y + 0.02j) / t ** 2 + 0.01 + 0.02j, -y * np.exp(-1j * phi) / t],
                         [-y * np.exp(1j * phi) / t, y + 0.02j]])
    np.testing.assert_allclose(ybus, expected, rtol=1e-14)


# -- equilibria and Jacobians ----------------------------------------------------------------
CASES = {
    # line8-9.B: a candidate TCSC on a line out of service (no effect); line1-2.B: in service
    "68-bus, line 8-9 out, every output": (dict(SMALL_SIGNAL_68, inputs=[
        "G9.Vref", "line8-9.B", "G3.Pm", "line1-2.B"], outputs=EVERY_OUTPUT_68),
        {"lines_out": ["8-9"]}),
    "68-bus as shipped (smpexc, PSS on G9)": ({"file": "data16m", "reference_machine": "none",
                                               "inputs": ["G9.Vref"]}, {"load_scale": 1.1}),
    "39-bus, transient machines": ({"file": "datane", "q_limits": True}, {}),
    "Kundur with the file's turbine-governors (tg)": (
        {"file": "d2asbeg", "overrides": {"ignore_tables": ["lmod_con", "rlmod_con"]},
         "inputs": ["G1.Vref", "G3.Pm"], "outputs": ["G1.Pe", "G2.omega"]},
        {"load_scale": 1.05}),
    "39-bus with tg on G2-G9 and tg_hydro on G1 from overrides": (
        {"file": "datane", "q_limits": True, "reference_machine": "none",
         "overrides": {"tg_con": [[2, 1, 1, 0.05, 0.38, 1.5, 0.1, -0.1, 0.05, 5, 0.2, 5, 1]]
                       + [[1, m, 1, 20, 10, 0.1, 0.5, 0.1, 1.25, 5, 0, 0, 0]
                          for m in range(2, 10)]},
         "inputs": ["G9.Vref", "G2.Pm"]}, {"lines_out": ["1-39"]}),
    "Kundur with saturation and PSS": ({"file": "d2asbegp", "overrides": IGNORE,
                                         "outputs": ["G1.Pe", "G2.Qe", "line3-4.Q"]}, {}),
    "SMIB with TCSC and a classical machine": (
        {"file": "datasmib_tcsc", "overrides": {"exc_con": [], "ignore_tables": ["tg_con",
                                                                                  "ibus_con"]},
         "inputs": ["TCSC1.B", "G1.Pm"], "outputs": ["TCSC1.B", "line3-2.P", "G1.omega"]}, {}),
    "SMIB with the file's ST3 exciter": (
        {"file": "datasmib_tcsc", "overrides": {"ignore_tables": ["tg_con", "ibus_con"]},
         "inputs": ["G1.Vref", "TCSC1.B"], "outputs": ["G1.Pe", "G1.omega"]}, {}),
    "SMIB with an SVC (lead-lag) and a TCSC": (
        {"file": "datasmib_tcsc", "overrides": {
            "exc_con": [], "ignore_tables": ["tg_con", "ibus_con"],
            "svc_con": [[1, 4, 100, 6, -6, 33.3, 0.05, 0.3, 0.2]]},
         "inputs": ["SVC1.Vref", "TCSC1.B"], "outputs": ["SVC1.B", "bus4.V"]}, {}),
}


@pytest.fixture(scope="module")
def bound():
    out = {}
    for key, (params, op) in CASES.items():
        plant = PstCasePlant(params)
        eq = _equilibrium(plant, **op)
        out[key] = (plant, eq)
    return out


@pytest.mark.parametrize("key", list(CASES))
def test_equilibrium_is_a_rest_point(bound, key):
    plant, eq = bound[key]
    b = plant.at(eq)
    assert np.max(np.abs(b.f(eq.x, eq.z, eq.u))) < 1e-9
    assert np.max(np.abs(b.g(eq.x, eq.z, eq.u))) < 1e-9


@pytest.mark.parametrize("key", list(CASES))
def test_analytic_jacobians_match_central_differences(bound, key):
    plant, eq = bound[key]
    analytic = plant.jacobians(eq)
    numeric = central_difference_jacobians(plant.at(eq), eq)
    for block, value in analytic.items():
        scale = max(1.0, float(np.max(np.abs(value), initial=0.0)))
        assert np.max(np.abs(value - numeric[block]), initial=0.0) < 2e-6 * scale, block


def test_jacobians_away_from_equilibrium_68_bus(bound):
    """The simulator calls the Jacobians at points off the equilibrium."""
    plant, eq = bound["68-bus, line 8-9 out, every output"]
    rng = np.random.default_rng(1)
    x = eq.x + 1e-2 * rng.standard_normal(eq.x.size)
    z = eq.z + 1e-2 * rng.standard_normal(eq.z.size)
    u = eq.u + 1e-2
    moved = type(eq)(eq.operating_point, x, z, u, eq.y, eq.diagnostics)
    analytic = plant.jacobians(moved)
    numeric = central_difference_jacobians(plant.at(eq), moved)
    for block, value in analytic.items():
        scale = max(1.0, float(np.max(np.abs(value), initial=0.0)))
        assert np.max(np.abs(value - numeric[block]), initial=0.0) < 2e-6 * scale, block


def test_line_flows_balance_each_bus(bound):
    """Sum of the from-end flows of a bus's lines (both directions) = its injection."""
    plant, eq = bound["68-bus, line 8-9 out, every output"]
    b = plant.at(eq)
    q = b.unpack(eq.x, eq.z, eq.u)
    branches, ybus = b.network(b.setpoints.in_service)
    bus = int(b.case.bus_index([9])[0])
    v = q["V"]
    total = 0
    for k in range(len(branches.from_bus)):
        if branches.from_bus[k] == bus:
            total += v[bus] * np.conj(branches.yff[k] * v[bus] + branches.yft[k] * v[branches.to_bus[k]])
        elif branches.to_bus[k] == bus:
            total += v[bus] * np.conj(branches.ytf[k] * v[branches.from_bus[k]] + branches.ytt[k] * v[bus])
    injection = v[bus] * np.conj(ybus[bus] @ v)
    assert abs(total - injection) < 1e-10
    names = b.output_names
    assert eq.y[names.index("line8-9.P")] == 0.0          # out of service
    assert abs(eq.y[names.index("line1-2.P")] - b.line_flow(q, 0).real) < 1e-14


def test_pss_is_the_transfer_function_of_pst():
    """d2asbegp's PSS from speed to the exciter error: K T_w * sT_w/(1+sT_w) *
    (1+sT_1)/(1+sT_2) * (1+sT_3)/(1+sT_4) (PST pss.m v3.1), checked at 1 Hz."""
    plant = PstCasePlant({"file": "d2asbegp", "overrides": IGNORE})
    eq = _equilibrium(plant)
    b = plant.at(eq)
    c = plant.controls
    xc = eq.x[plant.layout.controls]
    A, B, _, _ = c.linearise(xc, b.control_signals(b.unpack(eq.x, eq.z, eq.u)))
    rows = [k for k, n in enumerate(c.names) if n.startswith("G1.pss")]
    s = 2j * np.pi
    a = A[np.ix_(rows, rows)]
    col = c.column("omega", 0)
    b = B[rows, col]
    # the PSS output enters the exciter state Efd through the error: read it from the
    # exciter row (T_A Efd' = K_A err - Efd)
    efd = c.names.index("G1.exc.Efd")
    ka_over_ta = 200 / 0.05
    out_row = A[efd, rows] / ka_over_ta
    feedthrough = B[efd, col] / ka_over_ta
    tf = out_row @ np.linalg.solve(s * np.eye(len(rows)) - a, b) + feedthrough
    kt, tw, t1, t2, t3, t4 = 100, 10, 0.05, 0.01, 0.05, 0.01
    expected = kt * s * tw / (1 + s * tw) * (1 + s * t1) / (1 + s * t2) * (1 + s * t3) / (1 + s * t4)
    assert abs(tf - expected) < 1e-9 * abs(expected)


def test_dc1_exciter_states_and_reference():
    """68-bus variant: 16 x 6 machine states + 9 x 3 DC1 states (V_R, Efd, R_f) = 123 with
    absolute angles (PST's count), and V_ref = Vt + V_R/K_A at rest."""
    plant = PstCasePlant(dict(SMALL_SIGNAL_68, reference_machine="none"))
    assert len(plant.state_names) == 123
    eq = _equilibrium(plant)
    c, b = plant.controls, plant.at(eq)
    q = b.unpack(eq.x, eq.z, eq.u)
    v_r = eq.x[plant.layout.controls][[c.names.index(f"G{k}.exc.VR") for k in range(1, 10)]]
    np.testing.assert_allclose(b.setpoints.vref, q["vt"][:9] + v_r / 30.0, rtol=1e-12)


# -- modes -------------------------------------------------------------------------------
def _electromechanical(plant, eq):
    j = plant.jacobians(eq)
    A = eliminate_algebraic(j)[0]
    ev = np.linalg.eigvals(A)
    return ev[(ev.imag > 2 * np.pi * 0.1) & (ev.imag < 2 * np.pi * 2.0)]


def test_68_bus_has_four_inter_area_modes_and_line_8_9_out_weakens_the_slowest():
    plant = PstCasePlant(SMALL_SIGNAL_68)
    base = _electromechanical(plant, _equilibrium(plant))
    weak = _electromechanical(plant, _equilibrium(plant, lines_out=["8-9"]))
    band = base[(base.imag / 2 / np.pi > 0.35) & (base.imag / 2 / np.pi < 0.8)]
    assert len(band) == 4
    slow, slow_weak = min(base, key=lambda e: e.imag), min(weak, key=lambda e: e.imag)
    assert slow_weak.imag < slow.imag and slow_weak.real > slow.real


# -- the Kundur plugin on the same machinery -----------------------------------------------
def test_kundur_plugin_modes_reproduced_by_the_generic_plant():
    """Same assumptions (plugins/tcscframe_pst/cases/kundur_plugin.m): the 27 eigenvalues of
    the machines and exciters agree to 1e-6 (the Kundur plugin's TCSC lag at -100 1/s, which
    nothing feeds back, is left out)."""
    from tcscframe_kundur.plant import KundurTwoArea

    kundur = KundurTwoArea({"variant": "full", "mechanical_input": "torque",
                            "tcsc_compensation": 0.0, "washout": False})
    eq_k = kundur.equilibrium(OperatingPoint("base"))
    ev_k = np.linalg.eigvals(eliminate_algebraic(kundur.jacobians(eq_k))[0])
    ev_k = ev_k[np.abs(ev_k + 1 / 0.01) > 1e-8]
    generic = PstCasePlant({"file": "kundur_plugin", "reference_machine": 3,
                            "inputs": ["G1.Vref"]})
    ev_g = np.linalg.eigvals(eliminate_algebraic(generic.jacobians(
        _equilibrium(generic)))[0])
    assert len(ev_k) == len(ev_g) == 27
    for value in ev_k:
        assert np.min(np.abs(ev_g - value)) < 1e-6 * max(1.0, abs(value))


# -- parameters and errors -------------------------------------------------------------------
def test_the_file_governors_are_read_unless_ignored(bound):
    """d2asbeg.m's tg_con: read, three states per machine after the exciters' and P_ref equal
    to each machine's mechanical power (w_f = 1); listed in ignore_tables, dropped as before
    (no governor state, the equilibrium's diagnostics name the table)."""
    plant, eq = bound["Kundur with the file's turbine-governors (tg)"]
    names = [n for n in plant.state_names if ".tg." in n]
    assert names == [f"G{m}.tg.tg{k}" for m in range(1, 5) for k in (1, 2, 3)]
    first = plant.state_names.index(names[0])
    assert ".exc." in plant.state_names[first - 1]
    setpoints = eq.diagnostics["setpoints"]
    np.testing.assert_allclose(setpoints["pref"], setpoints["pm"], rtol=1e-12)
    dropped = PstCasePlant({"file": "d2asbeg", "overrides": IGNORE})
    assert not any(".tg." in n for n in dropped.state_names)
    assert len(dropped.state_names) == len(plant.state_names) - 12
    assert "tg_con" in _equilibrium(dropped).diagnostics["ignored_tables"]


def test_a_wrong_governor_row_or_rest_is_named(tmp_path):
    """A tg_con parameter the library block refuses names the row (and the file's line); a
    steady state beyond T_max names the row and the limit, as PST's tg.m stops there."""
    row = [1, 1, 1, 20, 10, 0.1, 0.0, 0.1, 1.25, 5]
    with pytest.raises(ModelError, match=r"^overrides\.tg_con row 1: TC: must be > 0"):
        PstCasePlant({"file": "datane", "overrides": {"tg_con": [row]}})
    source = (Path(__file__).resolve().parents[2] / "plugins" / "tcscframe_pst" / "cases"
              / "d2asbeg.m").read_text()
    path = tmp_path / "case.m"
    path.write_text(source.replace("1  2  1  25.0  1.0  0.1  0.5 0.0 1.25 5.0;",
                                   "1  2  1  25.0  1.0  0.1  0.5 0.0 1.25 0.0;"))
    with pytest.raises(ModelError, match=rf"^{re.escape(str(path))}:\d+: tg_con row 2: T5: "
                                         "must be > 0"):
        PstCasePlant({"file": str(path), "overrides": {"ignore_tables": ["lmod_con",
                                                                         "rlmod_con"]}})
    low = [1, 1, 1, 20, 0.2, 0.1, 0.5, 0.1, 1.25, 5]      # G1 runs at 0.25 pu
    plant = PstCasePlant({"file": "datane", "overrides": {"tg_con": [low]}})
    with pytest.raises(ModelError, match=r"tg_con row 1: G1.tg: the steady state is on a "
                                         r"limit: demand = .* at its upper limit 0.2"):
        _equilibrium(plant)


def test_unknown_signal_names_are_model_errors():
    with pytest.raises(ModelError, match="G12.Vref.*no exciter"):
        PstCasePlant({"file": "data16m", "inputs": ["G12.Vref"]})
    with pytest.raises(ModelError, match="no such line"):
        PstCasePlant({"file": "data16m", "outputs": ["line1-5.P"]})
    with pytest.raises(ModelError, match="lines_out"):
        _equilibrium(PstCasePlant({"file": "data16m"}), lines_out=["1-5"])


def test_yaml_errors_name_file_line_and_field(write_yaml, registry):
    from tcscframe.errors import ConfigurationError
    from tcscframe.schema import load_experiment

    path = write_yaml("""
        name: bad
        plant:
          name: pst-case
          parameters:
            file: data16m
            overrides:
              exc_con: exc_con7
        lineariser: {name: analytic}
        operating_points: [{name: base}]
        uncertainty: {name: polytope}
        """)
    with pytest.raises(ConfigurationError) as info:
        load_experiment(path, registry)
    text = str(info.value)
    assert f"{path}:4:" in text and "exc_con7" in text and "plant.parameters" in text


def test_perturbed_scales_loads_and_trips_lines(bound):
    """A load step on the bound plant: the load current at bus 20 scales by exactly the
    factor (constant-impedance part at the same voltage), other buses keep theirs; a line
    trip removes its admittance."""
    plant, eq = bound["68-bus, line 8-9 out, every output"]
    b = plant.at(eq)
    q = b.unpack(eq.x, eq.z, eq.u)
    before = b.load_currents(q["V"])
    stepped = b.perturbed({"loads": {"20": {"p": 1.1, "q": 1.0}}})
    after = stepped.load_currents(q["V"])
    k = int(b.case.bus_index([20])[0])
    s_before = q["V"][k] * np.conj(before[k])
    s_after = q["V"][k] * np.conj(after[k])
    assert s_after.real == pytest.approx(1.1 * s_before.real, rel=1e-12)
    assert s_after.imag == pytest.approx(s_before.imag, rel=1e-12)
    np.testing.assert_array_equal(np.delete(after, k), np.delete(before, k))
    tripped = b.perturbed({"lines_out": ["1-2"]})
    assert not tripped.setpoints.in_service[0] and b.setpoints.in_service[0]
    assert np.max(np.abs(tripped.g(eq.x, eq.z, eq.u))) > 1e-3     # no longer at rest
    with pytest.raises(ModelError, match="generation"):
        b.perturbed({"generation_scale": 1.1})


def test_a_plant_after_a_line_trip_has_the_jacobians_of_its_own_network(bound):
    """The simulator asks a perturbed plant for its partial derivatives with the equilibrium
    the run started from (docs/simulation.md); after a line trip they must be those of the
    network without the line (central differences of the tripped plant's own f, g, h), not
    the pre-trip ones, or the chord Newton for the network stalls (it did on the 68-bus trip
    of line 8-9: max|g| 8.5e-9 after 25 iterations)."""
    plant, eq = bound["39-bus, transient machines"]
    tripped = plant.at(eq).perturbed({"lines_out": ["1-2"]})
    analytic = tripped.jacobians(eq)
    numeric = central_difference_jacobians(tripped, eq)
    before = plant.at(eq).jacobians(eq)
    assert np.max(np.abs(before["gz"] - numeric["gz"])) > 1e-2    # the line made a difference
    for key in ("gz", "gx", "fz", "hz"):
        scale = max(1.0, np.max(np.abs(numeric[key])))
        assert np.max(np.abs(analytic[key] - numeric[key])) < 2e-6 * scale, key
    # bound again at an equilibrium, a tripped plant is that equilibrium's plant
    again = tripped.at(eq).jacobians(eq)
    np.testing.assert_array_equal(again["gz"], before["gz"])
    # a line the case does not have, or a trip that islands a bus, is one clear error
    with pytest.raises(ModelError, match=r"lines_out: no line '1-99' \(lines are named"):
        plant.at(eq).perturbed({"lines_out": ["1-99"]})
    from tcscframe.registry import get_registry
    from tcscframe.types import Event

    simulator = get_registry().create("simulator", "scipy-dae", {})
    with pytest.raises(ModelError, match="with the lines out: bus 30 is isolated"):
        simulator.simulate(plant.at(eq), eq, None, [Event(0.5, {"lines_out": ["2-30"]})], 1.0)


def test_the_documented_example_works(tmp_path, registry):
    """docs/pst-cases.md section 1, with the shipped 68-bus file for ``my_grid.m``."""
    import re

    import yaml

    from tcscframe.schema import load_experiment

    text = (Path(__file__).resolve().parents[2] / "docs" / "pst-cases.md").read_text()
    block = re.search(r"```yaml\n(plant:.*?)```", text, re.S).group(1)
    data = yaml.safe_load(block.replace("my_grid.m", "data16m"))
    data.update(name="docs-example", lineariser={"name": "analytic"},
                uncertainty={"name": "polytope"})
    path = tmp_path / "example.yaml"
    path.write_text(yaml.safe_dump(data))
    loaded = load_experiment(path, registry)
    plant = registry.create("plant", "pst-case", loaded.experiment.plant.parameters)
    for point in loaded.experiment.operating_points:
        eq = plant.equilibrium(OperatingPoint(point.name, point.parameters))
        assert np.max(np.abs(plant.at(eq).g(eq.x, eq.z, eq.u))) < 1e-9


# -- what some columns mean, beyond where they land --------------------------------------------
def test_q_limits_turn_a_pv_bus_into_pq_at_its_limit():
    """datane.m with bus 31's Q_max (column 11) lowered to 4 pu: without limits its machine
    gives 4.39 pu; with them the bus becomes PQ at exactly 4 pu, its voltage drops below the
    set point, and the other PV buses keep theirs."""
    case = load_case("datane")
    ybus = admittance_matrix(case, np.ones(len(case.line["r"]), bool))
    b = case.bus
    row = int(case.bus_index([31])[0])
    b["q_max"][row] = 4.0
    args = (case, ybus, b["p_gen"], b["q_gen"].copy(), b["p_load"], b["q_load"])
    free = solve_load_flow(*args)
    limited = solve_load_flow(*args, q_limits=True)
    assert free.q_gen[row] > 4.0 + 1e-3 and free.limited == ()
    assert limited.limited == (row,)
    assert limited.q_gen[row] == pytest.approx(4.0, abs=1e-12)
    assert abs(limited.voltage[row]) < b["voltage"][row] - 1e-4
    pv = [k for k in np.flatnonzero(b["type"] == 2) if k != row]
    np.testing.assert_allclose(np.abs(limited.voltage[pv]), b["voltage"][pv], atol=1e-12)


def test_load_model_shares_give_constant_current_and_power():
    """load_model {p: current 1}: the active load current's magnitude does not change with
    |V|; {q: power 1}: Q does not change with |V| (PST nc_load)."""
    plant = PstCasePlant({"file": "data16m", "overrides": {
        "load_model": {"p": {"current": 1.0}, "q": {"power": 1.0}}}})
    eq = _equilibrium(plant)
    b = plant.at(eq)
    v = b.unpack(eq.x, eq.z, eq.u)["V"]
    k = int(b.case.bus_index([20])[0])
    s1 = v[k] * np.conj(b.load_currents(v)[k])
    s2 = 0.9 * v[k] * np.conj(b.load_currents(0.9 * v)[k])
    assert s2.real == pytest.approx(0.9 * s1.real, rel=1e-12)     # P proportional to |V|
    assert s2.imag == pytest.approx(s1.imag, rel=1e-12)           # Q constant


def test_damping_columns_enter_the_swing_equation(tmp_path):
    """mac_con columns 17 and 18 (d_o, d_1 at system frequency 1): d omega'/d omega =
    -(d_o + d_1)/(2H)."""
    plant = PstCasePlant({"file": "data16m"})
    j = plant.jacobians(_equilibrium(plant))
    k = plant.layout.omega[0]
    assert j["fx"][k, k] == 0.0                # data16m has no damping
    case_text = (Path(plant.case.file).read_text()
                 .replace("42.   0  0  53   0 0;", "42.   1.5  0.5  53   0 0;"))
    path = tmp_path / "damped.m"
    path.write_text(case_text)
    damped = PstCasePlant({"file": str(path)})
    jd = damped.jacobians(_equilibrium(damped))
    assert jd["fx"][k, k] == pytest.approx(-(1.5 + 0.5) / (2 * 42.0), rel=1e-12)


# -- what validate checks of a simulation (Plant.vocabulary) -------------------------------
PST_SIMULATION = """\
name: pst-simulation-check
plant:
  name: pst-case
  parameters: {file: datane, inputs: [G1.Vref], outputs: [G1.omega, line1-2.P]}
operating_points:
  - name: base
lineariser: {name: analytic}
uncertainty: {name: polytope}
simulation:
  name: scipy-dae
  duration: 2.0
  events:
    - {time: 0.5, changes: {load_scale: 1.01}}
    - {time: 1.0, changes: %s}
  signals: [G1.omega, %s]
"""


@pytest.mark.parametrize("changes, signal, field, line, message", [
    ("{}", "G1.omgea", "simulation.signals.1", 15, "unknown signal 'G1.omgea'"),
    ("{lod_scale: 1.1}", "G2.omega", "simulation.events.1.changes.lod_scale", 14,
     "unknown key"),
    ("{loads: {'999': {p: 1.1}}}", "G2.omega", "simulation.events.1.changes", 14,
     "'999' is not a bus of the case"),
    ("{lines_out: [1-39, 5-7]}", "G2.omega", "simulation.events.1.changes", 14,
     "no line '5-7'"),
    ("{generation_scale: 1.1}", "G2.omega", "simulation.events.1.changes", 14,
     "cannot rescale the generation"),
])
def test_simulation_signals_and_events_are_checked_at_validate(write_yaml, changes, signal,
                                                              field, line, message):
    """A misspelt signal or an event the case cannot take is reported by ``validate`` at its
    file and line, not after the run (the plant declares its vocabulary)."""
    from tcscframe.errors import ConfigurationError
    from tcscframe.schema import load_experiment

    path = write_yaml(PST_SIMULATION % (changes, signal))
    with pytest.raises(ConfigurationError) as info:
        load_experiment(path)
    [(file, found_line, found, text)] = info.value.issues
    assert (file, found_line, found) == (str(path), line, field) and message in text, text


def test_a_valid_pst_simulation_section_passes_validate(write_yaml):
    from tcscframe.schema import load_experiment

    load_experiment(write_yaml(PST_SIMULATION % ("{lines_out: [1-39], loads: {'3': {p: 1.1}}}",
                                                 "line1-2.P")))


_THREE_BUSES = ("bus = [1 1 0 0 0 0 0 0 0 1 0 0;\n"
                "       2 1 0 0 0 0.5 0.1 0 0 3 0 0;\n"
                "       3 1 0 0 0 0.2 0.05 0 0 3 0 0;\n"
                "       4 1 0 0 0 0.2 0.05 0 0 3 0 0];\n"
                "line = [%s];\n"
                "mac_con = [1 1 100 0.1 0 1 0.3 0.2 5 0.05 0.9 0.5 0.2 1 0.05 3 0 0 1 0 0];\n")


@pytest.mark.parametrize("lines, line, message", [
    ("1 2 0.01 0.1 0 1 0; 2 3 0.01 0.1 0 1 0", 4, "bus 4 is isolated"),
    ("1 2 0.01 0.1 0 1 0; 3 4 0.01 0.1 0 1 0", 3, "buses 3, 4 form an island without the "
     "swing bus")])
def test_isolated_buses_and_islands_are_named_before_the_load_flow(tmp_path, write_yaml, lines,
                                                                   line, message):
    """What was seen: an isolated bus passed ``validate`` and the run said "load flow
    diverged: no convergence after 0 iterations ... beyond the network's transfer
    capability" (no bus named, cause wrong). Now: refused at the bus's row of the case file,
    at ``validate``, one line."""
    from tcscframe.cli import main

    case_file = tmp_path / "grid.m"
    case_file.write_text(_THREE_BUSES % lines)
    with pytest.raises(CaseFileError) as info:
        load_case(str(case_file))
    assert f"{case_file}:{line}:" in str(info.value) and message in str(info.value)
    path = write_yaml(f"""
        name: islanded
        plant: {{name: pst-case, parameters: {{file: {case_file}}}}}
        operating_points: [{{name: base}}]
        uncertainty: {{name: polytope}}
        """)
    assert main(["validate", str(path)]) == 2


def test_lines_out_that_isolate_a_bus_are_named(tmp_path):
    from tcscframe_pst.network import check_connected

    case_file = tmp_path / "grid.m"
    case_file.write_text(_THREE_BUSES % "1 2 0.01 0.1 0 1 0; 2 3 0.01 0.1 0 1 0; "
                                        "3 4 0.01 0.1 0 1 0")
    case = load_case(str(case_file))
    check_connected(case, np.array([True, True, True]))
    with pytest.raises(ModelError, match="buses 3, 4 form an island"):
        check_connected(case, np.array([True, False, True]))


@pytest.mark.parametrize("number", ["1e400", "-1e400", "1.0e+309"])
def test_numbers_beyond_a_double_in_a_case_file_are_refused_at_their_line(tmp_path, number):
    """What was seen: ``1e400`` in a PST row passed ``validate`` (it reads as inf)."""
    case_file = tmp_path / "grid.m"
    text = _THREE_BUSES % "1 2 0.01 0.1 0 1 0; 2 3 0.01 0.1 0 1 0; 3 4 0.01 0.1 0 1 0"
    case_file.write_text(text.replace("2 1 0 0 0 0.5", f"2 1 0 0 0 {number}"))
    with pytest.raises(CaseFileError) as info:
        load_case(str(case_file))
    assert f"{case_file}:2:" in str(info.value) and number in str(info.value)
    assert "not a finite number" in str(info.value)


# -- candidate TCSCs on lines (siting) ------------------------------------------------------
def _transfer(plant, op, s):
    """``C (sI - A)^-1 B + D`` of the plant's linearisation at ``op`` (1 x 1)."""
    from tcscframe import api

    _, model = api.linearise(plant, OperatingPoint("op", op))
    n = model.A.shape[0]
    return (model.C @ np.linalg.solve(s * np.eye(n) - model.A, model.B) + model.D)[0, 0]


def test_a_line_input_is_psts_tcsc_on_that_line():
    """``line41-40.B`` (a candidate TCSC of the siting stage) is PST's ``tcsc`` on line 41-40
    with gain 1 and T = CANDIDATE_TCSC_TIME_CONSTANT_S: the same transfer function to the
    line's power as a ``tcsc_con`` row there (a second model of the same device), at two
    frequencies and two conditions; on a line out of service it does nothing."""
    from tcscframe_pst.layout import CANDIDATE_TCSC_TIME_CONSTANT_S as T

    overrides = dict(SMALL_SIGNAL_68["overrides"], tcsc_con=[[1, 41, 40, 1.0, T, 1.0, -1.0]])
    candidate = PstCasePlant(dict(SMALL_SIGNAL_68, inputs=["line41-40.B"],
                                  outputs=["line41-40.P"]))
    row = PstCasePlant(dict(SMALL_SIGNAL_68, overrides=overrides, inputs=["TCSC1.B"],
                            outputs=["line41-40.P"]))
    assert "line41-40.B" in candidate.state_names
    for op in ({}, {"lines_out": ["8-9"]}):
        for s in (2.5j, 0.3 + 8j):
            g = _transfer(candidate, op, s)
            assert abs(g) > 1e-3
            assert g == pytest.approx(_transfer(row, op, s), rel=1e-10)
    out = PstCasePlant(dict(SMALL_SIGNAL_68, inputs=["line8-9.B"], outputs=["line1-2.P"]))
    assert _transfer(out, {"lines_out": ["8-9"]}, 2.5j) == 0
    assert abs(_transfer(out, {}, 2.5j)) > 1e-4


def test_tcsc_candidate_lines_are_the_lines_not_the_transformers():
    """``tcsc_candidate_lines: all`` lists every transmission line's candidate TCSC with the
    line's own power (the local signal), and no transformer: neither a generator's step-up
    branch (41-66) nor a tapped one (12-11, tap 1.06); none by default; a line the case does
    not have is refused naming the parameter."""
    default = PstCasePlant(SMALL_SIGNAL_68)
    assert not any(n.startswith("line") for n in sum(default.candidate_signals(), ()))
    inputs, outputs = PstCasePlant(dict(SMALL_SIGNAL_68,
                                        tcsc_candidate_lines="all")).candidate_signals()
    lines = [n[len("line"):-len(".B")] for n in inputs if n.startswith("line")]
    assert [f"line{label}.P" for label in lines] == [n for n in outputs if n.startswith("line")]
    assert {"41-40", "42-41", "1-27", "8-9", "9-30/2"} <= set(lines)
    assert not {"41-66", "25-60", "12-11", "35-34"} & set(lines)
    assert len(lines) == 66        # 86 branches less 20 transformers
    inputs, outputs = PstCasePlant(dict(SMALL_SIGNAL_68, tcsc_candidate_lines=[
        "41-40"])).candidate_signals()
    assert inputs[-1] == "line41-40.B" and outputs[-1] == "line41-40.P"
    with pytest.raises(ValueError, match="tcsc_candidate_lines: 41-39: no such line"):
        PstCasePlant(dict(SMALL_SIGNAL_68, tcsc_candidate_lines=["41-39"]))
