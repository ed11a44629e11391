"""Reduce, then design, then certify on the full model: robust design at the scale of real grids.

The two LMI stages cost ``O(n^4)``-``O(n^6)`` per iteration in the plant order ``n``; a
controller of low order only needs the dynamics that matter for the loop (the poorly damped
electromechanical modes, the actuator, the washout). So:

1. :func:`reduce_polytope`: one projection ``(V, W)``, ``W^T V = I``, for every vertex, so that
   the reduced vertices ``(W^T A_i V, W^T B_i, C_i V)`` still define a polytope (the reduced
   model of an interior point is the same convex combination of the reduced vertices);
2. the design on the reduced polytope with any synthesiser (a callable);
3. optionally a reduction of the controller;
4. the certificate of the resulting controller on the **full-order** vertices
   (:func:`tcscframe.analysis.verification.verify`, whose LMI at this size runs in closed-loop modal
   coordinates with a structured Lyapunov matrix, :mod:`tcscframe.analysis.modal_lmi`), plus the
   eigenvalues of the vertices and of sampled interior points.

Two projections (``method``):

- ``"modal"``: modal truncation of the mean vertex, keeping every mode with damping below
  ``force_damping`` (and every electromechanical mode of ``band_hz`` below 30 % damping), then
  the most dominant others by ``|residue| / |Re(lambda)|`` (the peak of the mode's contribution
  to the frequency response; Rommes & Martins 2006) -- the actuator and washout poles come in
  that way. ``W`` are the matching left eigenvectors (a Petrov-Galerkin projection).
- ``"balanced"``: balanced truncation with the Gramians summed over the vertices
  (``P = sum P_i``, ``Q = sum Q_i``; with a shift ``A_i - a I`` when a vertex is unstable,
  ``a`` just above its largest real part), square-root projection (Tombs & Postlethwaite
  1987), after a common diagonal balancing for numerics.

References
----------
J. Rommes, N. Martins, "Efficient computation of transfer function dominant poles using subspace
acceleration", IEEE Trans. Power Systems 21 (2006) 1218-1226.
M. S. Tombs, I. Postlethwaite, "Truncated balanced realization of a stable non-minimal
state-space system", Int. J. Control 46 (1987) 1319-1330.
G. E. Dullerud, F. Paganini, "A Course in Robust Control Theory", Springer 2000, sec. 4.6
(balanced truncation of polytopic / uncertain systems with common Gramians).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np
import scipy.linalg as sla

from ..errors import ModelError
from ..analysis.modal_lmi import real_modal_basis
from ..lti.scaling import balance_polytope
from ..types import DesignResult, LinearModel, Specification, damping_ratio

METHODS = ("modal", "balanced")


@dataclass(frozen=True)
class PolytopeReduction:
    """Reduced vertices and the one projection that made them: ``x ~ V z``, ``z = W^T x``.

    ``kept`` (modal method) lists the kept modes of the mean vertex as ``(eigenvalue,
    reason)``; ``hankel_singular_values`` (balanced) those of the summed Gramians.
    ``requested_order`` is the order asked for (``None``: not given); the modal method keeps
    whole modes, so :attr:`order` (the true order) can be one below it, and ``note`` then says
    so (empty otherwise).
    """

    models: tuple[LinearModel, ...]
    V: np.ndarray
    W: np.ndarray
    method: str
    kept: tuple = ()
    hankel_singular_values: tuple[float, ...] = ()
    time_s: float = 0.0
    requested_order: int | None = None
    note: str = ""

    @property
    def order(self) -> int:
        """The number of states of the reduced vertices (the true order)."""
        return self.V.shape[1]


class ReducedOrderWarning(UserWarning):
    """Issued when the modal reduction of a polytope has fewer states than asked for (a complex
    pair does not fit in the last state): the reduced order is the true one, one below."""


def _project(models, V, W, method) -> tuple[LinearModel, ...]:
    names = tuple(f"{method}{k}" for k in range(V.shape[1]))
    return tuple(LinearModel(W.T @ m.A @ V, W.T @ m.B, m.C @ V, m.D, state_names=names,
                             input_names=m.input_names, output_names=m.output_names,
                             name=m.name, metadata={**dict(m.metadata), "reduced_from":
                                                    m.n_states}) for m in models)


@dataclass(frozen=True)
class RequiredOrder:
    """What the modal reduction must keep (:func:`required_design_order`).

    Parameters
    ----------
    order : int
        The smallest ``design_order`` that holds every mode it must keep (states).
    poorly_damped, electromechanical : int
        Modes (a pair counts once) of the mean vertex below ``force_damping``, and those of
        the electromechanical band below 30 % damping.
    force_damping : float
    band_hz : (float, float)
    """

    order: int
    poorly_damped: int
    electromechanical: int
    force_damping: float
    band_hz: tuple[float, float]

    def explain(self) -> str:
        return (f"needs design_order >= {self.order}: {self.poorly_damped} mode(s) below "
                f"{self.force_damping:.0%} damping and {self.electromechanical} "
                f"electromechanical mode(s) ({self.band_hz[0]:g}-{self.band_hz[1]:g} Hz, below "
                f"30 %) must be kept")


def _ranked_modes(basis, B_m, C_m, force_damping, band_hz):
    ranked = []
    for g, idx in enumerate(basis.groups):
        lam = basis.eigenvalues[g]
        zeta = float(damping_ratio([lam])[0])
        f_hz = abs(lam.imag) / (2 * np.pi)
        # the mode's transfer function from its coordinates: peak |residue| / |Re lambda|
        residue = np.linalg.norm(C_m[:, list(idx)]) * np.linalg.norm(B_m[list(idx)])
        dominance = residue / max(abs(lam.real), 1e-9 * max(abs(lam), 1e-300))
        if zeta < force_damping:
            reason, priority = "poorly damped", 0
        elif band_hz[0] <= f_hz <= band_hz[1] and zeta < 0.3:
            reason, priority = "electromechanical", 1
        else:
            reason, priority = "dominant", 2
        ranked.append((priority, -dominance if priority == 2 else zeta, g, reason))
    ranked.sort()
    return ranked


def _mean_basis(models):
    mean = LinearModel(sum(m.A for m in models) / len(models),
                       sum(m.B for m in models) / len(models),
                       sum(m.C for m in models) / len(models))
    basis = real_modal_basis(mean.A)
    return basis, basis.T_inv @ mean.B, mean.C @ basis.T


def _required(basis, ranked, force_damping, band_hz) -> RequiredOrder:
    widths = {0: 0, 1: 0}
    counts = {0: 0, 1: 0}
    for priority, _key, g, _reason in ranked:
        if priority < 2:
            widths[priority] += len(basis.groups[g])
            counts[priority] += 1
    return RequiredOrder(widths[0] + widths[1], counts[0], counts[1], force_damping,
                         tuple(band_hz))


def required_design_order(models: Sequence[LinearModel], force_damping: float = 0.1,
                          band_hz: tuple[float, float] = (0.1, 2.5)) -> RequiredOrder:
    """The smallest order of the modal reduction of :func:`reduce_polytope`: the states of the
    mean vertex's modes below ``force_damping`` and of its electromechanical modes
    (``band_hz``, below 30 % damping), which it always keeps."""
    basis, B_m, C_m = _mean_basis(tuple(models))
    return _required(basis, _ranked_modes(basis, B_m, C_m, force_damping, band_hz),
                     force_damping, band_hz)


def _modal(models, order, force_damping, band_hz):
    basis, B_m, C_m = _mean_basis(models)
    ranked = _ranked_modes(basis, B_m, C_m, force_damping, band_hz)
    required = _required(basis, ranked, force_damping, band_hz)
    if order < required.order:
        raise ModelError(f"design_order {order} is too small for the modal reduction: "
                         f"{required.explain()}")
    chosen, size = _select(basis, ranked, order)
    index = [i for g, _r in chosen for i in basis.groups[g]]
    V, W = basis.T[:, index], basis.T_inv[index].T
    kept = tuple((complex(basis.eigenvalues[g]), reason) for g, reason in chosen)
    return V, W, kept, (), _shortfall_note(order, size, basis.T.shape[0])


def _select(basis, ranked, order):
    """The ranked modes kept at ``order``, whole (a complex pair is never split): ``([(group,
    reason)], states)``, ``states`` one below ``order`` when only a pair is left to add."""
    chosen, size = [], 0
    for _priority, _key, g, reason in ranked:
        width = len(basis.groups[g])
        if size + width > order:
            continue
        chosen.append((g, reason))
        size += width
        if size == order:
            break
    return chosen, size


def modal_reduced_order(models: Sequence[LinearModel], order: int, force_damping: float = 0.1,
                        band_hz: tuple[float, float] = (0.1, 2.5)) -> int:
    """The order :func:`reduce_polytope` gives ``models`` at ``order`` with the modal method:
    ``order``, or one below when the next mode is a complex pair (no projection, no
    warning; ``order`` at least :func:`required_design_order`)."""
    basis, B_m, C_m = _mean_basis(tuple(models))
    return _select(basis, _ranked_modes(basis, B_m, C_m, force_damping, band_hz), order)[1]


def _shortfall_note(order: int, size: int, n: int) -> str:
    """Why the modal reduction has ``size < order`` states: a complex pair (two states, in
    real modal coordinates never split) is the next mode and only one state is left."""
    if size == order:
        return ""
    larger = (f"design_order {order + 1} keeps the next pair" if order + 1 < n else
              f"no larger reduction exists below the full {n} states")
    return (f"design_order {order} asked, reduced order {size}: the modal reduction keeps "
            f"whole modes and the next one is a complex pair (2 states); {larger}")


def _factor(gramian):
    values, vectors = np.linalg.eigh(0.5 * (gramian + gramian.T))
    values = np.clip(values, 0.0, None)
    return vectors * np.sqrt(values)[None, :]


def _balanced(models, order):
    # the family's common diagonal balancing (tcscframe.lti.scaling), for numerics: an exact
    # similarity, the Gramians transform with it; no time scaling here
    scale = balance_polytope([m.A for m in models]).state
    shift = max(max(float(np.max(np.linalg.eigvals(m.A).real)) for m in models), 0.0)
    shift = 1.01 * shift + (1e-6 if shift > 0 else 0.0)
    P = Q = 0.0
    for m in models:
        A = (m.A / scale[:, None]) * scale[None, :] - shift * np.eye(m.n_states)
        B, C = m.B / scale[:, None], m.C * scale[None, :]
        P = P + sla.solve_continuous_lyapunov(A, -B @ B.T)
        Q = Q + sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    Lc, Lo = _factor(P), _factor(Q)
    U, sigma, Vh = np.linalg.svd(Lo.T @ Lc)
    if order > int(np.sum(sigma > 1e-12 * sigma[0])):
        raise ModelError(f"design_order {order} exceeds the numerical order of the summed "
                         f"Gramians ({int(np.sum(sigma > 1e-12 * sigma[0]))})")
    root = 1.0 / np.sqrt(sigma[:order])
    V = (Lc @ Vh[:order].T) * root[None, :]
    W = (Lo @ U[:, :order]) * root[None, :]
    # back to the original coordinates: x = D x_b
    V, W = V * scale[:, None], W / scale[:, None]
    return V, W, (), tuple(float(s) for s in sigma)


def reduce_polytope(models: Sequence[LinearModel], order: int, method: str = "modal", *,
                    force_damping: float = 0.1, band_hz: tuple[float, float] = (0.1, 2.5),
                    ) -> PolytopeReduction:
    """Reduce every vertex with one projection (module docstring).

    Parameters
    ----------
    models : sequence of LinearModel
        The vertices (common states, inputs, outputs).
    order : int
        Order of the reduced vertices (< number of states). The modal method never splits a
        complex pair: when the next mode is a pair and one state is left, the reduction has
        ``order - 1`` states, ``PolytopeReduction.note`` says so and a
        :class:`ReducedOrderWarning` is issued.
    method : {"modal", "balanced"}
    force_damping : float
        Modal method: every mode of the mean vertex below this damping ratio is kept (a
        :class:`~tcscframe.errors.ModelError` says so when ``order`` cannot hold them).
    band_hz : (float, float)
        Modal method: electromechanical band, Hz; its modes below 30 % damping come next.

    Returns
    -------
    PolytopeReduction
    """
    start = time.perf_counter()
    models = tuple(models)
    n = models[0].n_states
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}")
    if not 1 <= order < n:
        raise ModelError(f"design_order must lie in 1..{n - 1} (the plant has {n} states), "
                         f"got {order}")
    if method == "modal":
        V, W, kept, hsv, note = _modal(models, order, force_damping, band_hz)
    else:
        (V, W, kept, hsv), note = _balanced(models, order), ""
    if note:
        warnings.warn(note, ReducedOrderWarning, stacklevel=2)
    return PolytopeReduction(_project(models, V, W, method), V, W, method, kept, hsv,
                             time.perf_counter() - start, int(order), note)


def reduced_vertices_keep_modes(full: Sequence[LinearModel], reduced: Sequence[LinearModel],
                                specification_damping: float = 0.3,
                                band_hz: tuple[float, float] = (0.1, 2.5)):
    """For every vertex, the electromechanical modes of the full model (``band_hz``, damping
    below ``specification_damping``) and their nearest reduced-model eigenvalue:
    ``{vertex: [(full eigenvalue, nearest reduced eigenvalue, relative distance)]}``."""
    out = {}
    for f, r in zip(full, reduced):
        lam_f = np.linalg.eigvals(f.A)
        lam_r = np.linalg.eigvals(r.A)
        rows = []
        for lam in lam_f:
            hz = lam.imag / (2 * np.pi)
            if lam.imag > 0 and band_hz[0] <= hz <= band_hz[1] and \
                    damping_ratio([lam])[0] < specification_damping:
                nearest = lam_r[np.argmin(np.abs(lam_r - lam))]
                rows.append((complex(lam), complex(nearest), float(abs(nearest - lam) /
                                                                    abs(lam))))
        out[f.name] = rows
    return out


def reduce_then_design(design: Callable[[Sequence[LinearModel], Specification], DesignResult],
                       uncertainty, specification: Specification, backend, *, order: int,
                       method: str = "modal", controller_order: int | None = None,
                       controller_reducer=None, design_margin: float = 0.0,
                       interior_samples: int = 50, seed: int = 0,
                       name: str = "reduced-design") -> DesignResult:
    """Design on a reduced polytope, certify on the full one.

    Parameters
    ----------
    design : callable ``(models, specification) -> DesignResult``
        The full-order design applied to the reduced vertices (e.g. ``dstab-lmi``'s stages).
    uncertainty : UncertaintySet
        The full-order polytope (vertices and interior samples).
    specification : Specification
    backend : SolverBackend
        For the certificate on the full polytope.
    order, method : int, str
        :func:`reduce_polytope`.
    controller_order : int, optional
        Reduce the designed controller to this order with ``controller_reducer`` (a
        :class:`~tcscframe.interfaces.Reducer`) before certifying it.
    design_margin : float
        Design for ``zeta_0 + design_margin`` on the reduced polytope.
    interior_samples, seed : int
        Interior points of the full polytope checked by eigenvalues.

    Returns
    -------
    DesignResult
        ``controller`` when certified on the full-order vertices (``certificate`` is that
        certificate, ``diagnostics["verdict"]`` :data:`VERDICT_CERTIFIED`) and when it meets
        the specification by exact eigenvalues at every checked model without a certificate
        (``certificate.feasible`` false, :data:`VERDICT_UNCERTIFIED`, the message says "no LMI
        certificate"): a controller that works is never discarded. ``None`` when some checked
        model is outside the region, with a message naming them and
        ``diagnostics["uncertified_min_damping_ratio"]``.
    """
    from ..analysis.verification import verify

    from ..analysis.diagnosis import diagnose

    start = time.perf_counter()
    models = tuple(uncertainty.vertices())
    # modes that no controller moves make the full polytope infeasible whatever the reduction
    preflight = diagnose(models, specification)
    if preflight.blocking:
        return DesignResult(name, specification, None, None, (), "infeasible",
                            "infeasible before any LMI: no controller from this input and "
                            "output can move " + "; ".join(m.describe() for m in
                                                          preflight.blocking[:5])
                            + ". " + " ".join(preflight.advice),
                            {"route": "reduce-design-certify", "failed_stage": "pre-flight",
                             "preflight": preflight.as_dict()})
    reduction = reduce_polytope(models, order, method)
    inner_spec = replace(specification, min_damping_ratio=min(
        specification.min_damping_ratio + design_margin, 0.99))
    diagnostics = {"route": "reduce-design-certify", "n_states": models[0].n_states,
                   "n_vertices": len(models), "design_order": reduction.order,
                   "requested_design_order": int(order), "model_reduction": method,
                   "reduction_time_s": reduction.time_s,
                   "kept_modes": [[lam.real, lam.imag, why] for lam, why in reduction.kept],
                   "design_min_damping_ratio": inner_spec.min_damping_ratio}
    # every message names the true order, and why it is below the one asked for
    note = f"; {reduction.note}" if reduction.note else ""
    if reduction.note:
        diagnostics["design_order_note"] = reduction.note
    t0 = time.perf_counter()
    inner = design(reduction.models, inner_spec)
    diagnostics["design_time_s"] = time.perf_counter() - t0
    diagnostics["reduced_design"] = dict(inner.diagnostics)
    if inner.controller is None:
        diagnostics["wall_time_s"] = time.perf_counter() - start
        return DesignResult(name, specification, None, inner.certificate, inner.stages,
                            inner.status, f"design on the reduced polytope (order "
                            f"{reduction.order}, {method}{note}) failed: {inner.message}",
                            diagnostics)
    controller = inner.controller
    if controller_order is not None and controller_order < controller.order:
        if controller_reducer is None:
            raise ValueError("controller_order needs a controller_reducer")
        controller = controller_reducer.reduce(controller, controller_order).controller
    controller = LinearModel(controller.A, controller.B, controller.C, controller.D,
                             state_names=tuple(f"xc{k}" for k in range(controller.order)),
                             input_names=controller.input_names,
                             output_names=controller.output_names, name=name,
                             metadata={**dict(inner.controller.metadata),
                                       "design_order": reduction.order,
                                       "model_reduction": method})
    t0 = time.perf_counter()
    checked = certify_on_polytope(controller, uncertainty, specification, backend,
                                  interior_samples=interior_samples, seed=seed)
    diagnostics["certification_time_s"] = time.perf_counter() - t0
    diagnostics["controller_order"] = controller.order
    by_kind = {}
    for point in checked.points:
        by_kind.setdefault(point.kind, []).append(point.min_damping_ratio)
    diagnostics["min_damping_ratio_by_kind"] = {k: min(v) for k, v in by_kind.items()}
    diagnostics["certificate_message"] = checked.certificate.message
    # the certificate is this controller's verdict on the full polytope: the verification
    # stage reuses it instead of solving the same LMI again
    diagnostics["certificate_is_verification"] = True
    diagnostics["wall_time_s"] = time.perf_counter() - start
    n_points = len(checked.points)
    if not checked.meets_specification and checked.all_points_in_region:
        # kept: it meets the specification by exact eigenvalues at every checked model; the
        # missing certificate is reported, the controller is not thrown away
        diagnostics["verdict"] = VERDICT_UNCERTIFIED
        diagnostics["certified"] = False
        message = (f"the order-{controller.order} controller designed on the reduced polytope "
                   f"(order {reduction.order}, {method}{note}) meets the specification at "
                   f"{n_points} models ({_counts(by_kind)}) by exact eigenvalues (minimum "
                   f"damping {checked.min_damping_ratio:.2%}); no LMI certificate on the "
                   f"{models[0].n_states}-state polytope: {checked.certificate.message}")
        return DesignResult(name, specification, controller, checked.certificate,
                            inner.stages, "feasible", message, diagnostics)
    if not checked.meets_specification:
        diagnostics["uncertified_min_damping_ratio"] = checked.min_damping_ratio
        outside = [p.name for p in checked.points if not p.in_region]
        message = (f"the order-{controller.order} controller designed on the reduced polytope "
                   f"(order {reduction.order}, {method}{note}) misses the specification on the "
                   f"full-order polytope ({models[0].n_states} states): outside the region at "
                   f"{', '.join(outside[:5])}" + (f" and {len(outside) - 5} more"
                                                   if len(outside) > 5 else "")
                   + f" (minimum damping {checked.min_damping_ratio:.2%}); "
                   f"{checked.certificate.message}; try a larger design_order or a "
                   "design_margin")
        return DesignResult(name, specification, None, checked.certificate, inner.stages,
                            "infeasible", message, diagnostics)
    diagnostics["verdict"] = VERDICT_CERTIFIED
    diagnostics["certified"] = True
    return DesignResult(name, specification, controller, checked.certificate, inner.stages,
                        "feasible", f"designed at order {reduction.order} ({method}{note}), "
                        f"controller of order {controller.order} certified on the "
                        f"{models[0].n_states}-state polytope ({checked.certificate.condition})",
                        diagnostics)


#: The verdicts of :func:`reduce_then_design` (``diagnostics["verdict"]``).
VERDICT_CERTIFIED = "certified"
VERDICT_UNCERTIFIED = "meets the specification; no LMI certificate"


def _counts(by_kind) -> str:
    names = {"vertex": "vertices", "interior": "interior samples",
             "operating-point": "operating points"}
    return ", ".join(f"{len(v)} {names.get(k, k)}" for k, v in by_kind.items())


def _fallback_methods(order: int) -> tuple[str, ...]:
    """The certificate tests after the structured modal one, none of them a repeat: the dense
    balanced and dense modal LMIs for small closed loops, the dense modal one up to
    :data:`~tcscframe.analysis.verification.DENSE_FALLBACK_ORDER` states, none above."""
    from ..analysis.verification import DENSE_FALLBACK_ORDER, DENSE_FIRST_ORDER

    if order <= DENSE_FIRST_ORDER:
        return ("balanced", "modal-dense")
    return ("modal-dense",) if order <= DENSE_FALLBACK_ORDER else ()


def certify_on_polytope(controller, uncertainty, specification: Specification, backend, *,
                        interior_samples: int = 50, seed: int = 0):
    """Eigenvalues at the vertices and ``interior_samples`` interior points, once; the
    structured modal certificate (fast at any size), then, only when every checked point is in
    the region and it failed, each other test of :func:`_fallback_methods` once (one model:
    the exact eigenvalue test). Every test runs at most once."""
    from dataclasses import replace as _replace

    from ..analysis.verification import _both, quadratic_d_stability, verify
    from ..lti.loops import closed_loop

    models = tuple(uncertainty.vertices())
    checked = verify(controller, uncertainty, specification, backend,
                     interior_samples=interior_samples, seed=seed,
                     method="modal-blocks" if len(models) > 1 else "auto")
    if checked.meets_specification or not checked.all_points_in_region or len(models) == 1:
        return checked
    loops = [closed_loop(v, controller) for v in models]
    certificate = checked.certificate
    for method in _fallback_methods(loops[0].n_states):
        attempt = quadratic_d_stability(loops, specification, backend, method=method)
        if attempt.feasible:
            return _replace(checked, certificate=attempt)
        certificate = _both(certificate, attempt)
    return _replace(checked, certificate=certificate)


__all__ = ["METHODS", "PolytopeReduction", "ReducedOrderWarning", "RequiredOrder",
           "VERDICT_CERTIFIED", "VERDICT_UNCERTIFIED", "certify_on_polytope",
           "modal_reduced_order", "reduce_polytope",
           "reduce_then_design", "required_design_order", "reduced_vertices_keep_modes"]
