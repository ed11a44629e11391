"""Generic helpers for controller order reduction and its a posteriori checks.

Reducer-specific mathematics (Gramians, balancing, residualisation) lives in the reducer plugins
(``tcscframe_reduction``); this module holds what every reducer and the pipeline share:

- :func:`stable_unstable_split` -- additive decomposition ``G = G_stable + G_kept`` by an ordered
  real Schur form and a Sylvester equation (Safonov, Jonckheere, Verma & Limebeer 1987);
- :func:`select_order` -- the smallest order whose error bound, or whose closed-loop
  verification, meets a criterion; :func:`reduce_controller` dispatches to a loop-aware reducer
  when plant models are given;
- :func:`closed_loop_min_damping` and :func:`compare_reducers` -- the reduction judged by the
  damping it keeps in the loop, not only by its open-loop error;
- :func:`verify_reduction` and :func:`verification_criterion` -- the a posteriori check of a
  reduced controller with the core verification
  (:func:`tcscframe.analysis.verification.verify`), loud when the specification is lost.

Norms and frequency responses are in :mod:`tcscframe.lti.norms`, the Bode comparison of the full
and reduced controllers (the paper's Fig. 6) in :mod:`tcscframe.report.figures`.

References
----------
Safonov, M. G., Jonckheere, E. A., Verma, M., Limebeer, D. J. N. (1987). Synthesis of positive
real multivariable feedback systems. Int. J. Control 45, 817-842 (the stable/unstable split).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from ..errors import ReductionError
from ..types import LinearModel, ReductionResult, damping_ratio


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
# Loop-aware dispatch, closed-loop damping, order selection
# --------------------------------------------------------------------------------------------
def reduce_controller(reducer, controller: LinearModel, order: int,
                      plant_models: Sequence[LinearModel] | None = None) -> ReductionResult:
    """Reduce with ``reducer``, passing the plant models (when given) to
    :meth:`Reducer.reduce_in_loop <tcscframe.interfaces.Reducer.reduce_in_loop>`, which a
    loop-aware reducer overrides and any other reducer inherits (it ignores the plants)."""
    if plant_models is not None:
        return reducer.reduce_in_loop(controller, order, tuple(plant_models))
    return reducer.reduce(controller, order)


def closed_loop_min_damping(controller: LinearModel, plant_models: Sequence[LinearModel]
                            ) -> float:
    """Smallest damping ratio of the closed-loop poles over ``plant_models`` (positive feedback
    ``u = K y``, :func:`tcscframe.lti.loops.closed_loop`). Negative when a loop is unstable."""
    from ..lti.loops import closed_loop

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
            if isinstance(candidate.check, SpecificationKept):
                row["lost"] = candidate.check.lost()
            rows.append(row)
        return {"criterion": self.criterion, "selected_order": self.order,
                "message": self.message, "candidates": rows}

    def __iter__(self):
        """Unpack as ``reduction, trace = select_order(...)``: the selected reduction (or, when
        no order passed, the :attr:`fallback` -- the trace and a warning say so) and
        :meth:`trace`."""
        return iter((self.result if self.result is not None else self.fallback, self.trace()))


@dataclass(frozen=True)
class SpecificationKept:
    """The engineer's specification checked on the closed loops of one candidate controller
    (:func:`specification_criterion`): ``check`` is the
    :class:`~tcscframe.analysis.targets.SpecificationCheck`."""

    check: Any

    @property
    def meets_specification(self) -> bool:
        return bool(self.check.passed)

    @property
    def min_damping_ratio(self) -> float | None:
        """The lowest closed-loop damping ratio of the judged modes (None: none judged)."""
        values = [v.closed_loop_damping for v in self.check.verdicts]
        return float(min(values)) if values else None

    def lost(self) -> list[dict]:
        """Every mode that misses its bound: where, which, how much it has and needs, and by
        how many damping points (percent) it falls short."""
        return [{"point": v.point, "role": v.role, "kind": v.kind,
                 "frequency_hz": v.frequency_hz, "damping_ratio": v.closed_loop_damping,
                 "required_damping_ratio": v.required,
                 "short_by_points": 100.0 * (v.required - v.closed_loop_damping)}
                for v in self.check.verdicts if not v.passed]

    def describe_lost(self, limit: int = 5) -> str:
        rows = self.lost()
        text = "; ".join(f"{r['point']}: {r['role']} {r['frequency_hz']:.3f} Hz at "
                         f"{r['damping_ratio']:.2%} (required {r['required_damping_ratio']:.2%},"
                         f" {r['short_by_points']:.2f} points short)" for r in rows[:limit])
        return text + (f" and {len(rows) - limit} more" if len(rows) > limit else "")


def specification_criterion(plant_models: Sequence[LinearModel], specification
                            ) -> Callable[[LinearModel], SpecificationKept]:
    """An order-selection criterion (:func:`select_order`): the reduced controller keeps the
    engineer's specification (:class:`~tcscframe.analysis.targets.EngineerSpecification`) by
    exact eigenvalues at every one of ``plant_models``."""
    from ..analysis.targets import check_specification
    from ..lti.loops import closed_loop

    plants = tuple(plant_models)

    def keeps_engineer_specification(controller: LinearModel) -> SpecificationKept:
        return SpecificationKept(check_specification(
            plants, [closed_loop(p, controller) for p in plants], specification))

    return keeps_engineer_specification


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
        last = next((c for c in reversed(candidates) if c.result is not None), None)
        if last is not None and isinstance(last.check, SpecificationKept):
            message += f"; at order {last.order} it loses {last.check.describe_lost()}"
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
#: The verdicts of :func:`reduction_verdict`, one per case.
REDUCED_MEETS = "reduced controller meets the specification"
NOT_CERTIFIED = ("reduced controller NOT CERTIFIED (no checked point violates the "
                 "specification; the LMI test failed)")
REDUCTION_BREAKS = "REDUCTION BREAKS THE SPECIFICATION"
FULL_FAILS_TOO = "the full controller does not meet the specification either"


def reduction_verdict(meets_specification: bool, detail: str,
                      points_in_region: bool | None = None,
                      full_meets_specification: bool | None = None) -> str:
    """The one line reports print for a reduced controller (the same words here and in the
    run's report).

    A controller whose every checked point lies in the region but whose LMI certificate failed
    is *not certified*, not broken: the quadratic test is sufficient only, and a solver can
    fail numerically (``points_in_region=True`` says so). A controller that violates the
    specification *breaks* it only when the full controller meets it; when the full controller
    fails too (``full_meets_specification=False``) the reduction is not to blame and the line
    says so; ``None`` (the full controller was not checked) blames the reduction."""
    if meets_specification:
        verdict = REDUCED_MEETS
    elif points_in_region:
        verdict = NOT_CERTIFIED
    elif full_meets_specification is False:
        verdict = f"reduced controller does not meet the specification; {FULL_FAILS_TOO}"
    else:
        verdict = REDUCTION_BREAKS
    return f"{verdict}: {detail}"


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
        One line for reports; starts with ``"REDUCTION BREAKS THE SPECIFICATION"`` when a checked
        point violates it, ``"reduced controller NOT CERTIFIED"`` when only the LMI failed.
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

    Runs :func:`tcscframe.analysis.verification.verify` (the D-stability LMI with the controller
    fixed, plus closed-loop eigenvalues on the vertices and ``interior_samples`` interior points).
    When the reduced controller fails, a :class:`ReducedControllerWarning` is issued (unless
    ``warn`` is false) and logged at ERROR level, and ``message`` says so first.
    ``verify_options`` (``seed``, ``extra_models``, ``margin``) go to ``verify``; a
    ``backend`` of ``None`` skips the LMI.
    """
    import logging
    import warnings

    from ..analysis import verification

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
    message = reduction_verdict(result.meets_specification, detail,
                                result.all_points_in_region,
                                None if full_verification is None
                                else bool(full_verification.meets_specification))
    if not result.meets_specification:
        logging.getLogger(__name__).error(message)
        if warn:
            warnings.warn(message, ReducedControllerWarning, stacklevel=2)
    return ReductionCheck(reduction, result, full_verification, message)


def verification_criterion(uncertainty, specification, backend, interior_samples: int = 20,
                           **verify_options) -> Callable[[LinearModel], Any]:
    """A :func:`select_order` criterion that verifies each candidate with the core
    verification (``verify_options`` passed on) and returns its ``VerificationResult``."""
    from ..analysis import verification

    def verifies_on_uncertainty_set(controller: LinearModel):
        return verification.verify(controller, uncertainty, specification, backend,
                                   interior_samples=interior_samples, **verify_options)

    return verifies_on_uncertainty_set
