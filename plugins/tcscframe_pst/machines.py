"""Synchronous machines as PST defines them, written as one vectorised linear flux system.

Per machine ``k`` the flux states are ``s = (E'q, psi_kd, E'd, psi_kq)`` (PST's ``eqprime``,
``psikd``, ``edprime``, ``psikq``; absent states are zero), and for every model

- subtransient fluxes ``psi''d = cd . s + e0``, ``psi''q = cq . s``;
- stator (PST's ``ed``, ``eq``): ``vd = -ra id - psi''q + x'' iq``,
  ``vq = -ra iq + psi''d - x'' id``;
- air-gap power ``Te = psi''d iq - psi''q id`` (= pelect + ra |i|^2, machine base);
- ``s' = M s + N (id, iq) + F Efd + sat`` with ``sat`` on the E'q row only.

``mac_sub`` (R. P. Schulz's model as PST codes it): with PST's ``mac_pot`` constants
m6..m15 (see :func:`machine_constants`), ``psi''d = m9 E'q + m10 psi_kd``,
``psi''q = m14 E'd + m15 psi_kq``, x'' = x''d (PST sets x''q = x''d);
T'do E'q' = Efd - fldcur, fldcur = E_Isat(E'q) + m6 (E'q - psi_kd) + m7 id;
T''do psi_kd' = -psi_kd + E'q - m8 id; T'qo E'd' = -E'd - m11 (E'd - psi_kq) - m12 iq;
T''qo psi_kq' = E'd - psi_kq - m13 iq.
``mac_tra``: psi''d = E'q, psi''q = -E'd, x'' = x'd (PST sets x'q = x'd);
T'do E'q' = Efd - E_Isat(E'q) - (xd - x'd) id; T'qo E'd' = -E'd + (xq - x'q) iq.
``mac_em``: psi''d = e0 = |E'| fixed at equilibrium, psi''q = 0, x'' = x'd; no flux states.
Saturation (PST): E_Isat = a E'q^2 + b E'q + c fitted through (0.8, 0.8), (1, 1 + S(1.0)),
(1.2, 1.2 (1 + S(1.2))), and E_Isat = E'q below E'q = 0.8.
Zero T'qo and T''qo are replaced by 999 s as PST does (and x'q by x''q when T''qo = 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SUB, TRA, EM = "mac_sub", "mac_tra", "mac_em"
FLUX_STATES = ("Eq_t", "psi_kd", "Ed_t", "psi_kq")
#: flux states present per model
PRESENT = {SUB: (True, True, True, True), TRA: (True, False, True, False),
           EM: (False, False, False, False)}


def machine_models(machine) -> np.ndarray:
    """The PST model of each machine from its data: x''d > 0 -> mac_sub; else xd > 0 ->
    mac_tra; else mac_em."""
    return np.where(machine["xd_st"] > 0, SUB, np.where(machine["xd"] > 0, TRA, EM))


@dataclass(frozen=True)
class MachineSet:
    """Vectorised constants of all machines (arrays over machines)."""

    models: np.ndarray
    present: np.ndarray   # (n, 4) bool
    cd: np.ndarray        # (n, 4)
    cq: np.ndarray
    xpp: np.ndarray
    ra: np.ndarray
    M: np.ndarray         # (n, 4, 4)
    N: np.ndarray         # (n, 4, 2)
    F: np.ndarray         # (n, 4)
    td0: np.ndarray       # T'do (saturation row), inf where absent
    sat_abc: np.ndarray   # (n, 3); zeros where no saturation
    h: np.ndarray
    damping: np.ndarray
    scale: np.ndarray     # machine MVA / system MVA
    xq_angle: np.ndarray  # reactance that places the rotor angle at initialisation
    x_d: np.ndarray
    x_dt: np.ndarray
    x_l: np.ndarray
    x_qt: np.ndarray
    x_qst: np.ndarray


def _saturation(s10, s12):
    inverse = np.linalg.inv(np.array([[0.64, 0.8, 1.0], [1.0, 1.0, 1.0], [1.44, 1.2, 1.0]]))
    rhs = np.column_stack([np.full_like(s10, 0.8), 1.0 + s10, 1.2 * (1.0 + s12)])
    return rhs @ inverse.T


def build_machines(machine, base_mva: float) -> MachineSet:
    """Constants of every machine (no per-machine loop: each model is a mask)."""
    mac = {k: np.asarray(v, float).copy() for k, v in machine.items() if not k.startswith("_")}
    models = machine_models(mac)
    n = len(models)
    sub, tra, em = models == SUB, models == TRA, models == EM
    mac["xq_st"] = np.where(sub, mac["xd_st"], mac["xq_st"])          # PST: x''q = x''d
    mac["xq_t"] = np.where(tra, mac["xd_t"], mac["xq_t"])             # PST: x'q = x'd
    no_tqst = sub & (mac["tq0_st"] == 0)
    mac["tq0_st"] = np.where(no_tqst, 999.0, mac["tq0_st"])
    mac["xq_t"] = np.where(no_tqst, mac["xq_st"], mac["xq_t"])
    mac["tq0_t"] = np.where((sub | tra) & (mac["tq0_t"] == 0), 999.0, mac["tq0_t"])
    xd, xdt, xdst, xl = mac["xd"], mac["xd_t"], mac["xd_st"], mac["xl"]
    xq, xqt, xqst = mac["xq"], mac["xq_t"], mac["xq_st"]
    safe = lambda a: np.where(a == 0, 1.0, a)  # noqa: E731  (only used where the model has it)
    m8 = xdt - xl
    m9 = (xdst - xl) / safe(m8)
    m7 = (xd - xdt) * m9
    m10 = (xdt - xdst) / safe(m8)
    m6 = (xd - xdt) / safe(m8) * m10
    m13 = xqt - xl
    m14 = (xqst - xl) / safe(m13)
    m12 = (xq - xqt) * m14
    m15 = (xqt - xqst) / safe(m13)
    m11 = (xq - xqt) / safe(m13) * m15
    cd = np.zeros((n, 4))
    cq = np.zeros((n, 4))
    M = np.zeros((n, 4, 4))
    N = np.zeros((n, 4, 2))
    F = np.zeros((n, 4))
    td, tds = safe(mac["td0_t"]), safe(mac["td0_st"])
    tq, tqs = safe(mac["tq0_t"]), safe(mac["tq0_st"])
    # mac_sub
    cd[sub, 0], cd[sub, 1] = m9[sub], m10[sub]
    cq[sub, 2], cq[sub, 3] = m14[sub], m15[sub]
    M[sub, 0, 0], M[sub, 0, 1] = -(1 + m6[sub]) / td[sub], m6[sub] / td[sub]
    N[sub, 0, 0] = -m7[sub] / td[sub]
    M[sub, 1, 0], M[sub, 1, 1], N[sub, 1, 0] = 1 / tds[sub], -1 / tds[sub], -m8[sub] / tds[sub]
    M[sub, 2, 2], M[sub, 2, 3] = -(1 + m11[sub]) / tq[sub], m11[sub] / tq[sub]
    N[sub, 2, 1] = -m12[sub] / tq[sub]
    M[sub, 3, 2], M[sub, 3, 3], N[sub, 3, 1] = 1 / tqs[sub], -1 / tqs[sub], -m13[sub] / tqs[sub]
    # mac_tra
    cd[tra, 0], cq[tra, 2] = 1.0, -1.0
    M[tra, 0, 0], N[tra, 0, 0] = -1 / td[tra], -(xd - xdt)[tra] / td[tra]
    M[tra, 2, 2], N[tra, 2, 1] = -1 / tq[tra], (xq - xqt)[tra] / tq[tra]
    F[sub | tra, 0] = 1 / td[sub | tra]
    xpp = np.where(sub, xdst, xdt)
    sat_abc = _saturation(mac["s10"], mac["s12"])
    has_sat = (sub | tra) & ((mac["s10"] != 0) | (mac["s12"] != 0))
    sat_abc[~has_sat] = 0.0
    present = np.array([PRESENT[m] for m in models], bool).reshape(n, 4)
    return MachineSet(models, present, cd, cq, xpp, mac["ra"], M, N, F,
                      np.where(sub | tra, td, np.inf), sat_abc, mac["h"],
                      mac["d0"] + mac["d1"], mac["base_mva"] / base_mva,
                      np.where(em, xdt, xq), xd, xdt, xl, xqt, xqst)


def saturation_term(ms: MachineSet, eq_t):
    """Contribution of saturation to E'q' and its derivative: ``-(E_Isat - E'q)/T'do`` (zero
    below E'q = 0.8 and for machines without saturation data)."""
    a, b, c = ms.sat_abc.T
    active = (eq_t >= 0.8) & ((a != 0) | (b != 0) | (c != 0))
    extra = np.where(active, a * eq_t ** 2 + (b - 1.0) * eq_t + c, 0.0)
    slope = np.where(active, 2 * a * eq_t + b - 1.0, 0.0)
    return -extra / ms.td0, -slope / ms.td0


def field_current(ms: MachineSet, s, i_d, i_q, rows):
    """PST's ``fldcur`` of machines ``rows`` (machine base): ``-T'do`` times the part of
    ``E'q'`` without ``E_fd``, i.e. ``E_Isat(E'q) + m6 (E'q - psi_kd) + m7 id`` for ``mac_sub``
    (what ``exc_st3``'s rectifier loading reads)."""
    rate = (np.einsum("kj,kj->k", ms.M[rows, 0, :], s[rows])
            + np.einsum("kj,kj->k", ms.N[rows, 0, :], np.column_stack([i_d, i_q])[rows]))
    rate += saturation_term(ms, s[:, 0])[0][rows]
    return -rate * ms.td0[rows]


def field_current_partials(ms: MachineSet, s, rows):
    """Derivatives of :func:`field_current` of machines ``rows`` with respect to their flux
    states ``s`` (shape ``(k, 4)``) and ``(id, iq)`` (``(k, 2)``)."""
    td0 = ms.td0[rows][:, None]
    d_s = ms.M[rows, 0, :].copy()
    d_s[:, 0] += saturation_term(ms, s[:, 0])[1][rows]
    return -td0 * d_s, -td0 * ms.N[rows, 0, :]


def initialise(ms: MachineSet, voltage, current):
    """Rest state of every machine from its terminal voltage and output current (complex,
    network frame, current on the machine base), as PST's ``mac_*`` initialisation:
    rotor angle of ``V + (ra + j xq) I`` (``x'd`` for mac_em), Park's frame, fluxes from the
    stator, field voltage from ``E'q' = 0``.

    Returns ``(delta, id, iq, s (n, 4), e0, efd, te)``.
    """
    e_behind = voltage + (ms.ra + 1j * ms.xq_angle) * current
    delta = np.angle(e_behind)
    rotation = 1j * np.exp(-1j * delta)        # network frame -> Park's (d + jq)
    i_dq = current * rotation
    v_dq = voltage * rotation
    i_d, i_q = i_dq.real, i_dq.imag
    v_d, v_q = v_dq.real, v_dq.imag
    sub, tra, em = (ms.models == m for m in (SUB, TRA, EM))
    s = np.zeros((len(delta), 4))
    eqra = v_q + ms.ra * i_q
    edra = -v_d - ms.ra * i_d
    s[sub, 0] = (eqra + ms.x_dt * i_d)[sub]
    s[sub, 1] = (eqra + ms.x_l * i_d)[sub]
    s[sub, 2] = (edra + ms.x_qt * i_q)[sub]
    s[sub, 3] = (edra + ms.x_l * i_q)[sub]
    s[tra, 0] = (eqra + ms.x_dt * i_d)[tra]
    s[tra, 2] = (v_d + ms.ra * i_d - ms.x_dt * i_q)[tra]
    e0 = np.where(em, np.abs(e_behind), 0.0)
    sat, _ = saturation_term(ms, s[:, 0])
    # Efd from E'q' = 0: F Efd = -(M s + N i + sat)
    rate = np.einsum("kij,kj->ki", ms.M, s) + np.einsum("kij,kj->ki", ms.N,
                                                         np.column_stack([i_d, i_q]))
    rate[:, 0] += sat
    with np.errstate(divide="ignore", invalid="ignore"):
        efd = np.where(ms.F[:, 0] > 0, -rate[:, 0] / np.where(ms.F[:, 0] > 0, ms.F[:, 0], 1), 0)
    psi_d = np.sum(ms.cd * s, axis=1) + e0
    psi_q = np.sum(ms.cq * s, axis=1)
    te = psi_d * i_q - psi_q * i_d
    return delta, i_d, i_q, s, e0, efd, te
