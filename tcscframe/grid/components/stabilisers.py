"""Power system stabilisers as blocks: PSS/E IEEEST, STAB1, ST2CUT, PSS2A, PSS2B (IEEE PSS1A,
PSS2A, PSS2B) (PST's ``pss`` is in :mod:`.pst_controls`).

A stabiliser reads the rotor speed ``omega`` (pu; the block takes the deviation
``omega - 1`` itself), the electrical power ``Pe`` (machine base) or the terminal voltage
``Vt``, as its input-signal codes select, and gives ``Vs``, added at its exciter's summing
junction. At rest (a steady state) its washouts make ``Vs = 0``. Input codes: 1 rotor speed
deviation, 3 electrical power, 5 terminal voltage; the others (bus frequency, accelerating
power, voltage derivative) and remote-bus inputs are refused with the record's line. The
voltage cut-off of IEEEST and ST2CUT (``VCU``, ``VCL``) is not modelled (it switches the
output off outside a voltage band; a steady state sits inside it).

References
----------
IEEE Std 421.5-2016, §9.2 (PSS1A, Fig. 9-1), §9.3 (PSS2A/PSS2B, Fig. 9-2). Siemens PTI,
*PSS/E Model Library* (Stabilizer models): IEEEST, STAB1, ST2CUT, PSS2A, PSS2B, with the parameter
order of their DYR records.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .control import Chain, ControlBlock, from_record

__all__ = ["IEEEST", "STAB1", "ST2CUT", "PSS2A", "PSS2B", "DYR_MODELS"]

#: PSS/E input-signal codes supported, and the port each reads.
SIGNALS = {1: "omega", 3: "Pe", 5: "Vt"}


def _signal(c: Chain, code: int):
    port = SIGNALS[code]
    return c.u[port] - 1.0 if port == "omega" else c.u[port]


def _ports(*codes: int) -> tuple[str, ...]:
    ports = []
    for code in codes:
        if code and SIGNALS[code] not in ports:
            ports.append(SIGNALS[code])
    return tuple(ports)


class _Stabiliser(ControlBlock):
    outputs = ("Vs",)
    rest = {}

    def _code(self, label: str, code: float, allow_none: bool = False) -> None:
        allowed = set(SIGNALS) | ({0} if allow_none else set())
        self._require(code in allowed, label, f"input signal code {code:g} is not supported "
                      f"(supported: {', '.join(str(k) for k in sorted(allowed))})")

    def _local(self, label: str, bus: float) -> None:
        self._require(bus == 0, label, "a remote-bus input is not supported (give 0)")

    def _proper(self, lead: str, lag: str) -> None:
        self._require(getattr(self, lag.lower()) > 0 or getattr(self, lead.lower()) == 0,
                      lead, f"a lead with {lag} = 0 is not proper")

    def _nonnegative(self, *names: str) -> None:
        for label in names:
            self._require(getattr(self, label.lower()) >= 0, label, "must be >= 0")


@dataclass(frozen=True)
class IEEEST(_Stabiliser):
    """IEEE PSS1A-type stabiliser (PSS/E IEEEST): filter
    ``(1 + A_5 s + A_6 s^2) / ((1 + A_1 s + A_2 s^2)(1 + A_3 s + A_4 s^2))``, lead-lags
    ``T_1/T_2``, ``T_3/T_4``, washout ``K_S s T_5/(1 + s T_6)``, output limited (windup) to
    ``[L_SMIN, L_SMAX]``. ICONs ``MODE`` (input code) and ``BUSR``, then the CONs, in DYR
    order."""

    name: str
    mode: float
    busr: float
    a1: float
    a2: float
    a3: float
    a4: float
    a5: float
    a6: float
    t1: float
    t2: float
    t3: float
    t4: float
    t5: float
    t6: float
    ks: float
    lsmax: float
    lsmin: float
    vcu: float
    vcl: float

    @property
    def inputs(self):
        return _ports(int(self.mode))

    def _check(self):
        self._code("MODE", self.mode)
        self._local("BUSR", self.busr)
        self._nonnegative("A1", "A2", "A3", "A4", "T1", "T2", "T3", "T4", "T5")
        self._require(self.t6 > 0, "T6", "must be > 0 (the washout)")
        self._proper("T1", "T2")
        self._proper("T3", "T4")
        numerator, denominator = self.filter_polynomials()
        self._require(len(np.trim_zeros(numerator, "b")) <= len(np.trim_zeros(denominator, "b")),
                      "A6" if self.a6 else "A5", "the filter is not proper")
        self._require(self.lsmax > self.lsmin, "LSMAX", "must exceed LSMIN")

    def filter_polynomials(self):
        """Numerator and denominator of the filter, ascending powers of ``s``."""
        denominator = np.polynomial.polynomial.polymul([1, self.a1, self.a2],
                                                       [1, self.a3, self.a4])
        return np.array([1.0, self.a5, self.a6]), denominator

    def _chain(self, c: Chain):
        numerator, denominator = self.filter_polynomials()
        v = c.rational("F", _signal(c, int(self.mode)), numerator, denominator)
        v = c.lead_lag("LL1", v, self.t1, self.t2)
        v = c.lead_lag("LL2", v, self.t3, self.t4)
        v = c.washout("W", v, self.ks * self.t5 / self.t6, self.t6)
        c.output("Vs", c.clip("Vs", v, self.lsmin, self.lsmax))


@dataclass(frozen=True)
class STAB1(_Stabiliser):
    """Speed-sensitive stabiliser (PSS/E STAB1): ``K s/(1 + s T)`` of the speed deviation,
    lead-lags ``T_1/T_3``, ``T_2/T_4``, output limited (windup) to ``[-H_LIM, H_LIM]``;
    CONs in DYR order ``K/T, T, T1/T3, T3, T2/T4, T4, HLIM``."""

    name: str
    k_t: float
    t: float
    t1_t3: float
    t3: float
    t2_t4: float
    t4: float
    hlim: float
    inputs = ("omega",)

    def _check(self):
        self._require(self.t > 0, "T", "must be > 0 (the washout)")
        self._nonnegative("T3", "T4")
        self._require(self.t3 > 0 or self.t1_t3 == 0, "T1/T3", "T3 = 0 needs T1/T3 = 0")
        self._require(self.t4 > 0 or self.t2_t4 == 0, "T2/T4", "T4 = 0 needs T2/T4 = 0")
        self._require(self.hlim > 0, "HLIM", "must be > 0")

    def _chain(self, c: Chain):
        v = c.washout("W", c.u["omega"] - 1.0, self.k_t, self.t)
        v = c.lead_lag("LL1", v, self.t1_t3 * self.t3, self.t3)
        v = c.lead_lag("LL2", v, self.t2_t4 * self.t4, self.t4)
        c.output("Vs", c.clip("Vs", v, -self.hlim, self.hlim))


@dataclass(frozen=True)
class ST2CUT(_Stabiliser):
    """Dual-input stabiliser (PSS/E ST2CUT): ``K_1/(1 + s T_1)`` of input 1 plus
    ``K_2/(1 + s T_2)`` of input 2, washout ``s T_3/(1 + s T_4)``, lead-lags ``T_5/T_6``,
    ``T_7/T_8``, ``T_9/T_10``, output limited (windup) to ``[L_SMIN, L_SMAX]``. ICONs
    ``MODE``, ``BUSR``, ``MODE2``, ``BUSR2`` (code 0: no second input), then the CONs."""

    name: str
    mode: float
    busr: float
    mode2: float
    busr2: float
    k1: float
    k2: float
    t1: float
    t2: float
    t3: float
    t4: float
    t5: float
    t6: float
    t7: float
    t8: float
    t9: float
    t10: float
    lsmax: float
    lsmin: float
    vcu: float
    vcl: float

    @property
    def inputs(self):
        return _ports(int(self.mode), int(self.mode2))

    def _check(self):
        self._code("MODE", self.mode)
        self._code("MODE2", self.mode2, allow_none=True)
        self._local("BUSR", self.busr)
        self._local("BUSR2", self.busr2)
        self._nonnegative("T1", "T2", "T3", "T5", "T6", "T7", "T8", "T9", "T10")
        self._require(self.t4 > 0, "T4", "must be > 0 (the washout)")
        for lead, lag in (("T5", "T6"), ("T7", "T8"), ("T9", "T10")):
            self._proper(lead, lag)
        self._require(self.lsmax > self.lsmin, "LSMAX", "must exceed LSMIN")

    def _chain(self, c: Chain):
        v = c.lag("L1", _signal(c, int(self.mode)), self.k1, self.t1)
        if self.mode2:
            v = v + c.lag("L2", _signal(c, int(self.mode2)), self.k2, self.t2)
        v = c.washout("W", v, self.t3 / self.t4, self.t4)
        v = c.lead_lag("LL1", v, self.t5, self.t6)
        v = c.lead_lag("LL2", v, self.t7, self.t8)
        v = c.lead_lag("LL3", v, self.t9, self.t10)
        c.output("Vs", c.clip("Vs", v, self.lsmin, self.lsmax))


class _DualInput(_Stabiliser):
    """The chain of PSS2A and PSS2B (IEEE Std 421.5-2016 Fig. 9-2); PSS2A has no third
    lead-lag (``T_10 = T_11 = 0``) and no input limits."""

    @property
    def inputs(self):
        return _ports(int(self.j1), int(self.j2))

    def _check(self):
        self._code("J1", self.j1)
        self._code("J2", self.j2)
        self._local("K1", self.k1)
        self._local("K2", self.k2)
        self._require(self.m in range(0, 6) and self.n in range(0, 5), "M",
                      "M must be 0..5 and N 0..4")
        self._require(self.tw1 > 0, "TW1", "must be > 0 (the washout)")
        self._require(self.tw3 > 0, "TW3", "must be > 0 (the washout)")
        self._nonnegative("TW2", "T6", "TW4", "T7", "T8", "T9", "T1", "T2", "T3", "T4")
        self._require(not (self.m * self.n) or self.t9 > 0 or self.t8 == 0, "T8",
                      "the ramp-tracking filter is not proper with T9 = 0")
        self._require(self.m > 0 or self.t8 == 0 or self.n == 0, "T8",
                      "the ramp-tracking filter is not proper with M = 0")
        self._proper("T1", "T2")
        self._proper("T3", "T4")
        self._require(self.vstmax > self.vstmin, "VSTMAX", "must exceed VSTMIN")

    def ramp_polynomials(self):
        """Numerator and denominator of the ramp-tracking filter, ascending powers."""
        p = np.polynomial.polynomial
        n, m = int(self.n), int(self.m)
        return p.polypow([1.0, self.t8], n), p.polypow([1.0, self.t9], m * n)

    def _input_limits(self, index: int):
        return None, None

    def _chain(self, c: Chain):
        low, high = self._input_limits(1)
        v1 = c.washout("W1", c.clip("VSI1", _signal(c, int(self.j1)), low, high), 1.0,
                       self.tw1)
        if self.tw2 > 0:
            v1 = c.washout("W2", v1, 1.0, self.tw2)
        v1 = c.lag("L6", v1, 1.0, self.t6)
        low, high = self._input_limits(2)
        v2 = c.washout("W3", c.clip("VSI2", _signal(c, int(self.j2)), low, high), 1.0,
                       self.tw3)
        if self.tw4 > 0:
            v2 = c.washout("W4", v2, 1.0, self.tw4)
        v2 = c.lag("L7", v2, self.ks2, self.t7)
        numerator, denominator = self.ramp_polynomials()
        ramp = c.rational("R", v1 + v2 * self.ks3, numerator, denominator)
        v = c.lead_lag("LL1", (ramp - v2) * self.ks1, self.t1, self.t2)
        v = c.lead_lag("LL2", v, self.t3, self.t4)
        v = c.lead_lag("LL3", v, getattr(self, "t10", 0.0), getattr(self, "t11", 0.0))
        c.output("Vs", c.clip("Vs", v, self.vstmin, self.vstmax))


@dataclass(frozen=True)
class PSS2A(_DualInput):
    """IEEE PSS2A dual-input stabiliser (PSS/E PSS2A; IEEE Std 421.5-2016 Fig. 9-2 without
    the PSS2B third lead-lag and input limits).

    Input 1 through washouts ``T_W1``, ``T_W2`` and ``1/(1 + s T_6)``; input 2 through
    washouts ``T_W3``, ``T_W4`` and ``K_S2/(1 + s T_7)`` (giving ``V_2``); the sum (input-1
    path) ``+ K_S3 V_2`` through the ramp-tracking filter
    ``[(1 + s T_8)/(1 + s T_9)^M]^N``; minus ``V_2``; ``K_S1``; lead-lags ``T_1/T_2``,
    ``T_3/T_4``; output limited (windup) to ``[V_STMIN, V_STMAX]``. A zero washout ``T_W2`` or
    ``T_W4`` and a zero lag ``T_6``, ``T_7`` are bypassed (421.5 §9.3). ICONs ``J1, K1, J2,
    K2, M, N``, then the CONs, in DYR order.
    """

    name: str
    j1: float
    k1: float
    j2: float
    k2: float
    m: float
    n: float
    tw1: float
    tw2: float
    t6: float
    tw3: float
    tw4: float
    t7: float
    ks2: float
    ks3: float
    t8: float
    t9: float
    ks1: float
    t1: float
    t2: float
    t3: float
    t4: float
    vstmax: float
    vstmin: float


@dataclass(frozen=True)
class PSS2B(_DualInput):
    """IEEE PSS2B (PSS/E PSS2B): PSS2A with a third lead-lag ``T_10/T_11`` and the input
    signals limited (windup) to ``[V_S1MIN, V_S1MAX]``, ``[V_S2MIN, V_S2MAX]``. ICONs as
    PSS2A, CONs ``... T4, T10, T11, VS1MAX, VS1MIN, VS2MAX, VS2MIN, VSTMAX, VSTMIN``."""

    name: str
    j1: float
    k1: float
    j2: float
    k2: float
    m: float
    n: float
    tw1: float
    tw2: float
    t6: float
    tw3: float
    tw4: float
    t7: float
    ks2: float
    ks3: float
    t8: float
    t9: float
    ks1: float
    t1: float
    t2: float
    t3: float
    t4: float
    t10: float
    t11: float
    vs1max: float
    vs1min: float
    vs2max: float
    vs2min: float
    vstmax: float
    vstmin: float

    def _check(self):
        super()._check()
        self._nonnegative("T10", "T11")
        self._proper("T10", "T11")
        self._require(self.vs1max > self.vs1min, "VS1MAX", "must exceed VS1MIN")
        self._require(self.vs2max > self.vs2min, "VS2MAX", "must exceed VS2MIN")

    def _input_limits(self, index: int):
        return ((self.vs1min, self.vs1max) if index == 1 else (self.vs2min, self.vs2max))


_NAMES = {
    "IEEEST": ("MODE", "BUSR", "A1", "A2", "A3", "A4", "A5", "A6", "T1", "T2", "T3", "T4",
               "T5", "T6", "KS", "LSMAX", "LSMIN", "VCU", "VCL"),
    "STAB1": ("K/T", "T", "T1/T3", "T3", "T2/T4", "T4", "HLIM"),
    "ST2CUT": ("MODE", "BUSR", "MODE2", "BUSR2", "K1", "K2", "T1", "T2", "T3", "T4", "T5",
               "T6", "T7", "T8", "T9", "T10", "LSMAX", "LSMIN", "VCU", "VCL"),
    "PSS2A": ("J1", "K1", "J2", "K2", "M", "N", "TW1", "TW2", "T6", "TW3", "TW4", "T7", "KS2",
              "KS3", "T8", "T9", "KS1", "T1", "T2", "T3", "T4", "VSTMAX", "VSTMIN"),
    "PSS2B": ("J1", "K1", "J2", "K2", "M", "N", "TW1", "TW2", "T6", "TW3", "TW4", "T7", "KS2",
              "KS3", "T8", "T9", "KS1", "T1", "T2", "T3", "T4", "T10", "T11", "VS1MAX",
              "VS1MIN", "VS2MAX", "VS2MIN", "VSTMAX", "VSTMIN"),
}
_CLASSES = {"IEEEST": IEEEST, "STAB1": STAB1, "ST2CUT": ST2CUT, "PSS2A": PSS2A,
            "PSS2B": PSS2B}


def _factory(model):
    return lambda record, name, machine_base_mva, **_: from_record(
        _CLASSES[model], _NAMES[model], record, name)


#: Stabiliser models by DYR name: ``(record, name, machine_base_mva) -> Block``, parameters
#: in the PSS/E Model Library's DYR order (``ModelError`` with ``FILE:LINE`` otherwise).
DYR_MODELS = {model: _factory(model) for model in _NAMES}
