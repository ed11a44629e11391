"""The flux-linear synchronous machine block that every model of
:mod:`tcscframe.grid.components.machines` is (equations, units and references there).

:class:`FluxMachine` evaluates ``f``, ``h`` and their analytic Jacobians for any flux-rate
matrices ``M, N, F``, subtransient EMF rows ``ad, aq``, stator reactances, swing form and
saturation term (:class:`Saturation`); :func:`quadratic_saturation` gives PSS/E's saturation
coefficients.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from tcscframe.errors import ModelError

from .base import BlockJacobians

__all__ = ["FluxMachine", "Saturation", "NO_SATURATION", "quadratic_saturation",
           "MACHINE_INPUTS", "MACHINE_OUTPUTS", "SwingForm", "SWING_FORMS"]

MACHINE_INPUTS = ("V_re", "V_im", "Efd", "Pm")
MACHINE_OUTPUTS = ("I_re", "I_im", "omega", "delta", "Pe", "Qe", "Vt", "Ifd")


# -- swing equation ------------------------------------------------------------------------
@dataclass(frozen=True)
class SwingForm:
    """One form of the swing equation, ``2H omega' = rate(omega, P_m, T_e, D)``.

    ``rate(omega, pm, te, damping)`` and ``partials(omega, pm, te, damping)`` (``d rate /
    d(omega, T_e, P_m)``) take arrays or floats; ``P_m`` is a power (divided by the speed) or
    a torque, as the form says.
    """

    name: str
    rate: Callable
    partials: Callable


def _power_rate(w, pm, te, d):
    return (pm - d * (w - 1.0)) / w - te


def _power_partials(w, pm, te, d):
    return -(pm - d * (w - 1.0)) / w ** 2 - d / w, -1.0, 1.0 / w


def _torque_rate(w, pm, te, d):
    return pm - te - d * (w - 1.0)


def _torque_partials(w, pm, te, d):
    return -d + 0.0 * w, -1.0, 1.0 + 0.0 * w


def _classical_rate(w, pm, te, d):
    return (pm - te) / w - d * (w - 1.0)


def _classical_partials(w, pm, te, d):
    return -(pm - te) / w ** 2 - d, -1.0 / w, 1.0 / w


def _mechanical_power_rate(w, pm, te, d):
    return pm / w - te - d * (w - 1.0)


def _mechanical_power_partials(w, pm, te, d):
    return -pm / w ** 2 - d, -1.0 + 0.0 * w, 1.0 / w


#: The swing forms (machines.py module docstring): ``power`` (PSS/E GENROU, GENSAL as
#: OpenIPSL codes them), ``torque`` (PST's ``mac_*``), ``classical`` (PSS/E GENCLS) and
#: ``mechanical_power``, ``P_m/omega - T_e - D (omega - 1)`` (Kundur 1994 sec. 3.9: the
#: mechanical torque ``P_m/omega`` of a constant mechanical power, the damping a torque; the
#: Kundur plugin's).
SWING_FORMS = {form.name: form for form in (
    SwingForm("power", _power_rate, _power_partials),
    SwingForm("torque", _torque_rate, _torque_partials),
    SwingForm("classical", _classical_rate, _classical_partials),
    SwingForm("mechanical_power", _mechanical_power_rate, _mechanical_power_partials))}


# -- saturation --------------------------------------------------------------------------
def quadratic_saturation(s10: float, s12: float, where: str = "") -> tuple[float, float]:
    """``(A, B)`` of PSS/E's ``S_e(x) = B (x - A)^2 / x`` through ``S(1.0)``, ``S(1.2)``
    (``(0, 0)``: no saturation)."""
    if s10 == 0 and s12 == 0:
        return 0.0, 0.0
    if not (s10 > 0 and s12 > 1.2 * s10):
        raise ModelError(f"{where}saturation needs S(1.2) > 1.2 S(1.0) > 0 (got S(1.0)={s10:g}, "
                         f"S(1.2)={s12:g})")
    ratio = np.sqrt(1.2 * s12 / s10)               # (1.2 - A) / (1 - A)
    a = (ratio - 1.2) / (ratio - 1.0)
    return float(a), float(s10 / (1.0 - a) ** 2)


@dataclass(frozen=True)
class Saturation:
    """A saturation term ``sat(s)`` added to the flux rates, with its Jacobian ``d sat/ds``.

    ``kind``: ``"flux"`` (GENROU: on |psi''| in both axes), ``"eq"`` (GENSAL: on E'_q),
    ``"pst"`` (PST's E_Isat on E'_q); ``rows`` the rates it enters, ``gains`` their factors.
    """

    kind: str
    coefficients: tuple
    rows: tuple = ()
    gains: tuple = ()

    def __call__(self, s, ad, aq):
        n = s.size
        term, jac = np.zeros(n), np.zeros((n, n))
        if self.kind == "flux":
            a, b = self.coefficients
            ed, eq = ad @ s, aq @ s
            psi = np.hypot(ed, eq)
            if b == 0 or psi <= a:
                return term, jac
            se = b * (psi - a) ** 2 / psi
            dse = b * (psi - a) * (psi + a) / psi ** 2
            dpsi = (ed * ad + eq * aq) / psi
            for row, gain, e, de in zip(self.rows, self.gains, (eq, ed), (aq, ad)):
                term[row] = -gain * e * se
                jac[row] = -gain * (se * de + e * dse * dpsi)
        elif self.kind == "eq":
            a, b = self.coefficients
            (row,), (gain,) = self.rows, self.gains
            if b != 0 and s[0] > a:
                term[row] = -gain * b * (s[0] - a) ** 2
                jac[row, 0] = -gain * 2 * b * (s[0] - a)
        elif self.kind == "pst":
            a, b, c = self.coefficients
            (row,), (gain,) = self.rows, self.gains
            if (a, b, c) != (0, 0, 0) and s[0] >= 0.8:
                term[row] = -gain * (a * s[0] ** 2 + (b - 1.0) * s[0] + c)
                jac[row, 0] = -gain * (2 * a * s[0] + b - 1.0)
        return term, jac


NO_SATURATION = Saturation("none", ())


def _row_in(row, transform, inverse):
    """``row T^-1``; exactly a unit vector when ``row`` is a row of ``T`` (an EMF that is
    one of the new states), where the product would leave rounding in the other entries."""
    for r, candidate in enumerate(transform):
        if np.array_equal(candidate, row):
            return np.eye(len(transform))[r]
    return row @ inverse


# -- the block ---------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class FluxMachine:
    """A flux-linear synchronous machine (module docstring), a :class:`Block`.

    Attributes
    ----------
    name : str
    flux_states : tuple of str
        Names of ``s``.
    M, N, F : ndarray
        Flux-rate matrices, shapes ``(n, n)``, ``(n, 2)``, ``(n,)``, 1/s.
    ad, aq : ndarray, shape (n,)
        ``E''_d = ad . s``, ``E''_q = aq . s + field_gain * E_fd``.
    field_gain : float
        1 for the classical machine (its EMF is ``E_fd``), else 0.
    xd2, xq2, ra : float
        Stator ``X''_d``, ``X''_q``, ``R_a``, pu on the machine base.
    inertia, damping : float
        ``H`` (s, machine base), ``D`` (pu torque per pu speed).
    scale : float
        ``S_n / S_base``.
    omega_b : float
        Base angular frequency, rad/s.
    field_row : int or None
        Row of ``E'_q`` in ``s`` and its ``T'_d0`` (``field_time``), for ``Ifd``.
    swing : str
        A key of :data:`SWING_FORMS`: the swing equation's form.
    saturation : Saturation
    xq_angle : float
        Reactance placing the rotor angle at a steady state, ``V + (R_a + j X) I``.
    """

    name: str
    flux_states: tuple
    M: np.ndarray
    N: np.ndarray
    F: np.ndarray
    ad: np.ndarray
    aq: np.ndarray
    xd2: float
    xq2: float
    ra: float
    inertia: float
    damping: float
    scale: float
    omega_b: float
    field_gain: float = 0.0
    field_row: int | None = None
    field_time: float = 0.0
    swing: str = "power"
    saturation: Saturation = NO_SATURATION
    xq_angle: float = 0.0
    inputs: tuple = MACHINE_INPUTS
    outputs: tuple = MACHINE_OUTPUTS
    states: tuple = field(init=False)

    def __post_init__(self):
        if self.swing not in SWING_FORMS:
            raise ModelError(f"{self.name}: unknown swing form {self.swing!r} (one of "
                             f"{', '.join(SWING_FORMS)})")
        object.__setattr__(self, "states", ("delta", "omega") + tuple(self.flux_states))
        impedance = np.array([[-self.ra, self.xq2], [-self.xd2, -self.ra]])
        object.__setattr__(self, "_z_inverse", np.linalg.inv(impedance))

    # -- the equations, with their derivatives ---------------------------------------------
    def _evaluate(self, x, u, derivatives: bool):
        x, u = np.asarray(x, float), np.asarray(u, float)
        delta, omega, s = x[0], x[1], x[2:]
        voltage = u[0] + 1j * u[1]
        efd, pm = u[2], u[3]
        rotation = 1j * np.exp(-1j * delta)                 # network -> (d + jq)
        v = voltage * rotation
        vdq = np.array([v.real, v.imag])
        e = np.array([self.ad @ s, self.aq @ s + self.field_gain * efd])
        zi = self._z_inverse
        i = zi @ (vdq - e)
        i_d, i_q = i
        gap = self.xq2 - self.xd2
        te = e[0] * i_d + e[1] * i_q + gap * i_d * i_q
        sat, dsat = self.saturation(s, self.ad, self.aq)
        sdot = self.M @ s + self.N @ i + self.F * efd + sat
        two_h = 2 * self.inertia
        swing = SWING_FORMS[self.swing]
        wdot = swing.rate(omega, pm, te, self.damping) / two_h
        f = np.concatenate([[self.omega_b * (omega - 1.0), wdot], sdot])
        back = np.exp(1j * (delta - np.pi / 2))            # (d + jq) -> network
        current = self.scale * (i_d + 1j * i_q) * back
        ifd = efd - self.field_time * sdot[self.field_row] if self.field_row is not None \
            else efd
        h = np.array([current.real, current.imag, omega, delta, te,
                      vdq[1] * i_d - vdq[0] * i_q, abs(voltage), ifd])
        if not derivatives:
            return f, h
        n = s.size
        # d(vd, vq) / d(delta, V_re, V_im); d(e) / d(s, Efd)
        dv = np.array([[vdq[1], rotation.real, -rotation.imag],
                       [-vdq[0], rotation.imag, rotation.real]])
        de_s = np.vstack([self.ad, self.aq])
        de_f = np.array([0.0, self.field_gain])
        di_v = zi @ dv                                      # columns delta, V_re, V_im
        di_s = -zi @ de_s
        di_f = -zi @ de_f
        dte_i = np.array([e[0] + gap * i_q, e[1] + gap * i_d])
        dte_e = np.array([i_d, i_q])
        dte_v = dte_i @ di_v
        dte_s = dte_i @ di_s + dte_e @ de_s
        dte_f = dte_i @ di_f + dte_e @ de_f
        n_x, n_u = n + 2, 4
        fx, fu = np.zeros((n_x, n_x)), np.zeros((n_x, n_u))
        fx[0, 1] = self.omega_b
        d_omega, d_te, d_pm = swing.partials(omega, pm, te, self.damping)
        fx[1, 1], k, d_pm = d_omega / two_h, d_te / two_h, d_pm / two_h
        fx[1, 0], fx[1, 2:] = k * dte_v[0], k * dte_s
        fu[1, :2], fu[1, 2], fu[1, 3] = k * dte_v[1:], k * dte_f, d_pm
        fx[2:, 0] = self.N @ di_v[:, 0]
        fx[2:, 2:] = self.M + dsat + self.N @ di_s
        fu[2:, :2] = self.N @ di_v[:, 1:]
        fu[2:, 2] = self.N @ di_f + self.F
        hx, hu = np.zeros((8, n_x)), np.zeros((8, n_u))
        # I = scale (i_d + j i_q) e^{j(delta - pi/2)}
        dc = self.scale * back * (di_v[0] + 1j * di_v[1])     # over delta, V_re, V_im
        dc_delta = dc[0] + 1j * current
        dc_s = self.scale * back * (di_s[0] + 1j * di_s[1])
        dc_f = self.scale * back * (di_f[0] + 1j * di_f[1])
        for row, part in ((0, np.real), (1, np.imag)):
            hx[row, 0], hx[row, 2:] = part(dc_delta), part(dc_s)
            hu[row, :2], hu[row, 2] = part(dc[1:]), part(dc_f)
        hx[2, 1] = hx[3, 0] = 1.0
        hx[4, 0], hx[4, 2:] = dte_v[0], dte_s
        hu[4, :2], hu[4, 2] = dte_v[1:], dte_f
        # Qe = vq i_d - vd i_q
        dq_v = i_d * dv[1] - i_q * dv[0] + vdq[1] * di_v[0] - vdq[0] * di_v[1]
        hx[5, 0], hx[5, 2:] = dq_v[0], vdq[1] * di_s[0] - vdq[0] * di_s[1]
        hu[5, :2], hu[5, 2] = dq_v[1:], vdq[1] * di_f[0] - vdq[0] * di_f[1]
        if abs(voltage) > 0:
            hu[6, :2] = np.array([u[0], u[1]]) / abs(voltage)
        hu[7, 2] = 1.0
        if self.field_row is not None:
            hx[7] -= self.field_time * fx[2 + self.field_row]
            hu[7] -= self.field_time * fu[2 + self.field_row]
        return f, h, BlockJacobians(fx, fu, hx, hu)

    def f(self, x, u):
        return self._evaluate(x, u, False)[0]

    def in_coordinates(self, flux_states: tuple, transform) -> "FluxMachine":
        """The same machine in the flux states ``s_new = T s`` named ``flux_states``
        (``T`` = ``transform``, invertible): ``M T^-1`` conjugated, ``N``, ``F`` and the EMF
        rows carried over (``T M T^-1``, ``T N``, ``T F``, ``a T^-1``). The field row must
        stay a state of its own (a row of ``T`` picking it). A saturated machine is refused:
        its saturation term is written in its own states.
        """
        if self.saturation.kind != "none":
            raise ModelError(f"{self.name}: a saturated machine keeps its own flux states")
        transform = np.asarray(transform, float)
        inverse = np.linalg.inv(transform)
        field_row = None
        if self.field_row is not None:
            unit = np.eye(len(self.flux_states))[self.field_row]
            rows = [r for r in range(len(transform)) if np.array_equal(transform[r], unit)]
            if not rows:
                raise ModelError(f"{self.name}: the new states must keep "
                                 f"{self.flux_states[self.field_row]} as a state")
            field_row = rows[0]
        return replace(self, flux_states=tuple(flux_states), M=transform @ self.M @ inverse,
                       N=transform @ self.N, F=transform @ self.F,
                       ad=_row_in(self.ad, transform, inverse),
                       aq=_row_in(self.aq, transform, inverse), field_row=field_row)

    def h(self, x, u):
        return self._evaluate(x, u, False)[1]

    def jacobians(self, x, u) -> BlockJacobians:
        return self._evaluate(x, u, True)[2]

    # -- steady state ----------------------------------------------------------------------
    def initialise(self, known: Mapping[str, float]):
        """Rest state from ``V_re, V_im, I_re, I_im`` (system base): the rotor angle of
        ``V + (R_a + j X_q) I`` and the fluxes of the unsaturated machine, then Newton's
        method on the flux rates and the current (which saturation makes nonlinear)."""
        voltage = known["V_re"] + 1j * known["V_im"]
        target = (known["I_re"] + 1j * known["I_im"])
        current = target / self.scale
        delta = float(np.angle(voltage + (self.ra + 1j * self.xq_angle) * current))
        rotation = 1j * np.exp(-1j * delta)
        v, i = voltage * rotation, current * rotation
        e = np.array([v.real, v.imag]) - np.linalg.solve(self._z_inverse, [i.real, i.imag])
        n = len(self.flux_states)
        # unsaturated rest: M s + N i + F Efd = 0 and E''_q (E''_d holds by the choice of
        # delta), a square system; E''_d too, by least squares, if that one is singular
        lhs = np.zeros((n + 2, n + 1))
        lhs[:n, :n], lhs[:n, n] = self.M, self.F
        lhs[n, :n], lhs[n, n], lhs[n + 1, :n] = self.aq, self.field_gain, self.ad
        rhs = np.concatenate([-self.N @ [i.real, i.imag], e[::-1]])
        try:
            guess = np.linalg.solve(lhs[:n + 1], rhs[:n + 1])
        except np.linalg.LinAlgError:
            guess = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        unknown = np.concatenate([[delta], guess])         # delta, s, Efd
        for _ in range(30):
            x = np.concatenate([[unknown[0], 1.0], unknown[1:n + 1]])
            u = np.array([voltage.real, voltage.imag, unknown[-1], 0.0])
            f, h = self._evaluate(x, u, False)
            residual = np.concatenate([f[2:], h[:2] - [target.real, target.imag]])
            if np.max(np.abs(residual)) < 1e-12 * (1.0 + abs(target)):
                break                 # at once without saturation: the start is exact
            jac = self._evaluate(x, u, True)[2]
            columns = [0] + list(range(2, n + 2))
            matrix = np.vstack([np.column_stack([jac.fx[2:][:, columns], jac.fu[2:, 2]]),
                                np.column_stack([jac.hx[:2][:, columns], jac.hu[:2, 2]])])
            unknown = unknown - np.linalg.solve(matrix, residual)
        else:
            raise ModelError(f"{self.name}: no steady state of the machine at V={voltage:.4g}, "
                             f"I={target:.4g} (saturation too steep?)")
        te = h[4]
        pm = te                       # omega = 1: P_m = T_e in either swing form
        u = np.array([voltage.real, voltage.imag, unknown[-1], pm])
        h = self.h(x, u)
        ports = dict(zip(self.outputs, h.tolist()))
        ports.update(Efd=float(unknown[-1]), Pm=float(pm))
        return x, ports
