"""Bus admittance matrix with PST's conventions, and a Newton-Raphson load flow with PST's
bus-type semantics.

Branch model (PST ``y_sparse.m``): series ``y = 1/(r + jx)``, half of the charging ``jb/2`` at
each end, an off-nominal tap and phase shift at the from end with the complex factor
``a = exp(-j phase)/tap`` (tap 0 means 1; this is PST's sign of the phase shift, the opposite of
MATPOWER's), so that ``Yff = |a|^2 (y + jb/2)``, ``Yft = -a y``, ``Ytf = -conj(a) y``,
``Ytt = y + jb/2``. Bus shunts ``G + jB`` (columns 8, 9) are added to the diagonal.

Load flow (PST ``loadflow.m`` semantics): the swing bus (type 1) holds its voltage magnitude
and angle; PV buses (type 2) hold |V| and inject ``P_gen - P_load``; PQ buses (type 3) inject
``P_gen - P_load`` and ``Q_gen - Q_load``. Loads are constant power in the load flow. With
``q_limits`` a PV bus whose generation Q leaves [Q_min, Q_max] (columns 12, 11) becomes a PQ
bus at the violated limit and the load flow is solved again.

References
----------
R. D. Zimmerman, C. E. Murillo-Sanchez, R. J. Thomas, "MATPOWER", IEEE Trans. Power Systems
26(1), 2011 (the complex form of the power-flow Jacobian, ``dSbus_dV``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcscframe.errors import ModelError


@dataclass(frozen=True)
class Branches:
    """The in-service branches as 2x2 admittances: ``I_from = yff V_f + yft V_t``,
    ``I_to = ytf V_f + ytt V_t`` (pu on the system base)."""

    f: np.ndarray
    t: np.ndarray
    yff: np.ndarray
    yft: np.ndarray
    ytf: np.ndarray
    ytt: np.ndarray


def branch_admittances(case, in_service: np.ndarray) -> Branches:
    line = case.line
    f = case.bus_index(line["from_bus"])
    t = case.bus_index(line["to_bus"])
    z = line["r"] + 1j * line["x"]
    if np.any(np.abs(z) == 0):
        bad = int(np.flatnonzero(np.abs(z) == 0)[0])
        raise ModelError(f"{case.file}: line row {bad + 1} has zero impedance")
    y = 1.0 / z
    tap = np.where(np.abs(line["tap"]) > 0, line["tap"], 1.0)
    a = np.exp(-1j * np.deg2rad(line["phase"])) / tap
    charging = 0.5j * line["b"]
    scale = in_service.astype(float)
    return Branches(f, t, scale * np.abs(a) ** 2 * (y + charging), scale * (-a * y),
                    scale * (-np.conj(a) * y), scale * (y + charging))


def disconnected_buses(case, in_service: np.ndarray) -> list[list[int]]:
    """The groups of buses (bus numbers) that no line in service connects to the swing bus:
    isolated buses and islands. A load flow on such a network has a singular Jacobian, so it
    is refused before it starts, naming the buses. (Connected components of the branch graph,
    :func:`scipy.sparse.csgraph.connected_components`.)"""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = case.n_buses
    keep = np.asarray(in_service, bool)
    f = case.bus_index(case.line["from_bus"][keep])
    t = case.bus_index(case.line["to_bus"][keep])
    graph = coo_matrix((np.ones(len(f)), (f, t)), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    if count == 1:
        return []
    swing = np.flatnonzero(case.bus["type"].astype(int) == 1)
    main = label[swing[0]] if len(swing) else np.bincount(label).argmax()
    numbers = case.bus["number"].astype(int)
    groups = [sorted(int(b) for b in numbers[label == k]) for k in range(count) if k != main]
    return sorted(groups, key=lambda g: g[0])


def describe_disconnected(groups: list[list[int]]) -> str:
    """One phrase naming isolated buses and islands, e.g. ``bus 7 is isolated (no line in
    service reaches it)``."""
    def shown(numbers):
        return ", ".join(str(b) for b in numbers[:8]) + (", ..." if len(numbers) > 8 else "")

    isolated = [g[0] for g in groups if len(g) == 1]
    islands = [g for g in groups if len(g) > 1]
    parts = []
    if isolated:
        parts.append(f"bus{'es' if len(isolated) > 1 else ''} {shown(isolated)} "
                     f"{'are' if len(isolated) > 1 else 'is'} isolated (no line in service "
                     "reaches it)")
    parts += [f"buses {shown(g)} form an island without the swing bus" for g in islands]
    return "; ".join(parts)


def check_connected(case, in_service: np.ndarray, context: str = "") -> None:
    """Raise a :class:`ModelError` naming the isolated buses and islands, if any."""
    groups = disconnected_buses(case, in_service)
    if groups:
        raise ModelError(f"{case.file}: {context}{describe_disconnected(groups)}; a load flow "
                         "needs every bus connected to the swing bus")


def admittance_matrix(case, branches: Branches) -> np.ndarray:
    """Dense bus admittance matrix (n_buses x n_buses): at a few hundred buses a dense matrix
    is faster than a sparse one for what the plant does with it."""
    n = case.n_buses
    ybus = np.zeros((n, n), complex)
    np.add.at(ybus, (branches.f, branches.f), branches.yff)
    np.add.at(ybus, (branches.f, branches.t), branches.yft)
    np.add.at(ybus, (branches.t, branches.f), branches.ytf)
    np.add.at(ybus, (branches.t, branches.t), branches.ytt)
    ybus[np.diag_indices(n)] += case.bus["g_shunt"] + 1j * case.bus["b_shunt"]
    return ybus


@dataclass(frozen=True)
class LoadFlow:
    """A solved load flow: complex voltages, generation per bus (pu), iterations, mismatch,
    and the PV buses that hit a Q limit."""

    voltage: np.ndarray
    p_gen: np.ndarray
    q_gen: np.ndarray
    iterations: int
    mismatch: float
    limited: tuple[int, ...] = ()


def _newton(ybus, voltage, s_spec, pv, pq, tolerance, max_iterations):
    """Polar Newton-Raphson: unknowns angles of PV+PQ buses and magnitudes of PQ buses."""
    angle_buses = np.concatenate([pv, pq])
    magnitude = np.abs(voltage)
    angle = np.angle(voltage)
    for iteration in range(max_iterations + 1):
        current = ybus @ voltage
        mismatch_s = voltage * np.conj(current) - s_spec
        residual = np.concatenate([mismatch_s.real[angle_buses], mismatch_s.imag[pq]])
        norm = float(np.max(np.abs(residual))) if residual.size else 0.0
        if not np.isfinite(norm):
            break
        if norm <= tolerance:
            return voltage, iteration, norm
        if iteration == max_iterations:
            break
        # dS/dVa and dS/dVm (MATPOWER's dSbus_dV), dense
        # (diagonal matrices as broadcasting: diag(a) @ M = a[:, None] * M)
        unit = voltage / np.abs(voltage)
        ds_dva = 1j * voltage[:, None] * np.conj(np.diag(current) - ybus * voltage[None, :])
        ds_dvm = (voltage[:, None] * np.conj(ybus * unit[None, :])
                  + np.diag(np.conj(current) * unit))
        jac = np.block([
            [ds_dva.real[np.ix_(angle_buses, angle_buses)], ds_dvm.real[np.ix_(angle_buses, pq)]],
            [ds_dva.imag[np.ix_(pq, angle_buses)], ds_dvm.imag[np.ix_(pq, pq)]]])
        try:
            step = np.linalg.solve(jac, -residual)
        except np.linalg.LinAlgError:
            break
        angle[angle_buses] += step[:len(angle_buses)]
        magnitude[pq] += step[len(angle_buses):]
        voltage = magnitude * np.exp(1j * angle)
    raise ModelError(f"load flow diverged: no convergence after {iteration} iterations "
                     f"(largest mismatch {norm:.3g} pu, tolerance {tolerance:g}); the "
                     "operating point is probably beyond the network's transfer capability")


def solve_load_flow(case, ybus, p_gen, q_gen, p_load, q_load, q_limits=False,
                    tolerance=1e-10, max_iterations=30) -> LoadFlow:
    """Solve the load flow (see the module docstring); all powers pu on the system base."""
    bus = case.bus
    types = bus["type"].astype(int)
    swing = np.flatnonzero(types == 1)
    pv = np.flatnonzero(types == 2)
    pq = np.flatnonzero(types == 3)
    voltage = bus["voltage"] * np.exp(1j * np.deg2rad(bus["angle"]))
    voltage[pq] = np.where(np.abs(voltage[pq]) > 0, voltage[pq], 1.0)
    q_fixed = q_gen.copy()
    limited: list[int] = []
    total = 0
    for _ in range(len(pv) + 1):
        s_spec = (p_gen - p_load) + 1j * (q_fixed - q_load)
        voltage, iterations, norm = _newton(ybus, voltage, s_spec, pv, pq, tolerance,
                                            max_iterations)
        total += iterations
        injection = voltage * np.conj(ybus @ voltage)
        q_solved = injection.imag + q_load
        if not q_limits:
            break
        q_max, q_min = bus["q_max"][pv], bus["q_min"][pv]
        over = (q_solved[pv] > q_max + 1e-9) & (q_max > q_min)
        under = (q_solved[pv] < q_min - 1e-9) & (q_max > q_min)
        if not (np.any(over) or np.any(under)):
            break
        hit = pv[over | under]
        q_fixed[pv[over]] = q_max[over]
        q_fixed[pv[under]] = q_min[under]
        limited.extend(int(b) for b in hit)
        pq = np.sort(np.concatenate([pq, hit]))
        pv = np.setdiff1d(pv, hit)
    injection = voltage * np.conj(ybus @ voltage)
    p_out = injection.real + p_load
    q_out = injection.imag + q_load
    # generation is what the solution says only where it is free (swing: P and Q, PV: Q)
    p_res = p_gen.copy()
    p_res[swing] = p_out[swing]
    q_res = q_fixed.copy()
    free_q = np.concatenate([swing, pv])
    q_res[free_q] = q_out[free_q]
    return LoadFlow(voltage, p_res, q_res, total, norm, tuple(limited))
