"""Generic helpers for controller order reduction and its a posteriori checks.

Reducer-specific mathematics (Gramians, balancing, residualisation) lives in the reducer plugins
(``tcscframe_reduction``); this module holds what every reducer and the pipeline share:

- :func:`hinf_norm` -- the H-infinity (more precisely L-infinity) norm of a linear model by the
  Hamiltonian bisection of Boyd & Balakrishnan (1990) in the form of Bruinsma & Steinbuch (1990);
- :func:`stable_unstable_split` -- additive decomposition ``G = G_stable + G_kept`` by an ordered
  real Schur form and a Sylvester equation (Safonov, Jonckheere, Verma & Limebeer 1987);
- :func:`frequency_response`, :func:`frequency_response_comparison` and
  :func:`bode_comparison_figure` -- the full and reduced controllers side by side (the paper's
  Fig. 6);
- :func:`select_order` -- the smallest order whose error bound, or whose closed-loop
  verification, meets a criterion; :func:`reduce_controller` dispatches to a loop-aware reducer
  when plant models are given;
- :func:`closed_loop_min_damping` and :func:`compare_reducers` -- the reduction judged by the
  damping it keeps in the loop, not only by its open-loop error.

- :func:`verify_reduction` and :func:`verification_criterion` -- the a posteriori check of a
  reduced controller with the core verification (:func:`tcscframe.verification.verify`), loud
  when the specification is lost.

References
----------
Boyd, S., Balakrishnan, V. (1990). A regularity result for the singular values of a transfer
matrix and a quadratically convergent algorithm for computing its L-infinity norm. Systems &
Control Letters 15, 1-7.
Bruinsma, N. A., Steinbuch, M. (1990). A fast algorithm to compute the H-infinity norm of a
transfer function matrix. Systems & Control Letters 14, 287-293.
Safonov, M. G., Jonckheere, E. A., Verma, M., Limebeer, D. J. N. (1987). Synthesis of positive
real multivariable feedback systems. Int. J. Control 45, 817-842 (the stable/unstable split).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from .errors import ReductionError
from .types import LinearModel, ReductionResult, damping_ratio

#: Default frequency grid of the comparisons, Hz (covers washout, electromechanical modes and
#: the fast controller poles of an LMI design).
DEFAULT_FREQUENCIES_HZ = np.logspace(-3, 3, 600)
#: The band of electromechanical (local and inter-area) modes, Hz.
ELECTROMECHANICAL_BAND_HZ = (0.1, 2.0)


# --------------------------------------------------------------------------------------------
# Frequency responses and norms
# --------------------------------------------------------------------------------------------
def _matrices(model):
    if isinstance(model, LinearModel):
        return model.A, model.B, model.C, model.D
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in model)
    return A, B, C, D


def _evaluate(A, B, C, D, s_values) -> np.ndarray:
    """``C (sI - A)^-1 B + D`` at each complex ``s``, shape (k, p, m)."""
    s_values = np.atleast_1d(np.asarray(s_values, dtype=complex))
    n = A.shape[0]
    out = np.empty((s_values.size, C.shape[0], B.shape[1]), dtype=complex)
    if n == 0:
        out[:] = D
        return out
    # Batched dense solves: the models here have tens of states, so a Hessenberg-based
    # evaluation would save little and the batch keeps the loop in LAPACK.
    eye = np.eye(n)
    for start in range(0, s_values.size, 256):
        chunk = s_values[start:start + 256]
        systems = chunk[:, None, None] * eye - A
        solved = np.linalg.solve(systems, np.broadcast_to(B, (chunk.size,) + B.shape))
        out[start:start + chunk.size] = C @ solved + D
    return out


def frequency_response(model, frequencies_hz) -> np.ndarray:
    """Complex frequency response ``G(j 2 pi f)``.

    Parameters
    ----------
    model : LinearModel or tuple (A, B, C, D)
    frequencies_hz : array_like
        Frequencies in Hz.

    Returns
    -------
    ndarray of complex, shape (k, p, m)
    """
    A, B, C, D = _matrices(model)
    return _evaluate(A, B, C, D, 2j * np.pi * np.asarray(frequencies_hz, dtype=float))


def transfer_function_at(model, s_values) -> np.ndarray:
    """``G(s) = C (sI - A)^-1 B + D`` at complex points ``s`` (1/s), shape (k, p, m)."""
    return _evaluate(*_matrices(model), s_values)


def _sigma_max(A, B, C, D, omega) -> np.ndarray:
    response = _evaluate(A, B, C, D, 1j * np.atleast_1d(omega))
    return np.linalg.norm(response, ord=2, axis=(1, 2))


def _hamiltonian(A, B, C, D, gamma):
    """Hamiltonian whose imaginary eigenvalues j*w are the frequencies where ``gamma`` is a
    singular value of ``G(jw)`` (Bruinsma & Steinbuch 1990, eq. 5)."""
    m, p = B.shape[1], C.shape[0]
    R = D.T @ D - gamma ** 2 * np.eye(m)
    S = D @ D.T - gamma ** 2 * np.eye(p)
    R_inv = np.linalg.inv(R)
    return np.block([
        [A - B @ R_inv @ D.T @ C, -gamma * B @ R_inv @ B.T],
        [gamma * C.T @ np.linalg.solve(S, C), -A.T + C.T @ D @ R_inv @ B.T]])


def hinf_norm(model, rel_tol: float = 1e-7, return_frequency: bool = False,
              max_iterations: int = 60):
    """The L-infinity norm ``sup_w sigma_max(G(jw))`` of a continuous-time model.

    For a stable model this is the H-infinity norm. python-control's ``hinfnorm`` needs slycot
    (GPL), hence this implementation with SciPy: the two-step level-set iteration of Bruinsma &
    Steinbuch (1990): a lower bound from candidate frequencies (the poles' magnitudes and a
    coarse grid), then ``gamma = (1 + 2 rel_tol) * lower``; the imaginary eigenvalues of the
    Hamiltonian at ``gamma`` bracket the frequency intervals where ``sigma_max > gamma``, whose
    midpoints raise the lower bound. It converges quadratically; the loop ends when the
    Hamiltonian has no imaginary eigenvalue, i.e. the true norm is below ``gamma``.

    Parameters
    ----------
    model : LinearModel or tuple (A, B, C, D)
    rel_tol : float
        Relative accuracy of the result.
    return_frequency : bool
        Also return the peak frequency in rad/s.
    max_iterations : int

    Returns
    -------
    norm : float
        ``inf`` when the model has a pole on the imaginary axis.
    frequency : float
        Peak frequency (rad/s), only with ``return_frequency``.

    Examples
    --------
    >>> hinf_norm(([[-2.0]], [[1.0]], [[3.0]], [[0.0]]))   # 3/(s+2): peak 1.5 at w = 0
    1.5
    """
    A, B, C, D = _matrices(model)
    n = A.shape[0]
    if n == 0 or not (B.any() and C.any()):
        value = float(np.linalg.norm(D, 2)) if D.size else 0.0
        return (value, np.inf) if return_frequency else value
    # A diagonal similarity (LAPACK gebal) equalises stiff, badly scaled coordinates; the
    # transfer function is unchanged.
    A, (scaling, _) = sla.matrix_balance(A, permute=False, separate=True)
    B, C = B / scaling[:, None], C * scaling[None, :]
    poles = np.linalg.eigvals(A)
    if np.any(np.abs(poles.real) <= 1e-13 * np.maximum(1.0, np.abs(poles))):
        frequency = float(np.abs(poles[np.argmin(np.abs(poles.real))].imag))
        return (np.inf, frequency) if return_frequency else np.inf
    magnitudes = np.abs(poles)
    grid = np.logspace(np.log10(max(magnitudes.min(), 1e-8)) - 2,
                       np.log10(magnitudes.max()) + 2, 120)
    candidates = np.concatenate([[0.0], magnitudes, np.abs(poles.imag), grid])
    values = _sigma_max(A, B, C, D, candidates)
    best = int(np.argmax(values))
    lower, peak = float(values[best]), float(candidates[best])
    d_norm = float(np.linalg.norm(D, 2))
    if d_norm > lower:
        lower, peak = d_norm, np.inf
    if lower == 0.0:
        return (0.0, 0.0) if return_frequency else 0.0
    for _ in range(max_iterations):
        gamma = (1.0 + 2.0 * rel_tol) * lower
        eigenvalues = np.linalg.eigvals(_hamiltonian(A, B, C, D, gamma))
        scale = max(1.0, float(np.max(np.abs(eigenvalues))))
        on_axis = eigenvalues[np.abs(eigenvalues.real) <= 1e-8 * scale]
        omegas = np.unique(np.round(np.sort(np.abs(on_axis.imag)), 12))
        if omegas.size == 0:
            break
        if omegas.size == 1:  # a tangency: the peak itself
            mids = omegas
        else:
            lo, hi = omegas[:-1], omegas[1:]
            mids = np.where(lo > 0, np.sqrt(lo * np.maximum(hi, 1e-300)), 0.5 * (lo + hi))
        values = _sigma_max(A, B, C, D, mids)
        best = int(np.argmax(values))
        if values[best] <= lower * (1.0 + 1e-12):
            break  # no progress: rounding decides the last digits
        lower, peak = float(values[best]), float(mids[best])
    lower, peak = _polish_peak(A, B, C, D, lower, peak)
    return (lower, peak) if return_frequency else lower


def _polish_peak(A, B, C, D, value, peak):
    """Refine the last digits of a peak by a bounded scalar search in log frequency (the
    level-set loop stops within its tolerance, this makes the value a sharper lower bound)."""
    from scipy.optimize import minimize_scalar

    if not np.isfinite(peak) or peak <= 0:
        return value, peak
    found = minimize_scalar(lambda log_w: -_sigma_max(A, B, C, D, np.exp(log_w))[0],
                            bounds=(np.log(peak) - 0.05, np.log(peak) + 0.05),
                            method="bounded", options={"xatol": 1e-10})
    if -found.fun > value:
        return float(-found.fun), float(np.exp(found.x))
    return value, peak


# --------------------------------------------------------------------------------------------
# Additive stable / unstable decomposition
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StableUnstableSplit:
    """``G(s) = G_stable(s) + G_kept(s)``.

    Parameters
    ----------
    stable : LinearModel
        The part whose poles have damping ratio above the tolerance (carries ``D``).
    kept : LinearModel
        Unstable poles and poles within the tolerance of the imaginary axis, ``D = 0``; a
        reducer keeps it unchanged.
    axis_tolerance : float
    """

    stable: LinearModel
    kept: LinearModel
    axis_tolerance: float

    @property
    def kept_order(self) -> int:
        return self.kept.n_states


def is_kept_pole(eigenvalue: complex, axis_tolerance: float, spectral_scale: float) -> bool:
    """Whether a pole belongs to the kept (unstable or near-imaginary-axis) part:
    ``Re(s) >= -axis_tolerance * |s|`` (damping ratio below the tolerance), with a floor of
    ``1e-12 * spectral_scale`` so that a pole at the origin counts as on the axis."""
    return (eigenvalue.real >= -axis_tolerance * abs(eigenvalue)
            or abs(eigenvalue) <= 1e-12 * spectral_scale)


def stable_unstable_split(model: LinearModel, axis_tolerance: float = 1e-6
                          ) -> StableUnstableSplit:
    """Split ``model`` additively into a stable part and a kept part.

    An ordered real Schur form ``Q^T A Q = [[A11, A12], [0, A22]]`` puts the stable poles
    (damping ratio ``> axis_tolerance``) in ``A11``; ``A11 X - X A22 + A12 = 0`` (a Sylvester
    equation, solvable because the two spectra are disjoint) decouples the blocks.

    Parameters
    ----------
    model : LinearModel
    axis_tolerance : float
        Poles with ``Re(s) >= -axis_tolerance |s|`` (unstable, on or too near the imaginary
        axis) go to the kept part.

    Returns
    -------
    StableUnstableSplit

    Raises
    ------
    ReductionError
        When the two parts cannot be decoupled accurately (poles of both kinds too close).
    """
    A, B, C, D = model.A, model.B, model.C, model.D
    n = A.shape[0]
    names = dict(input_names=model.input_names, output_names=model.output_names)
    if n == 0:
        empty = LinearModel(np.zeros((0, 0)), np.zeros((0, B.shape[1])),
                            np.zeros((C.shape[0], 0)), np.zeros_like(D), **names)
        return StableUnstableSplit(model, empty, axis_tolerance)
    scale = float(np.max(np.abs(np.linalg.eigvals(A)))) or 1.0

    def stable(real, imag):
        return not is_kept_pole(complex(real, imag), axis_tolerance, scale)

    T, Q, n_stable = sla.schur(A, output="real", sort=stable)
    A11, A12, A22 = T[:n_stable, :n_stable], T[:n_stable, n_stable:], T[n_stable:, n_stable:]
    X = sla.solve_sylvester(A11, -A22, -A12) if 0 < n_stable < n else \
        np.zeros((n_stable, n - n_stable))
    residual = np.linalg.norm(A11 @ X - X @ A22 + A12)
    if residual > 1e-8 * max(1.0, np.linalg.norm(T)) * max(1.0, np.linalg.norm(X)):
        raise ReductionError(
            f"cannot decouple the stable and unstable parts of {model.name or 'the model'} "
            f"(Sylvester residual {residual:.2e}): poles of the two parts are too close")
    Bq, Cq = Q.T @ B, C @ Q
    B1, B2 = Bq[:n_stable] - X @ Bq[n_stable:], Bq[n_stable:]
    C1, C2 = Cq[:, :n_stable], Cq[:, :n_stable] @ X + Cq[:, n_stable:]
    stable_part = LinearModel(A11, B1, C1, D, name=f"{model.name}:stable",
                              state_names=[f"s{k}" for k in range(n_stable)], **names)
    kept_part = LinearModel(A22, B2, C2, np.zeros_like(D), name=f"{model.name}:kept",
                            state_names=[f"u{k}" for k in range(n - n_stable)], **names)
    return StableUnstableSplit(stable_part, kept_part, axis_tolerance)


def parallel(first: LinearModel, second: LinearModel, name: str = "",
             metadata: Mapping | None = None) -> LinearModel:
    """``first + second`` (same inputs and outputs), states ``[x_first; x_second]`` renamed
    ``xr0..`` (reduced coordinates have no physical meaning)."""
    A = sla.block_diag(first.A, second.A)
    n = A.shape[0]
    return LinearModel(A, np.vstack([first.B, second.B]), np.hstack([first.C, second.C]),
                       first.D + second.D, state_names=[f"xr{k}" for k in range(n)],
                       input_names=first.input_names, output_names=first.output_names,
                       name=name, metadata=metadata)


def difference_norm(first, second) -> float:
    """``|| first - second ||_inf`` of two models with the same inputs and outputs."""
    A1, B1, C1, D1 = _matrices(first)
    A2, B2, C2, D2 = _matrices(second)
    A = sla.block_diag(A1, A2)
    B = np.vstack([B1, B2])
    C = np.hstack([C1, -C2])
    return hinf_norm((A, B, C, D1 - D2))


def check_order(controller: LinearModel, order) -> int:
    """Validate a requested reduced order: an integer in ``1..n``.

    Raises
    ------
    ReductionError
        With the controller's order in the message.
    """
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
        raise ReductionError(f"the reduced order must be an integer, got {order!r}")
    n = controller.n_states
    if n == 0:
        raise ReductionError(f"controller {controller.name!r} has no states: nothing to reduce")
    if not 1 <= order <= n:
        raise ReductionError(f"cannot reduce controller {controller.name!r} of order {n} to "
                             f"order {order}: the order must lie in 1..{n}")
    return int(order)


# --------------------------------------------------------------------------------------------
# Frequency-response comparison (the paper's Fig. 6)
# --------------------------------------------------------------------------------------------
def _magnitude_phase(response):
    magnitude_db = 20.0 * np.log10(np.maximum(np.abs(response), 1e-300))
    phase_deg = np.degrees(np.unwrap(np.angle(response), axis=0))
    return magnitude_db, phase_deg


def frequency_response_comparison(full: LinearModel, reduced: LinearModel,
                                  frequencies_hz=None) -> dict[str, np.ndarray]:
    """The numbers behind a Bode comparison of a full and a reduced controller.

    Parameters
    ----------
    full, reduced : LinearModel
        Same inputs and outputs.
    frequencies_hz : array_like, optional
        Default :data:`DEFAULT_FREQUENCIES_HZ` (1 mHz to 1 kHz).

    Returns
    -------
    dict of ndarray
        ``frequency_hz`` (k,); ``magnitude_db_full``, ``phase_deg_full``,
        ``magnitude_db_reduced``, ``phase_deg_reduced`` (k, p, m) with phases unwrapped along
        frequency; ``absolute_error`` ``|G - Gr|`` and ``relative_error`` ``|G - Gr| / |G|``
        (k, p, m), per channel.
    """
    if (full.n_inputs, full.n_outputs) != (reduced.n_inputs, reduced.n_outputs):
        raise ReductionError("the full and reduced models have different numbers of inputs or "
                             "outputs")
    frequencies = np.asarray(DEFAULT_FREQUENCIES_HZ if frequencies_hz is None
                             else frequencies_hz, dtype=float)
    if frequencies.ndim != 1 or frequencies.size == 0 or np.any(frequencies < 0):
        raise ReductionError("frequencies_hz must be a non-empty 1-d array of frequencies >= 0")
    response_full = frequency_response(full, frequencies)
    response_reduced = frequency_response(reduced, frequencies)
    mag_full, phase_full = _magnitude_phase(response_full)
    mag_reduced, phase_reduced = _magnitude_phase(response_reduced)
    error = np.abs(response_full - response_reduced)
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = error / np.abs(response_full)
    return {"frequency_hz": frequencies, "magnitude_db_full": mag_full,
            "phase_deg_full": phase_full, "magnitude_db_reduced": mag_reduced,
            "phase_deg_reduced": phase_reduced, "absolute_error": error,
            "relative_error": relative}


def bode_comparison_figure(full: LinearModel, reduced_by_label: Mapping[str, LinearModel],
                           path, frequencies_hz=None, title: str = "",
                           band_hz=ELECTROMECHANICAL_BAND_HZ):
    """Write magnitude and phase of the full and reduced controllers to an image file.

    Uses matplotlib's object API with the Agg canvas (no pyplot global state, no display).

    Parameters
    ----------
    full : LinearModel
    reduced_by_label : mapping label -> LinearModel
        E.g. ``{"balanced truncation, order 4": ...}``.
    path : str or Path
        Output file; the format follows the suffix (``.png``, ``.pdf``, ``.svg``).
    frequencies_hz : array_like, optional
    title : str
    band_hz : tuple or None
        Band shaded on both axes (the electromechanical modes by default).

    Returns
    -------
    dict
        The numbers behind the figure: ``{label: frequency_response_comparison(...)}``.
    """
    from pathlib import Path

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(7.0, 6.0))
    FigureCanvasAgg(figure)
    ax_mag, ax_phase = figure.subplots(2, 1, sharex=True)
    data = {label: frequency_response_comparison(full, model, frequencies_hz)
            for label, model in reduced_by_label.items()}
    if not data:
        data = {"": frequency_response_comparison(full, full, frequencies_hz)}
    first = next(iter(data.values()))
    frequency = first["frequency_hz"]
    channels = [(i, j) for i in range(full.n_outputs) for j in range(full.n_inputs)]

    def channel_label(base, i, j):
        if len(channels) == 1:
            return base
        return f"{base} [{full.output_names[i]} <- {full.input_names[j]}]"

    for i, j in channels:
        label = channel_label(f"full (order {full.n_states})", i, j)
        ax_mag.semilogx(frequency, first["magnitude_db_full"][:, i, j], "k-", lw=2, label=label)
        ax_phase.semilogx(frequency, first["phase_deg_full"][:, i, j], "k-", lw=2)
        for (name, values), style in zip(data.items(), ["--", "-.", ":", (0, (5, 1))] * 4):
            if name == "":
                continue
            ax_mag.semilogx(frequency, values["magnitude_db_reduced"][:, i, j], linestyle=style,
                            label=channel_label(name, i, j))
            ax_phase.semilogx(frequency, values["phase_deg_reduced"][:, i, j], linestyle=style)
    if band_hz is not None:
        for axis in (ax_mag, ax_phase):
            axis.axvspan(*band_hz, color="0.9", zorder=0)
    ax_mag.set_ylabel("magnitude (dB)")
    ax_phase.set_ylabel("phase (deg)")
    ax_phase.set_xlabel("frequency (Hz)")
    ax_mag.legend(fontsize="small")
    for axis in (ax_mag, ax_phase):
        axis.grid(True, which="both", alpha=0.3)
    if title:
        ax_mag.set_title(title)
    figure.tight_layout()
    figure.savefig(Path(path))
    return {} if "" in data else data


# --------------------------------------------------------------------------------------------
# Loop-aware dispatch, closed-loop damping, order selection
# --------------------------------------------------------------------------------------------
def reduce_controller(reducer, controller: LinearModel, order: int,
                      plant_models: Sequence[LinearModel] | None = None) -> ReductionResult:
    """Reduce with ``reducer``, passing the plant models to a loop-aware reducer.

    A reducer that knows the controller sits in a loop (closed-loop weighting) implements
    ``reduce_in_loop(controller, order, plant_models)``; any other reducer ignores the plants.
    """
    if plant_models is not None and hasattr(reducer, "reduce_in_loop"):
        return reducer.reduce_in_loop(controller, order, tuple(plant_models))
    return reducer.reduce(controller, order)


def closed_loop_min_damping(controller: LinearModel, plant_models: Sequence[LinearModel]
                            ) -> float:
    """Smallest damping ratio of the closed-loop poles over ``plant_models`` (positive feedback
    ``u = K y``, :func:`tcscframe.loops.closed_loop`). Negative when a loop is unstable."""
    from .loops import closed_loop

    return float(min(np.min(damping_ratio(closed_loop(plant, controller).poles()))
                     for plant in plant_models))


class ReducedControllerWarning(UserWarning):
    """Issued when a reduced controller does not meet the specification on the uncertainty
    set (the full one may have)."""


@dataclass(frozen=True)
class OrderCandidate:
    """One order tried by :func:`select_order`.

    ``result`` is ``None`` when the reducer refused the order (``message`` says why);
    ``check`` is whatever the criterion returned (a ``VerificationResult`` for a verifying
    criterion).
    """

    order: int
    result: ReductionResult | None
    passed: bool
    check: Any = None
    message: str = ""


@dataclass(frozen=True)
class OrderSelection:
    """Outcome of :func:`select_order`: ``result`` is the reduction at the smallest order that
    passed, or ``None`` (with ``message``) when none did."""

    criterion: str
    candidates: tuple[OrderCandidate, ...] = field(default_factory=tuple)
    message: str = ""

    @property
    def selected(self) -> OrderCandidate | None:
        return next((c for c in self.candidates if c.passed), None)

    @property
    def order(self) -> int | None:
        return self.selected.order if self.selected else None

    @property
    def result(self) -> ReductionResult | None:
        return self.selected.result if self.selected else None

    @property
    def fallback(self) -> ReductionResult | None:
        """The reduction at the largest order the reducer accepted (what to report when no
        order passed)."""
        return next((c.result for c in reversed(self.candidates) if c.result is not None),
                    None)

    def trace(self) -> dict:
        """JSON-able record of the selection: criterion, chosen order and every candidate."""
        rows = []
        for candidate in self.candidates:
            row = {"order": candidate.order, "passed": candidate.passed,
                   "message": candidate.message}
            if candidate.result is not None:
                row.update(hinf_error=candidate.result.hinf_error,
                           error_bound=candidate.result.error_bound)
            zeta = getattr(candidate.check, "min_damping_ratio", None)
            if zeta is not None:
                row["min_damping_ratio"] = float(zeta)
            rows.append(row)
        return {"criterion": self.criterion, "selected_order": self.order,
                "message": self.message, "candidates": rows}

    def __iter__(self):
        """Unpack as ``reduction, trace = select_order(...)``: the selected reduction (or, when
        no order passed, the :attr:`fallback` -- the trace and a warning say so) and
        :meth:`trace`."""
        return iter((self.result if self.result is not None else self.fallback, self.trace()))


def _passed(check) -> bool:
    if isinstance(check, (bool, np.bool_)):
        return bool(check)
    if hasattr(check, "meets_specification"):
        return bool(check.meets_specification)
    raise ReductionError("an order-selection criterion must return a bool or an object with "
                         f"'meets_specification', got {type(check).__name__}")


def select_order(reducer, controller: LinearModel, orders: Sequence[int],
                 criterion: float | Callable[[LinearModel], Any],
                 plant_models: Sequence[LinearModel] | None = None,
                 stop_at_first: bool = True) -> OrderSelection:
    """The smallest order in ``orders`` whose reduction meets ``criterion``.

    Parameters
    ----------
    reducer : tcscframe.interfaces.Reducer
    controller : LinearModel
    orders : sequence of int
        Tried in increasing order.
    criterion : float or callable
        A float is a tolerance on the a priori error bound ``||K - Kr||_inf <= tol`` (on the
        measured error when the method has no bound). A callable receives the reduced
        controller and returns a bool, or an object with ``meets_specification`` such as the
        :class:`~tcscframe.types.VerificationResult` of the core verification (see
        :func:`verification_criterion`).
    plant_models : sequence of LinearModel, optional
        Passed to a loop-aware reducer (:func:`reduce_controller`).
    stop_at_first : bool
        Stop at the first order that passes (verifications are expensive); ``False`` tries
        every order, for comparison tables.

    Returns
    -------
    OrderSelection
        Every candidate tried, with its result and check; ``selection.result`` is ``None``
        when no order passed (the caller must then keep the full controller or say so).
    """
    orders = sorted({check_order(controller, order) for order in orders})
    if not orders:
        raise ReductionError("select_order needs at least one candidate order")
    if callable(criterion):
        describe = f"verification ({getattr(criterion, '__name__', type(criterion).__name__)})"
    else:
        tolerance = float(criterion)
        if not tolerance > 0:
            raise ReductionError(f"an error-bound tolerance must be > 0, got {criterion!r}")
        describe = f"error bound <= {tolerance:g}"
    candidates = []
    for order in orders:
        try:
            result = reduce_controller(reducer, controller, order, plant_models)
        except ReductionError as exc:
            candidates.append(OrderCandidate(order, None, False, None, str(exc)))
            continue
        if callable(criterion):
            check = criterion(result.controller)
            passed = _passed(check)
        else:
            measured = result.error_bound if result.error_bound is not None else \
                result.hinf_error
            check, passed = measured, bool(measured <= tolerance)
        candidates.append(OrderCandidate(order, result, passed, check))
        if passed and stop_at_first:
            break
    selection = OrderSelection(describe, tuple(candidates))
    if selection.selected is None:
        message = (f"NO ORDER in {orders} met the criterion ({describe}) with reducer "
                   f"{getattr(reducer, 'name', reducer)!r}; the largest order tried is "
                   "returned as the fallback and does not meet it")
        import warnings

        warnings.warn(message, ReducedControllerWarning, stacklevel=2)
    else:
        message = f"order {selection.order} is the smallest that meets {describe}"
    return OrderSelection(describe, tuple(candidates), message)


def compare_reducers(reducers: Mapping[str, Any], controller: LinearModel,
                     orders: Sequence[int], plant_models: Sequence[LinearModel],
                     check_models: Sequence[LinearModel] | None = None) -> list[dict]:
    """Rows ``{method, order, min_damping_ratio, hinf_error, error_bound, unstable_order,
    message}`` for every reducer and order: the damping each reduction keeps in the loop on
    ``check_models`` (default: ``plant_models``; pass vertices plus interior samples), beside
    its open-loop error. ``min_damping_ratio`` of the full controller is in the row with
    ``order = controller.n_states`` and method ``"full"``."""
    check_models = tuple(check_models if check_models is not None else plant_models)
    rows = [{"method": "full", "order": controller.n_states,
             "min_damping_ratio": closed_loop_min_damping(controller, check_models),
             "hinf_error": 0.0, "error_bound": 0.0, "unstable_order": 0, "message": ""}]
    for label, reducer in reducers.items():
        for order in orders:
            try:
                result = reduce_controller(reducer, controller, order, plant_models)
            except ReductionError as exc:
                rows.append({"method": label, "order": order, "min_damping_ratio": np.nan,
                             "hinf_error": np.nan, "error_bound": None, "unstable_order": 0,
                             "message": str(exc)})
                continue
            rows.append({"method": label, "order": order,
                         "min_damping_ratio": closed_loop_min_damping(result.controller,
                                                                      check_models),
                         "hinf_error": result.hinf_error, "error_bound": result.error_bound,
                         "unstable_order": result.unstable_order, "message": result.notes})
    return rows


# --------------------------------------------------------------------------------------------
# A posteriori verification of a reduced controller
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ReductionCheck:
    """A reduced controller verified on the uncertainty set with the core verification.

    Parameters
    ----------
    reduction : ReductionResult
    verification : VerificationResult
        Of the reduced controller.
    full_verification : VerificationResult or None
        Of the full controller, when given, for the comparison in ``message``.
    message : str
        One line for reports; starts with ``"REDUCTION BREAKS THE SPECIFICATION"`` when it does.
    """

    reduction: ReductionResult
    verification: Any
    full_verification: Any = None
    message: str = ""

    @property
    def meets_specification(self) -> bool:
        return bool(self.verification.meets_specification)


def verify_reduction(reduction: ReductionResult, uncertainty, specification, backend,
                     interior_samples: int = 20, full_verification=None,
                     warn: bool = True, **verify_options) -> ReductionCheck:
    """Verify a reduced controller on the same uncertainty set as the full one.

    Runs :func:`tcscframe.verification.verify` (the D-stability LMI with the controller fixed,
    plus closed-loop eigenvalues on the vertices and ``interior_samples`` interior points).
    When the reduced controller fails, a :class:`ReducedControllerWarning` is issued (unless
    ``warn`` is false) and logged at ERROR level, and ``message`` says so first.
    ``verify_options`` (``seed``, ``extra_models``, ``margin``) go to ``verify``; a
    ``backend`` of ``None`` skips the LMI.
    """
    import logging
    import warnings

    from . import verification

    result = verification.verify(reduction.controller, uncertainty, specification, backend,
                                 interior_samples=interior_samples, **verify_options)
    zeta = result.min_damping_ratio
    target = specification.min_damping_ratio
    certificate = result.certificate
    lmi = "not run" if certificate is None else ("feasible" if certificate.feasible
                                                 else "infeasible")
    detail = (f"{reduction.method} order {reduction.order} (from {reduction.original_order}): "
              f"min damping {zeta:.2%} on {len(result.points)} points (target {target:.2%}), "
              f"LMI {lmi}")
    if full_verification is not None:
        detail += f"; full controller: {full_verification.min_damping_ratio:.2%}"
    if result.meets_specification:
        message = f"reduced controller meets the specification: {detail}"
    else:
        message = f"REDUCTION BREAKS THE SPECIFICATION: {detail}"
        logging.getLogger(__name__).error(message)
        if warn:
            warnings.warn(message, ReducedControllerWarning, stacklevel=2)
    return ReductionCheck(reduction, result, full_verification, message)


def verification_criterion(uncertainty, specification, backend, interior_samples: int = 20,
                           **verify_options) -> Callable[[LinearModel], Any]:
    """A :func:`select_order` criterion that verifies each candidate with the core
    verification (``verify_options`` passed on) and returns its ``VerificationResult``."""
    from . import verification

    def verifies_on_uncertainty_set(controller: LinearModel):
        return verification.verify(controller, uncertainty, specification, backend,
                                   interior_samples=interior_samples, **verify_options)

    return verifies_on_uncertainty_set
