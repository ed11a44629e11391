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
   other states free). Each direction is accepted when the columns it combines cancel:
   ``|A v| / |A diag(v)|_F`` below :data:`NAMED_TOLERANCE` (1e-5; modulo ``v_a`` for the
   speed drift). A model that has the direction misses by round-off or by its linearisation's
   error (2e-13 with the analytic lineariser on the 68-bus model, 4.5e-7 with every entry
   perturbed by 3e-7, below the error of PST's finite differences, whose +-0.0117 pair needs
   about ten times that); one that has none by far more (the equal angles of the 68-bus model
   with a reference machine: 0.42). A speed damping ``d`` (1/s on every machine) gives the
   speed drift a ratio of 1.6e-4 ``d`` on the 68-bus model: below about 0.06 1/s it is counted
   as the rigid-body mode, as it cannot be told from a perturbed one.
2. **Without names** (a model from another tool given as bare matrices), a documented relative
   criterion on the two eigenvalues of smallest magnitude (their eigenvectors by inverse
   iteration): (i) an eigenvalue that is numerically zero, ``|lambda| + |A v - lambda v| <=
   KERNEL_TOLERANCE |A|_F`` (1e-10, round-off); (ii) the pair (a real pair, or a conjugate
   pair when the chain is perturbed the other way) when their eigenvectors are parallel to
   within :data:`JORDAN_ANGLE` (1e-3 rad) -- the signature of a perturbed Jordan block, which
   distinct physical modes do not have -- and the pair is small against the slowest
   electromechanical mode (0.1-2.5 Hz), below :data:`BAND_FRACTION` of it.

The modes found are, from names, the eigenvalues of ``A`` nearest to those of its compression
``Q^T A Q`` on the directions' span (one per direction), and without names the eigenvalues that
met the criterion. :func:`tcscframe.analysis.diagnosis.remove_reference_mode` takes the
directions out of every vertex with one transformation (states relative to reference states,
exact when the span is invariant); verification leaves the modes out of the specification. A
model without any structural direction costs one matrix-vector product and one least-squares
solve (no eigen-decomposition).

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

#: Cancellation ratio ``|A v| / |A diag(v)|_F`` below which a named structural direction is a
#: null vector (module docstring).
NAMED_TOLERANCE = 1e-5
#: Without names: an eigenvalue with ``(|lambda| + |A v - lambda v|) / |A|_F`` below this is a
#: numerical zero.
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
        Named: ``|A v| / |A diag(v)|_F`` per direction (modulo the earlier directions);
        without names: the criterion's relative residual.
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


def _cancellation(residual: np.ndarray, A: np.ndarray, v: np.ndarray) -> float:
    """``|residual| / |A diag(v)|_F``: how completely the columns that ``v`` combines cancel
    (0 for an exact null vector), independent of the model's fastest states."""
    size = float(np.linalg.norm(A * v[None, :]))
    return float(np.linalg.norm(residual)) / max(size, np.finfo(float).tiny)


def _named_directions(A, angles, speeds):
    n = A.shape[0]
    directions, kinds, residuals = [], [], []
    if angles:
        v_a = np.zeros(n)
        v_a[angles] = 1.0
        residual = _cancellation(A @ v_a, A, v_a)
        if residual <= NAMED_TOLERANCE:
            directions.append(v_a)
            kinds.append("equal-angle")
            residuals.append(residual)
    if speeds:
        # A (v_s + Z w) = 0 modulo the angle direction, every speed component 1, the other
        # states free: the steady response of (say) a washout to a common speed offset
        v_s = np.zeros(n)
        v_s[speeds] = 1.0
        taken = set(speeds) | set(angles)
        free = [j for j in range(n) if j not in taken]
        project = np.eye(n)
        for d in directions:
            project -= np.outer(d, d) / (d @ d)
        w = np.linalg.lstsq(project @ A[:, free], -project @ (A @ v_s), rcond=None)[0] \
            if free else np.zeros(0)
        v = v_s.copy()
        v[free] = w
        residual = _cancellation(project @ A @ v, A, v)
        if residual <= NAMED_TOLERANCE:
            directions.append(v)
            kinds.append("speed-drift")
            residuals.append(residual)
    return directions, kinds, residuals


def _slowest_band_mode(eigenvalues):
    hz = np.abs(eigenvalues.imag) / (2 * np.pi)
    band = np.abs(eigenvalues[(hz >= 0.1) & (hz <= 2.5)])
    return float(np.min(band)) if band.size else float(np.max(np.abs(eigenvalues), initial=0))


def _eigenvector(A, lam, scale, rng):
    """The eigenvector of ``A`` for its eigenvalue ``lam``, by two steps of inverse iteration
    (O(n^3 / 3) instead of the full eigenvector matrix)."""
    n = A.shape[0]
    shifted = A - (lam + 1e-12 * scale) * np.eye(n)
    x = rng.standard_normal(n) + 0j
    for _ in range(2):
        try:
            x = np.linalg.solve(shifted, x)
        except np.linalg.LinAlgError:       # lam is exactly an eigenvalue of a tiny model
            x = np.linalg.svd(shifted)[2][-1].conj()
            break
        x /= np.linalg.norm(x)
    return x / np.linalg.norm(x)


def _numerical_directions(A, eigenvalues, scale):
    order = np.argsort(np.abs(eigenvalues))[:2]
    rng = np.random.default_rng(0)
    vectors = {k: _eigenvector(A, eigenvalues[k], scale, rng) for k in order}
    residual = {k: float(np.linalg.norm(A @ v - eigenvalues[k] * v) / scale + abs(
        eigenvalues[k]) / scale) for k, v in vectors.items()}
    kernel = [k for k in order if residual[k] <= KERNEL_TOLERANCE]
    if kernel:
        return ([vectors[k].real if np.linalg.norm(vectors[k].real) > 0.5 else vectors[k].imag
                 for k in kernel], ["null-space"] * len(kernel), [residual[k] for k in kernel],
                [int(k) for k in kernel])
    if len(order) < 2:
        return [], [], [], []
    i, j = order
    ui, uj = vectors[i], vectors[j]
    # a real pair, or a conjugate pair (a chain perturbed the other way): parallel eigenvectors
    sine = np.sqrt(max(1.0 - abs(np.vdot(ui, uj)) ** 2, 0.0))
    small = max(abs(eigenvalues[i]), abs(eigenvalues[j])) <= \
        BAND_FRACTION * _slowest_band_mode(eigenvalues)
    if sine > JORDAN_ANGLE or not small:
        return [], [], [], []
    # the chain's plane: the two leading real directions of the pair's eigenvectors
    q = np.linalg.svd(np.column_stack([ui.real, ui.imag, uj.real, uj.imag]))[0][:, :2]
    invariance = float(np.linalg.norm(A @ q - q @ (q.T @ A @ q)) / scale)
    return [q[:, 0], q[:, 1]], ["null-space", "null-space"], [invariance] * 2, [int(i), int(j)]


def rigid_body_modes(model: LinearModel, *, angle_states: Sequence[int] | None = None,
                     speed_states: Sequence[int] | None = None,
                     eigenvalues: np.ndarray | None = None) -> RigidBodyModes:
    """The rigid-body / reference modes of ``model`` (module docstring).

    Parameters
    ----------
    model : LinearModel
    angle_states, speed_states : sequence of int, optional
        Indices of the rotor-angle and speed states; default: the states named ``*.delta`` /
        ``*.angle`` and ``*.omega`` / ``*.speed``. Without either, the numerical criterion.
    eigenvalues : ndarray, optional
        The eigenvalues of ``model.A`` (1/s) when the caller has them (``model.poles()``), so
        that they are not computed again; they must be ``A``'s own, in its coordinates.

    Returns
    -------
    RigidBodyModes
        Empty (false) when the model has none.
    """
    return rigid_body_modes_of(model.A, model.state_names, angle_states=angle_states,
                               speed_states=speed_states, eigenvalues=eigenvalues)


def named_rigid_body_states(state_names: Sequence[str]) -> tuple[list[int], list[int]]:
    """The indices of the rotor-angle and the speed states that :func:`rigid_body_modes`
    recognises by name (``*.delta`` / ``*.angle``, ``*.omega`` / ``*.speed``): found once for
    many models with the same states (:func:`rigid_body_modes_of`)."""
    return (_indices(state_names, ANGLE_STATE, None), _indices(state_names, SPEED_STATE, None))


def rigid_body_modes_of(A: np.ndarray, state_names: Sequence[str] = (), *,
                        angle_states: Sequence[int] | None = None,
                        speed_states: Sequence[int] | None = None,
                        eigenvalues: np.ndarray | None = None) -> RigidBodyModes:
    """:func:`rigid_body_modes` of the state matrix ``A`` (1/s) with states ``state_names``,
    without a :class:`LinearModel` (for stacked closed loops); the same parameters."""
    A = np.asarray(A, float)
    if A.size == 0:
        return RigidBodyModes()
    if eigenvalues is not None:
        eigenvalues = np.asarray(eigenvalues, complex)
        if eigenvalues.shape != (A.shape[0],):
            raise ValueError(f"{eigenvalues.size} eigenvalues given for a {A.shape[0]}-state "
                             "matrix")

    def spectrum():
        return np.linalg.eigvals(A) if eigenvalues is None else eigenvalues

    # the Frobenius norm: as good a scale as the 2-norm for relative tolerances, without an SVD
    scale = max(float(np.linalg.norm(A)), np.finfo(float).tiny)
    names = tuple(state_names)
    angles = _indices(names, ANGLE_STATE, angle_states)
    speeds = _indices(names, SPEED_STATE, speed_states)
    if angles or speeds:
        directions, kinds, residuals = _named_directions(A, angles, speeds)
        if not directions:      # the usual verdict, reached without any eigen-decomposition
            return RigidBodyModes()
        eigenvalues = spectrum()
        # the modes: the eigenvalues of A nearest to those of its compression on the span
        Q = np.linalg.qr(np.column_stack(directions))[0]
        chosen = []
        for mu in np.linalg.eigvals(Q.T @ A @ Q):
            distance = np.abs(eigenvalues - mu)
            distance[chosen] = np.inf
            chosen.append(int(np.argmin(distance)))
        evidence = "state names"
    else:
        eigenvalues = spectrum()
        directions, kinds, residuals, chosen = _numerical_directions(A, eigenvalues, scale)
        if not directions:
            return RigidBodyModes()
        evidence = "null space"
    chosen = sorted(chosen, key=lambda k: abs(eigenvalues[k]))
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
           "RigidBodyModes", "named_rigid_body_states", "rigid_body_mask", "rigid_body_modes",
           "rigid_body_modes_of"]
