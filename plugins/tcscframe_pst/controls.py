"""A PST case's exciters (``exc_con``) and stabilisers (``pss_con``) as blocks of the grid
model library, and their evaluation as one subsystem of the plant.

The equations are the library's (:mod:`tcscframe.grid.components.pst_controls`: PST's
``smpexc``, ``exc_dc12`` DC1/DC2, ``exc_st3`` and ``pss``, limits and DC saturation
included); this module reads a case's rows into those blocks, lays out their states and
connects them: a stabiliser's output ``Vs`` into its machine's exciter, and the signals the
machines and the network give (:data:`SIGNALS`) into both.

Signals
-------
``signals`` is an array of shape ``(len(SIGNALS), n_exciters)``, row ``k`` signal
``SIGNALS[k]`` of every exciter's machine: terminal voltage |Vt| (pu), speed (pu), electrical
power ``Pe`` (machine base), the exciter's reference ``Vref`` (the set point plus the plant's
``G<n>.Vref`` input), and for ``exc_st3`` the machine's field current ``Ifd`` (PST's
``fldcur``, machine base) and its terminal voltage and current phasors (``V_re``, ``V_im``
system base; ``I_re``, ``I_im`` system base, the block scales them by ``S_base / S_n``).
Columns of :meth:`Controls.linearise`'s ``B`` and ``D`` are ``k * n_exciters + e``
(:meth:`Controls.column`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcscframe.errors import ModelError
from tcscframe.grid.components.control import ParameterError
from tcscframe.grid.components.pst_controls import (PSTDCExciter, PSTSimpleExciter,
                                                    PSTST3Exciter, PSTStabiliser)

from .case import _row_error

#: The signals every exciter and stabiliser may read, in the row order of ``signals``.
SIGNALS = ("Vt", "omega", "Pe", "Vref", "Ifd", "V_re", "V_im", "I_re", "I_im")
_SIGNAL_ROW = {name: k for k, name in enumerate(SIGNALS)}


@dataclass(frozen=True)
class Device:
    """One machine's exciter and its stabiliser (or ``None``), with where their states are
    in the controls' state vector."""

    machine: int                   # 0-based machine
    exciter: object                # a library exciter block
    stabiliser: object | None      # a library stabiliser block
    exciter_states: np.ndarray     # positions in the controls' states
    stabiliser_states: np.ndarray


def _exciter_block(exc, e: int, name: str, current_scale: float):
    """The library block of ``exc_con`` row ``e`` (columns as :mod:`tcscframe_pst.columns`
    names them)."""
    kind = int(exc["type"][e])
    p = {key: float(exc[key][e]) for key in ("tr", "ka", "ta", "tb", "tc", "vr_max", "vr_min")}
    if kind == 0:
        return PSTSimpleExciter(name, p["tr"], p["ka"], p["ta"], p["tb"], p["tc"],
                                p["vr_max"], p["vr_min"])
    if kind == 3:
        st3 = {key: float(exc[key][e]) for key in ("kj", "kp", "theta_p", "ki", "xl_st3",
                                                   "kc", "kg")}
        return PSTST3Exciter(name, p["tr"], p["ka"], p["ta"], p["tb"], p["tc"], st3["kj"],
                             st3["kp"], st3["theta_p"], st3["ki"], st3["xl_st3"], st3["kc"],
                             st3["kg"], current_scale=current_scale)
    dc = [float(exc[key][e]) for key in ("ke", "te", "e1", "se1", "e2", "se2", "kf", "tf")]
    return PSTDCExciter(name, kind, p["tr"], p["ka"], p["ta"], p["tb"], p["tc"], p["vr_max"],
                        p["vr_min"], *dc)


def _stabiliser_block(pss, p: int, name: str):
    values = [float(pss[key][p]) for key in ("type", "gain_tw", "tw", "t1", "t2", "t3", "t4",
                                             "max", "min")]
    return PSTStabiliser(name, *values)


class Controls:
    """The exciters and stabilisers of a case (see the module docstring).

    Parameters
    ----------
    case : PstCase
    machine_labels : sequence of str
        ``G<n>`` of every machine (the prefix of the state names).
    current_scale : ndarray
        ``S_base / S_n`` of every machine (system-base currents to the machine base).

    Raises
    ------
    ModelError
        ``CASE.m:LINE: exc_con row R: ...`` (or ``pss_con``) for a parameter the library
        block refuses.
    """

    def __init__(self, case, machine_labels, current_scale):
        exc, pss = case.exciter, case.pss
        n_e = len(exc["type"])
        machines = case.machine_index(exc["machine"]) if n_e else np.zeros(0, int)
        pss_of = ({int(m): k for k, m in enumerate(case.machine_index(pss["machine"]))}
                  if len(pss["type"]) else {})
        names, devices = [], []
        for e in range(n_e):
            m = int(machines[e])
            label = machine_labels[m]
            try:
                exciter = _exciter_block(exc, e, f"{label}.exc", float(current_scale[m]))
            except ParameterError as error:
                raise _row_error(case, "exc_con", exc, e,
                                 f"{error.parameter}: {error.reason}") from None
            stabiliser = None
            if m in pss_of:
                try:
                    stabiliser = _stabiliser_block(pss, pss_of[m], f"{label}.pss")
                except ParameterError as error:
                    raise _row_error(case, "pss_con", pss, pss_of[m],
                                     f"{error.parameter}: {error.reason}") from None
            start = len(names)
            names += [f"{exciter.name}.{s}" for s in exciter.states]
            middle = len(names)
            if stabiliser is not None:
                names += [f"{stabiliser.name}.{s}" for s in stabiliser.states]
            devices.append(Device(m, exciter, stabiliser, np.arange(start, middle),
                                  np.arange(middle, len(names))))
        self.names = tuple(names)
        self.devices = tuple(devices)
        self.machines = np.array([d.machine for d in devices], int)
        self.n_machines = case.n_machines
        self.st3 = np.array([isinstance(d.exciter, PSTST3Exciter) for d in devices], bool)

    @property
    def n_states(self) -> int:
        return len(self.names)

    @property
    def n_exciters(self) -> int:
        return len(self.devices)

    def column(self, signal: str, e: int) -> int:
        """Column of ``signal`` of exciter ``e`` in :meth:`linearise`'s ``B`` and ``D``."""
        return _SIGNAL_ROW[signal] * self.n_exciters + e

    @staticmethod
    def _inputs(block, signals, e, vs=0.0):
        return np.array([vs if port == "Vs" else signals[_SIGNAL_ROW[port], e]
                         for port in block.inputs])

    def evaluate(self, xc, signals) -> tuple[np.ndarray, np.ndarray]:
        """``(xc', Efd)``: the state derivatives and every exciter's field voltage."""
        rates = np.empty(self.n_states)
        efd = np.empty(self.n_exciters)
        for e, d in enumerate(self.devices):
            vs = 0.0
            if d.stabiliser is not None:
                rate, out = d.stabiliser.evaluate(xc[d.stabiliser_states],
                                                  self._inputs(d.stabiliser, signals, e))
                rates[d.stabiliser_states] = rate
                vs = out[0]
            rate, out = d.exciter.evaluate(xc[d.exciter_states],
                                           self._inputs(d.exciter, signals, e, vs))
            rates[d.exciter_states] = rate
            efd[e] = out[0]
        return rates, efd

    def linearise(self, xc, signals):
        """``(A, B, C, D)``: ``d xc'/d xc``, ``d xc'/d signals``, ``d Efd/d xc``,
        ``d Efd/d signals`` (columns as :meth:`column`), the stabiliser's ``Vs`` closed into
        its exciter."""
        n, n_e = self.n_states, self.n_exciters
        n_s = len(SIGNALS) * n_e
        A, B = np.zeros((n, n)), np.zeros((n, n_s))
        C, D = np.zeros((n_e, n)), np.zeros((n_e, n_s))
        for e, d in enumerate(self.devices):
            rows = d.exciter_states
            vs, jp = 0.0, None
            if d.stabiliser is not None:
                xp = xc[d.stabiliser_states]
                up = self._inputs(d.stabiliser, signals, e)
                jp = d.stabiliser.jacobians(xp, up)
                vs = d.stabiliser.evaluate(xp, up)[1][0]
            je = d.exciter.jacobians(xc[rows], self._inputs(d.exciter, signals, e, vs))
            A[np.ix_(rows, rows)] = je.fx
            C[e, rows] = je.hx[0]
            for k, port in enumerate(d.exciter.inputs):
                if port != "Vs":
                    B[rows, self.column(port, e)] += je.fu[:, k]
                    D[e, self.column(port, e)] += je.hu[0, k]
            if jp is None:
                continue
            # Vs = h_pss(x_pss, input): its derivatives chained through the exciter's
            k_vs = d.exciter.inputs.index("Vs")
            prows = d.stabiliser_states
            source = self.column(d.stabiliser.inputs[0], e)
            A[np.ix_(prows, prows)] = jp.fx
            B[prows, source] += jp.fu[:, 0]
            A[np.ix_(rows, prows)] = np.outer(je.fu[:, k_vs], jp.hx[0])
            B[rows, source] += je.fu[:, k_vs] * jp.hu[0, 0]
            C[e, prows] = je.hu[0, k_vs] * jp.hx[0]
            D[e, source] += je.hu[0, k_vs] * jp.hu[0, 0]
        return A, B, C, D

    def initialise(self, signals, efd) -> tuple[np.ndarray, np.ndarray]:
        """``(xc, Vref)`` at rest: every stabiliser from its input, every exciter from its
        machine's field voltage ``efd`` (one per exciter) and ``signals`` (``Vref`` unused).

        Raises
        ------
        ModelError
            From the library block, naming it and, for a steady state on a limit, the limit.
        """
        xc, vref = np.zeros(self.n_states), np.zeros(self.n_exciters)
        for e, d in enumerate(self.devices):
            try:
                xc[d.stabiliser_states], xc[d.exciter_states], vref[e] = self._rest(
                    d, e, signals, efd[e])
            except ModelError as exc:
                raise ModelError(f"exc_con row {e + 1}: {exc}") from None
        return xc, vref

    def _rest(self, d: Device, e: int, signals, efd: float):
        known = {name: float(signals[k, e]) for k, name in enumerate(SIGNALS)
                 if name != "Vref"}
        x_p = np.zeros(0)
        if d.stabiliser is not None:
            x_p, _ = d.stabiliser.initialise(known)
            known["Vs"] = float(d.stabiliser.evaluate(
                x_p, self._inputs(d.stabiliser, signals, e))[1][0])
        known["Efd"] = float(efd)
        x_e, ports = d.exciter.initialise(known)
        return x_p, x_e, ports["Vref"]
