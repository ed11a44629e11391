"""The Kundur plugin's static exciter, T_E Efd' = K_A (Vref - |V|) - Efd (docs/kundur.md), is
the library's PST smpexc with T_R = T_B = T_C = 0 and no limits, and PSS/E's SEXS with
T_A/T_B = T_B = 0: at the plugin's equilibrium the library block returns the plugin's
reference, and its f and Jacobian equal the plugin's exciter rows (1e-12; f to 1e-11 absolute,
the rounding of its K_A/T_E = 2e4 terms) there and at points off it. (The plugin takes its
exciter rows from the smpexc block's state-space form, tcscframe_kundur.machines; the SEXS
block is a second, independent reading of the same equation.)"""

import numpy as np
import pytest

from tcscframe import OperatingPoint
from tcscframe.grid.components.exciters import SEXS
from tcscframe.grid.components.pst_controls import PSTSimpleExciter
from tcscframe.registry import get_registry


@pytest.fixture(scope="module")
def bound():
    plant = get_registry().create("plant", "kundur-two-area", {"variant": "full",
                                                                "exciter_gain": {"G2": 150.0}})
    eq = plant.equilibrium(OperatingPoint("base"))
    return plant.at(eq), eq


def _blocks(plant, j):
    ka, te = float(plant.exciter_gain[j]), float(plant.exciter_time_constant[j])
    return (PSTSimpleExciter(f"{plant.machines[j]}.exc", 0.0, ka, te, 0.0, 0.0),
            SEXS(f"{plant.machines[j]}.SEXS", 0.0, 0.0, ka, te, -1e6, 1e6))


def _terminal(plant, z, j):
    column = plant.bus_column[plant.machine_bus[j]]
    return complex(z[column], z[column + 1]), column


@pytest.mark.parametrize("which", [0, 1], ids=["smpexc", "SEXS"])
def test_library_exciter_is_the_kundur_exciter(bound, which):
    plant, eq = bound
    jac = plant.jacobians(eq)
    rng = np.random.default_rng(3)
    for j, machine in enumerate(plant.machines):
        block = _blocks(plant, j)[which]
        row = plant.index["Efd"][j]
        v, column = _terminal(plant, eq.z, j)
        x0, ports = block.initialise({"Efd": eq.x[row], "Vt": abs(v)})
        assert ports["Vref"] == pytest.approx(plant.setpoints.voltage_reference[j], rel=1e-12)
        assert x0[block.states.index("Efd")] == pytest.approx(eq.x[row], rel=1e-12)
        for step in range(4):
            # at the equilibrium, then at random points off it (the exciter row is linear)
            x = eq.x + (0.05 * rng.standard_normal(eq.x.size) if step else 0.0)
            z = eq.z + (0.05 * rng.standard_normal(eq.z.size) if step else 0.0)
            v, _ = _terminal(plant, z, j)
            u = np.array([abs(v), ports["Vref"], 0.0])
            state = np.array([x[row]])
            rate = block.f(state, u)[0]
            # the rate is a difference of terms K_A/T_E |V| ~ 2e4: rounding ~1e-16 of those
            assert rate == pytest.approx(plant.f(x, z, eq.u)[row], rel=1e-12, abs=1e-11)
            j_block = block.jacobians(state, u)
            j_plant = plant.jacobians(type(eq)(eq.operating_point, x, z, eq.u, eq.y,
                                               eq.diagnostics)) if step else jac
            assert j_block.fx[0, 0] == pytest.approx(j_plant["fx"][row, row], rel=1e-12)
            # Vt = |V|: d/d(Re V, Im V) = (Re V, Im V)/|V|
            d_vt = np.array([v.real, v.imag]) / abs(v)
            np.testing.assert_allclose(j_block.fu[0, 0] * d_vt,
                                       j_plant["fz"][row, column:column + 2], rtol=1e-12)
            assert j_block.hx[0, 0] == 1.0 and not np.any(j_block.hu)
        assert block.outputs == ("Efd",) and block.states[-1] == "Efd"
