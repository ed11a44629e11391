"""A posteriori verification of a fixed controller on an uncertainty set.

With the controller fixed, the sector LMI of every vertex's closed loop is an LMI in the
Lyapunov matrix alone (Kuiava, Ramos & Bretas 2007, eq. (18)): one ``X > 0`` with
``Phi(A_cl,i X) < 0`` for every vertex proves that every closed loop of the convex hull keeps its
poles in the region (quadratic D-stability, Chilali & Gahinet 1996). The eigenvalues of every
vertex, of sampled interior points and of any extra operating points back it up, and are the only
evidence when the LMI is not run or fails.

Caveat: the closed loop is affine in the plant matrices only when the controller is strictly
proper (``Dc = 0``) or ``B`` and ``C`` do not both vary; with ``Dc != 0`` the term ``B Dc C`` is
bilinear, the vertex certificate no longer covers the hull exactly, and the certificate's message
says so (the interior samples still test it).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..lmi.regions import certified, region_certificate_margins
from ..lti.loops import closed_loop, closed_loop_state_matrices
from ..types import (Certificate, LinearModel, PointCheck, Specification, VerificationResult,
                     damping_ratio)
from .certificates import AnalysisOptions, named_matrices, quadratic_certificate
from .rigid_body import (named_rigid_body_states, rigid_body_mask, rigid_body_modes,
                         rigid_body_modes_of)


def _point(model: LinearModel, kind: str, specification: Specification) -> PointCheck:
    eigenvalues = np.linalg.eigvals(model.A) if model.n_states else np.zeros(0, complex)
    # rigid-body / reference modes left in the closed loop (recognised from the structure,
    # tcscframe.analysis.rigid_body) are no oscillation: outside every specification
    rigid = rigid_body_modes(model) if model.n_states else None
    return _judged(model.name, kind, eigenvalues, rigid, specification)


def _judged(name: str, kind: str, eigenvalues, rigid, specification) -> PointCheck:
    mask = rigid_body_mask(None, eigenvalues, rigid) if rigid else \
        np.zeros(eigenvalues.shape, bool)
    judged = eigenvalues[~mask]
    zeta = float(np.min(damping_ratio(judged))) if judged.size else np.inf
    return PointCheck(name, kind, eigenvalues, zeta, specification.contains(judged),
                      tuple(complex(lam) for lam in eigenvalues[mask]))


def _closed_loop_points(plants: Sequence[LinearModel], controller: LinearModel, kind: str,
                        specification: Specification) -> list[PointCheck]:
    """:func:`_point` of every plant's closed loop with ``controller``: for plants with common
    signals (interior samples, operating points of one model) the closed loops' state matrices
    and eigenvalues stacked (:func:`tcscframe.lti.loops.closed_loop_state_matrices`, one
    LAPACK call per matrix from one numpy call) and the states' names read once; the same
    numbers as one :func:`_point` per closed loop, to round-off."""
    plants = list(plants)
    if len(plants) < 2 or any(not p.same_signals(plants[0]) for p in plants[1:]):
        return [_point(closed_loop(p, controller), kind, specification) for p in plants]
    matrices = closed_loop_state_matrices(plants, controller)
    if matrices.shape[1] == 0:
        return [_point(closed_loop(p, controller), kind, specification) for p in plants]
    names = plants[0].state_names + tuple(f"controller.{n}" for n in controller.state_names)
    angles, speeds = named_rigid_body_states(names)
    return [_judged(plant.name, kind, eigenvalues,
                    rigid_body_modes_of(A, names, angle_states=angles, speed_states=speeds),
                    specification)
            for plant, A, eigenvalues in zip(plants, matrices, np.linalg.eigvals(matrices))]


def _backend(backend):
    if backend is None or isinstance(backend, str):
        from ..registry import get_registry

        return get_registry().create_backend(backend or "auto")
    return backend


#: Closed-loop orders up to which the dense LMI in diagonally balanced coordinates (the
#: paper's (18) as posed since the first session) is the first test; above it the modal,
#: structured test of :mod:`tcscframe.analysis.modal_lmi` comes first (docs/scaling.md).
DENSE_FIRST_ORDER = 60

#: Closed-loop orders up to which the dense LMI (modal coordinates) is tried when the
#: structured test fails: its dense Schur complement has (N(N+1)/2)^2 entries (N = 100:
#: 200 MB, about 1 min per solve here; N = 130: 580 MB and several minutes).
DENSE_FALLBACK_ORDER = 100

METHODS = ("auto", "balanced", "modal-blocks", "modal-dense", "eigenvalues")


def exact_single_model(closed_loop_model: LinearModel, specification: Specification,
                       ) -> Certificate:
    """For one model, D-stability with a Lyapunov matrix is *equivalent* to every eigenvalue in
    the region (Chilali & Gahinet 1996, Theorem 2.2): the exact test is the eigenvalue test.
    The real-modal ``X = T T^T`` is attached as a Lyapunov matrix when it checks out (it does
    for a diagonalisable matrix), but the verdict is the eigenvalues'."""
    from .modal_lmi import real_modal_basis

    A = np.asarray(closed_loop_model.A, float)
    eigenvalues = np.linalg.eigvals(A)
    inside = specification.contains(eigenvalues)
    zeta = float(np.min(damping_ratio(eigenvalues))) if eigenvalues.size else np.inf
    lyapunov, margins = {}, {}
    try:
        if A.size:  # a loop without states has no basis (and nothing to certify)
            basis = real_modal_basis(A)
            X = basis.T @ basis.T.T
            margins = region_certificate_margins({closed_loop_model.name or "model": A}, X,
                                                 specification, form="X")
            if certified(margins):
                lyapunov = {"X": X}
    except np.linalg.LinAlgError:  # defective: no modal basis; the eigenvalues still decide
        pass
    message = ("certified by the exact test for one model (eigenvalues in the region; "
               f"minimum damping {zeta:.4g})" if inside else
               f"not in the region: the exact test for one model (eigenvalues; minimum "
               f"damping {zeta:.4g}) fails: the specification is violated")
    return Certificate(bool(inside), "exact-eigenvalue-test (one model)", specification,
                       margins, {}, lyapunov, None, message,
                       checked_by=f"the eigenvalues of the one model against the region "
                       f"(exact for one model; minimum damping {zeta:.4g}); no solver")


def quadratic_d_stability(closed_loops: Sequence[LinearModel], specification: Specification,
                          backend=None, *, margin: float = 1e-6, balance: bool = True,
                          method: str = "auto", full_block: int = 30) -> Certificate:
    """The certificate of a fixed controller: the exact test or the LMI, as ``method`` says.

    ``"auto"``: one model -> :func:`exact_single_model`; a closed loop of at most
    :data:`DENSE_FIRST_ORDER` states -> the dense LMI in balanced coordinates (``"balanced"``:
    :func:`tcscframe.analysis.certificates.quadratic_certificate`, the one quadratic test, with
    ``margin`` and ``balance``), then, if that is not certified, the dense LMI in closed-loop
    modal coordinates (better conditioned); larger -> the modal LMI with a structured Lyapunov
    matrix (``"modal-blocks"``, :func:`tcscframe.analysis.modal_lmi.modal_certificate`, full
    block on ``full_block`` critical coordinates), then the dense modal one up to
    :data:`DENSE_FALLBACK_ORDER` states. A failure's message says whether it is numerical
    (solver status, eigenvalue check) or a proof that no such Lyapunov matrix exists.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}")
    closed_loops = list(closed_loops)
    order = closed_loops[0].n_states
    if method == "eigenvalues" or (method == "auto" and len(closed_loops) == 1):
        if len(closed_loops) != 1:
            raise ValueError("the eigenvalue test is exact for one model only")
        return exact_single_model(closed_loops[0], specification)
    backend = _backend(backend)
    matrices = named_matrices(closed_loops)
    if method in ("modal-blocks", "modal-dense"):
        from .modal_lmi import modal_certificate

        return modal_certificate(matrices, specification, backend, margin=margin,
                                 structure="blocks" if method == "modal-blocks" else "full",
                                 full_block=full_block)
    if method == "balanced" or order <= DENSE_FIRST_ORDER:
        first = quadratic_certificate(matrices, specification, backend,
                                      AnalysisOptions(balance=balance, margin=margin))
        if first.feasible or method == "balanced":
            return first
        from .modal_lmi import modal_certificate

        second = modal_certificate(matrices, specification, backend, margin=margin,
                                   structure="full")
        return second if second.feasible else _both(first, second)
    from .modal_lmi import modal_certificate

    first = modal_certificate(matrices, specification, backend, margin=margin,
                              structure="blocks", full_block=full_block)
    if first.feasible or order > DENSE_FALLBACK_ORDER:
        return first
    second = modal_certificate(matrices, specification, backend, margin=margin,
                               structure="full")
    return second if second.feasible else _both(first, second)


def _both(first: Certificate, second: Certificate) -> Certificate:
    """The first failed certificate with the second attempt's verdict appended."""
    from dataclasses import replace

    return replace(first, message=f"{first.message}; then {second.condition}: "
                                  f"{second.message}")


def verify(controller: LinearModel, uncertainty, specification: Specification, backend=None, *,
           interior_samples: int = 200, seed: int = 0,
           extra_models: Sequence[LinearModel] = (),
           margin: float = 1e-6, method: str = "auto") -> VerificationResult:
    """Check ``controller`` on every model of ``uncertainty``.

    Parameters
    ----------
    controller : LinearModel
        Full or reduced; its inputs are plant outputs and its outputs plant inputs (matched by
        name, positive feedback, :func:`tcscframe.lti.loops.closed_loop`).
    uncertainty : UncertaintySet
    specification : Specification
    backend : SolverBackend, str or None
        Backend of the LMI (``"auto"``: the preferred installed one); ``None`` skips the LMI
        (eigenvalue checks only, ``certificate=None``).
    interior_samples : int
        Number of interior points drawn with ``uncertainty.sample(interior_samples, seed)``.
    extra_models : sequence of LinearModel
        Further plants to check by eigenvalues (e.g. intermediate operating points).
    method : str
        Of the certificate (:func:`quadratic_d_stability`); ``"auto"`` uses the exact
        eigenvalue test for one model.

    Returns
    -------
    VerificationResult
        ``certificate`` (``None`` when no backend was given) and one :class:`PointCheck` per
        vertex, interior sample and extra model.
    """
    if interior_samples < 0:
        raise ValueError("interior_samples must be >= 0")
    vertices = tuple(uncertainty.vertices())
    vertex_loops = [closed_loop(v, controller) for v in vertices]
    points = [_point(loop, "vertex", specification) for loop in vertex_loops]
    if interior_samples:
        points += _closed_loop_points(uncertainty.sample(interior_samples, seed), controller,
                                      "interior", specification)
    points += _closed_loop_points(extra_models, controller, "operating-point", specification)
    certificate = None
    if backend is not None:
        certificate = quadratic_d_stability(vertex_loops, specification, backend,
                                            margin=margin, method=method)
        if np.any(controller.D != 0) and _varies(vertices, "B") and _varies(vertices, "C"):
            from dataclasses import replace

            certificate = replace(certificate, message=certificate.message + (
                "; the controller has Dc != 0 and both B and C vary: the closed loop is not "
                "affine in the polytope, so the vertex certificate does not cover the hull "
                "exactly (see the interior samples)"))
    return VerificationResult(certificate, tuple(points), specification)


def _varies(models, attribute) -> bool:
    first = getattr(models[0], attribute)
    return any(not np.array_equal(getattr(m, attribute), first) for m in models[1:])


__all__ = ["DENSE_FALLBACK_ORDER", "DENSE_FIRST_ORDER", "exact_single_model",
           "quadratic_d_stability", "verify"]
