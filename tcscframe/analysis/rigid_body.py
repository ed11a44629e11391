"""Rigid-body and reference modes of a multimachine model, recognised from its structure.

A multimachine model whose network sees angle differences only has two structural modes at or
near zero that no damping controller should (or can) move:

- the **equal-angle mode**: moving every rotor angle alike changes no power, so ``A v_a = 0``
  for the direction ``v_a`` that is 1 on every angle state and 0 elsewhere (absent when the
  angles are taken relative to a reference machine);
- the **speed-drift mode**: with constant mechanical power and no speed damping, a common speed
  offset (``v_s``: 1 on every speed state, plus whatever steady response other states such as
  a PSS washout have) only makes the angles drift together, ``A v_s = omega_0 v_a`` (absolute
  angles: a Jordan chain of the zero eigenvalue) or ``A v_s = 0`` (relative angles).

Rounding or a finite-difference linearisation perturbs the Jordan chain ``[[0, omega_0],
[eps, 0]]`` into the pair ``+-sqrt(eps omega_0)``: ``+-0.0117 1/s`` in PST's exported 68-bus
models for ``eps`` of a few 1e-7. That pair is as small as a genuine slow mode, so its size
says nothing; its *structure* does. :func:`rigid_body_modes` therefore finds the directions,
not small eigenvalues:

1. **From state names** (``*.delta`` / ``*.angle`` and ``*.omega`` / ``*.speed``, or the
   indices given): ``v_a`` is tested as a null vector, and the speed-drift direction is the
   least-squares solution of ``A v = 0`` modulo ``v_a`` with every speed component 1 (the
   other states free). Each direction is accepted when its residual ``|A v| / (|A|_2 |v|)``
   is below :data:`NAMED_TOLERANCE` (1e-5): a structural direction of a model that has one
   misses by round-off or by the linearisation's error (1e-16 for the analytic lineariser,
   about 1e-9 for PST's ``svm_mgen``), one that has none by 1e-3 or more (0.0022 for the equal-
   angle direction of the 68-bus model with a reference machine).
2. **Without names** (a model from another tool given as bare matrices), a documented relative
   criterion: (i) an eigenvalue that is numerically zero, ``|A v| <= KERNEL_TOLERANCE |A|_2
   |v|`` (1e-10); (ii) the two eigenvalues of smallest magnitude (a real pair, or a conjugate
   pair when the chain is perturbed the other way) when their eigenvectors are parallel to within :data:`JORDAN_ANGLE` (1e-3 rad) -- the signature of a perturbed
   Jordan block, which distinct physical modes do not have -- and the pair is small against
   the slowest electromechanical mode (0.1-2.5 Hz), below :data:`BAND_FRACTION` of it.

The modes found are the eigenvalues whose eigenvectors lie closest to the span of the
directions (one per direction). :func:`remove_rigid_body` takes the directions out of every
vertex with one transformation (states relative to reference states, exact when the span is
invariant); verification leaves them out of the specification.

References
----------
P. Kundur, *Power System Stability and Control*, McGraw-Hill, 1994, sec. 12.3 (the zero and
near-zero eigenvalues of the multimachine state matrix).
G. Rogers, *Power System Oscillations*, Kluwer, 2000, sec. 2.3 and 4.2 (the rigid-body modes
of PST's models and their removal).
J. H. Wilkinson, *The Algebraic Eigenvalue Problem*, Oxford, 1965, ch. 2 (a perturbed Jordan
block of size 2 splits as the square root of the perturbation; its eigenvectors stay nearly
parallel).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..types import LinearModel

#: Relative residual ``|A v| / (|A|_2 |v|)`` below which a named structural direction is a
#: null vector (module docstring).
NAMED_TOLERANCE = 1e-5
#: Without names: an eigenvector with ``|A v| / (|A|_2 |v|)`` below this is a numerical zero.
KERNEL_TOLERANCE = 1e-10
#: Without names: two eigenvectors closer than this angle (rad) form a perturbed Jordan block.
JORDAN_ANGLE = 1e-3
#: Without names: the Jordan pair must be below this fraction of the slowest electromechanical
#: mode's magnitude (0.1-2.5 Hz), so a defective fast block is never taken for a rigid body.
BAND_FRACTION = 0.05

ANGLE_STATE = re.compile(r"(^|[._])(delta|angle)$", re.IGNORECASE)
SPEED_STATE = re.compile(r"(^|[._])(omega|speed)$", re.IGNORECASE)


@dataclass(frozen=True)
class RigidBodyModes:
    """The rigid-body / reference modes of one model.

    Parameters
    ----------
    eigenvalues : tuple of complex
        The model's eigenvalues that are rigid-body modes (1/s), one per direction.
    directions : ndarray
        ``(n_states, r)``, one structural direction per column (``r`` = 0, 1 or 2).
    kinds : tuple of str
        ``"equal-angle"``, ``"speed-drift"`` or ``"null-space"`` per direction.
    evidence : str
        ``"state names"`` or ``"null space"`` (the criterion of the module docstring used).
    residuals : tuple of float
        ``|A v| / (|A|_2 |v|)`` per direction (modulo the earlier directions).
    """

    eigenvalues: tuple[complex, ...] = ()
    directions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    kinds: tuple[str, ...] = ()
    evidence: str = ""
    residuals: tuple[float, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.kinds)

    def describe(self) -> str:
        if not self:
            return "no rigid-body mode"
        return ", ".join(f"{kind} {lam.real:+.3g}" + (f"{lam.imag:+.3g}j" if lam.imag else "")
                         for kind, lam in zip(self.kinds, self.eigenvalues)) + \
            f" (from the {self.evidence})"

    def as_dict(self) -> dict:
        return {"eigenvalues": [[lam.real, lam.imag] for lam in self.eigenvalues],
                "kinds": list(self.kinds), "evidence": self.evidence,
                "residuals": list(self.residuals)}


def _indices(names, pattern, given):
    if given is not None:
        return [int(i) for i in given]
    return [j for j, name in enumerate(names) if pattern.search(name)]


def _named_directions(A, angles, speeds, scale):
    n = A.shape[0]
    directions, kinds, residuals = [], [], []
    if angles:
        v_a = np.zeros(n)
        v_a[angles] = 1.0
        residual = np.linalg.norm(A @ v_a) / (scale * np.linalg.norm(v_a))
        if residual <= NAMED_TOLERANCE:
            directions.append(v_a)
            kinds.append("equal-angle")
            residuals.append(float(residual))
    if speeds:
        # A (v_s + Z w) = 0 modulo the angle direction, every speed component 1, the other
        # states free: the steady response of (say) a washout to a common speed offset
        v_s = np.zeros(n)
        v_s[speeds] = 1.0
        free = [j for j in range(n) if j not in set(speeds) | set(angles)]
        project = np.eye(n)
        for d in directions:
            project -= np.outer(d, d) / (d @ d)
        w = np.linalg.lstsq(project @ A[:, free], -project @ (A @ v_s), rcond=None)[0] \
            if free else np.zeros(0)
        v = v_s.copy()
        v[free] = w
        residual = np.linalg.norm(project @ A @ v) / (scale * np.linalg.norm(v))
        if residual <= NAMED_TOLERANCE:
            directions.append(v)
            kinds.append("speed-drift")
            residuals.append(float(residual))
    return directions, kinds, residuals


def _slowest_band_mode(eigenvalues):
    hz = np.abs(eigenvalues.imag) / (2 * np.pi)
    band = np.abs(eigenvalues[(hz >= 0.1) & (hz <= 2.5)])
    return float(np.min(band)) if band.size else float(np.max(np.abs(eigenvalues), initial=0))


def _numerical_directions(A, eigenvalues, vectors, scale):
    order = np.argsort(np.abs(eigenvalues))
    norms = np.linalg.norm(vectors, axis=0)
    kernel = [k for k in order[:2]
              if np.linalg.norm(A @ vectors[:, k]) <= KERNEL_TOLERANCE * scale * norms[k]]
    if kernel:
        return [np.real_if_close(vectors[:, k]).real for k in kernel], ["null-space"] * \
            len(kernel), [float(np.linalg.norm(A @ vectors[:, k]) / (scale * norms[k]))
                          for k in kernel]
    if len(order) < 2:
        return [], [], []
    i, j = order[:2]
    ui, uj = vectors[:, i] / norms[i], vectors[:, j] / norms[j]
    # a real pair, or a conjugate pair (a chain perturbed the other way): parallel eigenvectors
    sine = np.sqrt(max(1.0 - abs(np.vdot(ui, uj)) ** 2, 0.0))
    small = max(abs(eigenvalues[i]), abs(eigenvalues[j])) <= \
        BAND_FRACTION * _slowest_band_mode(eigenvalues)
    if sine > JORDAN_ANGLE or not small:
        return [], [], []
    # the chain's plane: the two leading real directions of the pair's eigenvectors
    q = np.linalg.svd(np.column_stack([ui.real, ui.imag, uj.real, uj.imag]))[0][:, :2]
    residual = np.linalg.norm(A @ q - q @ (q.T @ A @ q)) / scale
    return [q[:, 0], q[:, 1]], ["null-space", "null-space"], [float(residual)] * 2


def rigid_body_modes(model: LinearModel, *, angle_states: Sequence[int] | None = None,
                     speed_states: Sequence[int] | None = None) -> RigidBodyModes:
    """The rigid-body / reference modes of ``model`` (module docstring).

    Parameters
    ----------
    model : LinearModel
    angle_states, speed_states : sequence of int, optional
        Indices of the rotor-angle and speed states; default: the states named ``*.delta`` /
        ``*.angle`` and ``*.omega`` / ``*.speed``. Without either, the numerical criterion.

    Returns
    -------
    RigidBodyModes
        Empty (false) when the model has none.
    """
    A = np.asarray(model.A, float)
    if A.size == 0:
        return RigidBodyModes()
    scale = max(float(np.linalg.norm(A, 2)), np.finfo(float).tiny)
    names = model.state_names
    angles = _indices(names, ANGLE_STATE, angle_states)
    speeds = _indices(names, SPEED_STATE, speed_states)
    eigenvalues, vectors = np.linalg.eig(A)
    if angles or speeds:
        directions, kinds, residuals = _named_directions(A, angles, speeds, scale)
        evidence = "state names"
    else:
        directions, kinds, residuals = _numerical_directions(A, eigenvalues, vectors, scale)
        evidence = "null space"
    if not directions:
        return RigidBodyModes()
    Q = np.linalg.qr(np.column_stack(directions))[0]
    unit = vectors / np.linalg.norm(vectors, axis=0)
    # sine of the angle between each eigenvector and the span of the directions
    sines = np.linalg.norm(unit - Q @ (Q.conj().T @ unit), axis=0)
    chosen = np.argsort(sines)[:len(directions)]
    chosen = chosen[np.argsort(np.abs(eigenvalues[chosen]))]
    return RigidBodyModes(tuple(complex(eigenvalues[k]) for k in chosen),
                          np.column_stack(directions), tuple(kinds), evidence,
                          tuple(residuals))


def rigid_body_mask(model: LinearModel, eigenvalues: np.ndarray,
                    modes: RigidBodyModes | None = None) -> np.ndarray:
    """Boolean mask of ``eigenvalues`` (of ``model``, possibly computed in other coordinates or
    time scale already undone) that are its rigid-body modes: the nearest one to each."""
    modes = rigid_body_modes(model) if modes is None else modes
    eigenvalues = np.asarray(eigenvalues, complex)
    mask = np.zeros(eigenvalues.shape, bool)
    for lam in modes.eigenvalues:
        distance = np.where(mask, np.inf, np.abs(eigenvalues - lam))
        if distance.size:
            mask[int(np.argmin(distance))] = True
    return mask


__all__ = ["BAND_FRACTION", "JORDAN_ANGLE", "KERNEL_TOLERANCE", "NAMED_TOLERANCE",
           "RigidBodyModes", "rigid_body_mask", "rigid_body_modes"]
