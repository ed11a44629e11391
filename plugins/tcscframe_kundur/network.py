"""Bus admittance matrix and power flow of the two-area system, on the shared network library
(:mod:`tcscframe.grid`).

The network is held as a fixed sparse admittance matrix plus the one branch whose impedance the
TCSC changes (a :class:`tcscframe.grid.SeriesDevice`), so that the dynamic model can rebuild its
effect for any TCSC reactance cheaply.

TCSC placement (see ``docs/kundur.md``): the TCSC is in series with the bus 7-8 double circuit.
The two identical 110 km circuits are combined into one pi equivalent; the TCSC's capacitive
reactance ``X_tcsc`` is subtracted from that pi's *series* branch, so the line-charging halves
stay at buses 7 and 8. The tie-line reactance that the compensation refers to is the series
reactance of the whole 7-8-9 corridor (both double circuits), 2 x 110 km x 0.001 / 2 = 0.11 pu.

References
----------
P. Kundur, *Power System Stability and Control*, 1994, Example 12.6 (data).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from tcscframe import grid

from . import data


@dataclass(frozen=True)
class Network:
    """Admittances of the 11-bus system on 100 MVA, buses indexed ``bus - 1``.

    Attributes
    ----------
    y_fixed : scipy.sparse.csr_matrix (11, 11)
        Everything except the series branch of the TCSC circuit (bus 7-8).
    tcsc_from, tcsc_to : int
        0-based indices of the TCSC circuit's ends (bus 7 and bus 8).
    tcsc_line_impedance : complex
        Series impedance of the bus 7-8 double circuit (two circuits in parallel), pu.
    tie_line_reactance : float
        Series reactance of the 7-8-9 corridor, pu: the base of the compensation share.
    tcsc : tcscframe.grid.SeriesDevice
        The TCSC as a series device on the bus 7-8 circuit.
    """

    y_fixed: sp.csr_matrix
    tcsc_from: int
    tcsc_to: int
    tcsc_line_impedance: complex
    tie_line_reactance: float
    tcsc: grid.SeriesDevice = field(default=None)
    n_buses: int = len(data.BUSES)
    shunt_admittance: np.ndarray = field(default=None)
    y_fixed_dense: np.ndarray = field(default=None)

    @property
    def max_tcsc_reactance(self) -> float:
        """Largest TCSC reactance accepted, pu: 95 % of the bus 7-8 circuit's series reactance
        (beyond it the corridor approaches series resonance and the power flow is meaningless)."""
        return 0.95 * self.tcsc_line_impedance.imag

    def tcsc_branch_admittance(self, x_tcsc):
        """Series admittance of the bus 7-8 circuit with a TCSC of capacitive reactance
        ``x_tcsc`` (pu, positive = capacitive) in series."""
        return self.tcsc.admittance(x_tcsc)

    def network_currents(self, voltage: np.ndarray, x_tcsc: float) -> np.ndarray:
        """``Y(x_tcsc) V``: current leaving each bus into the network (dense: at 11 buses a
        dense product is ten times faster than a sparse one, and f, g are called often)."""
        current = self.y_fixed_dense @ voltage
        i, k = self.tcsc_from, self.tcsc_to
        branch = self.tcsc_branch_admittance(x_tcsc) * (voltage[i] - voltage[k])
        current[i] += branch
        current[k] -= branch
        return current

    def dense_admittance_matrix(self, x_tcsc: float) -> np.ndarray:
        """:meth:`admittance_matrix` as a dense array (for the Jacobians, which the simulator
        asks for hundreds of times: building the sparse sum cost more than the rest)."""
        y = self.tcsc_branch_admittance(x_tcsc)
        i, k = self.tcsc_from, self.tcsc_to
        matrix = np.array(self.y_fixed_dense, dtype=complex)
        matrix[i, i] += y
        matrix[k, k] += y
        matrix[i, k] -= y
        matrix[k, i] -= y
        return matrix

    def admittance_matrix(self, x_tcsc: float) -> sp.csr_matrix:
        """Full bus admittance matrix with the TCSC set to ``x_tcsc``."""
        y = self.tcsc_branch_admittance(x_tcsc)
        i, k = self.tcsc_from, self.tcsc_to
        extra = sp.csr_matrix(([y, -y, -y, y], ([i, i, k, k], [i, k, i, k])),
                              shape=(self.n_buses, self.n_buses))
        return (self.y_fixed + extra).tocsr()


def build_network(network_data: data.NetworkData, machine_rating_mva: float) -> Network:
    """Assemble :class:`Network` from line and transformer data (Kundur 1994, Ex. 12.6)."""
    n = len(data.BUSES)
    x_transformer = network_data.transformer_reactance * data.SYSTEM_BASE_MVA / machine_rating_mva
    ends, resistance, reactance, charging, labels = [], [], [], [], []
    for gen_bus, net_bus in data.TRANSFORMERS:
        ends.append((gen_bus - 1, net_bus - 1))
        resistance.append(0.0)
        reactance.append(x_transformer)
        charging.append(0.0)
        labels.append(f"transformer {gen_bus}-{net_bus}")
    for a, b, length_km, circuits in data.LINES:
        # the parallel circuits as one pi: impedance / circuits, charging x circuits
        ends.append((a - 1, b - 1))
        resistance.append(network_data.line_resistance_per_km * length_km / circuits)
        reactance.append(network_data.line_reactance_per_km * length_km / circuits)
        charging.append(network_data.line_susceptance_per_km * length_km * circuits)
        labels.append(f"line {a}-{b}")
    ends = np.array(ends)
    branches = grid.branch_table(ends[:, 0], ends[:, 1], resistance, reactance, charging,
                                 labels=labels)
    shunt = np.zeros(n, complex)
    for bus, mvar in data.SHUNT_CAPACITORS_MVAR.items():
        shunt[bus - 1] = 1j * mvar / data.SYSTEM_BASE_MVA
    tcsc_branch = len(data.TRANSFORMERS) + [(a, b) for a, b, _, _ in data.LINES].index(
        data.TCSC_BRANCH)
    # summed branch by branch: the rounding this plugin's shipped results were validated with
    network = grid.build_network(n, branches, shunt, [("TCSC (bus 7-8)", tcsc_branch)],
                                 by_branch=True)
    tcsc = network.devices[0]
    tie_x = sum(network_data.line_reactance_per_km * length / circuits
                for a, b, length, circuits in data.LINES if (a, b) in data.TIE_LINE_CORRIDOR)
    return Network(y_fixed=network.fixed, tcsc_from=tcsc.from_bus, tcsc_to=tcsc.to_bus,
                   tcsc_line_impedance=tcsc.line_impedance, tie_line_reactance=float(tie_x),
                   tcsc=tcsc, shunt_admittance=shunt, y_fixed_dense=network.fixed.toarray())


# --------------------------------------------------------------------------------------------
# Power flow
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PowerFlowResult:
    """A converged power flow: complex bus voltages and the generators' P and Q (pu, 100 MVA).

    ``pickup`` is the distributed-slack variable lambda (pu): generator ``g`` produces its
    scheduled power plus ``participation[g] * pickup``.
    """

    voltage: np.ndarray
    generator_p: dict
    generator_q: dict
    iterations: int
    mismatch: float
    pickup: float


def solve_power_flow(ybus, load_power, generators, slack, participation=None,
                     slack_angle=0.0, max_iterations=20, tolerance=1e-10):
    """Newton-Raphson power flow (:func:`tcscframe.grid.solve_load_flow`).

    Parameters
    ----------
    ybus : sparse (n, n) complex
    load_power : ndarray (n,) complex
        Constant-power load at each bus, pu (P + jQ consumed).
    generators : dict name -> (bus index, scheduled P pu, voltage setpoint pu)
        Every generator bus is a PV bus; the slack's bus is also the angle reference.
    slack : str
        Generator whose bus is the angle reference (and, without ``participation``, the one
        generator that takes up the power balance).
    participation : dict name -> share, optional
        Distributed slack: the generators listed pick up the imbalance in these shares (summing
        to 1); the slack generator then keeps its scheduled power unless it is listed.
    slack_angle : float
        Reference angle, rad.

    Raises
    ------
    ModelError
        When the iteration does not converge, naming the last iteration and its mismatch.
    """
    n = ybus.shape[0]
    bus_type = np.full(n, int(grid.BusType.PQ))
    generation = np.zeros(n, complex)
    magnitude = np.ones(n)
    share = None if participation is None else np.zeros(n)
    for name, (bus, p_pu, v_pu) in generators.items():
        bus_type[bus] = grid.BusType.PV
        generation[bus] += p_pu
        magnitude[bus] = v_pu
        if share is not None:
            share[bus] += participation.get(name, 0.0)
    bus_type[generators[slack][0]] = grid.BusType.SLACK
    flow = grid.solve_load_flow(
        ybus, bus_type, generation, load_power, (magnitude, np.full(n, slack_angle)),
        participation=share, tolerance=tolerance, max_iterations=max_iterations,
        bus_names=[f"bus{k + 1}" for k in range(n)])
    # One generator per bus in this system: the bus injection is the generator's.
    produced = flow.injection + load_power
    gen_p = {name: float(produced[bus].real) for name, (bus, _, _) in generators.items()}
    gen_q = {name: float(produced[bus].imag) for name, (bus, _, _) in generators.items()}
    return PowerFlowResult(flow.voltage, gen_p, gen_q, flow.iterations, flow.mismatch,
                           flow.pickup)
