"""Static voltage-dependent loads as current injections: the ZIP (polynomial) load, PST's
``load_con`` shares and PSS/E's constant-current and constant-admittance load parts.

A ZIP load holding ``P0 + j Q0`` at the voltage magnitude ``V0`` draws

    S(V) = P0 (z_P v^2 + i_P v + p_P) + j Q0 (z_Q v^2 + i_Q v + p_Q),   v = |V| / V0,

with impedance, current and power shares ``z + i + p = 1`` for P and for Q (the polynomial
model of Kundur, *Power System Stability and Control*, 1994, §7.1; IEEE Task Force
on Load Representation, *Load representation for dynamic performance analysis*, IEEE Trans.
Power Syst. 8(2), 1993). Its current ``I = conj(S / V)`` is, with complex coefficients,

    I(V) = c_z V + c_i V / |V| + c_p V / |V|^2,
    c_z = (P0 z_P - j Q0 z_Q) / V0^2,   c_i = (P0 i_P - j Q0 i_Q) / V0,   c_p = P0 p_P - j Q0 p_Q,

so a load is three complex numbers, the network equations stay complex-linear in ``c_z`` (a
shunt admittance) and the derivatives with respect to ``(Re V, Im V)`` are closed-form
(:meth:`ZipLoads.partials`). PST's ``nc_load`` is this model with ``load_con``'s constant-power
and constant-current shares and the rest constant impedance, ``V0`` the load-flow voltage
(:meth:`ZipShares.with_impedance_rest`); PSS/E's load record gives the three parts directly in
MW and Mvar at 1 pu (:meth:`ZipLoads.from_psse`).

Units: powers and coefficients in pu on the system base, voltages in pu.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ZipShares", "ZipLoads"]


def _shares(values, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(values, float), (n,)).copy()


@dataclass(frozen=True)
class ZipShares:
    """Impedance, current and power shares of P and of Q (arrays over loads, or scalars).

    Attributes
    ----------
    p_impedance, p_current, p_power : ndarray or float
        Shares of the active power (``z_P``, ``i_P``, ``p_P``), summing to 1.
    q_impedance, q_current, q_power : ndarray or float
        Shares of the reactive power.
    """

    p_impedance: np.ndarray | float
    p_current: np.ndarray | float
    p_power: np.ndarray | float
    q_impedance: np.ndarray | float
    q_current: np.ndarray | float
    q_power: np.ndarray | float

    @classmethod
    def with_impedance_rest(cls, p_power, p_current, q_power, q_current) -> "ZipShares":
        """Constant-power and constant-current shares given, the rest constant impedance
        (PST's ``load_con``: columns 2-5; a bus it does not list is constant impedance)."""
        p_power, p_current = np.asarray(p_power, float), np.asarray(p_current, float)
        q_power, q_current = np.asarray(q_power, float), np.asarray(q_current, float)
        return cls(1.0 - p_power - p_current, p_current, p_power,
                   1.0 - q_power - q_current, q_current, q_power)


@dataclass(frozen=True)
class ZipLoads:
    """Loads ``I(V) = c_z V + c_i V/|V| + c_p V/|V|^2`` (module docstring).

    Attributes
    ----------
    bus : ndarray of int
        0-based bus of each load.
    impedance, current, power : ndarray of complex
        ``c_z`` (pu admittance), ``c_i`` (pu current), ``c_p`` (pu power), one per load.
    """

    bus: np.ndarray
    impedance: np.ndarray
    current: np.ndarray
    power: np.ndarray

    @classmethod
    def from_powers(cls, bus, p, q, v0, shares: ZipShares) -> "ZipLoads":
        """Loads drawing ``p + j q`` (pu) at the voltage magnitudes ``v0`` (pu), split by
        ``shares``."""
        bus = np.asarray(bus, int)
        n = bus.size
        p, q, v0 = (_shares(a, n) for a in (p, q, v0))
        s = {name: _shares(getattr(shares, name), n) for name in (
            "p_impedance", "p_current", "p_power", "q_impedance", "q_current", "q_power")}
        return cls(bus, (p * s["p_impedance"] - 1j * q * s["q_impedance"]) / v0 ** 2,
                   (p * s["p_current"] - 1j * q * s["q_current"]) / v0,
                   p * s["p_power"] - 1j * q * s["q_power"])

    @classmethod
    def from_psse(cls, bus, pl, ql, ip, iq, yp, yq, base_mva: float = 100.0) -> "ZipLoads":
        """PSS/E load records: constant power ``PL + j QL``, constant current ``IP + j IQ``
        and constant admittance ``YP + j YQ``, MW and Mvar at 1 pu voltage (``QL``, ``IQ``
        positive for an inductive load, ``YQ`` negative for one: Siemens PTI, *PSS/E Data
        Formats*, load data)."""
        scale = 1.0 / base_mva
        as_array = lambda a: np.atleast_1d(np.asarray(a, float)) * scale  # noqa: E731
        return cls(np.atleast_1d(np.asarray(bus, int)), as_array(yp) + 1j * as_array(yq),
                   as_array(ip) - 1j * as_array(iq), as_array(pl) - 1j * as_array(ql))

    def scaled(self, p_scale, q_scale) -> "ZipLoads":
        """Every load's P multiplied by ``p_scale`` and Q by ``q_scale`` (per load or
        scalars), the voltage characteristics kept (the real part of each coefficient carries
        P, the imaginary part -Q)."""
        def scale(c):
            return c.real * p_scale + 1j * c.imag * q_scale

        return ZipLoads(self.bus, scale(self.impedance), scale(self.current), scale(self.power))

    def currents(self, voltage, impedance: bool = True) -> np.ndarray:
        """Current drawn by each load (complex pu) at its bus voltage ``voltage`` (one per
        load); ``impedance=False`` leaves out ``c_z V`` (for a network that carries it as a
        shunt admittance)."""
        voltage = np.asarray(voltage, complex)
        magnitude = np.abs(voltage)
        out = self.current * voltage / magnitude + self.power * voltage / magnitude ** 2
        return self.impedance * voltage + out if impedance else out

    def powers(self, voltage) -> np.ndarray:
        """Complex power drawn by each load, ``V conj(I)`` (pu)."""
        voltage = np.asarray(voltage, complex)
        return voltage * np.conj(self.currents(voltage))

    def partials(self, voltage, impedance: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """``(dI/d Re V, dI/d Im V)`` of each load's current (complex, one per load): with
        ``d|V| = (Re V d Re V + Im V d Im V)/|V|``, ``d(V/|V|) = dV/|V| - V d|V|/|V|^2`` and
        ``d(V/|V|^2) = dV/|V|^2 - 2 V d|V|/|V|^3``."""
        voltage = np.asarray(voltage, complex)
        magnitude = np.abs(voltage)
        out = []
        for d_voltage, d_magnitude in ((1.0, voltage.real / magnitude),
                                       (1j, voltage.imag / magnitude)):
            d_current = self.current * (d_voltage / magnitude
                                        - voltage * d_magnitude / magnitude ** 2)
            d_power = self.power * (d_voltage / magnitude ** 2
                                    - 2 * voltage * d_magnitude / magnitude ** 3)
            out.append(self.impedance * d_voltage + d_current + d_power if impedance
                       else d_current + d_power)
        return out[0], out[1]

    def real_jacobian(self, voltage, impedance: bool = True) -> np.ndarray:
        """The partials as one real 2x2 block per load, ``[[dRe I/dRe V, dRe I/dIm V],
        [dIm I/dRe V, dIm I/dIm V]]``, shape ``(n, 2, 2)``."""
        d_re, d_im = self.partials(voltage, impedance)
        return np.stack([np.stack([d_re.real, d_im.real], -1),
                         np.stack([d_re.imag, d_im.imag], -1)], -2)
