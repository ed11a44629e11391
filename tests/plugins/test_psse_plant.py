"""The psse-case plant on the component library: the Kundur system written as RAW + DYR gives
the kundur-two-area plant's eigenvalues, its analytic Jacobians agree with central
differences, and its parameters fail with one-line errors."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.registry import get_registry
from tcscframe.types import OperatingPoint

KUNDUR = {"raw": "kundur-two-area.raw", "dyr": "kundur-two-area.dyr"}


def _psse(**extra):
    return get_registry().create("plant", "psse-case", {**KUNDUR, **extra})


def _eigenvalues(plant, op, lineariser="analytic"):
    model = get_registry().create("lineariser", lineariser).linearise(
        plant, plant.equilibrium(op))
    return np.linalg.eigvals(model.A)


@pytest.mark.parametrize("loads", [None, (1.1, 0.9)])
def test_kundur_raw_and_dyr_give_the_kundur_plugins_modes(loads):
    """The same equations twice: GENROU without saturation is Sauer & Pai's machine with
    X''q = X''d (Kundur's data), written by the library in states (E'q, psi_1d, E'd, psi_2q)
    and by the Kundur plugin in (E'q, E'd, E''q, E''d); the RAW file holds Kundur's network
    (parallel circuits as two records where the plugin combines them). So every eigenvalue
    must agree to the load flows' tolerance (1e-10 pu) and rounding: 1e-9 relative (6e-12
    measured). The plugin's full variant with constant field, no washout and no compensation
    has one state more, the TCSC's first-order lag (-1/T = -100 1/s), decoupled from the rest."""
    registry = get_registry()
    kundur = registry.create("plant", "kundur-two-area", {
        "variant": "full", "field_voltage": "constant", "washout": False,
        "tcsc_compensation": 0.0, "reference_machine": "G3"})
    if loads is None:
        ours = _eigenvalues(_psse(), OperatingPoint("base"))
        theirs = _eigenvalues(kundur, OperatingPoint("base"))
    else:
        l7, l9 = loads
        ours = _eigenvalues(_psse(), OperatingPoint("x", {"loads": {
            "7": {"p": l7, "q": l7}, "9": {"p": l9, "q": l9}}}))
        theirs = _eigenvalues(kundur, OperatingPoint("x", {"loads": {
            "L7": {"p": l7, "q": l7}, "L9": {"p": l9, "q": l9}}}))
    tcsc = np.argmin(np.abs(theirs + 100.0))
    assert theirs[tcsc] == pytest.approx(-100.0)
    theirs = np.delete(theirs, tcsc)
    assert ours.size == theirs.size == 23
    distance = np.abs(ours[:, None] - theirs[None, :]) / np.abs(theirs[None, :])
    assert np.max(distance.min(axis=1)) < 1e-9 and np.max(distance.min(axis=0)) < 1e-9


def test_analytic_jacobians_match_central_differences():
    plant = _psse(inputs=["G1.Efd", "G2.Pm"], outputs=["line7-8.P", "G1.omega", "bus9.V",
                                                       "G4.Qe", "G3.Ifd"])
    op = OperatingPoint("x", {"load_scale": 1.05, "lines_out": ["7-8/2"]})
    registry = get_registry()
    eq = plant.equilibrium(op)
    analytic = registry.create("lineariser", "analytic").linearise(plant, eq)
    numeric = registry.create("lineariser", "central-difference").linearise(plant, eq)
    for name in "ABCD":
        a, n = getattr(analytic, name), getattr(numeric, name)
        assert np.max(np.abs(a - n)) < 1e-5 * max(1.0, np.max(np.abs(n))), name


def test_equilibrium_and_named_signals():
    plant = _psse(inputs=["G1.Pm"], outputs=["line7-8.P", "line8-9.P", "G1.Pe", "G3.omega"])
    eq = plant.equilibrium(OperatingPoint("base"))
    flow_78, flow_89, pe, omega = eq.y
    # transfer from area 1 to area 2 (Kundur: about 400 MW over the tie), less the losses
    assert 3.5 < flow_89 < flow_78 < 4.5
    assert pe == pytest.approx((7.0 + 0.0025 * abs(7.0 + 1.85j) ** 2 / 1.03 ** 2 * 100 / 900)
                               * 100 / 900, rel=1e-3)
    assert omega == 1.0
    bound = plant.at(eq)
    assert np.max(np.abs(bound.f(eq.x, eq.z, eq.u))) < 1e-10
    assert np.max(np.abs(bound.g(eq.x, eq.z, eq.u))) < 1e-10
    assert plant.candidate_signals() == (("G1.Efd", "G2.Efd", "G3.Efd", "G4.Efd"),
                                         ("G1.omega", "G2.omega", "G3.omega", "G4.omega"))
    other = plant.with_signals(["G2.Efd"], ["G2.Vt"])
    assert other.input_names == ("G2.Efd",) and other.at(eq).h(eq.x, eq.z, [0.0]) == \
        pytest.approx([1.01])


@pytest.mark.parametrize("parameters, op, message", [
    ({"inputs": ["G1.omega"]}, None, r"inputs: 'G1.omega' is not an input of this case"),
    ({"outputs": ["line5-9.P"]}, None, r"outputs: signal 'line5-9.P' is not one"),
    ({}, {"lines_out": ["7-8/3"]}, r"lines_out: '7-8/3' is not a branch"),
    ({}, {"loads": {"77": {"p": 1.1}}}, r"loads: '77' is not a bus"),
    ({"reference_generator": "G7"}, None, r"reference_generator 'G7' is not"),
    ({"dyr": "nowhere.dyr"}, None, r"dyr: 'nowhere.dyr' not found .* shipped: "
                                   r"kundur-two-area-svc.dyr, kundur-two-area.dyr, pst-68bus.dyr"),
])
def test_bad_parameters_are_one_line_errors(parameters, op, message):
    with pytest.raises(ModelError, match=message) as info:
        plant = _psse(**parameters)
        plant.equilibrium(OperatingPoint("x", op or {}))
    assert "\n" not in str(info.value)


def test_islanding_lines_out_names_the_islands():
    with pytest.raises(ModelError, match="island"):
        _psse().equilibrium(OperatingPoint("x", {"lines_out": ["7-8"]}))


def _mac_sub_machines(plant):
    """The plant with PST's mac_sub (the same equations as GENROU, PST's swing with constant
    mechanical torque) in place of each generator's GENROU, from PST's own mac_con data."""
    from tcscframe.grid.components import assembly
    from tcscframe.grid.components import machines as mc
    from tcscframe_pst.case import load_case

    mac = load_case("data16m").machine
    generators = []
    for k, gen in enumerate(plant.generators):        # RAW generator k is mac_con row k
        block = mc.mac_sub(gen.name, mac["h"][k], mac["d0"][k] + mac["d1"][k], mac["xd"][k],
                           mac["xq"][k], mac["xd_t"][k], mac["xq_t"][k], mac["xd_st"][k],
                           mac["xl"][k], mac["td0_t"][k], mac["tq0_t"][k], mac["td0_st"][k],
                           mac["tq0_st"][k], mac["s10"][k], mac["s12"][k], mac["ra"][k],
                           machine_base_mva=mac["base_mva"][k], system_base_mva=100.0)
        generators.append(assembly.Generator(gen.name, gen.bus, (block,)))
    plant.generators = generators
    plant._template = plant._system(plant.network.admittance_matrix(dense=True),
                                    assembly.Loads(*np.zeros((3, len(plant.network.buses)))))
    return plant


def test_68_bus_raw_and_dyr_give_the_pst_plugins_modes():
    """pst-68bus.raw/.dyr (tools/pst_to_psse.py from PST's data16m) on the assembler with PST's
    mac_sub machines against the pst-case plant on data16m itself (exciters, stabilisers and
    load models removed: constant field, constant-impedance loads): the same 95 eigenvalues
    to 1e-9 (measured 1e-13; the load flows' tolerance and rounding), a zero among them (the
    common speed: constant torque and D = 0). With GENROU's swing (P_m / omega, the RAW+DYR as
    shipped) the 15 oscillatory modes move by the P_m d(omega) term: measured 0.11 % in
    frequency and 1.2 points of damping at most (bounds 0.5 %, 1.5 points)."""
    registry = get_registry()
    lineariser = registry.create("lineariser", "analytic")
    pst = registry.create("plant", "pst-case", {"file": "data16m", "overrides": {
        "exc_con": [], "pss_con": [], "load_con": [],
        "ignore_tables": ["tg_con", "lmod_con", "rlmod_con"]}})
    theirs = _eigenvalues(pst, OperatingPoint("base"))
    genrou = registry.create("plant", "psse-case", {"raw": "pst-68bus.raw",
                                                     "dyr": "pst-68bus.dyr"})
    as_shipped = _eigenvalues(genrou, OperatingPoint("base"))
    ours = _eigenvalues(_mac_sub_machines(registry.create(
        "plant", "psse-case", {"raw": "pst-68bus.raw", "dyr": "pst-68bus.dyr"})),
        OperatingPoint("base"))
    assert ours.size == theirs.size == as_shipped.size == 95
    distance = np.abs(ours[:, None] - theirs[None, :]) / (1.0 + np.abs(theirs[None, :]))
    assert np.max(distance.min(axis=1)) < 1e-9 and np.max(distance.min(axis=0)) < 1e-9
    for mode in theirs[theirs.imag > 0.5]:
        near = as_shipped[np.argmin(np.abs(as_shipped - mode))]
        assert abs(near.imag - mode.imag) < 0.005 * mode.imag
        assert abs(-near.real / abs(near) + mode.real / abs(mode)) < 0.015


@pytest.mark.slow
def test_a_load_step_simulates_as_on_the_kundur_plugin():
    """The nonlinear model and its events: the shipped Kundur RAW + DYR and the kundur-two-area
    plant (full, constant field, no compensation) simulated through a 5 % step of bus 9's P at
    1 s (scipy-dae): the same speed of G1 at every sample (to the integrator's tolerance)."""
    from tcscframe.types import Event

    registry = get_registry()
    simulator = registry.create("simulator", "scipy-dae", {})
    ours = _psse(outputs=["G1.omega"])
    kundur = registry.create("plant", "kundur-two-area", {
        "variant": "full", "field_voltage": "constant", "washout": False,
        "tcsc_compensation": 0.0, "outputs": ["Ptie"]})
    run = simulator.simulate(ours, ours.equilibrium(OperatingPoint("base")), None,
                             [Event(1.0, {"loads": {"9": {"p": 1.05}}})], 3.0)
    ref = simulator.simulate(kundur, kundur.equilibrium(OperatingPoint("base")), None,
                             [Event(1.0, {"loads": {"L9": {"p": 1.05}}})], 3.0)
    speed = ref.x[:, list(kundur.state_names).index("G1.omega")]
    assert run.t == pytest.approx(ref.t)
    assert np.max(np.abs(run.y[:, 0] - speed)) < 1e-6
    assert np.max(np.abs(speed - 1.0)) > 1e-4              # the step moved it


def test_events_scale_loads_and_take_lines_out():
    plant = _psse(outputs=["line8-9.P"])
    eq = plant.equilibrium(OperatingPoint("base", {"loads": {"9": {"p": 1.1}}}))
    bound = plant.at(eq)
    same = bound.perturbed({})
    assert np.max(np.abs(same.g(eq.x, eq.z, eq.u))) < 1e-10
    # relative to the bound point: 1.1 x (1/1.1) at bus 9 draws the file's load again; the
    # constant-admittance load's current at the bound voltages is back to 1/1.1 of it
    back = bound.perturbed({"loads": {"9": {"p": 1 / 1.1}}})
    nine = list(plant.network.names).index("bus9")
    y_bound, y_back = (b._bound[0].loads.admittance[nine] for b in (bound, back))
    assert y_back.real == pytest.approx(y_bound.real / 1.1, rel=1e-12)
    assert y_back.imag == pytest.approx(y_bound.imag, rel=1e-12)
    one_out = bound.perturbed({"lines_out": ["8-9/1"]})
    assert one_out.h(eq.x, eq.z, eq.u)[0] == pytest.approx(eq.y[0] / 2, rel=1e-9)
    with pytest.raises(ModelError, match="island"):
        bound.perturbed({"lines_out": ["8-9"]})
    with pytest.raises(ModelError, match="cannot rescale the generation"):
        bound.perturbed({"generation_scale": 1.1})


def test_the_shipped_68_bus_files_are_what_the_tool_writes(tmp_path):
    """pst-68bus.raw/.dyr are tools/pst_to_psse.py's output on PST's data16m, byte for byte."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("pst_to_psse",
                                                  root / "tools" / "pst_to_psse.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    raw, dyr = tool.pst_to_psse("data16m", tmp_path)
    shipped = root / "plugins" / "tcscframe_matpower" / "cases"
    assert raw.read_text() == (shipped / "pst-68bus.raw").read_text()
    assert dyr.read_text() == (shipped / "pst-68bus.dyr").read_text()


@pytest.fixture
def with_test_exciter(monkeypatch):
    """A DYR model 'TESTEX' (K, T: Efd' = (K (Vref - Vt + Vs) - Efd)/T) registered as an
    exciter the way the library's exciters module will register its models."""
    from support.blocks import FirstOrderExciter

    from tcscframe.grid.components import assembly

    found = assembly.dyr_models()

    def factory(record, name, machine_base_mva, **bases):
        return FirstOrderExciter(name, *record.values)

    monkeypatch.setattr(assembly, "dyr_models",
                        lambda: {**found, "TESTEX": ("exciter", factory)})


def _kundur_with_exciters(tmp_path, gain=200.0, time=0.01):
    from pathlib import Path

    cases = Path(__file__).resolve().parents[2] / "plugins" / "tcscframe_matpower" / "cases"
    dyr = tmp_path / "kundur-ex.dyr"
    dyr.write_text((cases / "kundur-two-area.dyr").read_text() + "".join(
        f"{bus} 'TESTEX' 1 {gain} {time} /\n" for bus in (1, 2, 3, 4)))
    return {"raw": "kundur-two-area.raw", "dyr": str(dyr)}


def test_an_exciter_from_the_dyr_file_plugs_in(with_test_exciter, tmp_path):
    """An exciter model of the library's DYR_MODELS is connected by port name (its Efd to the
    machine, the machine's Vt to it, Vref a set point): the Kundur RAW + DYR with a first-order
    exciter (K = 200, T = 0.01 s) on each machine gives the kundur-two-area plant's 27
    eigenvalues with its static exciters (full variant, no washout, no compensation; its TCSC
    lag set aside), to 1e-9 relative."""
    registry = get_registry()
    plant = registry.create("plant", "psse-case", {
        **_kundur_with_exciters(tmp_path), "inputs": ["G1.Vref"], "outputs": ["G1.Efd"]})
    assert "G1.TESTEX.Efd" in plant.state_names
    assert plant.candidate_signals()[0] == ("G1.Vref", "G2.Vref", "G3.Vref", "G4.Vref")
    ours = _eigenvalues(plant, OperatingPoint("base"))
    kundur = registry.create("plant", "kundur-two-area", {
        "variant": "full", "washout": False, "tcsc_compensation": 0.0})
    theirs = _eigenvalues(kundur, OperatingPoint("base"))
    theirs = np.delete(theirs, np.argmin(np.abs(theirs + 100.0)))
    assert ours.size == theirs.size == 27
    distance = np.abs(ours[:, None] - theirs[None, :]) / np.abs(theirs[None, :])
    assert np.max(distance.min(axis=1)) < 1e-9 and np.max(distance.min(axis=0)) < 1e-9


def test_an_exciter_on_a_classical_machine_is_refused(with_test_exciter, tmp_path):
    dyr = tmp_path / "c.dyr"
    dyr.write_text("1 'GENCLS' 1 6.0 1.0 /\n1 'TESTEX' 1 50 0.05 /\n")
    with pytest.raises(ModelError, match=r"c.dyr:2: G1 is a classical machine .* exciter"):
        get_registry().create("plant", "psse-case", {"raw": "case14.raw", "dyr": str(dyr)})


def test_two_machines_at_one_bus_share_it(tmp_path):
    """G1 of the Kundur RAW file as two identical 450 MVA units at bus 1 (each half of its P,
    Q shared by their equal Q ranges): their common motion is the 900 MVA machine's, so every
    eigenvalue of the one-machine case is one of the two-machine case (which has one more
    mode, the two units against each other), to 1e-8 relative."""
    from pathlib import Path

    cases = Path(__file__).resolve().parents[2] / "plugins" / "tcscframe_matpower" / "cases"
    raw = (cases / "kundur-two-area.raw").read_text()
    line = next(t for t in raw.splitlines() if t.startswith("1, '1', 700.0"))
    half = line.replace("700.0, 185.0", "350.0, 92.5").replace("900.0, 0.0025",
                                                               "450.0, 0.0025")
    (tmp_path / "k.raw").write_text(raw.replace(line, half + "\n" + half.replace("1, '1'",
                                                                                "1, '2'")))
    dyr = (cases / "kundur-two-area.dyr").read_text()
    first = next(t for t in dyr.splitlines() if t.startswith("1 'GENROU' 1"))
    (tmp_path / "k.dyr").write_text(dyr + first.replace("1 'GENROU' 1", "1 'GENROU' 2") + "\n")
    split = _psse(raw=str(tmp_path / "k.raw"), dyr=str(tmp_path / "k.dyr"))
    assert len(split.labels) == 5
    eq = split.equilibrium(OperatingPoint("base"))
    assert eq.diagnostics["generators"]["G1"] == pytest.approx(
        eq.diagnostics["generators"]["G2"])
    assert eq.diagnostics["generators"]["G1"]["p_mw"] == pytest.approx(350.0)
    ours = _eigenvalues(split, OperatingPoint("base"))
    theirs = _eigenvalues(_psse(), OperatingPoint("base"))
    assert ours.size == theirs.size + 6
    distance = np.abs(theirs[:, None] - ours[None, :]) / np.abs(theirs[:, None])
    assert np.max(distance.min(axis=1)) < 1e-8


def test_kundur_with_the_books_saturation(tmp_path):
    """Kundur's saturation data (A_sat = 0.015, B_sat = 9.6, psi_T1 = 0.9: S(psi) =
    A_sat e^{B_sat (psi - psi_T1)} / psi, so S(1.0) = 0.03918, S(1.2) = 0.2227) in the GENROU
    records: the equilibrium needs more field voltage than without, the analytic linear model
    (saturation Jacobians included) is the central-difference one, and the electromechanical
    modes move by little (within 2 % in frequency)."""
    from pathlib import Path

    s10 = 0.015 * np.exp(9.6 * 0.1)
    s12 = 0.015 * np.exp(9.6 * 0.3) / 1.2
    cases = Path(__file__).resolve().parents[2] / "plugins" / "tcscframe_matpower" / "cases"
    dyr = "".join(line.replace("0.0    0.0 /", f"{s10:.6f} {s12:.6f} /") + "\n"
                  for line in (cases / "kundur-two-area.dyr").read_text().splitlines())
    assert dyr.count(f"{s10:.6f}") == 4
    (tmp_path / "sat.dyr").write_text(dyr)
    registry = get_registry()
    saturated = _psse(dyr=str(tmp_path / "sat.dyr"), inputs=["G1.Efd"], outputs=["G1.omega"])
    plain = _psse(inputs=["G1.Efd"], outputs=["G1.omega"])
    op = OperatingPoint("base")
    eq_sat, eq_plain = saturated.equilibrium(op), plain.equilibrium(op)
    names = eq_sat.diagnostics["setpoint_names"]
    fields = [[value for name, value in zip(names, eq.diagnostics["setpoints"])
               if name.endswith(".Efd")] for eq in (eq_sat, eq_plain)]
    assert len(fields[0]) == 4
    assert np.all(np.array(fields[0]) > 1.03 * np.array(fields[1]))   # saturation costs Efd
    analytic = registry.create("lineariser", "analytic").linearise(saturated, eq_sat)
    numeric = registry.create("lineariser", "central-difference").linearise(saturated, eq_sat)
    assert np.max(np.abs(analytic.A - numeric.A)) < 1e-5 * np.max(np.abs(numeric.A))
    ours = np.linalg.eigvals(analytic.A)
    base = _eigenvalues(plain, op)
    for mode in base[base.imag > 1.0]:
        near = ours[np.argmin(np.abs(ours - mode))]
        assert abs(near.imag - mode.imag) < 0.02 * mode.imag


def _kundur_with(tmp_path, records):
    from pathlib import Path

    cases = Path(__file__).resolve().parents[2] / "plugins" / "tcscframe_matpower" / "cases"
    dyr = tmp_path / "kundur-controls.dyr"
    dyr.write_text((cases / "kundur-two-area.dyr").read_text() + "".join(
        f"{bus} {record} /\n" for bus in (1, 2, 3, 4) for record in records))
    return {"raw": "kundur-two-area.raw", "dyr": str(dyr)}


def test_the_librarys_sexs_gives_the_kundur_plugins_exciter_modes(tmp_path):
    """The library's SEXS (tcscframe.grid.components.exciters) read from the DYR file with
    TA/TB = 1 (no lead-lag), K = 200, TE = 0.01 s is the Kundur plugin's static exciter: its 27
    eigenvalues (full variant, no washout, no compensation, TCSC lag set aside) within 1e-9,
    plus one -1/TB per machine from the lead-lag's cancelled pole and zero."""
    pytest.importorskip("tcscframe.grid.components.exciters")
    registry = get_registry()
    plant = registry.create("plant", "psse-case", {
        **_kundur_with(tmp_path, ["'SEXS' 1 1.0 2.0 200 0.01 -10 10"]),
        "inputs": ["G1.Vref"], "outputs": ["G1.omega"]})
    ours = _eigenvalues(plant, OperatingPoint("base"))
    kundur = registry.create("plant", "kundur-two-area", {
        "variant": "full", "washout": False, "tcsc_compensation": 0.0})
    theirs = _eigenvalues(kundur, OperatingPoint("base"))
    theirs = np.delete(theirs, np.argmin(np.abs(theirs + 100.0)))
    assert ours.size == theirs.size + 4 == 31
    distance = np.abs(theirs[:, None] - ours[None, :]) / np.abs(theirs[:, None])
    assert np.max(distance.min(axis=1)) < 1e-9
    extra = [e for e in ours if np.min(np.abs(e - theirs)) > 1e-6 * abs(e)]
    assert np.allclose(extra, -0.5)


def test_exciter_stabiliser_and_governor_of_the_library_linearise_exactly(tmp_path):
    """SEXS, STAB1 and TGOV1 on every Kundur machine from the DYR file (51 states): the
    analytic linear model (every block's Jacobians through the assembler) is the
    central-difference one, and the speed reaches the stabiliser (its Vs output moves with
    omega)."""
    for module in ("exciters", "stabilisers", "governors"):
        pytest.importorskip(f"tcscframe.grid.components.{module}")
    registry = get_registry()
    plant = registry.create("plant", "psse-case", {
        **_kundur_with(tmp_path, ["'SEXS' 1 0.1 10 200 0.01 -10 10",
                                  "'STAB1' 1 20 10 0.05 0.02 3 5.4 0.1",
                                  "'TGOV1' 1 0.05 0.5 1.2 0.0 2.1 7.0 0.0"]),
        "inputs": ["G1.Pref", "G2.Vref"], "outputs": ["G1.omega", "G1.Vs", "line7-8.P"]})
    assert len(plant.state_names) == 51
    eq = plant.equilibrium(OperatingPoint("base"))
    analytic = registry.create("lineariser", "analytic").linearise(plant, eq)
    numeric = registry.create("lineariser", "central-difference").linearise(plant, eq)
    for name in "ABCD":
        a, n = getattr(analytic, name), getattr(numeric, name)
        assert np.max(np.abs(a - n)) < 1e-6 * max(1.0, np.max(np.abs(n))), name
    speed, vs = (list(plant.state_names).index("G1.omega"), 1)
    assert abs(analytic.C[vs, speed]) > 0


def test_constant_current_and_admittance_load_parts_hold_in_the_dynamics(tmp_path):
    """Bus 7's load with PSS/E constant-current and constant-admittance parts: the dynamic
    loads draw at the load-flow voltages what the load flow drew (the assembled system is at
    rest and the network balances, checked by initialise to 1e-7; here to 1e-10), and under
    a load step the parts scale with the rest."""
    from pathlib import Path

    raw = (Path(__file__).parents[2] / "plugins" / "tcscframe_matpower" / "cases"
           / "kundur-two-area.raw").read_text()
    old = "7, '1', 1, 1, 1, 967.0, 100.0, 0, 0, 0, 0,"
    assert old in raw
    (tmp_path / "zip.raw").write_text(raw.replace(
        old, "7, '1', 1, 1, 1, 567.0, 60.0, 200.0, 20.0, 200.0, -20.0,"))
    plant = _psse(raw=str(tmp_path / "zip.raw"), inputs=["G1.Efd"],
                  outputs=["bus7.V", "line6-7.P"])
    for op in (OperatingPoint("base"), OperatingPoint("x", {"loads": {"7": {"p": 1.1}}})):
        eq = plant.equilibrium(op)
        bound = plant.at(eq)
        assert np.max(np.abs(bound.f(eq.x, eq.z, eq.u))) < 1e-10
        assert np.max(np.abs(bound.g(eq.x, eq.z, eq.u))) < 1e-10
    analytic = get_registry().create("lineariser", "analytic").linearise(plant, eq)
    numeric = get_registry().create("lineariser", "central-difference").linearise(plant, eq)
    for name in "ABCD":
        a, n = getattr(analytic, name), getattr(numeric, name)
        assert np.max(np.abs(a - n)) < 1e-5 * max(1.0, np.max(np.abs(n))), name
    k = list(plant.network.names).index("bus7")
    _, _, _, parts, _ = plant._network_at(type(plant).OperatingPointParameters(
        loads={"7": {"p": 1.1}}))
    assert [part[k] * 100 for part in parts] == pytest.approx(
        [567.0 * 1.1 + 60.0j, 200.0 * 1.1 + 20.0j, 200.0 * 1.1 + 20.0j])
