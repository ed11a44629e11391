"""A SISO controller as the blocks a stabiliser is built from: gain, washout, lead-lag stages.

Utilities and simulators describe a power system stabiliser (or a TCSC's damping controller)
as a chain ``K * [s T_w / (1 + s T_w)] * prod (1 + s T_lead) / (1 + s T_lag)`` (IEEE Std
421.5-2016, PSS1A; Kundur 1994, section 12.5), not as state-space matrices. This module

- factors a state-space controller exactly into such a chain when its poles and zeros allow it
  (:func:`leadlag_chain`): a zero at the origin with a real pole is a washout, a real zero with a
  real pole a lead-lag stage, and what remains (complex pairs, surplus real roots) second-order
  sections ``(1 + b1 s + b2 s^2) / (1 + a1 s + a2 s^2)``;
- writes the chain as a PST ``pss_con`` row (Chow & Rogers, Power System Toolbox, ``pss.m``:
  ``col3 * s T_w/(1 + s T_w) * (1 + s T1)/(1 + s T2) * (1 + s T3)/(1 + s T4)``) and as a PSS/E
  IEEEST parameter set (IEEE Std 421.5 PSS1A with its second-order filter ``A1..A6``) when it
  fits those structures (:func:`pst_parameters`, :func:`ieeest_parameters`);
- fits the PST structure to the controller's frequency response over the electromechanical band
  when it does not (:func:`fit_pst_structure`), reporting the fit error.

The zeros come from :func:`tcscframe.lti.transfer.siso_zpk` (the Rosenbrock pencil).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..types import LinearModel
from .norms import frequency_response
from .transfer import siso_zpk

#: The band (Hz) over which a chain is compared with (or fitted to) its controller: the
#: electromechanical modes, local and inter-area (Kundur 1994, section 12.1).
BAND_HZ = (0.1, 3.0)

#: Frequencies of the comparison, log-spaced over :data:`BAND_HZ`.
N_FREQUENCIES = 200

#: A root is at the origin (a washout's zero) when its magnitude is below this fraction of the
#: largest pole or zero; real when its imaginary part is below this fraction of its magnitude.
ROOT_TOLERANCE = 1e-7

#: Function evaluations of one start of :func:`fit_pst_structure`: the short budget every
#: start gets, and the full one of the starts that are still promising after it (cost within
#: ``PROMISING_FACTOR`` of the best).
SHORT_EVALUATIONS = 100
MAX_EVALUATIONS = 400
PROMISING_FACTOR = 2.0

#: Default washout time constant (s) of a fitted chain when the controller has none: 10 s, the
#: usual PSS washout (Kundur 1994, example 12.4; PST's data16m.m).
DEFAULT_WASHOUT_S = 10.0


@dataclass(frozen=True)
class LeadLagChain:
    """``gain * prod_w [s T_w/(1 + s T_w)] * prod (1 + s T_lead)/(1 + s T_lag) * prod sections``.

    Parameters
    ----------
    gain : float
        K, controller output units per input unit (the high-frequency gain of the washouts
        times the gain of the stages at low frequency).
    washouts : tuple of float
        Washout time constants T_w, s.
    stages : tuple of (float, float)
        Lead-lag stages ``(T_lead, T_lag)``, s (``T_lead = 0``: a pure lag).
    sections : tuple of ((float, float), (float, float))
        Second-order sections ``((b1, b2), (a1, a2))`` of ``(1 + b1 s + b2 s^2) /
        (1 + a1 s + a2 s^2)``, in s and s^2 (complex pairs, or two real roots left over).
    exact : bool
        True when the chain is the controller's transfer function factored exactly; False when
        it is a frequency-response fit.
    max_relative_error : float
        ``max |chain(j w) - F(j w)| / max |F(j w)|`` over :attr:`band_hz` (measured, for an exact
        chain as well: its rounding error).
    band_hz : (float, float)
        Band of the comparison, Hz.
    """

    gain: float
    washouts: tuple = ()
    stages: tuple = ()
    sections: tuple = ()
    exact: bool = True
    max_relative_error: float = 0.0
    band_hz: tuple = BAND_HZ
    notes: tuple = field(default=())

    @property
    def order(self) -> int:
        return len(self.washouts) + len(self.stages) + sum(
            2 if den[1] != 0 else (1 if den[0] != 0 else 0) for _, den in self.sections)

    def response(self, frequencies_hz) -> np.ndarray:
        """The chain's complex frequency response at ``frequencies_hz`` (Hz)."""
        s = 2j * np.pi * np.asarray(frequencies_hz, float)
        return self.gain * _chain_shape(self, s)

    def as_dict(self) -> dict:
        return {"gain": self.gain, "washouts_s": list(self.washouts),
                "stages_s": [{"T_lead": a, "T_lag": b} for a, b in self.stages],
                "sections": [{"numerator_b1_b2": list(n), "denominator_a1_a2": list(d)}
                             for n, d in self.sections],
                "exact": self.exact, "max_relative_error": self.max_relative_error,
                "band_hz": list(self.band_hz), "order": self.order, "notes": list(self.notes),
                "form": "gain * prod s T_w/(1 + s T_w) * prod (1 + s T_lead)/(1 + s T_lag) * "
                        "prod (1 + b1 s + b2 s^2)/(1 + a1 s + a2 s^2)"}


class NotLeadLag(ValueError):
    """The controller has no lead-lag form (not SISO, or not stable); the message says why."""


def _chain_shape(chain: LeadLagChain, s) -> np.ndarray:
    value = np.ones_like(s, dtype=complex)
    for tw in chain.washouts:
        value *= s * tw / (1 + s * tw)
    for lead, lag in chain.stages:
        value *= (1 + s * lead) / (1 + s * lag)
    for (b1, b2), (a1, a2) in chain.sections:
        value *= (1 + b1 * s + b2 * s * s) / (1 + a1 * s + a2 * s * s)
    return value


def band_frequencies(band_hz=BAND_HZ) -> np.ndarray:
    return np.logspace(np.log10(band_hz[0]), np.log10(band_hz[1]), N_FREQUENCIES)


def siso_response(model: LinearModel, frequencies_hz) -> np.ndarray:
    return frequency_response(model, frequencies_hz)[:, 0, 0]


def relative_error(chain: LeadLagChain, model: LinearModel, band_hz=BAND_HZ) -> float:
    """``max |chain - F| / max |F|`` over ``band_hz`` (the error measure of every chain)."""
    f = band_frequencies(band_hz)
    reference = siso_response(model, f)
    scale = max(float(np.max(np.abs(reference))), np.finfo(float).tiny)
    return float(np.max(np.abs(chain.response(f) - reference)) / scale)


def _check_deployable_form(model: LinearModel):
    if model.n_inputs != 1 or model.n_outputs != 1:
        raise NotLeadLag(f"not SISO ({model.n_outputs} outputs x {model.n_inputs} inputs): "
                         "lead-lag blocks are single-input single-output; use the state-space "
                         "file")
    zeros, poles, _ = siso_zpk(model)
    zeros = _refined_zeros(model, zeros) if model.n_states else zeros
    unstable = poles[poles.real >= 0]
    if unstable.size:
        raise NotLeadLag("the controller itself is not stable (poles "
                         + ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in unstable)
                         + " 1/s): a lead-lag chain of stable blocks would be another "
                           "controller; use the state-space file")
    return zeros, poles


def _refined_zeros(model: LinearModel, zeros) -> np.ndarray:
    """The zeros polished by Newton's method on ``F(s) = 0`` (``F' = -C (sI - A)^-2 B``): the
    Rosenbrock pencil's zeros of a controller in poorly scaled coordinates are good to ~1e-7
    only, and every factored time constant inherits their error. A step is kept only when it
    lowers ``|F|``; a multiple zero converges slowly and keeps its pencil value."""
    A, B, C, D = model.A, model.B[:, 0], model.C[0], model.D[0, 0]
    eye = np.eye(model.n_states)

    def value_and_slope(z):
        x = np.linalg.solve(z * eye - A, B)
        return C @ x + D, -C @ np.linalg.solve(z * eye - A, x)

    out = []
    for z in np.asarray(zeros, complex):
        for _ in range(8):
            try:
                f, slope = value_and_slope(z)
                if f == 0 or slope == 0:
                    break
                candidate = z - f / slope
                if not np.isfinite(candidate) or abs(value_and_slope(candidate)[0]) >= abs(f):
                    break
            except np.linalg.LinAlgError:  # a zero on a pole (a cancelled pair): keep it
                break
            z = candidate
        out.append(z)
    zeros = np.array(out, complex)
    # keep conjugate pairs exact conjugates (Newton moves each member on its own)
    return np.where(np.abs(zeros.imag) <= ROOT_TOLERANCE * np.abs(zeros), zeros.real + 0j,
                    zeros)


def _split(roots, scale):
    """Roots at the origin (count), real roots, and complex roots with positive imaginary
    part (one per conjugate pair)."""
    roots = np.asarray(roots, complex)
    origin = np.abs(roots) < ROOT_TOLERANCE * scale
    rest = roots[~origin]
    real = np.abs(rest.imag) <= ROOT_TOLERANCE * np.abs(rest)
    return int(origin.sum()), np.sort(rest[real].real), rest[~real & (rest.imag > 0)]


def _quadratic_from(roots) -> tuple[float, float]:
    """``(b1, b2)`` of ``prod (1 - s/r)`` over one or two roots (a conjugate pair or reals)."""
    roots = list(roots)
    if len(roots) == 1:
        return (float(np.real(-1 / roots[0])), 0.0)
    r1, r2 = roots
    return (float(np.real(-(1 / r1 + 1 / r2))), float(np.real(1 / (r1 * r2))))


def leadlag_chain(model: LinearModel) -> LeadLagChain:
    """The controller's transfer function factored exactly into washouts, lead-lag stages and
    second-order sections (see the module docstring).

    A zero at the origin takes the slowest real pole as its washout; real zeros and real poles
    pair into stages slowest with slowest (any pairing gives the same product; this one keeps
    each stage's lead and lag time constants of the same size); complex pairs and surplus real
    roots form second-order sections. The gain is matched at 1 Hz.

    Raises
    ------
    NotLeadLag
        Not SISO, the controller unstable, or a zero at the origin without a real pole to make
        its washout.
    """
    zeros, poles = _check_deployable_form(model)
    scale = max(1.0, float(np.max(np.abs(np.concatenate([zeros, poles, [1.0]])))))
    n_origin, real_zeros, complex_zeros = _split(zeros, scale)
    _, real_poles, complex_poles = _split(poles, scale)
    real_poles = list(real_poles[np.argsort(np.abs(real_poles))])  # slowest first
    if n_origin > len(real_poles):
        raise NotLeadLag(f"{n_origin} zeros at the origin but {len(real_poles)} real poles: no "
                         "washout form")
    washouts = tuple(float(-1 / real_poles.pop(0)) for _ in range(n_origin))
    real_zeros = list(real_zeros[np.argsort(np.abs(real_zeros))])
    stages = []
    while real_zeros and real_poles:
        stages.append((float(-1 / real_zeros.pop(0)), float(-1 / real_poles.pop(0))))
    numerators = [[z, np.conj(z)] for z in complex_zeros] + \
        [real_zeros[k:k + 2] for k in range(0, len(real_zeros), 2)]
    denominators = [[p, np.conj(p)] for p in complex_poles] + \
        [real_poles[k:k + 2] for k in range(0, len(real_poles), 2)]
    sections = []
    for k, den in enumerate(denominators):
        num = _quadratic_from(numerators[k]) if k < len(numerators) else (0.0, 0.0)
        sections.append((num, _quadratic_from(den)))
    if len(numerators) > len(denominators):  # only for an improper model, which siso_zpk rejects
        raise NotLeadLag("more zeros than poles: not a proper controller")
    chain = LeadLagChain(1.0, washouts, tuple(stages), tuple(sections))
    s0 = np.array([2j * np.pi * 1.0])
    gain = complex(siso_response(model, [1.0])[0] / _chain_shape(chain, s0)[0]).real
    chain = LeadLagChain(gain, washouts, tuple(stages), tuple(sections))
    return LeadLagChain(gain, washouts, tuple(stages), tuple(sections), exact=True,
                        max_relative_error=relative_error(chain, model))


def fit_pst_structure(model: LinearModel, washout_s: float | None = None,
                      band_hz=BAND_HZ) -> LeadLagChain:
    """The chain of PST's ``pss`` structure (one washout, two lead-lag stages) whose frequency
    response is closest to the controller's over ``band_hz``.

    The washout time constant is the controller's own (its slowest real pole, when it has a
    zero at the origin), else ``washout_s`` (default :data:`DEFAULT_WASHOUT_S`); the four
    stage time constants are fitted with the gain (the lags in logarithmic coordinates,
    positive: stable stages; the leads free in sign, as a designed controller may have a zero
    in the right half-plane) by :func:`scipy.optimize.least_squares` with the analytic
    Jacobian, from a grid of starts whose gain is the least-squares one (each start
    :data:`SHORT_EVALUATIONS` evaluations first, the full :data:`MAX_EVALUATIONS` only while it
    is within :data:`PROMISING_FACTOR` of the best). The result's ``max_relative_error`` is
    the measure of :func:`relative_error`.

    Raises
    ------
    NotLeadLag
        Not SISO or not stable.
    """
    from scipy.optimize import least_squares

    zeros, poles = _check_deployable_form(model)
    if washout_s is None:
        try:
            exact = leadlag_chain(model)
            washout_s = exact.washouts[0] if exact.washouts else DEFAULT_WASHOUT_S
        except NotLeadLag:
            washout_s = DEFAULT_WASHOUT_S
    # a coarser grid for the fit than for its error (smooth responses; 4x faster)
    f = np.logspace(np.log10(band_hz[0]), np.log10(band_hz[1]), N_FREQUENCIES // 4)
    s = 2j * np.pi * f
    target = siso_response(model, f)
    scale = max(float(np.max(np.abs(target))), np.finfo(float).tiny)
    washout = s * washout_s / (1 + s * washout_s)

    def shape(t1, t2, t3, t4):
        return washout * (1 + s * t1) / (1 + s * t2) * (1 + s * t3) / (1 + s * t4)

    def best_gain(g):
        return float(np.real(np.vdot(g, target)) / max(np.vdot(g, g).real, 1e-300))

    # x = [K, T1, log T2, T3, log T4]: the lags positive (stable stages), the leads free in
    # sign (a designed controller may have a zero in the right half-plane)
    def times(x):
        return x[1], np.exp(x[2]), x[3], np.exp(x[4])

    last = {}  # the solver asks for the Jacobian at the point of the last residual

    def shape_at(x):
        if last.get("x") is None or not np.array_equal(last["x"], x):
            last["x"], last["shape"] = np.array(x, float), shape(*times(x))
        return last["shape"]

    def residual(x):
        e = (x[0] * shape_at(x) - target) / scale
        return np.concatenate([e.real, e.imag])

    def jacobian(x):
        t1, t2, t3, t4 = times(x)
        g = shape_at(x)
        columns = [g, x[0] * g * s / (1 + s * t1), -x[0] * g * s * t2 / (1 + s * t2),
                   x[0] * g * s / (1 + s * t3), -x[0] * g * s * t4 / (1 + s * t4)]
        J = np.stack(columns, axis=1) / scale
        return np.concatenate([J.real, J.imag])

    bounds = ([-np.inf, -100.0, np.log(1e-4), -100.0, np.log(1e-4)],
              [np.inf, 100.0, np.log(100.0), 100.0, np.log(100.0)])
    # starts from lag to strong lead and a right-half-plane zero, the two stages unequal
    # (equal starts stay equal)
    starts = []
    for lag in (0.02, 0.1, 0.5):
        for ratio in (-1.0, 0.3, 3.0, 10.0):
            t = (lag * ratio, lag, 2 * lag * abs(ratio), 0.5 * lag)
            starts.append([best_gain(shape(*t)), t[0], np.log(t[1]), t[2], np.log(t[3])])

    def fit(x0, budget):
        return least_squares(residual, x0, jac=jacobian, bounds=bounds, max_nfev=budget)

    # Most of the time went into starts that crawl along a valley for the whole budget, far
    # from the best fit (their cost moves < 1 % between 100 and 400 evaluations). So every
    # start gets a short budget first; one that has not converged is run again from its
    # start with the full budget (the same run as with the full budget at once) only when
    # its cost is within PROMISING_FACTOR of the best after the short budget.
    first = [fit(x0, SHORT_EVALUATIONS) for x0 in starts]
    threshold = PROMISING_FACTOR * min(r.cost for r in first)
    best = None
    for x0, result in zip(starts, first):
        if result.status == 0 and result.cost <= threshold:
            result = fit(x0, MAX_EVALUATIONS)
        if best is None or result.cost < best.cost:
            best = result
    t1, t2, t3, t4 = (float(v) for v in times(best.x))
    chain = LeadLagChain(float(best.x[0]), (float(washout_s),), ((t1, t2), (t3, t4)),
                         exact=False, band_hz=tuple(band_hz))
    return LeadLagChain(chain.gain, chain.washouts, chain.stages, exact=False,
                        max_relative_error=relative_error(chain, model, band_hz),
                        band_hz=tuple(band_hz),
                        notes=(f"fitted to the frequency response over {band_hz[0]:g}-"
                               f"{band_hz[1]:g} Hz (order {model.order} controller)",))


__all__ = ["BAND_HZ", "DEFAULT_WASHOUT_S", "LeadLagChain", "NotLeadLag", "band_frequencies",
           "fit_pst_structure", "leadlag_chain", "relative_error", "siso_response"]
