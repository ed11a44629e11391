"""A lead-lag chain (:mod:`tcscframe.lti.leadlag`) as the parameter sets of two standard
stabiliser models.

- PST ``pss_con`` (Chow & Rogers, Power System Toolbox 3, ``pss.m``): columns type, machine,
  gain, T_w, T1, T2, T3, T4, max, min; the block is ``col3 * s T_w/(1 + s T_w) * (1 + s T1)/
  (1 + s T2) * (1 + s T3)/(1 + s T4)`` (``T4 = 0``: no second stage). Column 3 is called "gain
  times washout time constant" in PST's data files because of the form ``K T_w s/(1 + s T_w)``;
  numerically it is the washout's high-frequency gain, the chain's ``gain``.
- PSS/E IEEEST (IEEE Std 421.5 PSS1A): ``KS * (1 + A5 s + A6 s^2) / ((1 + A1 s + A2 s^2)
  (1 + A3 s + A4 s^2)) * (1 + s T1)/(1 + s T2) * (1 + s T3)/(1 + s T4) * s T5/(1 + s T6)``.
- IEEE Std 421.5 PSS2A / PSS2B (the dual-input stabiliser; PSS/E ``PSS2A``, ``PSS2B``): input 1
  through washouts ``s T_W1/(1 + s T_W1) * s T_W2/(1 + s T_W2)`` and the transducer
  ``1/(1 + s T6)``; input 2 through ``s T_W3/(1 + s T_W3) * s T_W4/(1 + s T_W4) * K_S2/(1 + s T7)``;
  their sum ``path1 + K_S3 path2`` through the ramp-tracking filter
  ``[(1 + s T8)/(1 + s T9)^M]^N``, less ``path2``, times ``K_S1`` and the lead-lags
  ``(1 + s T1)/(1 + s T2) (1 + s T3)/(1 + s T4)`` (PSS2B: and ``(1 + s T10)/(1 + s T11)``).
  A zero ``T_W2``, ``T_W4``, ``T6`` or ``T7`` bypasses its block, ``N = 0`` (or ``M = 0`` with
  ``T8 = 0``) the filter. From one speed-like input the export sets ``K_S2 = K_S3 = 0``
  (input 2 unused), the ramp-tracking filter off (``T8 = T9 = 0``, ``M = N = 0``).

Each function returns the parameters, or raises :class:`~tcscframe.lti.leadlag.NotLeadLag`
saying why the chain does not fit the model.
"""

from __future__ import annotations

import numpy as np

from .leadlag import LeadLagChain, NotLeadLag


def _one_washout(chain: LeadLagChain, model: str) -> float:
    if len(chain.washouts) != 1:
        raise NotLeadLag(f"{model} has one washout; the controller has {len(chain.washouts)} "
                         "zeros at the origin")
    return chain.washouts[0]


def pst_parameters(chain: LeadLagChain) -> dict:
    """``{"K", "T_w", "T1", "T2", "T3", "T4"}`` of PST's ``pss`` (s; K in controller units)."""
    washout = _one_washout(chain, "PST's pss")
    if chain.sections or len(chain.stages) > 2:
        raise NotLeadLag(f"PST's pss has two real lead-lag stages; the controller has "
                         f"{len(chain.stages)} real stages and {len(chain.sections)} "
                         "second-order sections (complex poles or zeros)")
    stages = list(chain.stages) or [(1.0, 1.0)]  # T2 must be > 0: a unit stage
    t1, t2 = stages[0]
    t3, t4 = stages[1] if len(stages) > 1 else (0.0, 0.0)
    return {"K": chain.gain, "T_w": washout, "T1": t1, "T2": t2, "T3": t3, "T4": t4}


def pss_con_row(parameters: dict, signal_type: int = 1, machine: int = 0,
                limits: tuple[float, float] = (np.inf, -np.inf)) -> str:
    """One ``pss_con`` row: type (1 speed, 2 electrical power), machine, K, T_w, T1..T4, max,
    min, 17 significant digits (so that the row reproduces the chain to rounding)."""
    values = [parameters[k] for k in ("K", "T_w", "T1", "T2", "T3", "T4")]
    upper, lower = limits
    numbers = " ".join(f"{v:.17g}" for v in (*values, upper, lower))
    return f"{signal_type:d} {machine:d} {numbers}".replace("inf", "Inf")


def _multiply(p, q):
    return np.polynomial.polynomial.polymul(p, q)


def ieeest_parameters(chain: LeadLagChain) -> dict:
    """The IEEEST constants ``A1..A6, T1..T6, KS`` (s, s^2; KS in controller units).

    The first two real stages are T1/T2 and T3/T4; the washout is ``T5 = T6 = T_w``; every
    other stage and section goes into the second-order filter, which holds at most two zeros
    and four poles (two quadratics)."""
    washout = _one_washout(chain, "IEEEST")
    stages = list(chain.stages)
    t1, t2 = stages[0] if stages else (0.0, 0.0)
    t3, t4 = stages[1] if len(stages) > 1 else (0.0, 0.0)
    numerator = np.array([1.0])
    denominators = []  # coefficient arrays [1, a1(, a2)] of each remaining pole factor
    for lead, lag in stages[2:]:
        numerator = _multiply(numerator, [1.0, lead])
        denominators.append(np.array([1.0, lag]))
    for (b1, b2), (a1, a2) in chain.sections:
        numerator = _multiply(numerator, [1.0, b1, b2])
        denominators.append(np.trim_zeros(np.array([1.0, a1, a2]), "b"))
    numerator = np.trim_zeros(numerator, "b")
    quadratics = [d for d in denominators if len(d) == 3]
    linear = [d for d in denominators if len(d) == 2]
    quadratics += [_multiply(*linear[k:k + 2]) if k + 1 < len(linear) else linear[k]
                   for k in range(0, len(linear), 2)]
    if len(numerator) > 3 or len(quadratics) > 2:
        raise NotLeadLag(f"IEEEST holds two lead-lag stages and a filter of two zeros and four "
                         f"poles; the controller needs {len(numerator) - 1} zeros and "
                         f"{sum(len(q) - 1 for q in quadratics)} poles beyond its first two "
                         "stages")
    a = np.zeros(6)
    for k, quad in enumerate(quadratics):
        a[2 * k:2 * k + len(quad) - 1] = quad[1:]
    a[4:4 + len(numerator) - 1] = numerator[1:]
    names = ("A1", "A2", "A3", "A4", "A5", "A6")
    return {**{n: float(v) for n, v in zip(names, a)}, "T1": t1, "T2": t2, "T3": t3, "T4": t4,
            "T5": washout, "T6": washout, "KS": chain.gain}


def ieeest_response(parameters: dict, frequencies_hz) -> np.ndarray:
    """The IEEEST block's frequency response (the standard's formula, evaluated directly: an
    independent check of :func:`ieeest_parameters`)."""
    p = parameters
    s = 2j * np.pi * np.asarray(frequencies_hz, float)
    filt = (1 + p["A5"] * s + p["A6"] * s ** 2) / ((1 + p["A1"] * s + p["A2"] * s ** 2)
                                                  * (1 + p["A3"] * s + p["A4"] * s ** 2))
    return (p["KS"] * filt * (1 + p["T1"] * s) / (1 + p["T2"] * s) * (1 + p["T3"] * s)
            / (1 + p["T4"] * s) * p["T5"] * s / (1 + p["T6"] * s))


#: Lead-lag stages of IEEE 421.5's dual-input stabilisers.
PSS2_STAGES = {"PSS2A": 2, "PSS2B": 3}


def pss2_parameters(chain: LeadLagChain, variant: str = "PSS2A") -> dict:
    """The IEEE 421.5 PSS2A (or PSS2B) constants of a single-input chain (module docstring).

    One or two washouts go to ``T_W1, T_W2``; the first pure lag (a stage without lead) to the
    transducer ``T6``; the other stages to ``T1/T2, T3/T4`` (PSS2B: and ``T10/T11``). Input 2
    is unused (``K_S2 = K_S3 = 0``; its washouts ``T_W3 = T_W1``, ``T_W4 = 0`` and ``T7 = T6``
    are the usual placeholders), the ramp-tracking filter off. ``K_S1`` is the chain's gain.

    Raises
    ------
    NotLeadLag
        For a chain without washout or with more than two, with complex (second-order)
        sections, or with more stages than the variant holds.
    """
    if variant not in PSS2_STAGES:
        raise ValueError(f"variant must be one of {sorted(PSS2_STAGES)}")
    if not 1 <= len(chain.washouts) <= 2:
        raise NotLeadLag(f"{variant} has one or two washouts on input 1; the controller has "
                         f"{len(chain.washouts)} zeros at the origin")
    stages = list(chain.stages)
    for numerator, denominator in chain.sections:
        leads, lags = _time_constants(numerator), _time_constants(denominator)
        if leads is None or lags is None:
            raise NotLeadLag(f"{variant} has real lead-lag stages only; the controller has "
                             "second-order sections with complex poles or zeros")
        leads += [0.0] * (len(lags) - len(leads))
        stages += list(zip(leads, lags))
    lags = [k for k, (lead, _lag) in enumerate(stages) if lead == 0.0]
    t6 = stages.pop(lags[0])[1] if lags else 0.0
    if len(stages) > PSS2_STAGES[variant]:
        raise NotLeadLag(f"{variant} holds {PSS2_STAGES[variant]} lead-lag stages and one lag; "
                         f"the controller has {len(chain.stages)} real stages")
    stages += [(0.0, 0.0)] * (3 - len(stages))
    t_w1 = chain.washouts[0]
    out = {"K_S1": chain.gain, "T_W1": t_w1,
           "T_W2": chain.washouts[1] if len(chain.washouts) > 1 else 0.0, "T6": t6,
           "T_W3": t_w1, "T_W4": 0.0, "T7": t6, "K_S2": 0.0, "K_S3": 0.0,
           "T8": 0.0, "T9": 0.0, "M": 0, "N": 0,
           "T1": stages[0][0], "T2": stages[0][1], "T3": stages[1][0], "T4": stages[1][1]}
    if variant == "PSS2B":
        out.update({"T10": stages[2][0], "T11": stages[2][1]})
    return out


def _time_constants(coefficients) -> list[float] | None:
    """The time constants ``T`` of ``prod (1 + s T)`` equal to ``1 + c1 s + c2 s^2`` (surplus
    real roots that :func:`~tcscframe.lti.leadlag.leadlag_chain` left in a second-order
    section), or ``None`` for a complex pair."""
    c1, c2 = coefficients
    if c2 == 0.0:
        return [float(c1)] if c1 != 0.0 else []
    discriminant = c1 * c1 - 4.0 * c2
    if discriminant < 0.0:
        return None
    root = np.sqrt(discriminant)
    return sorted([float(0.5 * (c1 + root)), float(0.5 * (c1 - root))], reverse=True)


def _bypassed(value, block):
    """A block whose time constant is zero is bypassed (``1``)."""
    return block if value != 0 else 1.0


def pss2_response(parameters: dict, frequencies_hz, input2=None) -> np.ndarray:
    """Frequency response from input 1 of the PSS2A/PSS2B block (the standard's diagram,
    evaluated directly: an independent check of :func:`pss2_parameters`). ``input2``: the
    response of input 2 to input 1 when both are driven (``None``: input 2 held at zero)."""
    p = parameters
    s = 2j * np.pi * np.asarray(frequencies_hz, float)

    def washout(t):
        return _bypassed(t, s * t / (1 + s * t))

    path1 = washout(p["T_W1"]) * washout(p["T_W2"]) * _bypassed(p["T6"], 1 / (1 + s * p["T6"]))
    path2 = 0.0
    if input2 is not None:
        path2 = (np.asarray(input2) * washout(p["T_W3"]) * washout(p["T_W4"]) * p["K_S2"]
                 * _bypassed(p["T7"], 1 / (1 + s * p["T7"])))
    ramp = 1.0
    if p["N"] and (p["M"] or p["T8"]):
        ramp = ((1 + s * p["T8"]) / (1 + s * p["T9"]) ** p["M"]) ** p["N"]
    value = p["K_S1"] * ((path1 + p["K_S3"] * path2) * ramp - path2)
    for lead, lag in (("T1", "T2"), ("T3", "T4"), ("T10", "T11")):
        if lag in p and (p[lead] or p[lag]):
            value = value * (1 + s * p[lead]) / (1 + s * p[lag])
    return value


def pst_response(parameters: dict, frequencies_hz) -> np.ndarray:
    """PST's ``pss`` block's frequency response (``pss.m``'s equations: ``T4 = 0`` drops the
    second stage)."""
    p = parameters
    s = 2j * np.pi * np.asarray(frequencies_hz, float)
    value = p["K"] * s * p["T_w"] / (1 + s * p["T_w"]) * (1 + s * p["T1"]) / (1 + s * p["T2"])
    if p["T4"] != 0:
        value = value * (1 + s * p["T3"]) / (1 + s * p["T4"])
    return value


__all__ = ["PSS2_STAGES", "ieeest_parameters", "ieeest_response", "pss2_parameters",
           "pss2_response", "pss_con_row", "pst_parameters", "pst_response"]
