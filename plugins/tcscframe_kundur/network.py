"""Bus admittance matrix and Newton-Raphson power flow of the two-area system.

The network is held as a fixed sparse admittance matrix plus the one branch whose impedance the
TCSC changes, so that the dynamic model can rebuild its effect for any TCSC reactance cheaply.

TCSC placement (see ``docs/kundur.md``): the TCSC is in series with the bus 7-8 double circuit.
The two identical 110 km circuits are combined into one pi equivalent; the TCSC's capacitive
reactance ``X_tcsc`` is subtracted from that pi's *series* branch, so the line-charging halves
stay at buses 7 and 8. The tie-line reactance that the compensation refers to is the series
reactance of the whole 7-8-9 corridor (both double circuits), 2 x 110 km x 0.001 / 2 = 0.11 pu.

References
----------
R. D. Zimmerman, C. E. Murillo-Sanchez, R. J. Thomas, "MATPOWER", IEEE Trans. Power Systems
26(1), 2011 (the complex-derivative form of the power-flow Jacobian, ``dSbus_dV``).
P. Kundur, *Power System Stability and Control*, 1994, Example 12.6 (data).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from tcscframe.errors import ModelError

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
    """

    y_fixed: sp.csr_matrix
    tcsc_from: int
    tcsc_to: int
    tcsc_line_impedance: complex
    tie_line_reactance: float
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
        impedance = self.tcsc_line_impedance - 1j * x_tcsc
        if abs(impedance) < 1e-9:
            raise ModelError(f"TCSC reactance {x_tcsc} cancels the bus 7-8 line impedance")
        return 1.0 / impedance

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
    rows, cols, vals = [], [], []

    def add_branch(a, b, series_impedance, shunt_half=0.0, series=True):
        ia, ib = a - 1, b - 1
        if series:
            y = 1.0 / series_impedance
            rows.extend([ia, ia, ib, ib])
            cols.extend([ia, ib, ia, ib])
            vals.extend([y, -y, -y, y])
        rows.extend([ia, ib])
        cols.extend([ia, ib])
        vals.extend([1j * shunt_half, 1j * shunt_half])

    x_transformer = network_data.transformer_reactance * data.SYSTEM_BASE_MVA / machine_rating_mva
    for gen_bus, net_bus in data.TRANSFORMERS:
        add_branch(gen_bus, net_bus, 1j * x_transformer)
    tcsc_impedance = None
    for a, b, length_km, circuits in data.LINES:
        z = (network_data.line_resistance_per_km + 1j * network_data.line_reactance_per_km) \
            * length_km / circuits
        b_half = network_data.line_susceptance_per_km * length_km * circuits / 2.0
        is_tcsc = (a, b) == data.TCSC_BRANCH
        if is_tcsc:
            tcsc_impedance = z
        add_branch(a, b, z, b_half, series=not is_tcsc)
    shunt = np.zeros(n, complex)
    for bus, mvar in data.SHUNT_CAPACITORS_MVAR.items():
        shunt[bus - 1] = 1j * mvar / data.SYSTEM_BASE_MVA
    rows.extend(range(n))
    cols.extend(range(n))
    vals.extend(shunt)
    y_fixed = sp.csr_matrix((np.array(vals, complex), (rows, cols)), shape=(n, n))
    tie_x = sum(network_data.line_reactance_per_km * length / circuits
                for a, b, length, circuits in data.LINES if (a, b) in data.TIE_LINE_CORRIDOR)
    return Network(y_fixed=y_fixed, tcsc_from=data.TCSC_BRANCH[0] - 1,
                   tcsc_to=data.TCSC_BRANCH[1] - 1, tcsc_line_impedance=complex(tcsc_impedance),
                   tie_line_reactance=float(tie_x), shunt_admittance=shunt,
                   y_fixed_dense=y_fixed.toarray())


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


def _power_flow_jacobian(rows, cols, values, voltage, current):
    """dS/d(angle) and dS/d(|V|) as COO triplets over Y's sparsity pattern (MATPOWER
    ``dSbus_dV``, polar form), with the diagonal terms appended:

    dS/dangle = j diag(V) conj(diag(I) - Y diag(V)),
    dS/d|V| = diag(V) conj(Y diag(V/|V|)) + conj(diag(I)) diag(V/|V|).
    """
    unit = voltage / np.abs(voltage)
    buses = np.arange(voltage.size)
    all_rows = np.concatenate([rows, buses])
    all_cols = np.concatenate([cols, buses])
    d_angle = np.concatenate([-1j * voltage[rows] * np.conj(values * voltage[cols]),
                              1j * voltage * np.conj(current)])
    d_mag = np.concatenate([voltage[rows] * np.conj(values * unit[cols]),
                            np.conj(current) * unit])
    return all_rows, all_cols, d_angle, d_mag


def _reduced_jacobian(triplets, p_row, q_row, angle_col, mag_col, extra_column=None):
    """Assemble the NR Jacobian from COO triplets; ``*_row``/``*_col`` map buses to rows and
    columns (-1 where the equation or unknown is absent)."""
    rows, cols, d_angle, d_mag = triplets
    parts_r, parts_c, parts_v = [], [], []
    for row_map, part in ((p_row, np.real), (q_row, np.imag)):
        for col_map, block in ((angle_col, d_angle), (mag_col, d_mag)):
            r, c = row_map[rows], col_map[cols]
            keep = (r >= 0) & (c >= 0)
            parts_r.append(r[keep])
            parts_c.append(c[keep])
            parts_v.append(part(block[keep]))
    size = int(max(p_row.max(), q_row.max()) + 1)
    width = int(max(angle_col.max(), mag_col.max()) + 1)
    if extra_column is not None:
        nonzero = np.flatnonzero(extra_column)
        parts_r.append(nonzero)
        parts_c.append(np.full(nonzero.size, width))
        parts_v.append(extra_column[nonzero])
        width += 1
    return sp.csc_matrix((np.concatenate(parts_v), (np.concatenate(parts_r),
                                                    np.concatenate(parts_c))),
                         shape=(size, width))


def solve_power_flow(ybus, load_power, generators, slack, participation=None,
                     slack_angle=0.0, max_iterations=20, tolerance=1e-10):
    """Newton-Raphson power flow in polar coordinates with sparse Jacobian.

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
    gen_bus = {name: bus for name, (bus, _, _) in generators.items()}
    ref = gen_bus[slack]
    pq = [k for k in range(n) if k not in gen_bus.values()]
    distributed = participation is not None
    p_rows = [k for k in range(n) if k != ref or distributed]
    angle_cols = [k for k in range(n) if k != ref]

    ybus = sp.csr_matrix(ybus)
    coo = ybus.tocoo()
    p_row, q_row = np.full(n, -1), np.full(n, -1)
    p_row[p_rows] = np.arange(len(p_rows))
    q_row[pq] = len(p_rows) + np.arange(len(pq))
    angle_col, mag_col = np.full(n, -1), np.full(n, -1)
    angle_col[angle_cols] = np.arange(len(angle_cols))
    mag_col[pq] = len(angle_cols) + np.arange(len(pq))
    scheduled = np.zeros(n, complex)
    share = np.zeros(n)
    magnitude = np.ones(n)
    for name, (bus, p_pu, v_pu) in generators.items():
        scheduled[bus] += p_pu
        magnitude[bus] = v_pu
        if distributed:
            share[bus] += participation.get(name, 0.0)
    scheduled -= load_power
    angle = np.full(n, slack_angle)
    pickup = 0.0
    voltage = magnitude * np.exp(1j * angle)
    mismatch_norm = np.inf
    for iteration in range(max_iterations + 1):
        spec = scheduled + share * pickup
        mismatch = voltage * np.conj(ybus @ voltage) - spec
        residual = np.concatenate([mismatch.real[p_rows], mismatch.imag[pq]])
        mismatch_norm = float(np.max(np.abs(residual)))
        if not np.isfinite(mismatch_norm):
            break
        if mismatch_norm < tolerance:
            gen_p, gen_q = {}, {}
            injection = voltage * np.conj(ybus @ voltage) + load_power
            for name, bus in gen_bus.items():
                # One generator per bus in this system: the bus injection is the generator's.
                gen_p[name] = float(injection[bus].real)
                gen_q[name] = float(injection[bus].imag)
            return PowerFlowResult(voltage, gen_p, gen_q, iteration, mismatch_norm, pickup)
        if iteration == max_iterations:
            break
        triplets = _power_flow_jacobian(coo.row, coo.col, coo.data, voltage, ybus @ voltage)
        # d(mismatch)/d(pickup) = -share on the P rows (distributed slack only).
        extra = (np.concatenate([-share[p_rows], np.zeros(len(pq))]) if distributed else None)
        jacobian = _reduced_jacobian(triplets, p_row, q_row, angle_col, mag_col, extra)
        with np.errstate(all="ignore"):
            try:
                step = spla.spsolve(jacobian, -residual)
            except RuntimeError:
                step = np.full(jacobian.shape[1], np.nan)
        if not np.all(np.isfinite(step)):
            break
        angle[angle_cols] += step[:len(angle_cols)]
        magnitude[pq] += step[len(angle_cols):len(angle_cols) + len(pq)]
        if distributed:
            pickup += step[-1]
        voltage = magnitude * np.exp(1j * angle)
    raise ModelError(
        f"power flow diverged: no convergence after iteration {iteration} "
        f"(largest mismatch {mismatch_norm:.3g} pu on 100 MVA, tolerance {tolerance:g}); "
        "the operating point is probably beyond the network's transfer capability")
