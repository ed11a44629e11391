"""PST's exciters, stabiliser and turbine-governors as blocks: ``smpexc`` (simple exciter),
``exc_dc12`` (IEEE DC1, DC2), ``exc_st3`` (IEEE ST3), ``pss``, ``tg`` (governor, servo and
reheat) and ``tg_hydro`` (hydro governor and water column).

They follow PST 3.0's source (``smpexc.m``, ``exc_dc12.m``, ``exc_st3.m``, ``pss.m``,
``tg.m``, ``tg_hydro.m``): a
stage with a zero time constant has no state and its output is computed algebraically;
lead-lags keep PST's state (the lag part ``(1 - T_C/T_B)``, :func:`pst_lead_lag`); the DC
exciter's saturation is PST's exponential ``S_E(E) E = A e^{B |E|} |E|`` with
``B = ln(S_E2 E_2 / (S_E1 E_1)) / (E_2 - E_1)``, ``A = S_E1 / e^{B E_1}`` (or ``A = S_E1``,
``B = S_E2`` given directly when ``E_2 = 0``). Limits: ``smpexc``'s output and the DC
regulator's ``V_R`` are non-windup (DC2's scale with ``Vt``); both zero means no limit.
``K_E = 0`` (PST computes it so that ``V_R`` starts at 0) is refused here.

References
----------
J. H. Chow, K. W. Cheung, *A toolbox for power system dynamics and control engineering
education and research*, IEEE Trans. Power Syst. 7(4), 1992; *Power System Toolbox* 3.0
(MIT licence), ``smpexc.m``, ``exc_dc12.m``, ``exc_st3.m``, ``pss.m``, ``tg.m``,
``tg_hydro.m``. IEEE Std
421.5-2016 §5 (DC1A, DC2A), §7.4 (ST3A). P. W. Sauer, M. A. Pai, *Power System Dynamics and
Stability*, 1998, §7.2 (the speed governor, servo and reheat turbine of ``tg.m``). P. Kundur,
*Power System Stability and Control*, 1994, §9.1-9.2 (the water column's ``(1 - s T_w)/(1 +
s T_w/2)`` and the transient droop of ``tg_hydro.m``). G. Rogers,
*Power System Oscillations*, Kluwer, 2000, Appendix (PST's models).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .control import Chain, ControlBlock, compound_source_voltage
from .dual import exp, sqrt

__all__ = ["PSTSimpleExciter", "PSTDCExciter", "PSTST3Exciter", "PSTStabiliser",
           "PSTTurbineGovernor", "PSTHydroGovernor"]


def pst_lead_lag(c: Chain, name, v, lead, lag):
    """PST's lead-lag: ``T_lag x' = (1 - T_lead/T_lag) v - x``, output ``(T_lead/T_lag) v +
    x``; no stage when ``T_lag = 0``."""
    if lag <= 0:
        return v
    x = c.state(name)
    ratio = lead / lag
    c.rate(name, (v * (1.0 - ratio) - x) / lag)
    return v * ratio + x


class _PSTExciter(ControlBlock):
    inputs = ("Vt", "Vref", "Vs")
    outputs = ("Efd",)
    setpoint, target = "Vref", "Efd"

    @staticmethod
    def _bounds(low, high, scale=1.0):
        return (None, None) if low == high == 0 else (low * scale, high * scale)


@dataclass(frozen=True)
class PSTSimpleExciter(_PSTExciter):
    """PST ``smpexc`` (``exc_con`` type 0): transducer ``1/(1 + s T_R)``, lead-lag
    ``T_C/T_B``, ``K_A/(1 + s T_A)`` limited to ``[efd_min, efd_max]``."""

    name: str
    tr: float
    ka: float
    ta: float
    tb: float
    tc: float
    efd_max: float = 0.0
    efd_min: float = 0.0

    def _check(self):
        for label in ("tr", "ta", "tb", "tc"):
            self._require(getattr(self, label) >= 0, label.upper(), "must be >= 0")

    def _chain(self, c: Chain):
        v_tr = c.lag("VTR", c.u["Vt"], 1.0, self.tr)
        v = pst_lead_lag(c, "VAs", c.u["Vref"] - v_tr + c.u["Vs"], self.tc, self.tb)
        low, high = self._bounds(self.efd_min, self.efd_max)
        c.output("Efd", c.lag("Efd", v, self.ka, self.ta, low, high))


@dataclass(frozen=True)
class PSTDCExciter(_PSTExciter):
    """PST ``exc_dc12`` (``exc_con`` type 1: DC1, type 2: DC2, whose ``V_R`` limits scale
    with ``Vt``): transducer ``T_R``; rate feedback ``V_FB = (K_F/T_F)(Efd - R_f)``,
    ``T_F R_f' = Efd - R_f``; lead-lag ``T_C/T_B``; ``K_A/(1 + s T_A)`` giving ``V_R``;
    ``T_E Efd' = V_R - (K_E + S_E(Efd)) Efd`` (``Efd = V_R`` when ``T_E = 0``)."""

    name: str
    kind: float
    tr: float
    ka: float
    ta: float
    tb: float
    tc: float
    vr_max: float
    vr_min: float
    ke: float
    te: float
    e1: float
    se1: float
    e2: float
    se2: float
    kf: float
    tf: float

    def _check(self):
        self._require(self.kind in (1, 2), "type", "must be 1 (DC1) or 2 (DC2)")
        for label in ("tr", "ta", "tb", "tc", "te"):
            self._require(getattr(self, label) >= 0, label.upper(), "must be >= 0")
        self._require(self.tf > 0, "TF", "must be > 0")
        self._require(self.te > 0 or self.ta > 0, "TA", "T_A = T_E = 0 closes an algebraic "
                      "loop through the rate feedback")
        self._require(self.ke != 0 or self.te == 0, "KE", "K_E = 0 (computed by PST at "
                      "initialisation) is not supported: give K_E")

    @property
    def saturation_constants(self) -> tuple[float, float]:
        """PST's ``(A, B)`` (module docstring); ``(0, 0)`` without saturation."""
        if self.e2 == 0:
            return self.se1, self.se2
        if self.e1 <= 0 or self.se1 <= 0 or self.se2 <= 0:
            return 0.0, 0.0
        b = math.log(self.se2 * self.e2 / (self.e1 * self.se1)) / (self.e2 - self.e1)
        return self.se1 / math.exp(b * self.e1), b

    def _chain(self, c: Chain):
        v_tr = c.lag("VTR", c.u["Vt"], 1.0, self.tr)
        r_f = c.state("Rf")
        efd = c.state("Efd") if self.te > 0 else c.state("VR")
        feedback = (efd - r_f) * (self.kf / self.tf)
        v = pst_lead_lag(c, "VAs", c.u["Vref"] - v_tr - feedback + c.u["Vs"], self.tc,
                          self.tb)
        low, high = self._bounds(self.vr_min, self.vr_max, c.u["Vt"] if self.kind == 2 else 1.0)
        if self.te > 0:
            v_r = c.lag("VR", v, self.ka, self.ta, low, high)
            a, b = self.saturation_constants
            magnitude = efd if efd >= 0 else -efd
            saturation = exp(magnitude * b) * magnitude * a
            c.rate("Efd", (v_r - efd * self.ke - saturation) / self.te)
        else:
            c.rate("VR", c.hold("VR", efd, (v * self.ka - efd) / self.ta, low, high))
        c.rate("Rf", (efd - r_f) / self.tf)
        c.output("Efd", efd)


def pst_regulation(current):
    """PST's rectifier regulation ``F_EX(I_N)`` (``exc_st3.m``): ``1 - 0.5771 I_N`` below
    0.433, ``sqrt(0.75 - I_N^2)`` up to 0.75, ``1.732 (1 - I_N)`` above."""
    if current < 0.433:
        return 1.0 - current * 0.5771
    if current <= 0.75:
        return sqrt(0.75 - current * current)
    return (1.0 - current) * 1.732


@dataclass(frozen=True)
class PSTST3Exciter(_PSTExciter):
    """PST ``exc_st3`` (``exc_con`` type 3): transducer ``T_R``; ``V_A`` = PST lead-lag
    ``T_C/T_B`` of ``K_J (Vref - V_TR + Vs)``; ``T_A V_R' = K_A (V_A - K_G Efd) - V_R``;
    ``Efd = V_R V_B`` with ``V_B = V_E F_EX(I_N)``,
    ``V_E = |K_P e^{j theta_P} V_t + j (K_I + K_P e^{j theta_P} X_L) I_t|``,
    ``I_N = K_C I_fd / V_E`` (current on the machine base: the system-base network current
    times ``current_scale = S_base / S_n``). The limits ``E_fdmax``, ``V_Imax/min``,
    ``V_Rmax/min``, ``V_Gmax`` are not modelled, as in the PST plugin."""

    name: str
    tr: float
    ka: float
    ta: float
    tb: float
    tc: float
    kj: float
    kp: float
    theta_p: float
    ki: float
    xl: float
    kc: float
    kg: float
    current_scale: float = 1.0
    inputs = ("Vt", "Vref", "Vs", "Ifd", "V_re", "V_im", "I_re", "I_im")

    def _check(self):
        for label in ("tr", "tb", "tc"):
            self._require(getattr(self, label) >= 0, label.upper(), "must be >= 0")
        self._require(self.ta > 0, "TA", "must be > 0")
        self._require(self.kp != 0 or self.ki != 0, "KP", "K_P and K_I are both 0")

    def _chain(self, c: Chain):
        v_tr = c.lag("VTR", c.u["Vt"], 1.0, self.tr)
        v_a = pst_lead_lag(c, "VAs", (c.u["Vref"] - v_tr + c.u["Vs"]) * self.kj, self.tc,
                            self.tb)
        v_r = c.state("VR")
        v_e = compound_source_voltage(c, self.kp, self.theta_p, self.ki, self.xl,
                                      self.current_scale)
        efd = v_r * (v_e * pst_regulation(c.u["Ifd"] * self.kc / v_e))
        c.rate("VR", ((v_a - efd * self.kg) * self.ka - v_r) / self.ta)
        c.output("Efd", efd)


@dataclass(frozen=True)
class PSTStabiliser(ControlBlock):
    """PST's ``pss`` (``pss_con`` row): washout ``T_w`` with gain ``K T_w`` on the speed
    deviation (``kind`` 1) or the electrical power (``kind`` 2), lead-lags ``T_1/T_2`` and
    ``T_3/T_4`` in PST's form (the state is the lag part ``(1 - T_lead/T_lag)``; no stage
    when ``T_4 = 0``), output limited (windup) to ``[min, max]`` (no limit when both are 0).
    """

    outputs = ("Vs",)
    rest = {}

    name: str
    kind: float
    gain_tw: float
    tw: float
    t1: float
    t2: float
    t3: float = 0.0
    t4: float = 0.0
    vmax: float = 0.0
    vmin: float = 0.0

    @property
    def inputs(self):
        return ("omega",) if self.kind == 1 else ("Pe",)

    def _check(self):
        self._require(self.kind in (1, 2), "type", "must be 1 (speed) or 2 (power)")
        self._require(self.tw > 0, "T_w", "must be > 0")
        self._require(self.t2 > 0, "T_2", "must be > 0")
        self._require(self.vmax > self.vmin or self.vmax == self.vmin == 0, "max",
                      "must exceed min")

    def _chain(self, c: Chain):
        source = c.u["omega"] - 1.0 if self.kind == 1 else c.u["Pe"]
        v = c.washout("washout", source, self.gain_tw, self.tw)
        v = pst_lead_lag(c, "lead1", v, self.t1, self.t2)
        v = pst_lead_lag(c, "lead2", v, self.t3, self.t4)
        limited = self.vmax > self.vmin
        c.output("Vs", c.clip("Vs", v, self.vmin, self.vmax) if limited else v)


@dataclass(frozen=True)
class PSTTurbineGovernor(ControlBlock):
    """PST's ``tg`` (``tg_con`` row of turbine model 1): a speed governor with droop, a servo,
    and a reheat steam turbine, in pu on the machine base.

    ``demand = P_ref + (w_f - omega)/R``, clipped (windup) to ``[0, T_max]``; servo
    ``T_s tg1' = demand - tg1``; governor (transient gain) lead-lag ``(1 + s T_3)/(1 + s T_c)``
    and reheater lead-lag ``(1 + s T_4)/(1 + s T_5)`` in PST's form (:func:`pst_lead_lag`: the
    states ``tg2``, ``tg3`` are the lag parts), ``P_m`` the reheater's output. At rest
    ``P_m = tg1 = P_ref + (w_f - 1)/R``: ``P_ref`` (PST's ``tg_pot(:, 5)``) is solved so
    that ``P_m`` is the machine's.

    Parameters are the ``tg_con`` columns 3-10: ``w_f`` speed set point (pu), ``1/R``
    steady-state gain (pu power per pu speed; droop ``R``), ``T_max`` maximum power order (pu
    on the machine base), ``T_s`` servo, ``T_c`` governor, ``T_3`` transient gain, ``T_4``
    high-pressure section, ``T_5`` reheater time constants (s).
    """

    inputs = ("omega", "Pref")
    outputs = ("Pm",)
    setpoint, target = "Pref", "Pm"
    rest = {}

    name: str
    speed_setpoint: float
    gain: float
    t_max: float
    ts: float
    tc: float
    t3: float
    t4: float
    t5: float

    def _check(self):
        # PST's tg.m divides by T_s, T_c and T_5
        for label in ("ts", "tc", "t5"):
            self._require(getattr(self, label) > 0, label.upper(), "must be > 0")
        for label in ("t3", "t4"):
            self._require(getattr(self, label) >= 0, label.upper(), "must be >= 0")
        self._require(self.gain >= 0, "1/R", "must be >= 0")
        self._require(self.t_max > 0, "Tmax", "must be > 0")

    def _guess(self, known):
        pm = float(known["Pm"])
        return np.array([pm, (1 - self.t3 / self.tc) * pm, (1 - self.t4 / self.t5) * pm])

    def _chain(self, c: Chain):
        demand = c.u["Pref"] + (self.speed_setpoint - c.u["omega"]) * self.gain
        tg1 = c.lag("tg1", c.clip("demand", demand, 0.0, self.t_max), 1.0, self.ts)
        governor = pst_lead_lag(c, "tg2", tg1, self.t3, self.tc)
        c.output("Pm", pst_lead_lag(c, "tg3", governor, self.t4, self.t5))


@dataclass(frozen=True)
class PSTHydroGovernor(ControlBlock):
    """PST's ``tg_hydro`` (``tg_con`` row of turbine model 2): a hydro governor with
    permanent and transient droop, gate servo and a water column, in pu on the machine base.

    ``demand = P_ref + (w_f - omega)``; pilot ``tg1' = K_s (demand - tg1 - (R_p + R_t) tg2 +
    R_t tg3)/T_s``, the rate limited (windup) to ``[rate_min, rate_max]``; gate ``tg2' =
    tg1`` with non-windup limits ``[0, T_max]``; transient droop ``T_r tg3' = tg2 - tg3``;
    gate servo ``T_g tg4' = tg2 - tg4``; water column ``T_w tg5' = 2 (3 tg4 - tg5)``;
    ``P_m = tg5 - 2 tg4`` (``(1 - s T_w)/(1 + s T_w/2)`` from ``tg4``). At rest ``tg1 = 0``,
    ``tg2 = tg3 = tg4 = P_m``, ``tg5 = 3 P_m`` and ``P_ref = R_p P_m`` (PST's
    ``tg_pot(:, 5)``) at ``w_f = 1``.

    Parameters are the ``tg_con`` columns 3-13 of a model-2 row: ``w_f`` (pu), ``R_p``,
    ``R_t`` (pu), ``T_max`` (pu on the machine base), the rate limits (pu/s), ``T_s`` (s),
    ``K_s``, ``T_g``, ``T_r``, ``T_w`` (s).
    """

    inputs = ("omega", "Pref")
    outputs = ("Pm",)
    setpoint, target = "Pref", "Pm"
    rest = {}

    name: str
    speed_setpoint: float
    rp: float
    rt: float
    t_max: float
    rate_max: float
    rate_min: float
    ts: float
    ks: float
    tg: float
    tr: float
    tw: float

    def _check(self):
        # PST's tg_hydro.m divides by T_s, T_r, T_g and T_w
        for label in ("ts", "tg", "tr", "tw", "ks", "t_max"):
            self._require(getattr(self, label) > 0, label.upper(), "must be > 0")
        self._require(self.rp >= 0 and self.rt >= 0, "RP", "R_p and R_t must be >= 0")
        self._require(self.rate_max > 0, "RATE_MAX", "must be > 0")
        self._require(self.rate_min < 0, "RATE_MIN", "must be < 0")

    def _guess(self, known):
        pm = float(known["Pm"])
        return np.array([0.0, pm, pm, pm, 3.0 * pm])

    def _chain(self, c: Chain):
        demand = c.u["Pref"] + (self.speed_setpoint - c.u["omega"])
        tg1, tg2, tg3 = c.state("tg1"), c.state("tg2"), c.state("tg3")
        pilot = (demand - tg1 - tg2 * (self.rp + self.rt) + tg3 * self.rt) * (self.ks / self.ts)
        c.rate("tg1", c.clip("gate rate", pilot, self.rate_min, self.rate_max))
        c.rate("tg2", c.hold("gate", tg2, tg1, 0.0, self.t_max))
        c.rate("tg3", (tg2 - tg3) / self.tr)
        tg4 = c.lag("tg4", tg2, 1.0, self.tg)
        tg5 = c.state("tg5")
        c.rate("tg5", (tg4 * 3.0 - tg5) * (2.0 / self.tw))
        c.output("Pm", tg5 - tg4 * 2.0)
