"""Sixth-order synchronous machine (two-axis subtransient model) and its initialisation.

Equations (Sauer & Pai 1998, section 6.6 / eqs. (6.110)-(6.116), written, as in Kuiava et al.
2007 eqs. (2)-(9), with E''q = psi''d and E''d = -psi''q as states instead of the damper
fluxes psi1d, psi2q), per unit on the machine rating, stator transients neglected and
omega = 1 in the stator voltage equations:

- stator:   Vd = E''d + X''q Iq - Ra Id,   Vq = E''q - X''d Id - Ra Iq
- torque:   Te = E''d Id + E''q Iq + (X''q - X''d) Id Iq
- swing:    delta' = omega_s (omega - omega_frame),   2H omega' = Tm - Te - KD (omega - 1)
- T'd0 E'q'  = -(Xd-Xl)/(X'd-Xl) E'q + (Xd-X'd)/(X'd-Xl) E''q
               - (Xd-X'd)(X''d-Xl)/(X'd-Xl) Id + Efd
- T'q0 E'd'  = -(Xq-Xl)/(X'q-Xl) E'd + (Xq-X'q)/(X'q-Xl) E''d
               + (Xq-X'q)(X''q-Xl)/(X'q-Xl) Iq
- T''d0 E''q' = -E''q + E'q - (X'd-X''d) Id + T''d0 (X''d-Xl)/(X'd-Xl) E'q'
- T''q0 E''d' = -E''d + E'd + (X'q-X''q) Iq + T''q0 (X''q-Xl)/(X'q-Xl) E'd'

The d-q frame is tied to the network frame by ``(Vd + j Vq) e^{j(delta - pi/2)} = V`` (and the
same for currents), Sauer & Pai eq. (7.30).

References
----------
P. W. Sauer, M. A. Pai, *Power System Dynamics and Stability*, Prentice Hall 1998, ch. 6-7.
R. Kuiava, R. A. Ramos, N. G. Bretas, IEEE PES General Meeting 2007, eqs. (2)-(9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .data import MachineData


@dataclass(frozen=True)
class MachineCoefficients:
    """The constant coefficients of the sixth-order model (derived once from the data)."""

    a_eq: float    # coefficient of E'q in T'd0 E'q'
    a_eqs: float   # of E''q
    a_id: float    # of Id
    b_ed: float    # coefficient of E'd in T'q0 E'd'
    b_eds: float   # of E''d
    b_iq: float    # of Iq
    c_d: float     # (X''d - Xl)/(X'd - Xl): coupling of E'q' into E''q'
    c_q: float     # (X''q - Xl)/(X'q - Xl)
    xd_gap: float  # X'd - X''d
    xq_gap: float  # X'q - X''q

    @classmethod
    def from_data(cls, m: MachineData) -> "MachineCoefficients":
        dl = m.xd_transient - m.xl
        ql = m.xq_transient - m.xl
        return cls(a_eq=-(m.xd - m.xl) / dl, a_eqs=(m.xd - m.xd_transient) / dl,
                   a_id=-(m.xd - m.xd_transient) * (m.xd_subtransient - m.xl) / dl,
                   b_ed=-(m.xq - m.xl) / ql, b_eds=(m.xq - m.xq_transient) / ql,
                   b_iq=(m.xq - m.xq_transient) * (m.xq_subtransient - m.xl) / ql,
                   c_d=(m.xd_subtransient - m.xl) / dl, c_q=(m.xq_subtransient - m.xl) / ql,
                   xd_gap=m.xd_transient - m.xd_subtransient,
                   xq_gap=m.xq_transient - m.xq_subtransient)


def park(delta, voltage):
    """Network-frame phasor -> (d, q) components: ``(d + j q) = V e^{-j(delta - pi/2)}``."""
    rotated = voltage * np.exp(-1j * (delta - np.pi / 2))
    return rotated.real, rotated.imag


def electrical_torque(m: MachineData, eds, eqs, i_d, i_q):
    """Air-gap torque Te (pu on the machine rating)."""
    return eds * i_d + eqs * i_q + (m.xq_subtransient - m.xd_subtransient) * i_d * i_q


def flux_derivatives(m: MachineData, k: MachineCoefficients, eq, ed, eqs, eds, i_d, i_q, efd):
    """Time derivatives of (E'q, E'd, E''q, E''d), vectorised over machines."""
    deq = (k.a_eq * eq + k.a_eqs * eqs + k.a_id * i_d + efd) / m.td0_transient
    ded = (k.b_ed * ed + k.b_eds * eds + k.b_iq * i_q) / m.tq0_transient
    deqs = (-eqs + eq - k.xd_gap * i_d) / m.td0_subtransient + k.c_d * deq
    deds = (-eds + ed + k.xq_gap * i_q) / m.tq0_subtransient + k.c_q * ded
    return deq, ded, deqs, deds


def flux_jacobian(m: MachineData, k: MachineCoefficients):
    """Constant partial derivatives of (E'q', E'd', E''q', E''d') with respect to
    (E'q, E'd, E''q, E''d) [4x4], (Id, Iq) [4x2] and Efd [4]."""
    td, tq, tds, tqs = (m.td0_transient, m.tq0_transient, m.td0_subtransient,
                        m.tq0_subtransient)
    d_eq = np.array([k.a_eq, 0.0, k.a_eqs, 0.0]) / td
    d_ed = np.array([0.0, k.b_ed, 0.0, k.b_eds]) / tq
    d_eqs = np.array([1.0 / tds, 0.0, -1.0 / tds, 0.0]) + k.c_d * d_eq
    d_eds = np.array([0.0, 1.0 / tqs, 0.0, -1.0 / tqs]) + k.c_q * d_ed
    states = np.vstack([d_eq, d_ed, d_eqs, d_eds])
    i_eq = np.array([k.a_id / td, 0.0])
    i_ed = np.array([0.0, k.b_iq / tq])
    i_eqs = np.array([-k.xd_gap / tds, 0.0]) + k.c_d * i_eq
    i_eds = np.array([0.0, k.xq_gap / tqs]) + k.c_q * i_ed
    currents = np.vstack([i_eq, i_ed, i_eqs, i_eds])
    field = np.array([1.0 / td, 0.0, k.c_d / td, 0.0])
    return states, currents, field


@dataclass(frozen=True)
class MachineInitialState:
    """Steady state of one machine from its terminal voltage and power (machine base)."""

    delta: float
    eq: float
    ed: float
    eqs: float
    eds: float
    i_d: float
    i_q: float
    efd: float
    torque: float


def initialise_machine(m: MachineData, terminal_voltage: complex,
                       terminal_current: complex) -> MachineInitialState:
    """Solve the machine's equations at rest (all derivatives zero, omega = 1).

    ``terminal_current`` is the current *out of* the machine, pu on its rating. The rotor
    angle is the angle of ``V + (Ra + j Xq) I`` (Sauer & Pai eq. (7.84)); the flux states
    then follow from the stator and flux equations with zero derivatives.
    """
    delta = float(np.angle(terminal_voltage + (m.ra + 1j * m.xq) * terminal_current))
    v_d, v_q = park(delta, terminal_voltage)
    i_d, i_q = park(delta, terminal_current)
    eds = v_d + m.ra * i_d - m.xq_subtransient * i_q
    eqs = v_q + m.ra * i_q + m.xd_subtransient * i_d
    ed = eds - (m.xq_transient - m.xq_subtransient) * i_q
    eq = eqs + (m.xd_transient - m.xd_subtransient) * i_d
    k = MachineCoefficients.from_data(m)
    efd = -(k.a_eq * eq + k.a_eqs * eqs + k.a_id * i_d)
    torque = float(electrical_torque(m, eds, eqs, i_d, i_q))
    return MachineInitialState(delta, float(eq), float(ed), float(eqs), float(eds),
                               float(i_d), float(i_q), float(efd), torque)
