"""The assembler of tcscframe.grid.components.assembly: layout and names, initialisation from
a load flow, and its analytic Jacobians against central differences of its own f, g, h on a
three-bus system with a machine of each kind, an exciter and a droop governor with direct
feedthrough (test blocks written to the Block contract, tests/support/blocks.py)."""

import numpy as np
import pytest
from support.blocks import Droop, FirstOrderExciter

from tcscframe import grid
from tcscframe.errors import ModelError
from tcscframe.grid.components import assembly as asm
from tcscframe.grid.components import machines as mc


def three_bus(with_controls=True, reference="G1"):
    branches = grid.branch_table([0, 1, 0], [2, 2, 1], [0.01, 0.01, 0.02], [0.1, 0.12, 0.2],
                                 [0.02, 0.02, 0.04])
    ybus = grid.admittance_matrix(3, branches, dense=True)
    load = np.array([0, 0, 2.5 + 0.8j])
    flow = grid.solve_load_flow(ybus, np.array([3, 2, 1]), np.array([0, 1.2 + 0j, 0]), load,
                                (np.array([1.03, 1.01, 1.0]), np.zeros(3)))
    g1 = mc.genrou("G1", 5.0, 1.0, 1.8, 1.7, 0.3, 0.55, 0.25, 0.2, 8.0, 0.4, 0.03, 0.05, 0.1,
                   0.4, 0.003, machine_base_mva=300.0)
    g2 = mc.classical("G2", 4.0, 2.0, 0.3, machine_base_mva=200.0)
    blocks1 = (g1, FirstOrderExciter("G1.EX"), Droop("G1.GOV")) if with_controls else (g1,)
    generators = [asm.Generator("G1", 0, blocks1), asm.Generator("G2", 1, (g2,))]
    loads = asm.Loads.zip(load, flow.voltage, p=(0.5, 0.3, 0.2), q=(1.0, 0.0, 0.0))
    system = asm.DynamicSystem(generators, ybus, ["bus1", "bus2", "bus3"], loads,
                               reference=reference, branches=grid.branch_admittances(branches))
    currents = np.conj(flow.generation[[0, 1]] / flow.voltage[[0, 1]])
    return system, flow, currents


def test_layout_names_and_rest():
    system, flow, currents = three_bus()
    x, z, s = system.initialise(flow.voltage, currents)
    assert system.state_names == ("G1.omega", "G1.Eq_t", "G1.psi_1d", "G1.Ed_t", "G1.psi_2q",
                                  "G1.EX.Efd", "G2.delta", "G2.omega")
    assert system.setpoint_names == ("G1.Vref", "G1.Vs", "G1.Pref", "G2.Efd", "G2.Pm")
    assert system.algebraic_names[:2] == ("bus1.e", "bus1.f")
    assert np.max(np.abs(system.f(x, z, s))) < 1e-9
    assert np.max(np.abs(system.g(x, z, s))) < 1e-9
    signals = system.signal_index(["G1.Pm", "G1.Pref", "G1.Vt", "bus3.V", "line1-3.P",
                                   "G2.Pe", "bus3.angle", "line1-3.Q"])
    values = system.h(x, z, s, signals)
    # the branch's own two-port admittances (grid.branch_admittances), an independent formula
    br = grid.branch_admittances(grid.branch_table([0], [2], [0.01], [0.1], [0.02]))
    v = flow.voltage
    s13 = v[0] * np.conj(br.yff[0] * v[0] + br.yft[0] * v[2])
    assert values[4] + 1j * values[7] == pytest.approx(s13, rel=1e-12)
    assert values[6] == pytest.approx(np.angle(v[2]), rel=1e-12)
    assert values[0] == pytest.approx(values[1])          # droop at rated speed
    assert values[2] == pytest.approx(1.03, rel=1e-9)     # the load flow's set point
    assert values[3] == pytest.approx(abs(flow.voltage[2]))
    # G2's air-gap power = its scheduled 1.2 pu on 200 MVA (GENCLS without resistance)
    assert values[5] == pytest.approx(1.2 * 100 / 200, rel=1e-9)
    with pytest.raises(ModelError, match="'G9.omega' is not one of"):
        system.signal_index(["G9.omega"])


def _central(function, point, step=1e-6):
    cols = []
    for k in range(point.size):
        d = np.zeros_like(point)
        d[k] = step * max(1.0, abs(point[k]))
        cols.append((function(point + d) - function(point - d)) / (2 * d[k]))
    return np.column_stack(cols)


@pytest.mark.parametrize("reference", ["G1", None])
def test_jacobians_match_central_differences(reference):
    system, flow, currents = three_bus(reference=reference)
    x, z, s = system.initialise(flow.voltage, currents)
    rng = np.random.default_rng(2)
    # off the rest state so that no term vanishes by symmetry
    x = x + 0.01 * rng.standard_normal(x.size)
    z = z + 0.01 * rng.standard_normal(z.size)
    signals = system.signal_index(["G1.Pm", "G1.omega", "G2.Pe", "G1.Qe", "bus3.V",
                                   "line1-3.P", "line3-2.P", "G1.Vref", "bus2.angle",
                                   "line1-2.Q"])
    jac = system.jacobians(x, z, s, signals)
    funcs = {"f": lambda a, b, c: system.f(a, b, c), "g": lambda a, b, c: system.g(a, b, c),
             "h": lambda a, b, c: system.h(a, b, c, signals)}
    for name, fn in funcs.items():
        numeric = {"x": _central(lambda v: fn(v, z, s), x),
                   "z": _central(lambda v: fn(x, v, s), z),
                   "s": _central(lambda v: fn(x, z, v), s)}
        for wrt, expected in numeric.items():
            assert jac[name + wrt] == pytest.approx(expected, rel=1e-5, abs=1e-6), name + wrt


def test_state_space_and_missing_modules_tolerated():
    system, flow, currents = three_bus()
    x, z, s = system.initialise(flow.voltage, currents)
    jac = system.jacobians(x, z, s, system.signal_index(["G1.omega"]))
    A, B, C, D = asm.state_space(jac, [system.setpoint_names.index("G1.Vref")])
    assert A.shape == (8, 8) and B.shape == (8, 1) and C.shape == (1, 8)
    assert np.all(np.linalg.eigvals(A).real < 0)
    models = asm.dyr_models()
    assert {"GENCLS", "GENROU", "GENSAL"} <= set(models)
    assert models["GENROU"][0] == "machine"
