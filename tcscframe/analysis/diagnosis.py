"""Pre-flight diagnosis of a design problem, in milliseconds, before any LMI is posed.

For every vertex of a polytope and every mode outside a design stage's region (stage 1 aims at
``zeta_1``, stage 2 and the specification at ``zeta_0``), the normalised PBH measures from the
chosen input and output:

- controllability ``c = |w^H B| / (|w| |B|)`` (``w`` the left eigenvector): the cosine of the
  angle between ``w`` and the range of ``B``; ``c = 0`` is the Popov-Belevitch-Hautus rank test
  failing (Hautus 1969), a mode that no feedback from this input can move;
- observability ``o = |C v| / (|C| |v|)`` (``v`` the right eigenvector), its dual;
- the residue ``|C v w^H B| / |w^H v|`` (model units), the first-order speed at which an output
  feedback gain moves the mode (Pagola, Perez-Arriaga & Verghese 1989);
- the dominant states (largest participation factors, Perez-Arriaga, Verghese & Schweppe 1982).

The measures are taken in the common balanced, time-scaled coordinates of the design
(:func:`tcscframe.lti.scaling.scale_models`), so they mean the same thing as for the LMIs.

From them :func:`diagnose` suggests the stage-1 damping ratio. The state feedback
of stage 1 must place *every* mode of every vertex in the sector ``zeta >= zeta_1``; a mode that
is weakly controllable can only be moved a little with gains the LMI allows. The rule (a
calibration, documented in ``docs/scaling.md``): a mode whose controllability is a fraction
``rho`` of that of the best-controllable mode that must move at its vertex is assumed movable
by ``boost * rho / (1 - rho)`` in damping ratio; ``zeta_1`` is the default ``zeta_0 + boost``
capped by ``zeta_k + boost * rho_k / (1 - rho_k)`` over such modes and never below ``zeta_0``.
On the paper's design polytope nothing caps it (0.10); on the full four-machine model the
area-2 local mode of case 2 (5.8 %, rho = 0.29) caps it at 7.8 %. ``dstab-lmi`` tries
``zeta_0 + boost`` first and this suggestion only when that fails, so that every design that
was feasible before is unchanged (the suggestion is a calibration, not a proof: on the
``zeta_0 = 8 %`` paper variant it caps 13 % at 11.4 % although 13 % is feasible).

Modes outside the specification's region that are numerically uncontrollable or unobservable
(measure below ``STRUCTURAL_TOLERANCE``) block any design: :attr:`PreflightReport.blocking`
names them, by frequency, damping and dominant states, with what to do. A rigid-body or
reference mode of a multimachine model (recognised from the model's structure by
:mod:`tcscframe.analysis.rigid_body`, not by its size) is reported as such, with the
transformation that removes it (:func:`remove_reference_mode`); it blocks only when it is
uncontrollable or unobservable as well, and it is never named among a stage's hardest modes.

References
----------
M. L. J. Hautus, "Controllability and observability conditions of linear autonomous systems",
Indagationes Mathematicae 31 (1969) 443-448.
I. J. Perez-Arriaga, G. C. Verghese, F. C. Schweppe, "Selective modal analysis with applications
to electric power systems", IEEE Trans. PAS 101 (1982) 3117-3134.
F. L. Pagola, I. J. Perez-Arriaga, G. C. Verghese, "On sensitivities, residues and
participations: applications to oscillatory stability analysis and control", IEEE Trans. Power
Systems 4 (1989) 278-285.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ..lti.scaling import scale_models
from .rigid_body import rigid_body_mask
from ..types import LinearModel, Specification, damping_ratio

#: Normalised PBH measure below which a mode counts as uncontrollable (unobservable): no gain
#: the LMIs can find moves it. Well above round-off of ``eig`` on balanced models (1e-13).
STRUCTURAL_TOLERANCE = 1e-6



@dataclass(frozen=True)
class ModeDiagnosis:
    """One mode of one vertex outside a stage's region.

    Parameters
    ----------
    vertex : str
    eigenvalue : complex
        rad/s (original time scale).
    frequency_hz, damping_ratio : float
    controllability, observability : float
        Normalised PBH measures in [0, 1] (balanced coordinates).
    residue : float
        ``max |C v w^H B / w^H v|`` over the input-output pairs (model units, 1/s).
    relative_controllability : float
        ``controllability`` over the largest one among the modes of this vertex that stage 1
        must move (1 for the best-controllable).
    dominant_states : tuple of str
        The three states with the largest participation.
    outside : tuple of str
        ``"stage-1"`` and/or ``"specification"``.
    rigid_body : bool
        A rigid-body / reference mode, recognised from the model's structure
        (:func:`tcscframe.analysis.rigid_body.rigid_body_modes`), not from its size.
    """

    vertex: str
    eigenvalue: complex
    frequency_hz: float
    damping_ratio: float
    controllability: float
    observability: float
    residue: float
    relative_controllability: float
    dominant_states: tuple[str, ...]
    outside: tuple[str, ...]
    rigid_body: bool = False

    @property
    def structurally_fixed(self) -> bool:
        """Uncontrollable or unobservable to :data:`STRUCTURAL_TOLERANCE`: no controller
        from this input and output moves it."""
        return min(self.controllability, self.observability) < STRUCTURAL_TOLERANCE

    def describe(self) -> str:
        kind = "rigid-body/reference-angle mode " if self.rigid_body else ""
        return (f"{kind}{self.vertex}: {self.eigenvalue.real:.4g}{self.eigenvalue.imag:+.4g}j "
                f"({self.frequency_hz:.3f} Hz, damping {self.damping_ratio:.2%}; "
                f"controllability {self.controllability:.2g}, observability "
                f"{self.observability:.2g}; states {', '.join(self.dominant_states)})")

    def as_dict(self) -> dict:
        return {"vertex": self.vertex, "real": self.eigenvalue.real,
                "imag": self.eigenvalue.imag, "frequency_hz": self.frequency_hz,
                "damping_ratio": self.damping_ratio, "controllability": self.controllability,
                "observability": self.observability, "residue": self.residue,
                "relative_controllability": self.relative_controllability,
                "dominant_states": list(self.dominant_states), "outside": list(self.outside),
                "rigid_body": self.rigid_body, "structurally_fixed": self.structurally_fixed}


@dataclass(frozen=True)
class PreflightReport:
    """What :func:`diagnose` found.

    Parameters
    ----------
    modes : tuple of ModeDiagnosis
        Every mode of every vertex outside the stage-1 region or the specification's.
    stage1_damping_ratio : float
        The stage-1 damping ratio to use (the requested one, or the automatic choice).
    stage1_cap : float or None
        The automatic rule's cap (``None``: nothing caps the default).
    capping : tuple of ModeDiagnosis
        The modes that set the cap (at most five, the lowest caps first).
    blocking : tuple of ModeDiagnosis
        Modes outside the specification that no controller can move: the design is infeasible.
    advice : tuple of str
    time_s : float
    """

    modes: tuple[ModeDiagnosis, ...]
    stage1_damping_ratio: float
    stage1_cap: float | None
    capping: tuple[ModeDiagnosis, ...] = ()
    blocking: tuple[ModeDiagnosis, ...] = ()
    advice: tuple[str, ...] = ()
    time_s: float = 0.0
    automatic: bool = True

    @property
    def feasible_in_principle(self) -> bool:
        return not self.blocking

    def hardest_modes(self, stage: str, count: int = 3) -> tuple[ModeDiagnosis, ...]:
        """The ``count`` modes outside ``stage``'s region (``"stage-1"`` or
        ``"specification"``) that are hardest to move: smallest controllability for stage 1,
        smallest ``min(controllability, observability)`` for the output-feedback stage."""
        inside = [m for m in self.modes if stage in m.outside and not m.rigid_body]
        key = (lambda m: m.controllability) if stage == "stage-1" else \
            (lambda m: min(m.controllability, m.observability))
        return tuple(sorted(inside, key=key)[:count])

    def summary(self) -> str:
        lines = [f"pre-flight ({self.time_s * 1e3:.1f} ms): stage-1 damping allowed "
                 f"{self.stage1_damping_ratio:.3g}"
                 + (" (automatic" + (f", capped by {len(self.capping)} weakly controllable "
                                     f"mode(s))" if self.capping else ")")
                    if self.automatic else " (as given)")]
        lines += [f"  blocking: {m.describe()}" for m in self.blocking]
        lines += [f"  caps stage 1: {m.describe()}" for m in self.capping]
        lines += [f"  advice: {a}" for a in self.advice]
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {"stage1_damping_ratio": self.stage1_damping_ratio,
                "stage1_cap": self.stage1_cap, "automatic": self.automatic,
                "time_s": self.time_s, "modes": [m.as_dict() for m in self.modes],
                "capping": [m.as_dict() for m in self.capping],
                "blocking": [m.as_dict() for m in self.blocking], "advice": list(self.advice)}


def modal_measures(A: np.ndarray, B: np.ndarray, C: np.ndarray, input_scale=None,
                   output_scale=None):
    """``(eigenvalues, controllability, observability, residue, participation)`` of one model
    (participation ``[state, mode]`` normalised to sum 1 per mode).

    ``input_scale`` and ``output_scale`` (``Su``, ``Sy``, default ones) are those of a scaled
    model (:class:`tcscframe.lti.scaling.PolytopeScaling`, ``u = Su u_s``, ``y = Sy y_s``):
    the residue of the pair ``(i, j)`` is then returned in the original signals' units,
    ``Sy_i R_ij / Su_j``. The residue is invariant under a state similarity, so the state
    balancing needs no undoing; the time scaling (a factor ``w``) is the caller's."""
    eigenvalues, left, right = sla.eig(A, left=True, right=True)
    norm_b = max(np.linalg.norm(B), np.finfo(float).tiny)
    norm_c = max(np.linalg.norm(C), np.finfo(float).tiny)
    wB = left.conj().T @ B                          # (modes, inputs)
    Cv = C @ right                                  # (outputs, modes)
    w_norm = np.linalg.norm(left, axis=0)
    v_norm = np.linalg.norm(right, axis=0)
    controllability = np.linalg.norm(wB, axis=1) / (w_norm * norm_b)
    observability = np.linalg.norm(Cv, axis=0) / (v_norm * norm_c)
    wv = np.einsum("ij,ij->j", left.conj(), right)
    scale = np.where(np.abs(wv) > 0, np.abs(wv), np.finfo(float).tiny)
    # the pairs' residues are compared in the original signals' units, not the scaled ones
    ratio = np.outer(np.ones(C.shape[0]) if output_scale is None else output_scale,
                     1.0 / (np.ones(B.shape[1]) if input_scale is None else input_scale))
    residue = np.array([np.max(np.abs(np.outer(Cv[:, k], wB[k])) * ratio) / scale[k]
                        for k in range(len(eigenvalues))])
    products = np.abs(left.conj() * right)
    totals = products.sum(axis=0)
    participation = products / np.where(totals > 0, totals, 1.0)
    return eigenvalues, controllability, observability, residue, participation


def diagnose(models: Sequence[LinearModel], specification: Specification, *,
             stage1_damping_ratio: float | None = None, boost: float = 0.05,
             balance: bool = True) -> PreflightReport:
    """Diagnose the design of a controller for ``models`` (vertices of a polytope).

    Parameters
    ----------
    models : sequence of LinearModel
    specification : Specification
        The target region (``zeta_0``).
    stage1_damping_ratio : float, optional
        Given: used as is (the report still lists what lies outside it). ``None``: chosen by the
        rule of the module docstring from ``zeta_0 + boost``.
    boost : float
        The default stage-1 boost over ``zeta_0`` (``dstab-lmi``'s ``stage1_damping_boost``).
    balance : bool
        Measure in the design's balanced coordinates (recommended).

    Returns
    -------
    PreflightReport
    """
    start = time.perf_counter()
    models = tuple(models)
    zeta0 = specification.min_damping_ratio
    default = min(zeta0 + boost, 0.99)
    target = default if stage1_damping_ratio is None else stage1_damping_ratio
    scaling, matrices = scale_models(models, balance)
    frequency = scaling.frequency
    found: list[ModeDiagnosis] = []
    caps: list[tuple[float, ModeDiagnosis]] = []
    for model, (A, B, C) in zip(models, matrices):
        eigenvalues, ctrb, obsv, residue, participation = modal_measures(
            A, B, C, scaling.input, scaling.output)
        eigenvalues = eigenvalues * frequency
        zeta = damping_ratio(eigenvalues)
        # recognised from the model's structure (equal-angle / speed-drift directions), not
        # from the size of the eigenvalue (tcscframe.analysis.rigid_body)
        rigid = rigid_body_mask(model, eigenvalues)
        # near-zero real eigenvalues have no meaningful damping ratio: outside every sector
        zeta = np.where(rigid, -1.0, zeta)
        needs_moving = (zeta < target) & (eigenvalues.imag >= 0)
        best = float(np.max(ctrb[needs_moving & ~rigid], initial=0.0)) or 1.0
        for k in np.flatnonzero((zeta < max(target, zeta0)) & (eigenvalues.imag >= 0)):
            outside = tuple(name for name, level in (("stage-1", target),
                                                     ("specification", zeta0))
                            if zeta[k] < level)
            order = np.argsort(-participation[:, k])[:3]
            mode = ModeDiagnosis(
                model.name, complex(eigenvalues[k]), abs(eigenvalues[k].imag) / (2 * np.pi),
                float(zeta[k]), float(ctrb[k]), float(obsv[k]), float(residue[k] * frequency),
                float(ctrb[k] / best), tuple(model.state_names[j] for j in order), outside,
                bool(rigid[k]))
            found.append(mode)
            if "stage-1" in outside and not rigid[k]:
                rho = min(mode.relative_controllability, 1.0)
                if rho < 1.0:
                    caps.append((float(zeta[k]) + boost * rho / (1.0 - rho), mode))
    # a rigid-body mode blocks only when it is uncontrollable or unobservable (the usual case
    # for an absolute angle seen through powers or speed differences); a controllable and
    # observable one is moved by the controller like any other (the pst-kundur PSS case)
    blocking = tuple(m for m in found if "specification" in m.outside and m.structurally_fixed)
    cap, capping = None, ()
    if caps:
        cap = min(c for c, _m in caps)
        capping = tuple(m for c, m in sorted(caps, key=lambda cm: cm[0]) if c < default)[:5]
        if cap >= default:
            cap, capping = None, ()
    chosen = target
    if stage1_damping_ratio is None and cap is not None:
        chosen = max(zeta0, min(default, cap))
    advice = _advice(found, blocking, capping, chosen, zeta0)
    return PreflightReport(tuple(found), float(chosen), cap, capping, blocking, advice,
                           time.perf_counter() - start, stage1_damping_ratio is None)


def _advice(found, blocking, capping, chosen, zeta0) -> tuple[str, ...]:
    advice = []
    if any(m.rigid_body for m in found):
        advice.append("a rigid-body / reference mode (equal-angle or speed-drift direction, "
                      "recognised from the model's structure) lies outside every sector: the "
                      "uncertainty sets remove it (remove_reference_mode: auto, the default, "
                      "when no controller moves it; true always), or give the model in "
                      "relative angles")
    fixed = [m for m in blocking if not m.rigid_body]
    if fixed:
        advice.append(f"{len(fixed)} mode(s) below zeta_0 = {zeta0:g} cannot be moved from "
                      "this input and output (PBH measure < "
                      f"{STRUCTURAL_TOLERANCE:g}): change the input or the output signal, or "
                      "lower zeta_0 below their damping")
    if capping:
        advice.append(f"weakly controllable modes allow stage 1 about {chosen:.3g} rather "
                      "than zeta_0 + boost: dstab-lmi retries stage 1 there when zeta_0 + "
                      "boost fails (stage1_min_damping_ratio sets it by hand)")
    return tuple(advice)


# --------------------------------------------------------------------------------------------
# The rigid-body / reference-angle mode
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ReferenceModeRemoval:
    """The result of :func:`remove_reference_mode`.

    ``z = P x`` are the new states (``n - r``); ``x = R z + V zeta`` with ``V`` the ``r``
    removed directions (``directions``, one per column: the equal-angle and/or speed-drift
    direction of :func:`tcscframe.analysis.rigid_body.rigid_body_modes`); ``residuals`` are
    ``|A_i V - V H_i| / |A_i|`` (the directions' invariance) and ``|C_i V| / |C_i|`` per vertex
    (0: the removal is exact).
    """

    models: tuple[LinearModel, ...]
    directions: np.ndarray
    reference_states: tuple[str, ...]
    P: np.ndarray
    R: np.ndarray
    residuals: dict = field(default_factory=dict)
    kinds: tuple[str, ...] = ()

    @property
    def direction(self) -> np.ndarray:
        """The first removed direction (the equal-angle one when there is one)."""
        return self.directions[:, 0]

    @property
    def reference_state(self) -> str:
        return self.reference_states[0]


def _reference_rows(V, names, reference_state):
    """One reference state per direction, ``V[refs]`` well conditioned: the given one first,
    then greedily the largest entry of what each direction has left (Gaussian elimination)."""
    V = V.copy()
    refs = []
    for k in range(V.shape[1]):
        if k == 0 and reference_state is not None:
            r = names.index(reference_state)
        else:
            r = int(np.argmax(np.abs(V[:, k])))
        refs.append(r)
        V[:, k] /= V[r, k]
        for j in range(k + 1, V.shape[1]):
            V[:, j] -= V[r, j] * V[:, k]
    return refs


def _relative_name(name, coefficients, reference_names):
    terms = []
    for c, ref in zip(coefficients, reference_names):
        if abs(c) < 1e-9:
            continue
        terms.append(f"-{ref}" if abs(c - 1.0) < 1e-6 else f"-{c:.4g}*{ref}")
    return name + "".join(terms)


def remove_reference_mode(models: Sequence[LinearModel], reference_state: str | None = None,
                          ) -> ReferenceModeRemoval:
    """Remove the rigid-body (reference) modes of every vertex with one transformation.

    The absolute angle of a multimachine model is not determined by the network (it depends on
    angle differences only), so ``A v_a = 0`` for the direction ``v_a`` that moves every rotor
    angle alike, at every operating point; with constant mechanical power and no speed damping
    a common speed offset ``v_s`` only makes the angles drift together (``A v_s = omega_0
    v_a``, or 0 with relative angles). These directions ``V`` are found from the model's
    structure on the mean vertex (:func:`tcscframe.analysis.rigid_body.rigid_body_modes`;
    when it finds none, the null vector of the mean ``A``). With one reference state per
    direction (``reference_state`` for the first, default its largest entry),
    ``z = x_keep - V_keep V_ref^{-1} x_ref`` (angles and speeds relative to the reference
    machine) gives ``z' = P A R z + P B u``, ``y = C R z``, exactly when ``span V`` is
    invariant under every ``A`` and ``C V = 0``; the residuals say how far that holds (a speed
    output sees the speed drift: that steady component is what is dropped).

    Returns
    -------
    ReferenceModeRemoval
    """
    from .rigid_body import rigid_body_modes

    models = tuple(models)
    mean = LinearModel(sum(m.A for m in models) / len(models), models[0].B, models[0].C,
                       models[0].D, state_names=models[0].state_names)
    found = rigid_body_modes(mean)
    if found:
        V, kinds = np.array(found.directions), found.kinds
    else:
        V, kinds = np.linalg.svd(mean.A)[2][-1][:, None], ("null-space",)
    names = list(models[0].state_names)
    if reference_state is not None and abs(V[names.index(reference_state), 0]) < 1e-9:
        raise ValueError(f"reference state {reference_state!r} does not move in the "
                         f"{kinds[0]} direction")
    refs = _reference_rows(V, names, reference_state)
    n = len(names)
    keep = [j for j in range(n) if j not in refs]
    M = V[keep] @ np.linalg.inv(V[refs])           # z = x_keep - M x_refs
    eye = np.eye(n)
    P = eye[keep] - M @ eye[refs]
    R = eye[:, keep]
    reference_names = [names[r] for r in refs]
    new_names = [_relative_name(names[j], M[i], reference_names) for i, j in enumerate(keep)]
    Q = np.linalg.qr(V)[0]
    out, residuals = [], {}
    for m in models:
        AQ = m.A @ Q
        residuals[m.name] = {
            "A": float(np.linalg.norm(AQ - Q @ (Q.T @ AQ)) / max(np.linalg.norm(m.A), 1e-300)),
            "C": float(np.linalg.norm(m.C @ Q) / max(np.linalg.norm(m.C), 1e-300))}
        out.append(LinearModel(P @ m.A @ R, P @ m.B, m.C @ R, m.D, state_names=new_names,
                               input_names=m.input_names, output_names=m.output_names,
                               name=m.name, metadata={**dict(m.metadata),
                                                      "rigid_body_removed": list(kinds)}))
    return ReferenceModeRemoval(tuple(out), V, tuple(reference_names), P, R, residuals,
                                tuple(kinds))


__all__ = ["ModeDiagnosis", "PreflightReport", "ReferenceModeRemoval", "STRUCTURAL_TOLERANCE",
           "diagnose", "modal_measures", "remove_reference_mode"]
