"""The matpower-case plant: its linear modes (analytic Jacobians) against the classical model's
textbook form on the Kron-reduced network (an independent second method), and its one-line
errors."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.registry import get_registry
from tcscframe.types import OperatingPoint


def _plant(**parameters):
    return get_registry().create("plant", "matpower-case", parameters)


def _kron_modes(plant, eq):
    """Eigenvalues of ``2H/omega_b delta'' + D/omega_b delta' + K delta = 0``, ``K = dP/d delta`` (Kundur 1994,
    sec. 12.3; Anderson & Fouad ch. 2) with the synchronising coefficients
    ``K_ij = dP_i/d delta_j`` of the network reduced to the machines' internal nodes (loads as
    admittances, each machine's X'd as a branch), in absolute angles: one zero eigenvalue
    more than the plant, whose angles are relative to a reference machine."""
    b = plant.at(eq)
    n_bus, n_m = b.ybus.shape[0], len(b.labels)
    y_network = b.ybus + np.diag(b.setpoints.load_admittance)
    y_machine = 1.0 / (1j * b.reactance)
    y_network[b.machine_bus, b.machine_bus] += y_machine
    y_gn = np.zeros((n_m, n_bus), complex)
    y_gn[np.arange(n_m), b.machine_bus] = -y_machine
    reduced = np.diag(y_machine) - y_gn @ np.linalg.solve(y_network, y_gn.T)
    delta, _, _, _, _ = b._unpack(eq.x, eq.z)
    emf = b.setpoints.emf * np.exp(1j * delta)
    # P_i = Re(E_i conj(sum_j Y_ij E_j)); dP_i/d delta_j = Re(E_i conj(j Y_ij E_j)) (i != j)
    coupling = (emf[:, None] * np.conj(1j * reduced * emf[None, :])).real
    # K_ij = -dP_i/d delta_j, K_ii = sum_j dP_i/d delta_j (j != i): the rows of dP/d delta
    # sum to zero (turning every angle together changes nothing)
    stiffness = coupling - np.diag(np.diag(coupling))
    stiffness = -stiffness + np.diag(stiffness.sum(axis=1))
    to_machine = (plant.case.base_mva / b.rating)[:, None]
    a = np.block([[np.zeros((n_m, n_m)), b.omega_b * np.eye(n_m)],
                  [to_machine * stiffness / (2 * b.inertia[:, None]),
                   -np.diag(b.damping / (2 * b.inertia))]])
    return np.linalg.eigvals(a)


@pytest.mark.parametrize("parameters", [{"file": "case14"},
                                        {"file": "case39", "machines": {"G10": {"inertia_h": 50}}}])
def test_modes_are_those_of_the_kron_reduced_classical_model(parameters):
    plant = _plant(**parameters)
    eq = plant.equilibrium(OperatingPoint("base", {"load_scale": 1.05}))
    model = get_registry().create("lineariser", "analytic").linearise(plant, eq)
    ours = np.linalg.eigvals(model.A)
    reference = _kron_modes(plant, eq)
    reference = np.delete(reference, np.argmin(np.abs(reference)))
    assert ours.size == reference.size == 2 * len(plant.labels) - 1
    # every eigenvalue of each set has its match in the other (equal real parts -D/4H make
    # a sorted comparison pair them by rounding)
    distance = np.abs(ours[:, None] - reference[None, :]) / np.abs(reference[None, :])
    assert np.max(distance.min(axis=0)) < 1e-9 and np.max(distance.min(axis=1)) < 1e-9


def test_equilibrium_reproduces_the_load_flow_dispatch():
    plant = _plant(file="case14")
    eq = plant.equilibrium(OperatingPoint("base"))
    assert eq.diagnostics["generators"]["G2"]["p_mw"] == pytest.approx(40.0)
    assert eq.diagnostics["load_flow"]["mismatch_pu"] < 1e-10
    bound = plant.at(eq)
    assert np.max(np.abs(bound.f(eq.x, eq.z, eq.u))) < 1e-12
    assert np.max(np.abs(bound.g(eq.x, eq.z, eq.u))) < 1e-10


@pytest.mark.parametrize("parameters, message", [
    ({"file": "case14", "machines": {"G9": {}}}, "'G9' is not an in-service generator"),
    ({"file": "case14", "inputs": ["G1.Vref"]}, "'G1.Vref' is not an input"),
    ({"file": "case14", "outputs": ["bus99.V"]}, "'bus99.V' is not an output"),
    ({"file": "case14", "reference_generator": "G7"}, "'G7' is not an in-service"),
    ({"file": "no-such-case"}, "not found .* shipped: case14, case14.raw, case39"),
])
def test_bad_parameters_are_one_line_errors(parameters, message):
    with pytest.raises(ModelError, match=message):
        _plant(**parameters)


def test_several_generators_at_one_bus_are_refused(tmp_path):
    from pypower.api import case14

    from tcscframe.grid import write_matpower

    ppc = case14()
    gen = np.vstack([ppc["gen"], ppc["gen"][1]])
    path = write_matpower(tmp_path / "two.m", "two", 100, ppc["bus"], gen, ppc["branch"])
    with pytest.raises(ModelError, match="several generators in service at bus 2"):
        _plant(file=str(path))


def test_a_raw_file_of_the_same_network_gives_the_same_modes(tmp_path):
    """case14 read from its .m file and from a PSS/E RAW v33 file of the same data (written
    by the RAW reader's test writer): the same 9 eigenvalues."""
    import importlib.util
    from pathlib import Path

    from pypower.api import case14

    spec = importlib.util.spec_from_file_location(
        "raw_writer", Path(__file__).resolve().parents[1] / "core" / "test_grid_psse.py")
    writer = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(writer)
    path = tmp_path / "case14.raw"
    path.write_text(writer._raw(case14(), "kv"))
    lineariser = get_registry().create("lineariser", "central-difference")
    modes = []
    for file in ("case14", str(path)):
        plant = _plant(file=file)
        model = lineariser.linearise(plant, plant.equilibrium(OperatingPoint("base")))
        modes.append(np.linalg.eigvals(model.A))
    distance = np.abs(modes[0][:, None] - modes[1][None, :]) / np.abs(modes[1][None, :])
    assert modes[0].size == 9 and np.max(distance.min(axis=1)) < 1e-6


def _raw_writer():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "raw_writer", Path(__file__).resolve().parents[1] / "core" / "test_grid_psse.py")
    writer = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(writer)
    return writer._raw


GENCLS = {1: (6.0, 1.0), 2: (4.5, 2.0), 3: (3.0, 0.5), 6: (2.5, 3.0), 8: (3.5, 1.5)}


@pytest.fixture
def raw_and_dyr(tmp_path):
    """case14 as RAW with a source reactance ZX = 0.25 on every generator, and a DYR file
    with a GENCLS record per generator, one split over two lines, plus an induction motor
    (a model the library does not have)."""
    from pypower.api import case14

    text = _raw_writer()(case14())
    lines = text.splitlines()
    start = lines.index("0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA") + 1
    end = lines.index("0 / END OF GENERATOR DATA, BEGIN BRANCH DATA")
    for k in range(start, end):
        fields = lines[k].split(", ")
        fields[10] = "0.25"                   # ZX
        lines[k] = ", ".join(fields)
    raw = tmp_path / "c14.raw"
    raw.write_text("\n".join(lines) + "\n")
    records = [f"{bus} 'GENCLS' 1 {h} {d} /" for bus, (h, d) in GENCLS.items()]
    records[2] = "3 'GENCLS' '1'\n   3.0 0.5 / split record"
    records.append("1 'CIMTR3' 1 0.1 10 100 0.1 0 3 /")
    dyr = tmp_path / "c14.dyr"
    dyr.write_text("\n".join(records) + "\n")
    return raw, dyr


def test_gencls_records_give_the_modes_of_the_classical_plant(raw_and_dyr):
    """psse-case (GENCLS blocks on the assembler) against the matpower-case plant (its own
    classical model, checked against the Kron-reduced textbook form above) given the same
    machines: H, D and X'd = ZX converted from MBASE to the matpower plant's rating."""
    raw, dyr = raw_and_dyr
    registry = get_registry()
    plant = registry.create("plant", "psse-case", {"raw": str(raw), "dyr": str(dyr),
                                                   "ignore_models": ["CIMTR3"],
                                                   "outputs": ["G2.omega", "G3.Pe"]})
    reference = _plant(file=str(raw))
    mbase = plant.case.gen[:, 6]
    machines = {label: {"inertia_h": h * mb / rating, "damping": d * mb / rating,
                        "transient_reactance": 0.25 * rating / mb}
                for label, (h, d), mb, rating in zip(reference.labels, GENCLS.values(), mbase,
                                                     reference.rating)}
    reference = _plant(file=str(raw), machines=machines)
    lineariser = registry.create("lineariser", "analytic")
    op = OperatingPoint("base", {"load_scale": 1.05, "generation_scale": 1.05})
    eq = plant.equilibrium(op)
    ours = np.linalg.eigvals(lineariser.linearise(plant, eq).A)
    theirs = np.linalg.eigvals(lineariser.linearise(reference, reference.equilibrium(op)).A)
    assert sorted(plant.state_names) == sorted(reference.state_names)
    distance = np.abs(ours[:, None] - theirs[None, :]) / np.abs(theirs[None, :])
    assert np.max(distance.min(axis=1)) < 1e-9 and np.max(distance.min(axis=0)) < 1e-9
    bound = plant.at(eq)
    assert np.max(np.abs(bound.f(eq.x, eq.z, eq.u))) < 1e-10
    assert np.max(np.abs(bound.g(eq.x, eq.z, eq.u))) < 1e-10
    # G3 (bus 3) produces no P in case14: its air-gap power is its source resistance's loss, 0
    assert eq.y[1] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("edit, message", [
    (None, r"c14.dyr:7: DYR model 'CIMTR3' is not supported .* ignore_models"),
    (("2 'GENCLS' 1", "2 'GENCLS' 7"), r"c14.dyr:2: GENCLS for bus 2 machine '7': no such"),
    (("6 'GENCLS' 1 2.5 3.0 /", "6 'GENCLS' 1 2.5 /"),
     r"c14.dyr:5: GENCLS for G4 takes 2 parameters \(H, D\), got 1"),
    (("8 'GENCLS' 1", "1 'GENCLS' 1"), r"c14.dyr:6: a second machine model for bus 1"),
    (("8 'GENCLS' 1 3.5 1.5 /", "8 'GENROU' 1 8 0.03 0.4 0.05 3.5 0 1.8 1.7 0.3 0.55 0.25 "
      "0.3 0 0 /"), r"c14.dyr:6: GENROU for G5: X''d = 0.25 must exceed Xl = 0.3"),
    (("8 'GENCLS' 1 3.5 1.5 /", "8 'GENCLS' 1 3.5 1.5"), r"c14.dyr:6: record not ended"),
    (("6 'GENCLS' 1 2.5 3.0 /", "6 'GENCLS' 1 2.5 3.0"),     # runs into the next record
     r"c14.dyr:5: GENCLS record: could not convert string to float: 'GENCLS'"),
])
def test_dyr_errors_name_the_line(raw_and_dyr, edit, message):
    raw, dyr = raw_and_dyr
    text = dyr.read_text()
    if edit is not None:
        assert edit[0] in text
        text = text.replace(edit[0], edit[1], 1)
        if "not ended" in message:
            text = text.replace("1 'CIMTR3' 1 0.1 10 100 0.1 0 3 /\n", "")
    dyr.write_text(text)
    with pytest.raises(ModelError, match=message):
        get_registry().create("plant", "psse-case", {"raw": str(raw), "dyr": str(dyr)})


def test_a_raw_files_load_parts_and_remote_regulation_reach_the_plant(tmp_path):
    """case14 as RAW with bus 9's load split into constant power, current and admittance
    parts and the condenser at bus 8 holding bus 7 at 1.065 pu: the matpower-case plant's
    load flow honours both (|V7| = 1.065) and its constant-admittance loads, taken from the
    load drawn at the solved voltages, leave the network balanced at the equilibrium."""
    from pypower.api import case14

    text = _raw_writer()(case14())
    load = "9, '1', 1, 1, 1, 29.5, 16.6, 0, 0, 0, 0,"
    condenser = "8, '1', 0.0, 17.4, 24.0, -6.0, 1.09, 0,"
    assert load in text and condenser in text
    path = tmp_path / "parts.raw"
    path.write_text(text.replace(load, "9, '1', 1, 1, 1, 9.5, 6.6, 10.0, 5.0, 10.0, -5.0,")
                    .replace(condenser, "8, '1', 0.0, 17.4, 24.0, -6.0, 1.065, 7,"))
    plant = _plant(file=str(path), outputs=["bus7.V", "bus9.V"])
    eq = plant.equilibrium(OperatingPoint("base"))
    assert eq.y[0] == pytest.approx(1.065, abs=1e-10) and abs(eq.y[1] - 1.0) > 1e-3
    bound = plant.at(eq)
    assert np.max(np.abs(bound.g(eq.x, eq.z, eq.u))) < 1e-9
    assert np.max(np.abs(bound.f(eq.x, eq.z, eq.u))) < 1e-9
