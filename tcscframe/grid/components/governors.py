"""Turbine-governors of the PSS/E model library as blocks: TGOV1, IEEEG1, HYGOV.

A governor reads the rotor speed ``omega`` (pu; it takes the deviation ``omega - 1``
itself) and its load reference ``Pref`` (a set point, solved at initialisation so that the
mechanical power is the machine's) and gives the mechanical power ``Pm``, in pu on the
machine base.

References
----------
Siemens PTI, *PSS/E Model Library* (Turbine-governor models): TGOV1, IEEEG1, HYGOV, with the
parameter order of their DYR records. IEEE Committee Report, *Dynamic models for steam and
hydro turbines in power system studies*, IEEE Trans. PAS-92, 1973 (IEEEG1's source). IEEE PES
TR-1, *Dynamic Models for Turbine-Governors in Power System Studies*, 2013, §2.3 (HYGOV).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .control import Chain, ControlBlock, from_record

__all__ = ["TGOV1", "IEEEG1", "HYGOV", "DYR_MODELS"]


class _Governor(ControlBlock):
    inputs = ("omega", "Pref")
    outputs = ("Pm",)
    setpoint, target = "Pref", "Pm"
    rest = {}

    def _positive(self, *names: str) -> None:
        for label in names:
            self._require(getattr(self, label.lower()) > 0, label, "must be > 0")

    def _nonnegative(self, *names: str) -> None:
        for label in names:
            self._require(getattr(self, label.lower()) >= 0, label, "must be >= 0")


@dataclass(frozen=True)
class TGOV1(_Governor):
    """Steam turbine-governor (PSS/E TGOV1): ``(P_ref - dw/R)`` through ``1/(1 + s T_1)``
    with non-windup limits ``[V_MIN, V_MAX]``, then ``(1 + s T_2)/(1 + s T_3)``, minus the
    turbine damping ``D_t dw``. CONs in DYR order ``R, T1, VMAX, VMIN, T2, T3, Dt``."""

    name: str
    r: float
    t1: float
    vmax: float
    vmin: float
    t2: float
    t3: float
    dt: float

    def _check(self):
        self._positive("R", "T1", "T3")
        self._nonnegative("T2")
        self._require(self.vmax > self.vmin, "VMAX", "must exceed VMIN")

    def _chain(self, c: Chain):
        dw = c.u["omega"] - 1.0
        valve = c.lag("V", c.u["Pref"] - dw / self.r, 1.0, self.t1, self.vmin, self.vmax)
        c.output("Pm", c.lead_lag("LL", valve, self.t2, self.t3) - dw * self.dt)


@dataclass(frozen=True)
class IEEEG1(_Governor):
    """IEEE type 1 steam turbine-governor (PSS/E IEEEG1), the high-pressure shaft's power.

    Speed deviation through ``K (1 + s T_2)/(1 + s T_1)``; valve servo ``(P_ref - that -
    GV)/T_3`` limited to ``[U_C, U_O]`` (rate limits), integrated with non-windup limits
    ``[P_MIN, P_MAX]`` to the valve position ``GV``; four turbine stages
    ``1/(1 + s T_4)``, ``1/(1 + s T_5)``, ``1/(1 + s T_6)``, ``1/(1 + s T_7)`` (zero: the
    stage is absent); ``Pm = K_1 x_4 + K_3 x_5 + K_5 x_6 + K_7 x_7``. ICONs ``IBUS2``, ``ID2``
    (a cross-compound second machine, refused when not 0), then the CONs, in DYR order; the
    low-pressure shares ``K_2, K_4, K_6, K_8`` belong to that second machine and are unused.
    """

    name: str
    ibus2: float
    id2: float
    k: float
    t1: float
    t2: float
    t3: float
    uo: float
    uc: float
    pmax: float
    pmin: float
    t4: float
    k1: float
    k2: float
    t5: float
    k3: float
    k4: float
    t6: float
    k5: float
    k6: float
    t7: float
    k7: float
    k8: float

    def _check(self):
        self._require(self.ibus2 == 0, "IBUS2", "a cross-compound second machine is not "
                      "supported (give 0)")
        self._nonnegative("T1", "T2", "T4", "T5", "T6", "T7")
        self._require(self.t1 > 0 or self.t2 == 0, "T2", "a lead with T1 = 0 is not proper")
        self._positive("T3")
        self._require(self.uo > self.uc, "UO", "must exceed UC")
        self._require(self.pmax > self.pmin, "PMAX", "must exceed PMIN")
        self._require(self.k1 + self.k3 + self.k5 + self.k7 != 0, "K1",
                      "K1 + K3 + K5 + K7 = 0: no high-pressure power")

    def _chain(self, c: Chain):
        dw = c.u["omega"] - 1.0
        droop = c.lead_lag("LL", dw, self.t2, self.t1) * self.k
        gv = c.state("GV")
        rate = c.clip("valve rate", (c.u["Pref"] - droop - gv) / self.t3, self.uc, self.uo)
        c.rate("GV", c.hold("GV", gv, rate, self.pmin, self.pmax))
        x4 = c.lag("X4", gv, 1.0, self.t4)
        x5 = c.lag("X5", x4, 1.0, self.t5)
        x6 = c.lag("X6", x5, 1.0, self.t6)
        x7 = c.lag("X7", x6, 1.0, self.t7)
        c.output("Pm", x4 * self.k1 + x5 * self.k3 + x6 * self.k5 + x7 * self.k7)


@dataclass(frozen=True)
class HYGOV(_Governor):
    """Hydro turbine-governor (PSS/E HYGOV).

    Error ``n_ref - dw - R c`` through the filter ``1/(1 + s T_f)`` (``e``); governor
    ``c = (1 + s T_r)/(r T_r s) e`` with non-windup limits ``[G_MIN, G_MAX]`` on its integral
    part (``c`` clipped to them); gate servo ``1/(1 + s T_g)`` with rate limit ``±VELM``
    (``g``); water column ``dq/dt = (1 - (q/g)^2)/T_W``; ``Pm = A_t (q/g)^2 (q - q_NL) -
    D_turb g dw``. ``Pref`` is the speed reference ``n_ref`` (pu). CONs in DYR order
    ``R, r, Tr, Tf, Tg, VELM, GMAX, GMIN, TW, At, Dturb, qNL``.
    """

    name: str
    r: float
    r_temp: float
    tr: float
    tf: float
    tg: float
    velm: float
    gmax: float
    gmin: float
    tw: float
    at: float
    dturb: float
    qnl: float

    def _check(self):
        self._positive("R", "TF", "TG", "VELM", "TW", "At")
        self._require(self.r_temp > 0, "r", "must be > 0")
        self._require(self.tr > 0, "Tr", "must be > 0")
        self._require(self.gmax > self.gmin, "GMAX", "must exceed GMIN")

    def _guess(self, known):
        gate = known["Pm"] / self.at + self.qnl
        return np.array([0.0, gate, gate, gate])

    def _chain(self, c: Chain):
        dw = c.u["omega"] - 1.0
        e, integral, g, q = c.state("e"), c.state("c"), c.state("g"), c.state("q")
        gate_order = c.clip("c", integral + e / self.r_temp, self.gmin, self.gmax)
        c.rate("e", (c.u["Pref"] - dw - gate_order * self.r - e) / self.tf)
        c.rate("c", c.hold("c", integral, e / (self.r_temp * self.tr), self.gmin, self.gmax))
        c.rate("g", c.clip("gate rate", (gate_order - g) / self.tg, -self.velm, self.velm))
        head = (q / g) * (q / g)
        c.rate("q", (1.0 - head) / self.tw)
        c.output("Pm", head * (q - self.qnl) * self.at - g * dw * self.dturb)


_NAMES = {
    "TGOV1": ("R", "T1", "VMAX", "VMIN", "T2", "T3", "Dt"),
    "IEEEG1": ("IBUS2", "ID2", "K", "T1", "T2", "T3", "UO", "UC", "PMAX", "PMIN", "T4", "K1",
               "K2", "T5", "K3", "K4", "T6", "K5", "K6", "T7", "K7", "K8"),
    "HYGOV": ("R", "r", "Tr", "Tf", "Tg", "VELM", "GMAX", "GMIN", "TW", "At", "Dturb", "qNL"),
}
_CLASSES = {"TGOV1": TGOV1, "IEEEG1": IEEEG1, "HYGOV": HYGOV}


def _factory(model):
    return lambda record, name, machine_base_mva, **_: from_record(
        _CLASSES[model], _NAMES[model], record, name)


#: Governor models by DYR name: ``(record, name, machine_base_mva) -> Block``, parameters in
#: the PSS/E Model Library's DYR order (``ModelError`` with ``FILE:LINE`` otherwise).
DYR_MODELS = {model: _factory(model) for model in _NAMES}
