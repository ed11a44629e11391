"""SISO transfer functions from state-space models: zeros, poles and gain, and the factored
form a person reads in a report.

The zeros come from the Rosenbrock pencil rather than from polynomial coefficients
(``scipy.signal.ss2zpk``): for a 23rd-order controller with poles from 0.1 to 1000 1/s the
coefficients are badly conditioned and the zeros they give are wrong.
"""

from __future__ import annotations

import numpy as np

from ..types import LinearModel

#: Significant digits of the coefficients in :func:`factored_transfer_function`.
DIGITS = 4


def siso_zpk(model: LinearModel):
    """Zeros, poles (1/s) and gain of a SISO model (``(None, None, None)`` otherwise).

    Zeros are the finite generalised eigenvalues of the Rosenbrock pencil
    ``[[A, B], [C, D]] - s [[I, 0], [0, 0]]``; the gain ``k`` of ``k prod(s - z) / prod(s - p)``
    is matched at a test point on the imaginary axis beyond every pole and zero.
    """
    import scipy.linalg

    if model.n_inputs != 1 or model.n_outputs != 1:
        return None, None, None
    n = model.n_states
    poles = np.linalg.eigvals(model.A) if n else np.zeros(0, complex)
    pencil = np.block([[model.A, model.B], [model.C, model.D]])
    mass = np.zeros_like(pencil)
    mass[:n, :n] = np.eye(n)
    with np.errstate(all="ignore"):
        generalised = scipy.linalg.eigvals(pencil, mass)
    zeros = generalised[np.isfinite(generalised) & (np.abs(generalised) < 1e12)]
    s0 = 1j * (1.0 + np.max(np.abs(np.concatenate([poles, zeros, [1.0]]))))
    value = (model.C @ np.linalg.solve(s0 * np.eye(n) - model.A, model.B) + model.D)[0, 0] \
        if n else model.D[0, 0]
    # in logarithms: the products over a few hundred poles overflow a double
    with np.errstate(all="ignore"):
        gain = np.exp(np.log(complex(value)) + np.sum(np.log(s0 - poles))
                      - np.sum(np.log(s0 - zeros)))
    return zeros, poles, complex(gain).real


def _number(value: float) -> str:
    text = f"{value:.{DIGITS}g}"
    return "0" if text in ("-0", "0") else text


def _polynomial(coefficients: list[tuple[float, str]]) -> str:
    """``a s^2 + b s + 1`` from ``[(a, "s^2"), (b, "s"), (1, "")]``, signs written once."""
    parts = []
    for value, power in coefficients:
        if _number(value) == "0":
            continue
        magnitude = _number(abs(value))
        term = power if magnitude == "1" and power else f"{magnitude} {power}".strip()
        sign = "-" if value < 0 else "+"
        parts.append(term if not parts and sign == "+" else
                     f"-{term}" if not parts else f"{sign} {term}")
    return " ".join(parts)


def time_constant_factors(roots) -> tuple[list[str], float]:
    """The factors of ``prod(s - r)`` in time-constant form, each with unit constant term —
    ``(tau s + 1)`` for a real root, ``(s^2/wn^2 + 2 zeta s/wn + 1)`` written as
    ``(a s^2 + b s + 1)`` for a complex pair, ``s`` for a root at the origin — and the
    constant ``c`` with ``prod(s - r) = c * prod(factors)``. Slow factors first."""
    parts, log_constant, sign = _factors_and_log_constant(roots)
    with np.errstate(over="ignore"):
        return parts, sign * float(np.exp(log_constant))


def _factors_and_log_constant(roots) -> tuple[list[str], float, float]:
    """:func:`time_constant_factors` with the constant as ``sign * exp(log_constant)``: the
    constant of a controller of a few hundred states overflows a double."""
    roots = np.asarray(roots, complex)
    roots = roots[np.lexsort((roots.imag, np.abs(roots)))]
    parts, log_constant, sign = [], 0.0, 1.0
    used = np.zeros(len(roots), bool)
    for k, r in enumerate(roots):
        if used[k]:
            continue
        used[k] = True
        if abs(r) < 1e-12:
            parts.append("s")
        elif abs(r.imag) > 1e-9 * max(1.0, abs(r)):
            partner = np.argmin(np.where(used, np.inf, np.abs(roots - np.conj(r))))
            used[partner] = True
            w2 = abs(r) ** 2  # s^2 - 2 Re(r) s + |r|^2 = |r|^2 (s^2/|r|^2 - 2 Re(r)/|r|^2 s + 1)
            log_constant += np.log(w2)
            parts.append(f"({_polynomial([(1 / w2, 's^2'), (-2 * r.real / w2, 's'), (1, '')])})")
        else:
            log_constant += np.log(abs(r.real))
            sign *= -np.sign(r.real)
            parts.append(f"({_polynomial([(-1 / r.real, 's'), (1, '')])})")
    return parts, log_constant, sign


def factored_transfer_function(model: LinearModel) -> str:
    """A SISO model as ``K * N(s) / D(s)`` with every factor in time-constant form (unit
    constant term: ``(tau s + 1)``, ``(a s^2 + b s + 1)``, or ``s``), so that ``K`` is the
    gain at low frequency (the DC gain when there is no root at the origin); every number to
    :data:`DIGITS` significant digits. ``"(not SISO)"`` for another model."""
    zeros, poles, gain = siso_zpk(model)
    if zeros is None:
        return "(not SISO)"
    numerator, log_cz, sign_z = _factors_and_log_constant(zeros)
    denominator, log_cp, sign_p = _factors_and_log_constant(poles)
    # prod(s - z) = cz * N(s) and likewise for the poles; the sign of (-r) per root is in c
    with np.errstate(all="ignore"):
        k = float(gain) * sign_z * sign_p * float(np.exp(log_cz - log_cp))
    if not np.isfinite(k):  # beyond a double even in this form: say so, never "nan *"
        return (f"(order {len(poles)}: its factored gain is beyond a double; the controller "
                "file holds its state-space matrices)")
    return (f"{_number(k)} * " + (" ".join(numerator) or "1") + " / "
            + (" ".join(denominator) or "1"))


__all__ = ["DIGITS", "factored_transfer_function", "siso_zpk", "time_constant_factors"]
