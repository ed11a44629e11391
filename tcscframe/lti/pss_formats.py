"""A lead-lag chain (:mod:`tcscframe.lti.leadlag`) as the parameter sets of two standard
stabiliser models.

- PST ``pss_con`` (Chow & Rogers, Power System Toolbox 3, ``pss.m``): columns type, machine,
  gain, T_w, T1, T2, T3, T4, max, min; the block is ``col3 * s T_w/(1 + s T_w) * (1 + s T1)/
  (1 + s T2) * (1 + s T3)/(1 + s T4)`` (``T4 = 0``: no second stage). Column 3 is called "gain
  times washout time constant" in PST's data files because of the form ``K T_w s/(1 + s T_w)``;
  numerically it is the washout's high-frequency gain, the chain's ``gain``.
- PSS/E IEEEST (IEEE Std 421.5 PSS1A): ``KS * (1 + A5 s + A6 s^2) / ((1 + A1 s + A2 s^2)
  (1 + A3 s + A4 s^2)) * (1 + s T1)/(1 + s T2) * (1 + s T3)/(1 + s T4) * s T5/(1 + s T6)``.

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


def pst_response(parameters: dict, frequencies_hz) -> np.ndarray:
    """PST's ``pss`` block's frequency response (``pss.m``'s equations: ``T4 = 0`` drops the
    second stage)."""
    p = parameters
    s = 2j * np.pi * np.asarray(frequencies_hz, float)
    value = p["K"] * s * p["T_w"] / (1 + s * p["T_w"]) * (1 + s * p["T1"]) / (1 + s * p["T2"])
    if p["T4"] != 0:
        value = value * (1 + s * p["T3"]) / (1 + s * p["T4"])
    return value


__all__ = ["ieeest_parameters", "ieeest_response", "pss_con_row", "pst_parameters",
           "pst_response"]
