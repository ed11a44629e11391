"""Excitation systems of the PSS/E model library as blocks: SEXS, IEEEX1, EXDC2, ESDC1A,
ESDC2A, EXST1, ESST1A, ESST3A.

Every exciter takes the terminal voltage ``Vt``, its reference ``Vref`` (solved at
initialisation) and the stabiliser signal ``Vs`` (0 at rest), plus the field current ``Ifd``
where the rectifier loading or a current limit needs it, and gives the field voltage ``Efd``,
all in pu on the machine base (the PSS/E conventions: ``Ifd`` is ``XADIFD``, on the ``Efd``
base). The under- and over-excitation limiter inputs (``VUEL``, ``VOEL``) are not modelled: an
absent limiter, as when PSS/E runs the model without one.

References
----------
IEEE Std 421.5-2016, *IEEE Recommended Practice for Excitation System Models for Power System
Stability Studies*: DC1A §5.2 (Fig. 5-1), DC2A §5.3 (Fig. 5-2), ST1A §7.2 (Fig. 7-1), ST3A
§7.4 (Fig. 7-4), rectifier regulation Annex D.6, limiters Annex E. Siemens PTI, *PSS/E Model
Library* (Exciter models): SEXS, IEEEX1, EXDC2, ESDC1A, ESDC2A, EXST1, ESST1A, ESST3A, with
the parameter order of their DYR records.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .control import (Chain, ControlBlock, QuadraticSaturation, compound_source_voltage,
                      from_record, rectifier_regulation)
from .dual import value

__all__ = ["SEXS", "DCExciter", "EXST1", "ESST1A", "ESST3A", "DYR_MODELS"]


class _Exciter(ControlBlock):
    inputs = ("Vt", "Vref", "Vs")
    outputs = ("Efd",)
    setpoint, target = "Vref", "Efd"

    def _time_constants(self, *names: str) -> None:
        for label in names:
            self._require(getattr(self, label.lower()) >= 0, label, "must be >= 0")

    def _lead_lag(self, lead: str, lag: str) -> None:
        self._require(getattr(self, lag.lower()) > 0 or getattr(self, lead.lower()) == 0,
                      lead, f"a lead with {lag} = 0 is not proper")

    def _range(self, low: str, high: str) -> None:
        self._require(getattr(self, high.lower()) > getattr(self, low.lower()), high,
                      f"must exceed {low}")


@dataclass(frozen=True)
class SEXS(_Exciter):
    """Simplified excitation system (PSS/E SEXS): ``(1 + s T_A)/(1 + s T_B)`` then
    ``K/(1 + s T_E)`` with non-windup limits ``[E_MIN, E_MAX]``; parameters in DYR order
    (``TA/TB``, ``TB``, ``K``, ``TE``, ``EMIN``, ``EMAX``; times in s, the rest pu)."""

    name: str
    ta_tb: float
    tb: float
    k: float
    te: float
    emin: float
    emax: float

    def _check(self):
        self._time_constants("TB", "TE")
        self._require(self.tb > 0 or self.ta_tb == 0, "TA/TB", "TB = 0 needs TA/TB = 0")
        self._range("EMIN", "EMAX")

    def _chain(self, c: Chain):
        error = c.u["Vref"] - c.u["Vt"] + c.u["Vs"]
        lead = c.lead_lag("LL", error, self.ta_tb * self.tb, self.tb)
        c.output("Efd", c.lag("Efd", lead, self.k, self.te, self.emin, self.emax))


@dataclass(frozen=True)
class DCExciter(_Exciter):
    """DC commutator exciter: IEEEX1 and ESDC1A (IEEE DC1A), EXDC2 and ESDC2A (DC2A: the
    regulator limits scale with the terminal voltage, ``bus_fed``).

    Transducer ``1/(1 + s T_R)``; error ``Vref - V_C + Vs - V_F``; lead-lag ``T_C/T_B``;
    regulator ``K_A/(1 + s T_A)`` with non-windup limits ``[V_RMIN, V_RMAX]`` (times ``Vt``
    when bus-fed); exciter ``T_E dEfd/dt = V_R - (K_E Efd + S_E(Efd) Efd)`` with PSS/E's
    quadratic saturation; rate feedback ``s K_F/(1 + s T_F1)`` of ``Efd`` (absent when
    ``K_F = 0``). Parameters in DYR order; ``switch`` is read and not used (PSS/E keeps it
    for compatibility). ``K_E = 0``, which PSS/E replaces at initialisation by the value that
    starts ``V_R`` at zero, is refused (give ``K_E``).
    """

    name: str
    tr: float
    ka: float
    ta: float
    tb: float
    tc: float
    vrmax: float
    vrmin: float
    ke: float
    te: float
    kf: float
    tf1: float
    switch: float
    e1: float
    se1: float
    e2: float
    se2: float
    bus_fed: bool = False
    saturation: QuadraticSaturation = field(init=False, repr=False, compare=False)

    def _check(self):
        self._time_constants("TR", "TA", "TB", "TC")
        self._lead_lag("TC", "TB")
        self._range("VRMIN", "VRMAX")
        self._require(self.te > 0, "TE", "must be > 0 (the exciter's field)")
        self._require(self.ke != 0, "KE", "KE = 0 (computed by PSS/E at initialisation) is "
                      "not supported: give KE")
        self._require(self.kf == 0 or self.tf1 > 0, "TF1", "must be > 0 when KF != 0")
        object.__setattr__(self, "saturation", QuadraticSaturation.through(
            self.name, self.e1, self.se1, self.e2, self.se2))

    def _chain(self, c: Chain):
        vc = c.lag("VC", c.u["Vt"], 1.0, self.tr)
        efd = c.state("Efd")
        feedback = 0.0
        if self.kf != 0:
            xf = c.state("VF")
            c.rate("VF", (efd - xf) / self.tf1)
            feedback = (efd - xf) * (self.kf / self.tf1)
        error = c.u["Vref"] - vc + c.u["Vs"] - feedback
        lead = c.lead_lag("LL", error, self.tc, self.tb)
        scale = c.u["Vt"] if self.bus_fed else 1.0
        vr = c.lag("VR", lead, self.ka, self.ta, scale * self.vrmin, scale * self.vrmax)
        c.rate("Efd", (vr - efd * self.ke - self.saturation.times(efd)) / self.te)
        c.output("Efd", efd)


@dataclass(frozen=True)
class EXST1(_Exciter):
    """IEEE type ST1 (PSS/E EXST1): transducer ``T_R``; error limited to ``[V_IMIN, V_IMAX]``
    (windup); lead-lag ``T_C/T_B``; regulator ``K_A/(1 + s T_A)`` giving ``V_R``; output
    ``Efd = V_R`` limited (windup) to ``[Vt V_RMIN, Vt V_RMAX - K_C I_fd]``; rate feedback
    ``s K_F/(1 + s T_F)`` of ``V_R`` (equal to ``Efd`` inside the limits). Parameters in DYR
    order."""

    name: str
    tr: float
    vimax: float
    vimin: float
    tc: float
    tb: float
    ka: float
    ta: float
    vrmax: float
    vrmin: float
    kc: float
    kf: float
    tf: float
    inputs = ("Vt", "Vref", "Vs", "Ifd")

    def _check(self):
        self._time_constants("TR", "TC", "TB", "TA")
        self._lead_lag("TC", "TB")
        self._range("VIMIN", "VIMAX")
        self._range("VRMIN", "VRMAX")
        self._require(self.kf == 0 or self.tf > 0, "TF", "must be > 0 when KF != 0")
        self._require(self.kf == 0 or self.ta > 0, "TA", "must be > 0 when KF != 0 (the "
                      "rate feedback would close an algebraic loop)")

    def _chain(self, c: Chain):
        vc = c.lag("VC", c.u["Vt"], 1.0, self.tr)
        vr = c.state("VR") if self.ta > 0 else None
        feedback = 0.0
        if self.kf != 0:
            xf = c.state("VF")
            c.rate("VF", (vr - xf) / self.tf)
            feedback = (vr - xf) * (self.kf / self.tf)
        error = c.clip("VI", c.u["Vref"] - vc + c.u["Vs"] - feedback, self.vimin, self.vimax)
        lead = c.lead_lag("LL", error, self.tc, self.tb)
        if vr is None:
            vr = lead * self.ka
        else:
            c.rate("VR", (lead * self.ka - vr) / self.ta)
        vt, ifd = c.u["Vt"], c.u["Ifd"]
        c.output("Efd", c.clip("Efd", vr, vt * self.vrmin, vt * self.vrmax - ifd * self.kc))


@dataclass(frozen=True)
class ESST1A(_Exciter):
    """IEEE ST1A static exciter (PSS/E ESST1A). Error ``Vref - V_C - V_F`` (+ ``Vs`` when
    ``VOS = 1``) limited (windup) to ``[V_IMIN, V_IMAX]``; two lead-lags ``T_C/T_B``,
    ``T_C1/T_B1``; ``K_A/(1 + s T_A)`` with non-windup limits ``[V_AMIN, V_AMAX]`` giving
    ``V_A`` (+ ``Vs`` when ``VOS = 2``); field current limiter ``- K_LR max(0, I_fd - I_LR)``;
    output limited (windup) to ``[Vt V_RMIN, Vt V_RMAX - K_C I_fd]``; rate feedback
    ``s K_F/(1 + s T_F)`` of ``Efd``. ICONs ``UEL`` (1, 2, 3: where a UEL signal would enter;
    none is modelled) and ``VOS``, then the CONs, in DYR order."""

    name: str
    uel: float
    vos: float
    tr: float
    vimax: float
    vimin: float
    tc: float
    tb: float
    tc1: float
    tb1: float
    ka: float
    ta: float
    vamax: float
    vamin: float
    vrmax: float
    vrmin: float
    kc: float
    kf: float
    tf: float
    klr: float
    ilr: float
    inputs = ("Vt", "Vref", "Vs", "Ifd")

    def _check(self):
        self._require(self.uel in (1, 2, 3), "UEL", "must be 1, 2 or 3")
        self._require(self.vos in (1, 2), "VOS", "must be 1 or 2")
        self._time_constants("TR", "TC", "TB", "TC1", "TB1", "TA")
        self._lead_lag("TC", "TB")
        self._lead_lag("TC1", "TB1")
        self._range("VIMIN", "VIMAX")
        self._range("VAMIN", "VAMAX")
        self._range("VRMIN", "VRMAX")
        self._require(self.kf == 0 or self.tf > 0, "TF", "must be > 0 when KF != 0")
        self._require(self.kf == 0 or self.ta > 0, "TA", "must be > 0 when KF != 0 (the "
                      "rate feedback would close an algebraic loop)")

    def _chain(self, c: Chain):
        vt, ifd, vs = c.u["Vt"], c.u["Ifd"], c.u["Vs"]
        vc = c.lag("VC", vt, 1.0, self.tr)
        va = c.state("VA") if self.ta > 0 else None
        xf = c.state("VF") if self.kf != 0 else None
        efd = None
        if xf is not None:
            efd = self._output(c, va, vt, ifd, vs)
            feedback = (efd - xf) * (self.kf / self.tf)
            c.rate("VF", (efd - xf) / self.tf)
        else:
            feedback = 0.0
        error = c.u["Vref"] - vc - feedback + (vs if self.vos == 1 else 0.0)
        lead = c.lead_lag("LL1", c.clip("VI", error, self.vimin, self.vimax), self.tc, self.tb)
        lead = c.lead_lag("LL2", lead, self.tc1, self.tb1)
        if va is None:
            va = c.clip("VA", lead * self.ka, self.vamin, self.vamax)
        else:
            c.rate("VA", c.hold("VA", va, (lead * self.ka - va) / self.ta, self.vamin,
                                self.vamax))
        c.output("Efd", efd if efd is not None else self._output(c, va, vt, ifd, vs))

    def _output(self, c: Chain, va, vt, ifd, vs):
        signal = va + (vs if self.vos == 2 else 0.0)
        excess = (ifd - self.ilr) * self.klr
        if excess > 0:
            c.on_limit.append(f"field current limiter active (K_LR (I_fd - I_LR) = "
                              f"{value(excess):.6g})")
            if c.limits:
                signal = signal - excess
        return c.clip("Efd", signal, vt * self.vrmin, vt * self.vrmax - ifd * self.kc)


@dataclass(frozen=True)
class ESST3A(_Exciter):
    """IEEE ST3A potential- or compound-source static exciter (PSS/E ESST3A).

    Error ``Vref - V_C + Vs`` limited (windup) to ``[V_IMIN, V_IMAX]``; lead-lag
    ``T_C/T_B``; ``K_A/(1 + s T_A)`` with non-windup limits ``[V_RMIN, V_RMAX]`` giving
    ``V_R``; inner loop ``K_M/(1 + s T_M)`` of ``V_R - V_G`` with non-windup limits
    ``[V_MMIN, V_MMAX]`` giving ``V_M``, ``V_G = min(K_G Efd, V_GMAX)``; ``Efd = V_M V_B``
    with the rectifier voltage ``V_B = min(V_E F_EX(I_N), V_BMAX)``,
    ``V_E = |K_P e^{j theta_P} V_t + j (K_I + K_P e^{j theta_P} X_L) I_t|``,
    ``I_N = K_C I_fd / V_E``. ``V_t``, ``I_t`` are the network phasors ``V_re + j V_im``,
    ``I_re + j I_im`` (current on the system base, multiplied by ``current_scale = S_base /
    S_n`` to the machine base). Parameters in DYR order (``THETAP`` in degrees).
    """

    name: str
    tr: float
    vimax: float
    vimin: float
    km: float
    tc: float
    tb: float
    ka: float
    ta: float
    vrmax: float
    vrmin: float
    kg: float
    kp: float
    ki: float
    vbmax: float
    kc: float
    xl: float
    vgmax: float
    thetap: float
    tm: float
    vmmax: float
    vmmin: float
    current_scale: float = 1.0
    inputs = ("Vt", "Vref", "Vs", "Ifd", "V_re", "V_im", "I_re", "I_im")

    def _check(self):
        self._time_constants("TR", "TC", "TB", "TA")
        self._lead_lag("TC", "TB")
        self._range("VIMIN", "VIMAX")
        self._range("VRMIN", "VRMAX")
        self._range("VMMIN", "VMMAX")
        self._require(self.tm > 0, "TM", "must be > 0 (the inner loop through V_G would be "
                      "algebraic)")
        self._require(self.kp != 0 or self.ki != 0, "KP", "KP and KI are both 0: no source")
        self._require(self.vbmax > 0, "VBMAX", "must be > 0")

    def rectifier_voltage(self, c: Chain):
        """``V_B`` from the inputs (class docstring)."""
        ve = compound_source_voltage(c, self.kp, self.thetap, self.ki, self.xl,
                                     self.current_scale)
        regulation = rectifier_regulation(c.u["Ifd"] * self.kc / ve)
        return c.clip("VB", ve * regulation, None, self.vbmax)

    def _chain(self, c: Chain):
        vc = c.lag("VC", c.u["Vt"], 1.0, self.tr)
        error = c.clip("VI", c.u["Vref"] - vc + c.u["Vs"], self.vimin, self.vimax)
        lead = c.lead_lag("LL", error, self.tc, self.tb)
        vr = c.lag("VR", lead, self.ka, self.ta, self.vrmin, self.vrmax)
        vm = c.state("VM")
        efd = vm * self.rectifier_voltage(c)
        vg = c.clip("VG", efd * self.kg, None, self.vgmax)
        c.rate("VM", c.hold("VM", vm, ((vr - vg) * self.km - vm) / self.tm, self.vmmin,
                            self.vmmax))
        c.output("Efd", efd)


_DC = ("TR", "KA", "TA", "TB", "TC", "VRMAX", "VRMIN", "KE", "TE", "KF", "TF1", "Switch",
       "E1", "SE(E1)", "E2", "SE(E2)")
_NAMES = {
    "SEXS": ("TA/TB", "TB", "K", "TE", "EMIN", "EMAX"),
    "EXST1": ("TR", "VIMAX", "VIMIN", "TC", "TB", "KA", "TA", "VRMAX", "VRMIN", "KC", "KF",
              "TF"),
    "ESST1A": ("UEL", "VOS", "TR", "VIMAX", "VIMIN", "TC", "TB", "TC1", "TB1", "KA", "TA",
               "VAMAX", "VAMIN", "VRMAX", "VRMIN", "KC", "KF", "TF", "KLR", "ILR"),
    "ESST3A": ("TR", "VIMAX", "VIMIN", "KM", "TC", "TB", "KA", "TA", "VRMAX", "VRMIN", "KG",
               "KP", "KI", "VBMAX", "KC", "XL", "VGMAX", "THETAP", "TM", "VMMAX", "VMMIN"),
}


def _simple(cls, model):
    return lambda record, name, machine_base_mva, **_: from_record(
        cls, _NAMES[model], record, name)


def _dc(bus_fed):
    return lambda record, name, machine_base_mva, **_: from_record(
        DCExciter, _DC, record, name, bus_fed=bus_fed)


def _esst3a(record, name, machine_base_mva, system_base_mva=100.0):
    return from_record(ESST3A, _NAMES["ESST3A"], record, name,
                       current_scale=system_base_mva / machine_base_mva)


#: Exciter models by DYR name: ``(record, name, machine_base_mva, system_base_mva=100) ->
#: Block``; parameters in the PSS/E Model Library's DYR order (``ModelError`` with
#: ``FILE:LINE`` and the parameter otherwise).
DYR_MODELS = {
    "SEXS": _simple(SEXS, "SEXS"),
    "IEEEX1": _dc(False),
    "ESDC1A": _dc(False),
    "EXDC2": _dc(True),
    "ESDC2A": _dc(True),
    "EXST1": _simple(EXST1, "EXST1"),
    "ESST1A": _simple(ESST1A, "ESST1A"),
    "ESST3A": _esst3a,
}
