"""A PST case's turbine-governors (``tg_con``) as blocks of the grid model library, and their
evaluation as one subsystem of the plant.

The equations are the library's (:mod:`tcscframe.grid.components.pst_controls`:
``PSTTurbineGovernor``, PST's ``tg.m``; ``PSTHydroGovernor``, ``tg_hydro.m``); this module
reads a case's rows into those blocks, lays out their states and connects them: each
governor reads its machine's speed and gives its mechanical power (machine base), its load
reference ``P_ref`` solved at the equilibrium.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcscframe.errors import ModelError
from tcscframe.grid.components.control import ParameterError
from tcscframe.grid.components.pst_controls import PSTHydroGovernor, PSTTurbineGovernor

from .case import _row_error

#: The library block of each turbine model (``tg_con`` column 1) and the columns it takes.
_MODELS = {
    1: (PSTTurbineGovernor, "tg",
        ("speed_setpoint", "gain", "t_max", "ts", "tc", "t3", "t4", "t5")),
    2: (PSTHydroGovernor, "tg_hydro",
        ("speed_setpoint", "rp", "rt", "t_max_hydro", "rate_max", "rate_min", "ts_hydro", "ks",
         "tg", "tr", "tw")),
}


@dataclass(frozen=True)
class Governor:
    """One machine's turbine-governor and where its states are in the governors' states."""

    machine: int                   # 0-based machine
    block: PSTTurbineGovernor | PSTHydroGovernor
    states: np.ndarray             # positions in the governors' states


class Governors:
    """The turbine-governors of a case (see the module docstring).

    Parameters
    ----------
    case : PstCase
    machine_labels : sequence of str
        ``G<n>`` of every machine (the prefix of the state names).

    Raises
    ------
    ModelError
        ``CASE.m:LINE: tg_con row R: ...`` for a parameter the library block refuses.
    """

    def __init__(self, case, machine_labels):
        tg = case.governor
        n_g = len(tg.get("type", ()))
        machines = case.machine_index(tg["machine"]) if n_g else np.zeros(0, int)
        names, units = [], []
        for g in range(n_g):
            m = int(machines[g])
            cls, label, fields = _MODELS[int(tg["type"][g])]
            try:
                block = cls(f"{machine_labels[m]}.{label}",
                            *(float(tg[key][g]) for key in fields))
            except ParameterError as error:
                raise _row_error(case, "tg_con", tg, g,
                                 f"{error.parameter}: {error.reason}") from None
            start = len(names)
            names += [f"{block.name}.{s}" for s in block.states]
            units.append(Governor(m, block, np.arange(start, len(names))))
        self.names = tuple(names)
        self.units = tuple(units)
        self.machines = np.array([u.machine for u in units], int)

    @property
    def n_states(self) -> int:
        return len(self.names)

    def __len__(self) -> int:
        return len(self.units)

    def evaluate(self, xg, omega, pref) -> tuple[np.ndarray, np.ndarray]:
        """``(xg', Pm)``: the state derivatives and every governor's mechanical power, from
        the machines' speeds ``omega`` (all machines) and the references ``pref``."""
        rates, pm = np.empty(self.n_states), np.empty(len(self.units))
        for g, unit in enumerate(self.units):
            rate, out = unit.block.evaluate(xg[unit.states],
                                            np.array([omega[unit.machine], pref[g]]))
            rates[unit.states], pm[g] = rate, out[0]
        return rates, pm

    def linearise(self, xg, omega, pref):
        """``(A, b, C, d)``: ``d xg'/d xg``, ``d xg'/d omega`` (one column per governor: its
        machine's speed), ``d Pm/d xg`` (one row per governor), ``d Pm/d omega``."""
        n, n_g = self.n_states, len(self.units)
        A, b = np.zeros((n, n)), np.zeros((n, n_g))
        C, d = np.zeros((n_g, n)), np.zeros(n_g)
        for g, unit in enumerate(self.units):
            j = unit.block.jacobians(xg[unit.states], np.array([omega[unit.machine], pref[g]]))
            rows = unit.states
            A[np.ix_(rows, rows)] = j.fx
            b[rows, g] = j.fu[:, 0]
            C[g, rows] = j.hx[0]
            d[g] = j.hu[0, 0]
        return A, b, C, d

    def initialise(self, pm) -> tuple[np.ndarray, np.ndarray]:
        """``(xg, Pref)`` at rest (speed 1) with each governed machine's mechanical power
        ``pm`` (all machines, machine base).

        Raises
        ------
        ModelError
            ``tg_con row R: ...`` from the library block (a steady state on a limit: PST's
            ``tg.m`` stops for P_m above T_max or below 0 too).
        """
        xg, pref = np.zeros(self.n_states), np.zeros(len(self.units))
        for g, unit in enumerate(self.units):
            try:
                xg[unit.states], ports = unit.block.initialise(
                    {"omega": 1.0, "Pm": float(pm[unit.machine])})
            except ModelError as exc:
                raise ModelError(f"tg_con row {g + 1}: {exc}") from None
            pref[g] = ports["Pref"]
        return xg, pref
