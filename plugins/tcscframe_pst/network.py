"""PST's network conventions on the shared network library (:mod:`tcscframe.grid`).

Branch model (PST ``y_sparse.m``): series ``y = 1/(r + jx)``, half of the charging ``jb/2`` at
each end, an off-nominal tap and phase shift at the from end with the complex factor
``a = exp(-j phase)/tap`` (tap 0 means 1; this is PST's sign of the phase shift, the opposite of
MATPOWER's, so the phase is negated on the way into :class:`tcscframe.grid.BranchTable`).
Bus shunts ``G + jB`` (columns 8, 9) are added to the diagonal.

Load flow (PST ``loadflow.m`` semantics, solved by :func:`tcscframe.grid.solve_load_flow`): the
swing bus (type 1) holds its voltage magnitude and angle; PV buses (type 2) hold |V| and inject
``P_gen - P_load``; PQ buses (type 3) inject ``P_gen - P_load`` and ``Q_gen - Q_load``. Loads
are constant power in the load flow. With ``q_limits`` a PV bus whose generation Q leaves
[Q_min, Q_max] (columns 12, 11; a bus with Q_max <= Q_min has no limit) becomes a PQ bus at the
violated limit and the load flow is solved again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcscframe import grid
from tcscframe.errors import ModelError

#: PST's bus types (1 swing, 2 PV, 3 PQ) as the library's.
_BUS_TYPES = {1: grid.BusType.SLACK, 2: grid.BusType.PV, 3: grid.BusType.PQ}


def branch_table(case, in_service: np.ndarray) -> grid.BranchTable:
    """The case's line table as the library's branches (PST's phase sign negated)."""
    line = case.line
    n = len(line["r"])
    return grid.branch_table(
        case.bus_index(line["from_bus"]), case.bus_index(line["to_bus"]), line["r"], line["x"],
        line["b"], line["tap"], -np.deg2rad(line["phase"]), np.asarray(in_service, bool),
        labels=[f"{case.file}: line row {k + 1}" for k in range(n)])


def branch_admittances(case, in_service: np.ndarray) -> grid.BranchAdmittances:
    """The 2x2 admittance of every line (zero for one out of service)."""
    return grid.branch_admittances(branch_table(case, in_service))


def admittance_matrix(case, in_service: np.ndarray) -> np.ndarray:
    """Dense bus admittance matrix (n_buses x n_buses) with the lines of ``in_service``: at a
    few hundred buses a dense matrix is faster than a sparse one for what the plant does with
    it."""
    return grid.admittance_matrix(case.n_buses, branch_table(case, in_service),
                                  case.bus["g_shunt"] + 1j * case.bus["b_shunt"], dense=True)


def disconnected_buses(case, in_service: np.ndarray) -> list[list[int]]:
    """The groups of buses (bus numbers) that no line in service connects to the swing bus:
    isolated buses and islands. A load flow on such a network has a singular Jacobian, so it
    is refused before it starts, naming the buses (the library's :func:`tcscframe.grid.islands`
    on the graph of the lines in service, so that the case file's bus numbers are named)."""
    from scipy.sparse import coo_matrix

    n = case.n_buses
    keep = np.asarray(in_service, bool)
    f = case.bus_index(case.line["from_bus"][keep])
    t = case.bus_index(case.line["to_bus"][keep])
    parts = grid.islands(coo_matrix((np.ones(len(f)), (f, t)), shape=(n, n)))
    if len(parts) == 1:
        return []
    swing = np.flatnonzero(case.bus["type"].astype(int) == 1)
    main = next((k for k, part in enumerate(parts) if len(swing) and swing[0] in part), 0)
    numbers = case.bus["number"].astype(int)
    groups = [sorted(int(b) for b in numbers[part]) for k, part in enumerate(parts) if k != main]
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


def bus_types(case) -> np.ndarray:
    """The library's bus type of every bus of the case."""
    types = case.bus["type"].astype(int)
    unknown = sorted(set(types.tolist()) - set(_BUS_TYPES))
    if unknown:
        raise ModelError(f"{case.file}: bus type {unknown[0]} is not 1 (swing), 2 (PV) or "
                         "3 (PQ)")
    return np.array([_BUS_TYPES[t] for t in types], int)


def solve_load_flow(case, ybus, p_gen, q_gen, p_load, q_load, q_limits=False,
                    tolerance=1e-10, max_iterations=30) -> LoadFlow:
    """Solve the load flow (see the module docstring); all powers pu on the system base."""
    bus = case.bus
    types = bus_types(case)
    voltage = bus["voltage"] * np.exp(1j * np.deg2rad(bus["angle"]))
    pq = types == grid.BusType.PQ
    voltage[pq] = np.where(np.abs(voltage[pq]) > 0, voltage[pq], 1.0)
    limits = {}
    if q_limits:
        has_range = bus["q_max"] > bus["q_min"]
        limits = {"q_min": np.where(has_range, bus["q_min"], -np.inf),
                  "q_max": np.where(has_range, bus["q_max"], np.inf)}
    flow = grid.solve_load_flow(
        ybus, types, p_gen + 1j * q_gen, p_load + 1j * q_load, voltage, tolerance=tolerance,
        max_iterations=max_iterations, bus_names=[f"bus{int(b)}" for b in bus["number"]],
        **limits)
    return LoadFlow(flow.voltage, flow.generation.real, flow.generation.imag, flow.iterations,
                    flow.mismatch, flow.limited)
