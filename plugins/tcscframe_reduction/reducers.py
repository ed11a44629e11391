"""Reducer plugins built on SciPy: balanced truncation, residualisation, frequency-limited
balanced truncation and closed-loop weighted balanced truncation.

Every reducer here treats an unstable controller the same way (an LMI design does not bound
the controller's own poles): the controller is split additively into a stable part and a kept
part (unstable poles and poles whose damping ratio is below ``axis_tolerance``, i.e. on or
next to the imaginary axis), the stable part is reduced and the kept part is added back
unchanged (``unstable_part: keep``, the default; ``unstable_part: error`` refuses such a
controller instead). The result says which in ``unstable_order`` and ``notes``. Because the kept
part is identical, ``K - Kr = Ks - Ksr`` and the balanced-truncation bound of the stable part
bounds the whole error.
"""

from __future__ import annotations

from typing import Literal, Sequence

import numpy as np
from pydantic import Field, model_validator

from tcscframe.errors import ReductionError
from tcscframe.interfaces import Reducer, StrictParameters
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.norms import difference_norm
from tcscframe.reduction.core import check_order, parallel, stable_unstable_split
from tcscframe.types import LinearModel, ReductionResult

from . import balancing


class SplitParameters(StrictParameters):
    """Parameters shared by every reducer of this package."""

    axis_tolerance: float = Field(1e-6, gt=0, lt=1, description=(
        "poles with damping ratio below this (unstable, on or next to the imaginary axis) "
        "are kept unchanged, not reduced"))
    unstable_part: Literal["keep", "error"] = Field("keep", description=(
        "'keep': split off the unstable part and keep it; 'error': refuse such a controller"))


class ProjectionParameters(SplitParameters):
    variant: Literal["balancing-free", "square-root"] = Field("balancing-free", description=(
        "balancing-free square-root projection (Varga 1991) or the balancing square-root "
        "method (Tombs & Postlethwaite 1987); same transfer function, the first better "
        "conditioned"))


class _SplitReducer(Reducer):
    """Common frame: validate, split, reduce the stable part, add the kept part back, measure
    the error. Subclasses implement :meth:`_reduce_stable`."""

    Parameters = SplitParameters
    #: Whether ``error_bound`` is the balanced-truncation bound ``2 sum sigma_discarded``.
    has_error_bound = True

    def reduce(self, controller: LinearModel, order: int) -> ReductionResult:
        return self._reduce(controller, order, plant_models=None)

    def _reduce(self, controller, order, plant_models):
        order = check_order(controller, order)
        split = stable_unstable_split(controller, self.parameters.axis_tolerance)
        kept = split.kept_order
        if kept and self.parameters.unstable_part == "error":
            raise ReductionError(
                f"controller {controller.name!r} has {kept} poles that are unstable or within "
                f"damping ratio {self.parameters.axis_tolerance:g} of the imaginary axis "
                f"({_pole_list(split.kept.poles())}); {self.name!r} was told not to split "
                "them off (unstable_part: error)")
        if order < kept:
            raise ReductionError(
                f"cannot reduce controller {controller.name!r} to order {order}: its unstable "
                f"or imaginary-axis part ({_pole_list(split.kept.poles())}) has order {kept} "
                "and is kept unchanged; ask for an order >= "
                f"{kept}")
        stable = split.stable
        stable_order = order - kept
        if stable_order == stable.n_states:
            # nothing to discard: the controller itself (also when its realisation is not
            # minimal, where a projection onto `order` states would be ill-posed)
            A, B, C, D = stable.A, stable.B, stable.C, stable.D
            hsv = hankel_singular_values(stable) if stable.n_states else np.zeros(0)
            bound = 0.0
            notes = ["order equals the controller's order: returned unchanged"]
        elif stable.n_states == 0:
            hsv = np.zeros(0)
            A, B, C, D = stable.A, stable.B, stable.C, stable.D
            bound = 0.0
            notes = []
        else:
            A, B, C, D, hsv, bound, notes = self._reduce_stable(stable, stable_order,
                                                                plant_models)
        reduced_stable = LinearModel(A, B, C, D, input_names=controller.input_names,
                                     output_names=controller.output_names)
        hinf_error = difference_norm(stable, reduced_stable)
        if kept:
            notes.insert(0, f"unstable/imaginary-axis part of order {kept} split off (ordered "
                            "Schur form + Sylvester equation) and kept unchanged; the "
                            f"stable part of order {stable.n_states} was reduced to "
                            f"{stable_order}")
        if reduced_stable.n_states and np.any(reduced_stable.poles().real >= 0):
            notes.append("WARNING: the reduced stable part has unstable poles "
                         f"({_pole_list(reduced_stable.poles()[reduced_stable.poles().real >= 0])}"
                         "); hinf_error is the L-infinity norm of the error")
        metadata = dict(controller.metadata)
        metadata["reduction"] = {"method": self.name, "original_order": controller.n_states}
        reduced = parallel(reduced_stable, split.kept, name=f"{controller.name}:{self.name}-"
                           f"{order}" if controller.name else f"{self.name}-{order}",
                           metadata=metadata)
        return ReductionResult(method=self.name, controller=reduced,
                               original_order=controller.n_states, order=order,
                               hankel_singular_values=hsv, error_bound=bound,
                               hinf_error=hinf_error, unstable_order=kept,
                               notes="; ".join(notes))

    def _reduce_stable(self, stable: LinearModel, order: int, plant_models):
        raise NotImplementedError


def hankel_singular_values(model: LinearModel) -> np.ndarray:
    """Hankel singular values of a stable model, in decreasing order."""
    A, B, C, _ = balancing.diagonal_scaling(model.A, model.B, model.C)
    return balancing.balanced_basis(balancing.controllability_gramian(A, B),
                                    balancing.observability_gramian(A, C)).sigma


def _pole_list(poles, limit=4) -> str:
    shown = ", ".join(f"{p.real:.3g}{p.imag:+.3g}j" for p in list(poles)[:limit])
    return shown + (", ..." if len(poles) > limit else "")


def _discarded_bound(sigma, order) -> float:
    """Glover's (1984) bound ``2 * sum`` of the discarded Hankel singular values (each
    counted with its multiplicity: a valid, slightly conservative form)."""
    return float(2.0 * np.sum(sigma[order:]))


class BalancedTruncation(_SplitReducer):
    """Balanced truncation (Moore 1981) by the square-root method (Tombs & Postlethwaite 1987),
    balancing-free by default (Varga 1991), with Gramians from SciPy's Lyapunov solver.

    Unstable or imaginary-axis controller poles are split off and kept (see the module
    docstring). ``error_bound = 2 * sum`` of the discarded Hankel singular values of the stable
    part (Glover 1984).
    """

    name = "balanced-truncation"
    Parameters = ProjectionParameters
    summary = "Balanced truncation, square-root/balancing-free (SciPy); unstable part kept"

    def _reduce_stable(self, stable, order, plant_models):
        A, B, C, _ = balancing.diagonal_scaling(stable.A, stable.B, stable.C)
        basis = balancing.balanced_basis(balancing.controllability_gramian(A, B),
                                         balancing.observability_gramian(A, C))
        reduced = balancing.truncate(A, B, C, stable.D, basis, order,
                                     self.parameters.variant == "balancing-free")
        return (*reduced, basis.sigma, _discarded_bound(basis.sigma, order),
                [f"{self.parameters.variant} balanced truncation"])


class Residualisation(_SplitReducer):
    """Singular perturbation approximation of the balanced realisation (Liu & Anderson 1989):
    the discarded balanced states are set to their steady state, which keeps the DC gain of
    the (stable part of the) controller exactly. Same a priori bound as balanced truncation.
    """

    name = "residualisation"
    preserves_dc_gain = True
    summary = "Singular perturbation approximation of the balanced realisation (matches DC gain)"

    def _reduce_stable(self, stable, order, plant_models):
        A, B, C, _ = balancing.diagonal_scaling(stable.A, stable.B, stable.C)
        basis = balancing.balanced_basis(balancing.controllability_gramian(A, B),
                                         balancing.observability_gramian(A, C))
        reduced = balancing.residualise(A, B, C, stable.D, basis, order)
        return (*reduced, basis.sigma, _discarded_bound(basis.sigma, order),
                ["singular perturbation approximation of the square-root balanced realisation"])


class FrequencyLimitedParameters(ProjectionParameters):
    band_hz: tuple[float, float] = Field((0.1, 2.0), description=(
        "frequency band (Hz) where the reduced controller must be accurate: by default the "
        "electromechanical modes"))
    stability_preserving: bool = Field(True, description=(
        "use the modified Gramians of Gugercin & Antoulas (2004), whose truncation is always "
        "stable; false gives the plain Gawronski-Juang Gramians (may be unstable)"))

    @model_validator(mode="after")
    def _ordered_band(self):
        low, high = self.band_hz
        if not 0 <= low < high:
            raise ValueError(f"band_hz must satisfy 0 <= low < high, got {self.band_hz}")
        return self


class FrequencyLimitedBalancedTruncation(_SplitReducer):
    """Frequency-limited balanced truncation (Gawronski & Juang 1990) on ``band_hz``.

    The Gramians are restricted to the band, so the reduced controller is accurate where the
    electromechanical modes are and free elsewhere. There is no a priori error bound
    (``error_bound = None``). The plain band Gramians can give an unstable reduced model, so
    by default the stability-preserving modification of Gugercin & Antoulas (2004) is used
    (``stability_preserving: false`` for the plain method; a warning in ``notes`` says when a
    reduced model is unstable). ``hankel_singular_values`` holds the frequency-limited
    analogues.

    References
    ----------
    Gawronski, W., Juang, J.-N. (1990). Model reduction in limited time and frequency
    intervals. Int. J. Systems Science 21, 349-376.
    Gugercin, S., Antoulas, A. C. (2004). A survey of model reduction by balanced truncation
    and some new results. Int. J. Control 77, 748-766.
    """

    name = "frequency-limited"
    Parameters = FrequencyLimitedParameters
    has_error_bound = False
    summary = "Frequency-limited balanced truncation on a band (default 0.1-2 Hz)"

    def _reduce_stable(self, stable, order, plant_models):
        A, B, C, _ = balancing.diagonal_scaling(stable.A, stable.B, stable.C)
        band = tuple(2 * np.pi * f for f in self.parameters.band_hz)
        P, Q = balancing.frequency_limited_gramians(
            A, B, C, band, stability_preserving=self.parameters.stability_preserving)
        basis = balancing.balanced_basis(P, Q)
        reduced = balancing.truncate(A, B, C, stable.D, basis, order,
                                     self.parameters.variant == "balancing-free")
        low, high = self.parameters.band_hz
        kind = "stability-preserving " if self.parameters.stability_preserving else ""
        return (*reduced, basis.sigma, None,
                [f"{kind}frequency-limited balanced truncation on {low:g}-{high:g} Hz"])


class ClosedLoopWeightedParameters(ProjectionParameters):
    weighting: Literal["two-sided", "input", "output"] = Field("two-sided", description=(
        "closed-loop weights of Enns' method: input W_i = G (I - K G)^-1, output "
        "W_o = (I - K G)^-1, or both"))
    stability_preserving: bool = Field(True, description=(
        "modified weighted Gramians (Wang, Sreeram & Liu 1999) whose truncation is always "
        "stable; false gives Enns' Gramians (two-sided weights may give an unstable model)"))


class ClosedLoopWeightedTruncation(_SplitReducer):
    """Frequency-weighted balanced truncation (Enns 1984) with closed-loop weights.

    With ``u = K y`` (positive feedback) and a plant ``G``, replacing ``K`` by ``K + dK``
    changes the closed loop ``(I - K G)^-1`` by ``W_o dK W_i`` to first order, with
    ``W_i = G (I - K G)^-1`` and ``W_o = (I - K G)^-1`` (Anderson & Liu 1989). The weighted
    Gramians of the controller's (stable part's) states are summed over every plant model, so
    the reduction is accurate where it matters on the whole uncertainty set.

    It needs the plant models: call :meth:`reduce_in_loop` (the pipeline does, with the
    uncertainty set's vertices), or :func:`tcscframe.reduction.core.reduce_controller` with
    ``plant_models``. Plain :meth:`reduce` raises :class:`ReductionError` saying so. No a priori
    bound (``error_bound = None``). Enns' two-sided Gramians can give an unstable reduced
    model; by default they are replaced by the stability-preserving modification of Wang,
    Sreeram & Liu (1999) (``stability_preserving: false`` for Enns' own; ``notes`` warn when a
    reduced model is unstable).

    References
    ----------
    Enns, D. F. (1984). Model reduction with balanced realizations: an error bound and a
    frequency weighted generalization. Proc. 23rd IEEE CDC, 127-132.
    Anderson, B. D. O., Liu, Y. (1989). Controller reduction: concepts and approaches. IEEE TAC
    34, 802-812.
    Wang, G., Sreeram, V., Liu, W. Q. (1999). A new frequency-weighted balanced truncation
    method and an error bound. IEEE TAC 44, 1734-1737.
    """

    name = "closed-loop-weighted"
    Parameters = ClosedLoopWeightedParameters
    has_error_bound = False
    needs_plants = True
    summary = "Closed-loop (frequency) weighted balanced truncation, Enns 1984; needs the plants"

    def reduce(self, controller: LinearModel, order: int) -> ReductionResult:
        raise ReductionError(
            f"reducer {self.name!r} weights the reduction by the closed loop and needs the "
            "plant models: call reduce_in_loop(controller, order, plant_models) or "
            "tcscframe.reduction.core.reduce_controller(reducer, controller, order, plant_models)")

    def reduce_in_loop(self, controller: LinearModel, order: int,
                       plant_models: Sequence[LinearModel]) -> ReductionResult:
        """Reduce ``controller`` to ``order`` states, weighted by its loops with every model of
        ``plant_models`` (the full controller must stabilise each)."""
        plant_models = tuple(plant_models)
        if not plant_models:
            raise ReductionError(f"reducer {self.name!r} needs at least one plant model")
        return self._reduce(controller, order, plant_models)

    def _reduce_stable(self, stable, order, plant_models):
        A, B, C, scaling = balancing.diagonal_scaling(stable.A, stable.B, stable.C)
        n = A.shape[0]
        P = np.zeros((n, n))
        Q = np.zeros((n, n))
        controller = self._full_controller
        for plant in plant_models:
            weights = closed_loop_weights(plant, controller)
            if self.parameters.weighting in ("two-sided", "input"):
                P += input_weighted_gramian(A, B, weights["input"])
            else:
                P += balancing.controllability_gramian(A, B)
            if self.parameters.weighting in ("two-sided", "output"):
                Q += output_weighted_gramian(A, C, stable.D, weights["output"])
            else:
                Q += balancing.observability_gramian(A, C)
        if self.parameters.stability_preserving:
            P = balancing.stability_preserving_gramian(A, P)
            Q = balancing.stability_preserving_gramian(A.T, Q)
        basis = balancing.balanced_basis(P, Q)
        reduced = balancing.truncate(A, B, C, stable.D, basis, order,
                                     self.parameters.variant == "balancing-free")
        kind = ", stability-preserving Gramians" if self.parameters.stability_preserving else ""
        return (*reduced, basis.sigma, None,
                [f"closed-loop weighted ({self.parameters.weighting}{kind}) balanced "
                 f"truncation over {len(plant_models)} plant models"])

    def _reduce(self, controller, order, plant_models):
        self._full_controller = controller  # the weights use the whole controller's loop
        try:
            return super()._reduce(controller, order, plant_models)
        finally:
            del self._full_controller


def closed_loop_weights(plant: LinearModel, controller: LinearModel) -> dict:
    """Realisations ``(A, B, C, D)`` of ``W_i = G (I - K G)^-1`` (from a signal added to the
    controller's outputs to the controller's inputs) and ``W_o = (I - K G)^-1`` (from the same
    signal to the controller's outputs) for ``u = K y``.

    Raises
    ------
    ReductionError
        When the full controller does not stabilise ``plant`` (the weights must be stable).
    """
    loop = closed_loop(plant, controller)
    poles = loop.poles()
    if np.any(poles.real >= 0):
        raise ReductionError(
            f"the full controller does not stabilise plant model {plant.name!r} (closed-loop "
            f"pole {poles[np.argmax(poles.real)]:.3g}); closed-loop weighting needs a "
            "stabilising controller")
    actuated = [plant.input_names.index(name) for name in controller.output_names]
    measured = [plant.output_names.index(name) for name in controller.input_names]
    B_w = loop.B[:, actuated]
    C_y, D_y = loop.C[measured], loop.D[np.ix_(measured, actuated)]
    n_plant = plant.n_states
    # u (controller channels) = w + Cc xc + Dc y
    C_u = np.hstack([np.zeros((controller.n_outputs, n_plant)), controller.C]) + \
        controller.D @ C_y
    D_u = np.eye(controller.n_outputs) + controller.D @ D_y
    return {"input": (loop.A, B_w, C_y, D_y), "output": (loop.A, B_w, C_u, D_u)}


def input_weighted_gramian(A, B, weight) -> np.ndarray:
    """Controllability Gramian of ``K W_i`` restricted to ``K``'s states (Enns 1984)."""
    A_w, B_w, C_w, D_w = weight
    n = A.shape[0]
    A_aug = np.block([[A, B @ C_w], [np.zeros((A_w.shape[0], n)), A_w]])
    B_aug = np.vstack([B @ D_w, B_w])
    return balancing.controllability_gramian(A_aug, B_aug)[:n, :n]


def output_weighted_gramian(A, C, D, weight) -> np.ndarray:
    """Observability Gramian of ``W_o K`` restricted to ``K``'s states (Enns 1984)."""
    A_w, B_w, C_w, D_w = weight
    n = A.shape[0]
    A_aug = np.block([[A, np.zeros((n, A_w.shape[0]))], [B_w @ C, A_w]])
    C_aug = np.hstack([D_w @ C, C_w])
    return balancing.observability_gramian(A_aug, C_aug)[:n, :n]
