"""Newton-Raphson load flow in polar coordinates with a sparse Jacobian.

Bus types (MATPOWER's codes): a PQ bus (1) has its net injection ``S_gen - S_load`` given, a
PV bus (2) its active injection and voltage magnitude, the slack bus (3) its voltage magnitude
and angle. Loads are constant power, optionally with constant-current and constant-admittance
parts, ``S_load(|V|) = S_P + S_I |V| + S_Z |V|^2`` (powers at 1 pu voltage; PSS/E's load
record, MATPOWER 7's ZIP loads), whose ``dS/d|V|`` joins the Jacobian's diagonal. Two options:

- **distributed slack**: the buses with a participation share ``c_k`` (summing to 1) pick up
  the power imbalance, ``P_k = P_k^sched + c_k lambda``, with the pickup ``lambda`` one more
  unknown and the slack bus's active-power balance one more equation; the slack bus is then
  only the angle reference.
- **Q limits**: a PV bus whose generation Q leaves ``[q_min, q_max]`` becomes a PQ bus at the
  violated limit and the load flow is solved again from where it stopped (all violations at
  once, as PST's ``loadflow.m`` and MATPOWER's ``ENFORCE_Q_LIMS = 1``); the slack bus is never
  switched.

Before the solve the network's islands are found (:mod:`tcscframe.grid.islands`): a split
network is an error naming each island, not a singular Jacobian.

References
----------
W. F. Tinney, C. E. Hart, "Power flow solution by Newton's method", IEEE Trans. PAS 86(11),
1967. R. D. Zimmerman, C. E. Murillo-Sanchez, R. J. Thomas, "MATPOWER", IEEE Trans. Power
Systems 26(1), 2011 (the complex form of the Jacobian, ``dSbus_dV``).
"""

from __future__ import annotations

import enum
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from tcscframe.errors import ModelError

from .islands import check_single_island

#: Generation Q beyond a limit by more than this (pu) switches a PV bus to PQ.
Q_LIMIT_TOLERANCE = 1e-9


class BusType(enum.IntEnum):
    """Load-flow bus types, numbered as MATPOWER numbers them."""

    PQ = 1
    PV = 2
    SLACK = 3


@dataclass(frozen=True)
class LoadFlowSolution:
    """A converged load flow, pu on the system base.

    Attributes
    ----------
    voltage : ndarray (n,) complex
        Bus voltages, pu.
    generation : ndarray (n,) complex
        Generation per bus: the given value where it is fixed, the solved one where it is free
        (P and Q at the slack bus, Q at PV buses; with a distributed slack, the scheduled P
        plus the bus's share of the pickup).
    injection : ndarray (n,) complex
        Net injection ``V conj(Y V)`` of the solution, pu.
    iterations : int
        Newton steps, summed over the Q-limit passes.
    mismatch : float
        Largest power mismatch at convergence, pu.
    pickup : float
        Distributed-slack variable lambda, pu (0 without a distributed slack).
    limited : tuple of int
        PV buses switched to PQ at a Q limit, in the order they were switched.
    bus_type : ndarray of int
        The bus types after the Q-limit switching.
    """

    voltage: np.ndarray
    generation: np.ndarray
    injection: np.ndarray
    iterations: int
    mismatch: float
    pickup: float = 0.0
    limited: tuple = ()
    bus_type: np.ndarray = None


def _jacobian_triplets(coo, voltage, current, d_load=0.0):
    """dS/d(angle) and dS/d(|V|) as COO triplets over Y's pattern plus the diagonal
    (MATPOWER ``dSbus_dV``, polar form):

    dS/dangle = j diag(V) conj(diag(I) - Y diag(V)),
    dS/d|V| = diag(V) conj(Y diag(V/|V|)) + conj(diag(I)) diag(V/|V|).
    """
    rows, cols, values = coo.row, coo.col, coo.data
    unit = voltage / np.abs(voltage)
    buses = np.arange(voltage.size)
    all_rows = np.concatenate([rows, buses])
    all_cols = np.concatenate([cols, buses])
    d_angle = np.concatenate([-1j * voltage[rows] * np.conj(values * voltage[cols]),
                              1j * voltage * np.conj(current)])
    d_mag = np.concatenate([voltage[rows] * np.conj(values * unit[cols]),
                            np.conj(current) * unit + d_load])
    return all_rows, all_cols, d_angle, d_mag


def _assemble(triplets, p_row, q_row, angle_col, mag_col, size, width, extra_column=None):
    """The reduced Jacobian from the triplets; ``*_row``/``*_col`` map buses to equations
    and unknowns (-1 where absent); ``extra_column`` is d(mismatch)/d(pickup)."""
    rows, cols, d_angle, d_mag = triplets
    parts_r, parts_c, parts_v = [], [], []
    for row_map, part in ((p_row, np.real), (q_row, np.imag)):
        for col_map, block in ((angle_col, d_angle), (mag_col, d_mag)):
            r, c = row_map[rows], col_map[cols]
            keep = (r >= 0) & (c >= 0)
            parts_r.append(r[keep])
            parts_c.append(c[keep])
            parts_v.append(part(block[keep]))
    if extra_column is not None:
        nonzero = np.flatnonzero(extra_column)
        parts_r.append(nonzero)
        parts_c.append(np.full(nonzero.size, width - 1))
        parts_v.append(extra_column[nonzero])
    return sp.csc_matrix((np.concatenate(parts_v), (np.concatenate(parts_r),
                                                    np.concatenate(parts_c))),
                         shape=(size, width))


def _dense_jacobian(ybus, voltage, current, p_buses, angle_buses, pq, extra_column,
                    d_load=0.0, mag_buses=None):
    """The same Jacobian from a dense Y-bus (MATPOWER ``dSbus_dV`` with diagonal matrices as
    broadcasting: ``diag(a) @ M = a[:, None] * M``)."""
    mag_buses = pq if mag_buses is None else mag_buses
    unit = voltage / np.abs(voltage)
    ds_dva = 1j * voltage[:, None] * np.conj(np.diag(current) - ybus * voltage[None, :])
    ds_dvm = (voltage[:, None] * np.conj(ybus * unit[None, :])
              + np.diag(np.conj(current) * unit + d_load))
    jacobian = np.block([
        [ds_dva.real[np.ix_(p_buses, angle_buses)], ds_dvm.real[np.ix_(p_buses, mag_buses)]],
        [ds_dva.imag[np.ix_(pq, angle_buses)], ds_dvm.imag[np.ix_(pq, mag_buses)]]])
    if extra_column is not None:
        jacobian = np.column_stack([jacobian, extra_column])
    return jacobian


def _solve(jacobian, rhs):
    """The Newton step, or ``None`` when the Jacobian is singular."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", spla.MatrixRankWarning)
        try:
            if sp.issparse(jacobian):
                step = spla.spsolve(jacobian, rhs)
            else:
                step = np.linalg.solve(jacobian, rhs)
        except (RuntimeError, np.linalg.LinAlgError):
            return None
    return step if np.all(np.isfinite(step)) else None


def newton_raphson(ybus, voltage, s_spec, bus_type, share=None, tolerance=1e-10,
                   max_iterations=30, load_parts=None, remote=()):
    """Newton-Raphson on fixed bus types; returns ``(voltage, iterations, mismatch, pickup)``.

    ``ybus`` sparse gives a sparse Jacobian and LU, an ndarray a dense one (faster below a few
    hundred buses). ``voltage`` is the start, complex or a ``(magnitude, angle)`` pair (pu,
    rad). ``s_spec`` is the net scheduled injection per bus (pu), ``share`` the
    distributed-slack participation per bus (``None``: the slack bus balances alone).
    ``load_parts`` is ``(S_I, S_Z)``, the constant-current and constant-admittance loads per
    bus (pu at 1 pu voltage), drawn on top of ``s_spec``'s. ``remote`` lists pairs ``(g, r)``:
    PV bus ``g`` holds the magnitude of PQ bus ``r`` (given in ``voltage``) instead of its own,
    so ``|V_g|`` is an unknown and ``|V_r|`` is not (PSS/E's remote regulation, ``IREG``).

    Raises
    ------
    ModelError
        When the iteration does not converge, naming the last iteration and its mismatch.
    """
    n = ybus.shape[0]
    dense = not sp.issparse(ybus)
    pq = np.flatnonzero(bus_type == BusType.PQ)
    distributed = share is not None
    # unknowns: the angles of the PV buses, then of the PQ buses, then the PQ magnitudes (the
    # order of PST's loadflow.m, which fixes the rounding of the dense solve)
    angle_buses = np.concatenate([np.flatnonzero(bus_type == BusType.PV), pq])
    p_buses = angle_buses if not distributed else np.arange(n)
    p_row, q_row = np.full(n, -1), np.full(n, -1)
    p_row[p_buses] = np.arange(len(p_buses))
    q_row[pq] = len(p_buses) + np.arange(len(pq))
    angle_col, mag_col = np.full(n, -1), np.full(n, -1)
    angle_col[angle_buses] = np.arange(len(angle_buses))
    # the unknown magnitudes: the PQ buses', a remotely held bus's swapped for its regulator's
    mag_buses = pq
    if len(remote):
        held = {int(r): int(g) for g, r in remote}
        mag_buses = np.array([held.get(int(b), int(b)) for b in pq], int)
    mag_col[mag_buses] = len(angle_buses) + np.arange(len(pq))
    size = len(p_buses) + len(pq)
    width = len(angle_buses) + len(pq) + int(distributed)
    share = np.zeros(n) if share is None else np.asarray(share, float)
    extra = np.concatenate([-share[p_buses], np.zeros(len(pq))]) if distributed else None
    if isinstance(voltage, tuple):
        magnitude, angle = (np.array(part, float) for part in voltage)
        voltage = magnitude * np.exp(1j * angle)
    else:
        voltage = np.array(voltage, complex)
        magnitude, angle = np.abs(voltage), np.angle(voltage)
    coo = None if dense else ybus.tocoo()
    pickup, norm, iteration = 0.0, np.inf, 0
    s_current, s_admittance = (np.zeros(n), np.zeros(n)) if load_parts is None \
        else (np.asarray(part, complex) for part in load_parts)
    for iteration in range(max_iterations + 1):
        current = ybus @ voltage
        mismatch = voltage * np.conj(current) - (s_spec + share * pickup) \
            + s_current * magnitude + s_admittance * magnitude ** 2
        d_load = s_current + 2 * s_admittance * magnitude
        residual = np.concatenate([mismatch.real[p_buses], mismatch.imag[pq]])
        norm = float(np.max(np.abs(residual))) if residual.size else 0.0
        if not np.isfinite(norm):
            break
        if norm <= tolerance:
            return voltage, iteration, norm, pickup
        if iteration == max_iterations:
            break
        if dense:
            jacobian = _dense_jacobian(ybus, voltage, current, p_buses, angle_buses, pq, extra,
                                       d_load, mag_buses)
        else:
            jacobian = _assemble(_jacobian_triplets(coo, voltage, current, d_load), p_row,
                                 q_row, angle_col, mag_col, size, width, extra)
        step = _solve(jacobian, -residual)
        if step is None:
            break
        angle[angle_buses] += step[:len(angle_buses)]
        magnitude[mag_buses] += step[len(angle_buses):len(angle_buses) + len(pq)]
        if distributed:
            pickup += step[-1]
        voltage = magnitude * np.exp(1j * angle)
    raise ModelError(f"load flow diverged: no convergence after iteration {iteration} "
                     f"(largest mismatch {norm:.3g} pu, tolerance {tolerance:g}); the "
                     "operating point is probably beyond the network's transfer capability")


def _check_bus_types(bus_type, participation, bus_names):
    slack = np.flatnonzero(bus_type == BusType.SLACK)
    unknown = ~np.isin(bus_type, [int(t) for t in BusType])
    if np.any(unknown):
        k = int(np.flatnonzero(unknown)[0])
        name = bus_names[k] if bus_names is not None else f"bus index {k}"
        raise ModelError(f"{name}: bus type {bus_type[k]} is not PQ (1), PV (2) or slack (3)")
    if slack.size == 0:
        raise ModelError("load flow: no slack bus (type 3) to hold the angle reference")
    if participation is not None:
        if slack.size != 1:
            raise ModelError("load flow: a distributed slack takes exactly one angle "
                             f"reference, got {slack.size} slack buses")
        total = float(np.sum(participation))
        if abs(total - 1.0) > 1e-9 or np.any(np.asarray(participation) < 0):
            raise ModelError("load flow: participation shares must be non-negative and sum "
                             f"to 1 (they sum to {total:g})")
    return slack


def _remote_pairs(regulated, bus_type, bus_names):
    """``[(g, r)]``: the PV buses holding another bus's voltage, checked (the held bus a PQ
    bus, held by one PV bus only)."""
    if regulated is None:
        return []
    regulated = np.asarray(regulated, int)

    def name(k):
        return bus_names[k] if bus_names is not None else f"bus index {k}"

    pairs = []
    for g in np.flatnonzero(regulated != np.arange(bus_type.size)):
        r = int(regulated[g])
        if bus_type[g] == BusType.SLACK:
            raise ModelError(f"load flow: the slack bus {name(g)} regulates the voltage of "
                             f"{name(r)}; a slack bus holds its own")
        if bus_type[g] != BusType.PV:
            continue                 # a PQ bus (no generation in service) holds no voltage
        if bus_type[r] != BusType.PQ:
            raise ModelError(f"load flow: {name(g)} regulates the voltage of {name(r)}, which "
                             "is not a PQ bus (a PV or slack bus holds its own)")
        if any(r == other for _, other in pairs):
            raise ModelError(f"load flow: {name(r)}'s voltage is regulated by two buses "
                             "(sharing one remote bus between plants is not supported)")
        pairs.append((int(g), r))
    return pairs


def solve_load_flow(ybus, bus_type, generation, load, voltage, *, participation=None,
                    q_min=None, q_max=None, tolerance: float = 1e-10,
                    max_iterations: int = 30,
                    bus_names: Sequence[str] | None = None,
                    load_current=None, load_admittance=None,
                    regulated=None) -> LoadFlowSolution:
    """Solve the load flow (module docstring).

    Parameters
    ----------
    ybus : sparse or ndarray (n, n) complex
        Bus admittance matrix, pu (sparse: sparse Jacobian and LU; ndarray: dense).
    bus_type : array of int (n,)
        :class:`BusType` of each bus.
    generation, load : array (n,) complex
        Scheduled generation and constant-power load per bus, pu (generation Q is used at PQ
        buses only).
    voltage : array (n,) complex, or a pair (magnitude pu, angle rad) of arrays (n,)
        Start values; their magnitudes are the setpoints of PV and slack buses and the slack
        angle is the reference.
    participation : array (n,), optional
        Distributed-slack shares (non-negative, summing to 1).
    q_min, q_max : array (n,), optional
        Generation Q limits of the PV buses, pu (``inf`` for none); without them no limit is
        enforced.
    tolerance : float
        Largest power mismatch accepted, pu.
    max_iterations : int
        Newton steps per Q-limit pass.
    bus_names : sequence of str, optional
        Bus names for the messages.
    load_current, load_admittance : array (n,) complex, optional
        Constant-current and constant-admittance loads, pu at 1 pu voltage: drawing
        ``load_current |V|`` and ``load_admittance |V|^2``.
    regulated : array (n,) of int, optional
        The bus whose voltage magnitude each bus's generation holds (itself by default): a PV
        bus ``g`` with ``regulated[g] = r != g`` holds PQ bus ``r`` at the magnitude
        ``voltage`` gives it (remote regulation, PSS/E's ``IREG``), until a Q limit switches
        ``g`` to PQ and frees ``r``.

    Raises
    ------
    ModelError
        For a split network (naming its islands), bad bus types or shares, or divergence.
    """
    ybus = sp.csr_matrix(ybus) if sp.issparse(ybus) else np.asarray(ybus, complex)
    bus_type = np.asarray(bus_type, int).copy()
    generation = np.asarray(generation, complex).copy()
    load = np.asarray(load, complex)
    slack = _check_bus_types(bus_type, participation, bus_names)
    check_single_island(ybus, bus_names, slack)
    limits = q_min is not None or q_max is not None
    n = bus_type.size
    q_low = np.full(n, -np.inf) if q_min is None else np.asarray(q_min, float)
    q_high = np.full(n, np.inf) if q_max is None else np.asarray(q_max, float)
    limited: list[int] = []
    total = 0
    remote = _remote_pairs(regulated, bus_type, bus_names)
    parts = None
    if load_current is not None or load_admittance is not None:
        parts = tuple(np.zeros(n, complex) if part is None else np.asarray(part, complex)
                      for part in (load_current, load_admittance))

    def drawn(v):
        # the load at the voltages v, every part
        if parts is None:
            return load
        m = np.abs(v)
        return load + parts[0] * m + parts[1] * m ** 2

    for _ in range(int(np.sum(bus_type == BusType.PV)) + 1):
        voltage, iterations, norm, pickup = newton_raphson(
            ybus, voltage, generation - load, bus_type, participation, tolerance,
            max_iterations, parts, remote)
        total += iterations
        q_solved = (voltage * np.conj(ybus @ voltage)).imag + drawn(voltage).imag
        pv = np.flatnonzero(bus_type == BusType.PV)
        if not limits:
            break
        over = q_solved[pv] > q_high[pv] + Q_LIMIT_TOLERANCE
        under = q_solved[pv] < q_low[pv] - Q_LIMIT_TOLERANCE
        if not (np.any(over) or np.any(under)):
            break
        generation[pv[over]] = generation[pv[over]].real + 1j * q_high[pv[over]]
        generation[pv[under]] = generation[pv[under]].real + 1j * q_low[pv[under]]
        hit = pv[over | under]
        limited.extend(int(b) for b in hit)
        bus_type[hit] = BusType.PQ
        remote = [(g, r) for g, r in remote if g not in set(hit.tolist())]
    injection = voltage * np.conj(ybus @ voltage)
    solved = injection + drawn(voltage)
    share = np.zeros(n) if participation is None else np.asarray(participation, float)
    result = generation.real + share * pickup + 1j * generation.imag
    free_p = slack if participation is None else np.zeros(0, int)
    result[free_p] = solved[free_p].real + 1j * result[free_p].imag
    free_q = np.flatnonzero(bus_type != BusType.PQ)
    result[free_q] = result[free_q].real + 1j * solved[free_q].imag
    return LoadFlowSolution(voltage, result, injection, total, norm, pickup, tuple(limited),
                            bus_type)
