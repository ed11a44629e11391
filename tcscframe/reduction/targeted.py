"""The engineer's specification through the LMI route: design on the target modes, certify the
floor on the full closed loop.

One LMI region for every closed-loop pole cannot express "the target modes at ``zeta_t``, every
other mode no worse than it was": a mode that no actuator reaches, below ``zeta_t`` in open loop,
makes every such design infeasible. The targeted route splits the claim in two
(``docs/specification.md``, ``docs/lmi-synthesis.md`` §9):

1. :func:`target_projection`: one Petrov-Galerkin projection ``(V, W)`` of every vertex onto the
   modal subspace of the mean vertex's **target** modes (and, optionally, the most dominant
   other modes already at the design damping: actuator, washout), as in
   :func:`tcscframe.reduction.reduced_design.reduce_polytope`. Any synthesiser designs on that
   small polytope for the targets' damping; its certificate is about the design model only.
2. :func:`targeted_regions` sets the **floor** cone ``zeta >= zeta_c``: the lowest damping ratio
   the specification allows any closed-loop pole of any vertex (the requirement of every judged
   mode, ``open loop - delta`` for every other open-loop pole, the floor of the controller's own
   modes). :func:`certify_floor` proves, with one Lyapunov matrix for the closed loops of every
   vertex (the quadratic D-stability test, Chilali & Gahinet 1996), that **every pole of every
   closed loop of the convex hull** lies in that cone: nothing unstable, nothing below the
   floor, whatever the neglected modes do. The closed loop of a fixed controller is affine in
   the plant's ``(A, B, C)``, so the vertices' closed loops span the hull's.
3. The per-mode claims (each target at its damping, each other mode within ``delta`` of its open
   loop) are checked by exact eigenvalues at every vertex
   (:func:`tcscframe.analysis.targets.check_specification`); the synthesiser returns no
   controller when they fail. They are not certified between the vertices: an LMI region
   certifies a set of poles only through an invariant subspace, which the coupling of the
   target and other modes through the controller does not preserve.

A mode the input does not reach (``W_o^T B = 0``) or the output does not see is, exactly,
not moved by any controller: the closed loop is block triangular in modal coordinates.

References
----------
M. Chilali, P. Gahinet, "H-infinity design with pole placement constraints: an LMI approach",
IEEE Trans. Automatic Control 41(3), 1996.
I. J. Perez-Arriaga, G. C. Verghese, F. C. Schweppe, "Selective modal analysis with applications
to electric power systems", IEEE Trans. PAS 101 (1982) 3117-3134.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..analysis.modal_lmi import real_modal_basis
from ..analysis.rigid_body import rigid_body_mask
from ..analysis.targets import (EngineerSpecification, ModeInfo, classify_modes,
                                mode_requirement)
from ..errors import ModelError
from ..lti.loops import closed_loop
from ..types import Certificate, LinearModel, Specification, damping_ratio
from .reduced_design import PolytopeReduction, _project


@dataclass(frozen=True)
class TargetedRegions:
    """The two regions of the targeted route (module docstring).

    Parameters
    ----------
    target : Specification
        The design region of the target modes: the strictest target damping ratio and decay
        rate (1/s).
    floor : Specification
        The cone ``zeta >= zeta_c`` every closed-loop pole of every vertex must lie in.
    floor_reason : str
        Which mode (or the controller's own modes) sets ``zeta_c``, at which vertex.
    target_modes : tuple of ModeInfo
        The mean vertex's target modes.
    """

    target: Specification
    floor: Specification
    floor_reason: str
    target_modes: tuple[ModeInfo, ...]


def _mean_model(models: Sequence[LinearModel]) -> LinearModel:
    first = models[0]
    return first.replace(A=sum(m.A for m in models) / len(models),
                         B=sum(m.B for m in models) / len(models),
                         C=sum(m.C for m in models) / len(models), name="mean vertex")


def _targets_of(model: LinearModel, spec: EngineerSpecification) -> list[ModeInfo]:
    modes = classify_modes(model, spec.band_hz, spec.area_share, spec.machine_share)
    return [m for m in modes if any(t.selector.selects(m) for t in spec.targets)]


def targeted_regions(models: Sequence[LinearModel],
                     spec: EngineerSpecification) -> TargetedRegions:
    """The design region of the targets and the floor cone of the whole closed loop.

    Raises
    ------
    ModelError
        When a vertex has rigid-body modes (no cone holds a pole at the origin: remove the
        reference mode first, :func:`tcscframe.analysis.remove_reference_mode`).
    """
    models = tuple(models)
    floor = (spec.others_floor if spec.others_floor is not None else
             min(t.min_damping_ratio for t in spec.targets), "the controller's own modes")
    requirements = [floor]
    for model in models:
        eigenvalues = np.linalg.eigvals(model.A)
        if rigid_body_mask(model, eigenvalues).any():
            raise ModelError(f"model {model.name!r} has rigid-body modes: the targeted LMI "
                             "route needs them removed (remove_reference_mode)")
        judged = classify_modes(model, spec.band_hz, spec.area_share, spec.machine_share)
        taken = set()
        for mode in judged:
            role, need, _decay = mode_requirement(mode, spec)
            requirements.append((need, f"{role} mode {mode.frequency_hz:.3f} Hz "
                                       f"({mode.damping_ratio:.2%} open loop) at {model.name}"))
            taken.add(int(np.argmin(np.abs(eigenvalues - mode.eigenvalue))))
        for k, lam in enumerate(eigenvalues):
            if k in taken or lam.imag < 0:
                continue
            zeta = float(damping_ratio([lam])[0])
            requirements.append((zeta - spec.others_max_loss,
                                 f"open-loop pole {lam.real:.4g}{lam.imag:+.4g}j "
                                 f"({zeta:.2%}) at {model.name}"))
    zeta_c, reason = min(requirements, key=lambda r: r[0])
    strictest = max(spec.targets, key=lambda t: t.min_damping_ratio)
    decay = max((t.min_decay_rate for t in spec.targets if t.min_decay_rate), default=None)
    return TargetedRegions(Specification(strictest.min_damping_ratio, decay),
                           Specification(max(0.0, float(zeta_c))), reason,
                           tuple(_targets_of(_mean_model(models), spec)))


def target_projection(models: Sequence[LinearModel], spec: EngineerSpecification, *,
                      keep_dominant: int = 0, design_damping: float = 0.0
                      ) -> PolytopeReduction:
    """Every vertex projected onto the modal subspace of the mean vertex's target modes.

    Parameters
    ----------
    models : sequence of LinearModel
        The vertices.
    spec : EngineerSpecification
    keep_dominant : int
        Also keep this many of the other modes of the mean vertex (a complex pair counts once)
        that are already damped at ``design_damping`` or more, the most dominant first
        (``|residue| / |Re lambda|``, Rommes & Martins 2006): the actuator's and washout's
        poles, whose phase the design should see. Modes below ``design_damping`` are never
        added: the design would have to move them.
    design_damping : float

    Returns
    -------
    PolytopeReduction
        ``method="target-modes"``; ``kept`` names each kept mode ``"target"`` or
        ``"dominant"``.

    Raises
    ------
    ModelError
        When no open-loop mode is a target.
    """
    models = tuple(models)
    mean = _mean_model(models)
    basis = real_modal_basis(mean.A)
    targets = _targets_of(mean, spec)
    if not targets:
        raise ModelError("no open-loop mode of the mean vertex is a target of the "
                         "specification (validation.modes targets): nothing to design for")
    chosen = []
    for mode in targets:
        g = int(np.argmin(np.abs(basis.eigenvalues - mode.eigenvalue)))
        if g not in chosen:
            chosen.append(g)
    kept = [(complex(basis.eigenvalues[g]), "target") for g in chosen]
    if keep_dominant:
        B_m, C_m = basis.T_inv @ mean.B, mean.C @ basis.T
        ranked = []
        for g, idx in enumerate(basis.groups):
            lam = basis.eigenvalues[g]
            if g in chosen or float(damping_ratio([lam])[0]) < design_damping:
                continue
            residue = np.linalg.norm(C_m[:, list(idx)]) * np.linalg.norm(B_m[list(idx)])
            ranked.append((-residue / max(abs(lam.real), 1e-12), g))
        for _key, g in sorted(ranked)[:keep_dominant]:
            chosen.append(g)
            kept.append((complex(basis.eigenvalues[g]), "dominant"))
    index = [i for g in chosen for i in basis.groups[g]]
    V, W = basis.T[:, index], basis.T_inv[index].T
    return PolytopeReduction(_project(models, V, W, "target-modes"), V, W, "target-modes",
                             tuple(kept))


def certify_floor(controller: LinearModel, models: Sequence[LinearModel], floor: Specification,
                  backend) -> Certificate:
    """One Lyapunov matrix placing every pole of the closed loops of ``controller`` with every
    vertex (hence with every model of their convex hull) in ``floor``, checked by eigenvalues
    of its blocks: :func:`tcscframe.analysis.verification.quadratic_d_stability` (the dense
    quadratic test for small loops; above
    :data:`~tcscframe.analysis.verification.DENSE_FIRST_ORDER` states the modal LMI with a
    structured Lyapunov matrix, which a 124-state loop needs: the dense one did not finish in
    minutes and took more than 5 GB on the 68-bus polytope; one model: the exact test)."""
    from ..analysis.verification import quadratic_d_stability

    return quadratic_d_stability([closed_loop(m, controller) for m in models], floor, backend)


__all__ = ["TargetedRegions", "certify_floor", "target_projection", "targeted_regions"]
