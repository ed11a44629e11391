"""FACTS devices as blocks: a static var compensator (PSS/E CSVGN1) and a TCSC.

Both are network devices, not parts of a generator: their first inputs are the voltages at
their buses and their first outputs the currents they inject there (pu on the system base,
the network's reference frame), which :class:`~tcscframe.grid.components.devices.
NetworkDevice` connects to the network. Their equations are chains of stages
(:mod:`~tcscframe.grid.components.control`), so ``f``, ``h`` and the partial derivatives come
from the same lines on dual numbers.

**SVC** (:class:`CSVGN1`, Siemens PTI *PSS/E Model Library*, "CSVGN1: static shunt
compensator"; the IEEE/CIGRE basic SVC of CIGRE TB 25, 1986, and IEEE Special Stability
Controls Working Group, "Static var compensator models for power flow and dynamic performance
simulation", IEEE Trans. Power Syst. 9(1), 1994): the voltage error
``V - V_ref - V_s`` (``V_s`` the supplementary signal, PSS/E's VOTHSG) through
``K (1 + s T1)(1 + s T2)/((1 + s T3)(1 + s T4))`` limited to ``[V_MIN, V_MAX]``, then the
thyristor lag ``1/(1 + s T5)`` with non-windup limits ``[R_MIN/M_BASE, 1]``: the reactor's
share ``r`` of its rating ``M_BASE``. The susceptance is ``B = (C_BASE - M_BASE r)/S_BASE``
(pu on the system base, capacitive positive), the injected current ``I = -j B V``, the
reactive power generated ``Q = B |V|^2`` and the measured voltage ``V = |V|``. A rising voltage raises ``r`` and lowers ``B``
(``K > 0`` regulates).

**TCSC** (:class:`TCSC`; the first-order firing model of R. Kuiava, R. A. Ramos, N. G.
Bretas, IEEE PES General Meeting 2007, Fig. 2, and of A. D. Del Rosso, C. A. Canizares,
V. M. Dona, "A study of TCSC controller design for power system stability improvement",
IEEE Trans. Power Syst. 18(4), 2003; N. G. Hingorani, L. Gyugyi, *Understanding FACTS*,
2000, ch. 6): ``T dX/dt = X_ref - X`` with non-windup limits ``[X_min, X_max]`` on the
reactance ``X`` (pu on the system base, capacitive positive), in series with the branch
impedance ``z = r + j x`` between its two buses: ``y = 1/(z - j X)``, the current
``y (V_1 - V_2)`` leaves bus 1 and enters bus 2. A supplementary damping signal adds to
``X_ref``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcscframe.errors import ModelError

from .control import Chain, ControlBlock, from_record
from .dual import magnitude, value

__all__ = ["CSVGN1", "TCSC", "DYR_MODELS"]


@dataclass(frozen=True)
class CSVGN1(ControlBlock):
    """PSS/E CSVGN1 static var compensator at one bus (module docstring).

    Parameters
    ----------
    name : str
        ``SVC<k>``.
    k : float
        Regulator gain, pu reactor share per pu voltage.
    t1, t2, t3, t4 : float
        Lead and lag time constants, s (``T3`` or ``T4`` 0: that lead-lag absent, its lead
        must be 0 too).
    t5 : float
        Thyristor lag, s (> 0).
    rmin : float
        Reactor minimum, Mvar (``RMIN/MBASE`` is the lower limit of the reactor share).
    vmax, vmin : float
        Limits of the regulator output, pu.
    cbase : float
        Capacitor bank, Mvar.
    mbase : float
        Reactor rating (the generator record's ``MBASE``), MVA.
    system_base_mva : float
        ``SBASE``.
    """

    name: str
    k: float
    t1: float
    t2: float
    t3: float
    t4: float
    t5: float
    rmin: float
    vmax: float
    vmin: float
    cbase: float
    mbase: float = 100.0
    system_base_mva: float = 100.0

    inputs = ("V_re", "V_im", "Vref", "Vs")
    outputs = ("I_re", "I_im", "B", "Q", "V")
    setpoint, target = "Vref", "B"
    #: the network terminals: (voltage inputs, current outputs) per bus
    terminals = (("V_re", "V_im", "I_re", "I_im"),)

    def _check(self):
        for label in ("T1", "T2", "T3", "T4"):
            self._require(getattr(self, label.lower()) >= 0, label, "must be >= 0")
        self._require(self.t5 > 0, "T5", "must be > 0")
        self._require(self.t3 > 0 or self.t1 == 0, "T1", "a lead with T3 = 0 is not proper")
        self._require(self.t4 > 0 or self.t2 == 0, "T2", "a lead with T4 = 0 is not proper")
        self._require(self.k != 0, "K", "must not be 0")
        self._require(self.vmax > self.vmin, "VMAX", "must exceed VMIN")
        self._require(self.mbase > 0, "MBASE", "must be > 0")
        self._require(0 <= self.rmin / self.mbase < 1, "RMIN",
                      "RMIN/MBASE must lie in [0, 1)")

    def _chain(self, c: Chain):
        vr, vi = c.u["V_re"], c.u["V_im"]
        error = magnitude(vr, vi) - c.u["Vref"] - c.u["Vs"]
        lead1 = c.lead_lag("LL1", error * self.k, self.t1, self.t3)
        lead2 = c.clip("LL2", c.lead_lag("LL2", lead1, self.t2, self.t4),
                       self.vmin, self.vmax)
        share = c.lag("R", lead2, 1.0, self.t5, self.rmin / self.mbase, 1.0)
        b = (self.cbase - self.mbase * share) / self.system_base_mva
        c.output("I_re", vi * b)          # I = -j B V
        c.output("I_im", -(vr * b))
        c.output("B", b)
        c.output("Q", (vr * vr + vi * vi) * b)
        c.output("V", magnitude(vr, vi))

    def _guess(self, known):
        share = (self.cbase - known.get("B", 0.0) * self.system_base_mva) / self.mbase
        return np.full(len(self.states), share)


@dataclass(frozen=True)
class TCSC(ControlBlock):
    """A thyristor-controlled series capacitor in series with a branch (module docstring).

    Parameters
    ----------
    name : str
        ``TCSC<k>``.
    time_constant : float
        Firing-control lag ``T``, s (> 0).
    resistance, reactance : float
        The branch's series impedance ``r + j x`` it sits in, pu on the system base.
    x_min, x_max : float or None
        Non-windup limits of ``X``, pu (``None``: none).
    """

    name: str
    time_constant: float
    resistance: float
    reactance: float
    x_min: float | None = None
    x_max: float | None = None

    inputs = ("V_re", "V_im", "V2_re", "V2_im", "Xref")
    outputs = ("I_re", "I_im", "I2_re", "I2_im", "X", "P")
    setpoint, target = "Xref", "X"
    rest = {}
    terminals = (("V_re", "V_im", "I_re", "I_im"), ("V2_re", "V2_im", "I2_re", "I2_im"))

    def _check(self):
        self._require(self.time_constant > 0, "time_constant", "must be > 0")
        if self.x_min is not None and self.x_max is not None:
            self._require(self.x_max > self.x_min, "x_max", "must exceed x_min")

    def _chain(self, c: Chain):
        x = c.lag("X", c.u["Xref"], 1.0, self.time_constant, self.x_min, self.x_max)
        series = self.reactance - x            # z - jX = r + j (x_line - X)
        denominator = self.resistance * self.resistance + series * series
        if value(denominator) < 1e-18:
            if not c.placeholder:
                raise ModelError(f"{self.name}: its reactance {value(x):.6g} cancels the "
                                 "branch impedance")
            denominator = 1.0          # placeholder values: only the state names are wanted
        g, b = self.resistance / denominator, -(series / denominator)   # y = g + j b
        dr = c.u["V_re"] - c.u["V2_re"]
        di = c.u["V_im"] - c.u["V2_im"]
        cr, ci = g * dr - b * di, g * di + b * dr          # y (V1 - V2), leaving bus 1
        c.output("I_re", -cr)
        c.output("I_im", -ci)
        c.output("I2_re", cr)
        c.output("I2_im", ci)
        c.output("X", x)
        c.output("P", c.u["V_re"] * cr + c.u["V_im"] * ci)

    def _guess(self, known):
        return np.array([known.get("X", 0.0)])


_CSVGN1 = ("K", "T1", "T2", "T3", "T4", "T5", "RMIN", "VMAX", "VMIN", "CBASE")


def _csvgn1(record, name, machine_base_mva, system_base_mva=100.0, **_):
    return from_record(CSVGN1, _CSVGN1, record, name, mbase=machine_base_mva,
                       system_base_mva=system_base_mva)


#: FACTS models by DYR name: ``(record, name, machine_base_mva, system_base_mva) -> Block``
#: (CSVGN1 sits on a generator record whose ``MBASE`` is its reactor rating, as in PSS/E).
DYR_MODELS = {"CSVGN1": _csvgn1}

def susceptance_range(svc: CSVGN1) -> tuple[float, float]:
    """``(B_min, B_max)`` the thyristor limits allow, pu on the system base."""
    return ((svc.cbase - svc.mbase) / svc.system_base_mva,
            (svc.cbase - svc.rmin) / svc.system_base_mva)

