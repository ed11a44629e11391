"""Synchronous machines as :class:`~tcscframe.grid.components.base.Block` s.

Every model here is one *flux-linear* machine (:class:`FluxMachine`): rotor angle ``delta``,
speed ``omega`` and flux states ``s`` whose rates are linear in ``s``, the stator currents
and the field voltage, plus a saturation term,

    s' = M s + N (i_d, i_q) + F E_fd + sat(s),
    E''_d = a_d . s,    E''_q = a_q . s + k_f E_fd,
    v_d = E''_d + X''_q i_q - R_a i_d,    v_q = E''_q - X''_d i_d - R_a i_q,
    T_e = E''_d i_d + E''_q i_q + (X''_q - X''_d) i_d i_q,
    delta' = omega_b (omega - 1),
    2H omega' = P_m / omega - T_e - D (omega - 1)     (swing "power": PSS/E GENROU, GENSAL,
                                                       the Kundur plugin),
    2H omega' = P_m - T_e - D (omega - 1)             (swing "torque": PST's mac_* models),
    2H omega' = (P_m - T_e) / omega - D (omega - 1)   (swing "classical": PSS/E GENCLS),

stator transients neglected, omega = 1 in the stator (Sauer & Pai 1998 sec. 6.6; Kundur 1994
sec. 5.1), the d-q frame tied to the network frame by ``(v_d + j v_q) = V e^{-j(delta - pi/2)}``
(Sauer & Pai eq. (7.30)). The stator is solved for the currents in closed form, so a machine
has no algebraic variable: its outputs ``I_re, I_im`` are the current it injects into the
network, pu on the *system* base (``S_n / S_base`` times the machine-base current). The
field current ``Ifd`` (``X_ad I_fd`` on the non-reciprocal base of ``Efd``) is
``E_fd - T'_d0 E'_q'``. ``Pe`` is the air-gap torque ``T_e`` (= air-gap power at rated speed).

Models (:data:`DYR_MODELS` reads the first four from PSS/E DYR records):

- ``GENCLS`` (PSS/E Model Library; Kundur sec. 12.3): constant EMF ``|E'| = E_fd`` behind the
  source impedance ``R + jX'_d``, no flux state; swing in PSS/E's power form (so its linear
  model is that of the classical plant: ``(P_m - P_e)/omega`` linearises to ``dP_m - dP_e``).
- ``two_axis`` (Sauer & Pai sec. 6.10, "two-axis model"): states ``E'_q, E'_d``.
- ``sauer_pai`` (Sauer & Pai eqs. (6.110)-(6.116), the Kundur plugin's sixth-order machine):
  states ``E'_q, psi_1d, E'_d, psi_2q``, ``X''_q`` and ``X''_d`` distinct.
- ``GENROU`` (PSS/E Model Library, round rotor): the ``sauer_pai`` equations with
  ``X''_q = X''_d`` and PSS/E's quadratic saturation of the air-gap flux ``|psi''|``:
  ``X_ad I_fd`` gains ``E''_q S_e(|psi''|)``, ``X_aq I_1q`` gains
  ``E''_d S_e(|psi''|) (X_q - X_l)/(X_d - X_l)``.
- ``GENSAL`` (PSS/E Model Library, salient pole): d axis as GENROU, q axis one subtransient
  state ``T''_q0 E''_d' = -E''_d + (X_q - X''_q) i_q``, saturation ``S_e(E'_q) E'_q`` on the
  d axis only.
- ``mac_sub`` (PST's subtransient machine, Chow & Cheung 1992; ``mac_sub.m``): the ``GENROU``
  equations, with PST's swing (constant mechanical torque ``P_m``), in PST's states ``(E'_q, psi_kd, E'_d, psi_kq)`` (PST's ``E'_d`` is minus Sauer &
  Pai's) with PST's saturation ``E_Isat(E'_q) = a E'_q^2 + b E'_q + c`` through
  ``(0.8, 0.8), (1, 1 + S(1.0)), (1.2, 1.2 (1 + S(1.2)))`` above ``E'_q = 0.8``.

PSS/E quadratic saturation: ``S_e(x) = B (x - A)^2 / x`` above ``A``, with ``A, B`` through
``S_e(1.0) = S(1.0)`` and ``S_e(1.2) = S(1.2)``.

References
----------
P. W. Sauer, M. A. Pai, *Power System Dynamics and Stability*, Prentice Hall 1998, ch. 6-7.
P. Kundur, *Power System Stability and Control*, McGraw-Hill 1994.
Siemens PTI, *PSS/E Model Library* (GENCLS, GENROU, GENSAL; parameter order of the DYR
records). J. H. Chow, K. W. Cheung, *A toolbox for power system dynamics and control
engineering education and research*, IEEE Trans. Power Syst. 7(4), 1992 (PST).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from tcscframe.errors import ModelError

from .base import BlockJacobians

__all__ = ["FluxMachine", "DYR_MODELS", "classical", "two_axis", "sauer_pai", "genrou",
           "gensal", "mac_sub", "quadratic_saturation"]

MACHINE_INPUTS = ("V_re", "V_im", "Efd", "Pm")
MACHINE_OUTPUTS = ("I_re", "I_im", "omega", "delta", "Pe", "Qe", "Vt", "Ifd")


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
class _Saturation:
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


_NO_SATURATION = _Saturation("none", ())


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
        ``"power"``, ``"torque"`` or ``"classical"``: the swing equation's form (module
        docstring).
    saturation : _Saturation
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
    saturation: _Saturation = _NO_SATURATION
    xq_angle: float = 0.0
    inputs: tuple = MACHINE_INPUTS
    outputs: tuple = MACHINE_OUTPUTS
    states: tuple = field(init=False)

    def __post_init__(self):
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
        mechanical = pm / omega if self.swing == "power" else pm
        if self.swing == "classical":
            wdot = ((pm - te) / omega - self.damping * (omega - 1.0)) / two_h
        else:
            wdot = (mechanical - te - self.damping * (omega - 1.0)) / two_h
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
        k, d_pm = -1.0 / two_h, 1.0 / two_h
        if self.swing == "classical":
            fx[1, 1] = (-(pm - te) / omega ** 2 - self.damping) / two_h
            k, d_pm = -1.0 / (omega * two_h), 1.0 / (omega * two_h)
        elif self.swing == "power":
            fx[1, 1] = (-pm / omega ** 2 - self.damping) / two_h
            d_pm = 1.0 / (omega * two_h)
        else:
            fx[1, 1] = -self.damping / two_h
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
            f, h, jac = self._evaluate(x, u, True)
            residual = np.concatenate([f[2:], h[:2] - [target.real, target.imag]])
            if np.max(np.abs(residual)) < 1e-12 * (1.0 + abs(target)):
                break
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


# -- the models ----------------------------------------------------------------------------
def _common(name, h, d, ra, mbase, sbase, frequency):
    return dict(name=name, ra=float(ra), inertia=float(h), damping=float(d),
                scale=mbase / sbase, omega_b=2 * np.pi * frequency)


def classical(name, h, d, xd_t, ra=0.0, *, machine_base_mva=100.0, system_base_mva=100.0,
              base_frequency_hz=60.0) -> FluxMachine:
    """PSS/E GENCLS: ``|E'| = E_fd`` behind ``R_a + j X'_d`` (module docstring)."""
    empty = np.zeros(0)
    return FluxMachine(flux_states=(), M=np.zeros((0, 0)), N=np.zeros((0, 2)), F=empty,
                       ad=empty, aq=empty, xd2=xd_t, xq2=xd_t, field_gain=1.0,
                       swing="classical", xq_angle=xd_t,
                       **_common(name, h, d, ra, machine_base_mva, system_base_mva,
                                 base_frequency_hz))


def two_axis(name, h, d, xd, xq, xd_t, xq_t, td0_t, tq0_t, ra=0.0, *, machine_base_mva=100.0,
             system_base_mva=100.0, base_frequency_hz=60.0) -> FluxMachine:
    """Sauer & Pai's two-axis model: ``T'_d0 E'_q' = -E'_q - (X_d - X'_d) i_d + E_fd``,
    ``T'_q0 E'_d' = -E'_d + (X_q - X'_q) i_q``; ``E''_d = E'_d``, ``E''_q = E'_q`` behind
    ``X'_d``, ``X'_q``."""
    M = np.diag([-1.0 / td0_t, -1.0 / tq0_t])
    N = np.array([[-(xd - xd_t) / td0_t, 0.0], [0.0, (xq - xq_t) / tq0_t]])
    return FluxMachine(flux_states=("Eq_t", "Ed_t"), M=M, N=N, F=np.array([1.0 / td0_t, 0.0]),
                       ad=np.array([0.0, 1.0]), aq=np.array([1.0, 0.0]), xd2=xd_t, xq2=xq_t,
                       field_row=0, field_time=td0_t, xq_angle=xq,
                       **_common(name, h, d, ra, machine_base_mva, system_base_mva,
                                 base_frequency_hz))


def _subtransient_matrices(xd, xq, xd_t, xq_t, xd_s, xq_s, xl, td0_t, tq0_t, td0_s, tq0_s):
    """Sauer & Pai eqs. (6.110)-(6.116) in states ``(E'_q, psi_1d, E'_d, psi_2q)``:
    ``M, N, F, ad, aq``."""
    dl, ql = xd_t - xl, xq_t - xl
    kd, kq = (xd - xd_t) * (xd_t - xd_s) / dl ** 2, (xq - xq_t) * (xq_t - xq_s) / ql ** 2
    M = np.zeros((4, 4))
    N = np.zeros((4, 2))
    # T'd0 E'q' = -E'q - (Xd-X'd)[i_d - (X'd-X''d)/(X'd-Xl)^2 (psi_1d + (X'd-Xl) i_d - E'q)] + Efd
    M[0, 0], M[0, 1], N[0, 0] = (-1.0 - kd) / td0_t, kd / td0_t, \
        (-(xd - xd_t) + kd * dl) / td0_t
    # T''d0 psi_1d' = -psi_1d + E'q - (X'd - Xl) i_d
    M[1, 0], M[1, 1], N[1, 0] = 1.0 / td0_s, -1.0 / td0_s, -dl / td0_s
    # T'q0 E'd' = -E'd + (Xq-X'q)[i_q - (X'q-X''q)/(X'q-Xl)^2 (psi_2q + (X'q-Xl) i_q + E'd)]
    M[2, 2], M[2, 3], N[2, 1] = (-1.0 - kq) / tq0_t, -kq / tq0_t, \
        ((xq - xq_t) - kq * ql) / tq0_t
    # T''q0 psi_2q' = -psi_2q - E'd - (X'q - Xl) i_q
    M[3, 2], M[3, 3], N[3, 1] = -1.0 / tq0_s, -1.0 / tq0_s, -ql / tq0_s
    F = np.array([1.0 / td0_t, 0.0, 0.0, 0.0])
    # psi''d = E''q, psi''q = -E''d (Sauer & Pai (6.112)-(6.113))
    aq = np.array([(xd_s - xl) / dl, (xd_t - xd_s) / dl, 0.0, 0.0])
    ad = np.array([0.0, 0.0, (xq_s - xl) / ql, -(xq_t - xq_s) / ql])
    return M, N, F, ad, aq


def sauer_pai(name, h, d, xd, xq, xd_t, xq_t, xd_s, xq_s, xl, td0_t, tq0_t, td0_s, tq0_s,
              ra=0.0, *, machine_base_mva=100.0, system_base_mva=100.0,
              base_frequency_hz=60.0, saturation: tuple[float, float] = (0.0, 0.0),
              model="sauer_pai") -> FluxMachine:
    """Sauer & Pai's subtransient machine (the Kundur plugin's); ``saturation = (A, B)``
    adds GENROU's (module docstring)."""
    M, N, F, ad, aq = _subtransient_matrices(xd, xq, xd_t, xq_t, xd_s, xq_s, xl, td0_t, tq0_t,
                                             td0_s, tq0_s)
    sat = _NO_SATURATION
    if saturation[1] != 0:
        sat = _Saturation("flux", tuple(saturation), rows=(0, 2),
                          gains=(1.0 / td0_t, (xq - xl) / (xd - xl) / tq0_t))
    return FluxMachine(flux_states=("Eq_t", "psi_1d", "Ed_t", "psi_2q"), M=M, N=N, F=F,
                       ad=ad, aq=aq, xd2=xd_s, xq2=xq_s, field_row=0, field_time=td0_t,
                       saturation=sat, xq_angle=xq,
                       **_common(name, h, d, ra, machine_base_mva, system_base_mva,
                                 base_frequency_hz))


def genrou(name, h, d, xd, xq, xd_t, xq_t, xd_s, xl, td0_t, tq0_t, td0_s, tq0_s, s10=0.0,
           s12=0.0, ra=0.0, **bases) -> FluxMachine:
    """PSS/E GENROU (module docstring): ``sauer_pai`` with ``X''_q = X''_d`` and saturation
    on ``|psi''|``."""
    return sauer_pai(name, h, d, xd, xq, xd_t, xq_t, xd_s, xd_s, xl, td0_t, tq0_t, td0_s,
                     tq0_s, ra, saturation=quadratic_saturation(s10, s12, f"{name}: "),
                     **bases)


def gensal(name, h, d, xd, xq, xd_t, xd_s, xl, td0_t, td0_s, tq0_s, s10=0.0, s12=0.0,
           ra=0.0, *, machine_base_mva=100.0, system_base_mva=100.0,
           base_frequency_hz=60.0) -> FluxMachine:
    """PSS/E GENSAL (module docstring): states ``(E'_q, psi_kd, E''_d)``."""
    M4, N4, F4, _, aq4 = _subtransient_matrices(xd, xq, xd_t, xq, xd_s, xd_s, xl, td0_t, 1.0,
                                                td0_s, 1.0)
    M, N = np.zeros((3, 3)), np.zeros((3, 2))
    M[:2, :2], N[:2] = M4[:2, :2], N4[:2]
    M[2, 2], N[2, 1] = -1.0 / tq0_s, (xq - xd_s) / tq0_s
    a, b = quadratic_saturation(s10, s12, f"{name}: ")
    sat = _Saturation("eq", (a, b), rows=(0,), gains=(1.0 / td0_t,)) if b else _NO_SATURATION
    return FluxMachine(flux_states=("Eq_t", "psi_kd", "Ed_s"), M=M, N=N, F=F4[:3],
                       ad=np.array([0.0, 0.0, 1.0]), aq=np.concatenate([aq4[:2], [0.0]]),
                       xd2=xd_s, xq2=xd_s, field_row=0, field_time=td0_t, saturation=sat,
                       xq_angle=xq, **_common(name, h, d, ra, machine_base_mva,
                                              system_base_mva, base_frequency_hz))


def pst_saturation(s10: float, s12: float) -> tuple[float, float, float]:
    """PST's ``(a, b, c)`` of ``E_Isat = a E'_q^2 + b E'_q + c`` (module docstring)."""
    if s10 == 0 and s12 == 0:
        return 0.0, 0.0, 0.0
    points = np.array([[0.64, 0.8, 1.0], [1.0, 1.0, 1.0], [1.44, 1.2, 1.0]])
    return tuple(float(v) for v in np.linalg.solve(points, [0.8, 1.0 + s10, 1.2 * (1 + s12)]))


def mac_sub(name, h, d, xd, xq, xd_t, xq_t, xd_s, xl, td0_t, tq0_t, td0_s, tq0_s, s10=0.0,
            s12=0.0, ra=0.0, **bases) -> FluxMachine:
    """PST's ``mac_sub`` (module docstring): PST's zero ``T'_q0``, ``T''_q0`` become 999 s
    (and ``X'_q = X''_q`` when ``T''_q0 = 0``), as PST does."""
    if tq0_s == 0:
        tq0_s, xq_t = 999.0, xd_s
    tq0_t = tq0_t or 999.0
    machine = sauer_pai(name, h, d, xd, xq, xd_t, xq_t, xd_s, xd_s, xl, td0_t, tq0_t, td0_s,
                        tq0_s, ra, **bases)
    flip = np.diag([1.0, 1.0, -1.0, 1.0])          # PST's E'_d is minus Sauer & Pai's
    coefficients = pst_saturation(s10, s12)
    sat = (_Saturation("pst", coefficients, rows=(0,), gains=(1.0 / td0_t,))
           if any(coefficients) else _NO_SATURATION)
    return FluxMachine(flux_states=("Eq_t", "psi_kd", "Ed_t", "psi_kq"),
                       M=flip @ machine.M @ flip, N=flip @ machine.N, F=machine.F,
                       ad=machine.ad @ flip, aq=machine.aq @ flip, xd2=xd_s, xq2=xd_s,
                       ra=machine.ra, inertia=machine.inertia, damping=machine.damping,
                       scale=machine.scale, omega_b=machine.omega_b, name=name, field_row=0,
                       field_time=td0_t, saturation=sat, xq_angle=xq, swing="torque")


# -- DYR records ----------------------------------------------------------------------------
#: Parameter names of each DYR record, in the PSS/E Model Library's order.
DYR_PARAMETERS = {
    "GENCLS": ("H", "D"),
    "GENROU": ("T'do", "T''do", "T'qo", "T''qo", "H", "D", "Xd", "Xq", "X'd", "X'q", "X''d",
               "Xl", "S(1.0)", "S(1.2)"),
    "GENSAL": ("T'do", "T''do", "T''qo", "H", "D", "Xd", "Xq", "X'd", "X''d", "Xl", "S(1.0)",
               "S(1.2)"),
}


def _record_values(record, name: str) -> dict[str, float]:
    """The record's parameters by name, checked: count, positive times and H, D >= 0,
    saturation >= 0 (a one-line error naming ``FILE:LINE``, the model and the parameter)."""
    names = DYR_PARAMETERS[record.model]
    if record.values.size != len(names):
        raise ModelError(f"{record.where}: {record.model} for {name} takes {len(names)} "
                         f"parameters ({', '.join(names)}), got {record.values.size}")
    values = dict(zip(names, record.values.tolist()))
    for key, value in values.items():
        positive = key.startswith("T") or key == "H" or key.startswith("X")
        if (positive and not value > 0) or (not positive and value < 0):
            raise ModelError(f"{record.where}: {record.model} for {name}: {key} = {value:g} "
                             f"must be {'> 0' if positive else '>= 0'}")
    return values


def _ordered(record, name, chain):
    """Reactances must decrease strictly along ``chain`` (``(label, value)`` pairs; the first
    link may be equal: X_d = X'_d is a machine without transient saliency)."""
    for k, ((la, a), (lb, b)) in enumerate(zip(chain, chain[1:])):
        if not (a > b or (k == 0 and a == b)):
            raise ModelError(f"{record.where}: {record.model} for {name}: {la} = {a:g} must "
                             f"exceed {lb} = {b:g}")


def _bases(machine_base_mva, kw):
    return dict(machine_base_mva=machine_base_mva,
                system_base_mva=kw.get("system_base_mva", 100.0),
                base_frequency_hz=kw.get("base_frequency_hz", 60.0))


def _source(record, name, kw):
    source = complex(kw.get("source_impedance", 0j))
    if source.real < 0:
        raise ModelError(f"{record.where}: {record.model} for {name}: the source resistance "
                         f"ZR = {source.real:g} of the RAW generator record must be >= 0")
    return source


def _gencls_record(record, name, machine_base_mva, **kw) -> FluxMachine:
    p = _record_values(record, name)
    source = _source(record, name, kw)
    if not source.imag > 0:
        raise ModelError(f"{record.where}: GENCLS for {name} takes X'd from ZX of the RAW "
                         f"generator record, which is {source.imag:g} (must be > 0)")
    return classical(name, p["H"], p["D"], source.imag, source.real,
                     **_bases(machine_base_mva, kw))


def _genrou_record(record, name, machine_base_mva, **kw) -> FluxMachine:
    p = _record_values(record, name)
    _ordered(record, name, [("Xd", p["Xd"]), ("X'd", p["X'd"]), ("X''d", p["X''d"]),
                            ("Xl", p["Xl"])])
    _ordered(record, name, [("Xq", p["Xq"]), ("X'q", p["X'q"]), ("X''d", p["X''d"]),
                            ("Xl", p["Xl"])])
    source = _source(record, name, kw)
    return genrou(name, p["H"], p["D"], p["Xd"], p["Xq"], p["X'd"], p["X'q"], p["X''d"],
                  p["Xl"], p["T'do"], p["T'qo"], p["T''do"], p["T''qo"], p["S(1.0)"],
                  p["S(1.2)"], source.real, **_bases(machine_base_mva, kw))


def _gensal_record(record, name, machine_base_mva, **kw) -> FluxMachine:
    p = _record_values(record, name)
    _ordered(record, name, [("Xd", p["Xd"]), ("X'd", p["X'd"]), ("X''d", p["X''d"]),
                            ("Xl", p["Xl"])])
    _ordered(record, name, [("Xq", p["Xq"]), ("X''d", p["X''d"])])
    source = _source(record, name, kw)
    return gensal(name, p["H"], p["D"], p["Xd"], p["Xq"], p["X'd"], p["X''d"], p["Xl"],
                  p["T'do"], p["T''do"], p["T''qo"], p["S(1.0)"], p["S(1.2)"], source.real,
                  **_bases(machine_base_mva, kw))


def _with_saturation_errors(factory):
    """Saturation data errors carry the record's ``FILE:LINE`` too."""
    def build(record, name, machine_base_mva, **kw):
        try:
            return factory(record, name, machine_base_mva, **kw)
        except ModelError as exc:
            text = str(exc)
            if text.startswith(record.where):
                raise
            raise ModelError(f"{record.where}: {record.model} for {text}") from None
    build.__doc__ = factory.__doc__
    return build


#: DYR machine models: ``DYR_MODELS[model](record, name, machine_base_mva, *,
#: source_impedance=ZR + jZX (RAW, machine base), system_base_mva=100, base_frequency_hz=60)``
#: -> :class:`FluxMachine`.
DYR_MODELS = {"GENCLS": _with_saturation_errors(_gencls_record),
              "GENROU": _with_saturation_errors(_genrou_record),
              "GENSAL": _with_saturation_errors(_gensal_record)}
