"""Synchronous machines as :class:`~tcscframe.grid.components.base.Block` s.

Every model here is one *flux-linear* machine (:class:`FluxMachine`): rotor angle ``delta``,
speed ``omega`` and flux states ``s`` whose rates are linear in ``s``, the stator currents
and the field voltage, plus a saturation term,

    s' = M s + N (i_d, i_q) + F E_fd + sat(s),
    E''_d = a_d . s,    E''_q = a_q . s + k_f E_fd,
    v_d = E''_d + X''_q i_q - R_a i_d,    v_q = E''_q - X''_d i_d - R_a i_q,
    T_e = E''_d i_d + E''_q i_q + (X''_q - X''_d) i_d i_q,
    delta' = omega_b (omega - 1),
    2H omega' = (P_m - D (omega - 1)) / omega - T_e   (swing "power": PSS/E GENROU, GENSAL,
                                                       as OpenIPSL codes them; the Kundur
                                                       plugin's P_m / omega - T_e - D (omega
                                                       - 1) has the same linearisation),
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
  equations, with PST's swing (constant mechanical torque ``P_m``), in PST's states
  ``(E'_q, psi_kd, E'_d, psi_kq)`` (PST's ``E'_d`` is minus Sauer & Pai's) with PST's
  saturation ``E_Isat(E'_q) = a E'_q^2 + b E'_q + c`` through
  ``(0.8, 0.8), (1, 1 + S(1.0)), (1.2, 1.2 (1 + S(1.2)))`` above ``E'_q = 0.8``.
- ``mac_tra`` (PST's transient machine, ``mac_tra.m``): ``two_axis`` with ``X'_q = X'_d``,
  PST's ``E_Isat`` and swing; ``mac_em`` (``mac_em.m``): ``GENCLS`` with PST's swing.

PSS/E quadratic saturation: ``S_e(x) = B (x - A)^2 / x`` above ``A``, with ``A, B`` through
``S_e(1.0) = S(1.0)`` and ``S_e(1.2) = S(1.2)``.

References
----------
P. W. Sauer, M. A. Pai, *Power System Dynamics and Stability*, Prentice Hall 1998, ch. 6-7.
P. Kundur, *Power System Stability and Control*, McGraw-Hill 1994.
Siemens PTI, *PSS/E Model Library* (GENCLS, GENROU, GENSAL; parameter order of the DYR
records). J. H. Chow, K. W. Cheung, *A toolbox for power system dynamics and control
engineering education and research*, IEEE Trans. Power Syst. 7(4), 1992 (PST).
L. Vanfretti et al., *iTesla Power Systems Library (iPSL): a Modelica library for phasor
time-domain simulations*, SoftwareX 5, 2016 (OpenIPSL's PSS/E machines: the GENROU saturation
terms and the swing equation read there).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from tcscframe.errors import ModelError

from .flux_machine import NO_SATURATION, FluxMachine, Saturation, quadratic_saturation

__all__ = ["FluxMachine", "DYR_MODELS", "DYR_PARAMETERS", "classical", "two_axis", "sauer_pai",
           "genrou", "gensal", "mac_sub", "mac_tra", "mac_em", "pst_saturation",
           "quadratic_saturation"]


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
    sat = NO_SATURATION
    if saturation[1] != 0:
        sat = Saturation("flux", tuple(saturation), rows=(0, 2),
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
    sat = Saturation("eq", (a, b), rows=(0,), gains=(1.0 / td0_t,)) if b else NO_SATURATION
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
    sat = (Saturation("pst", coefficients, rows=(0,), gains=(1.0 / td0_t,))
           if any(coefficients) else NO_SATURATION)
    return FluxMachine(flux_states=("Eq_t", "psi_kd", "Ed_t", "psi_kq"),
                       M=flip @ machine.M @ flip, N=flip @ machine.N, F=machine.F,
                       ad=machine.ad @ flip, aq=machine.aq @ flip, xd2=xd_s, xq2=xd_s,
                       ra=machine.ra, inertia=machine.inertia, damping=machine.damping,
                       scale=machine.scale, omega_b=machine.omega_b, name=name, field_row=0,
                       field_time=td0_t, saturation=sat, xq_angle=xq, swing="torque")


def mac_tra(name, h, d, xd, xq, xd_t, td0_t, tq0_t, s10=0.0, s12=0.0, ra=0.0,
            **bases) -> FluxMachine:
    """PST's ``mac_tra`` (``mac_tra.m``): the ``two_axis`` machine with PST's ``X'_q = X'_d``,
    zero ``T'_q0`` as 999 s, PST's ``E_Isat`` saturation and constant-torque swing."""
    tq0_t = tq0_t or 999.0
    machine = two_axis(name, h, d, xd, xq, xd_t, xd_t, td0_t, tq0_t, ra, **bases)
    coefficients = pst_saturation(s10, s12)
    sat = (Saturation("pst", coefficients, rows=(0,), gains=(1.0 / td0_t,))
           if any(coefficients) else NO_SATURATION)
    return replace(machine, saturation=sat, swing="torque")


def mac_em(name, h, d, xd_t, ra=0.0, **bases) -> FluxMachine:
    """PST's ``mac_em`` (``mac_em.m``): the classical machine, constant ``|E'| = E_fd`` behind
    ``R_a + j X'_d``, with PST's constant-torque swing."""
    return replace(classical(name, h, d, xd_t, ra, **bases), swing="torque")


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
