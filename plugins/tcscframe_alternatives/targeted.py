"""The engineer's specification as an optimisation problem over a structured controller.

:mod:`tcscframe.analysis.targets` judges a closed loop mode by mode: each open-loop
electromechanical mode is followed into the closed loop (eigenvector similarity on the plant's
states, an optimal assignment) and held to its bound -- a target to its minimum damping (and
decay rate), any other mode to ``open loop - delta`` (or its floor), a closed-loop mode in the
band that matches none (the controller's own) to the floor. :class:`SpecificationProblem` turns
the same bounds into the *margins* ``zeta_j - bound_j`` of the eigenvalues they apply to, at every
model, and maximises the smallest margin (the bundle SQP of :mod:`.nonsmooth`, whose pieces are
these margins): a controller with a non-negative smallest margin meets the specification there.
Stability is the constraint ``Re(s) <= -alpha`` on every closed-loop eigenvalue except the
rigid-body modes (:mod:`tcscframe.analysis.rigid_body`), and a controller's own poles are kept in
``Re(s) <= -alpha_c``, ``|s| <= r`` (structurally true for lead-lag blocks).

A mode that no actuator reaches has a margin that the controller cannot change (``delta`` at the
start): the optimiser raises every other margin up to it and stops there, so a reachable target
ends at least ``delta`` above its bound unless something else limits it first. The matching
(modal shares, as the check's) is recomputed at every evaluation, so the margins are piecewise
smooth (the bundle QP and the soft minimum of :func:`smooth_merit` are built for that); the
accepted controller is judged afterwards by
:func:`tcscframe.analysis.targets.check_specification` itself, not by these margins.

The gradients are the eigenvalue derivatives of :mod:`.eigengrad` in the full controller
matrices, times the structure's Jacobian ``d vec(Ac, Bc, Cc, Dc) / d theta``
(:mod:`.structure`), so every structure shares one derivation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from tcscframe.analysis.rigid_body import rigid_body_modes
from tcscframe.analysis.targets import EngineerSpecification, classify_modes, modal_shares
from tcscframe.types import LinearModel

from .eigengrad import LoopPlant, closed_loop_matrix, damping_gradient, eigen_gradients
from .nonsmooth import Evaluation, Pieces, Region
from .structure import Structure


@dataclass(frozen=True)
class JudgedModes:
    """One model's open-loop modes under the specification: their eigenvalues (1/s), the
    inverse of the open loop's unit right eigenvectors and the modes' indices in it (for
    :func:`tcscframe.analysis.targets.modal_shares`), the damping bound of each, the decay
    rate asked (1/s; 0 for none), their roles, and the rigid-body eigenvalues (excluded)."""

    eigenvalues: np.ndarray
    inverse: np.ndarray
    indices: tuple[int, ...]
    bounds: np.ndarray
    decay: np.ndarray
    roles: tuple[str, ...]
    frequencies_hz: np.ndarray
    rigid: np.ndarray


def judged_modes(model: LinearModel, spec: EngineerSpecification) -> JudgedModes:
    """The bounds of :func:`tcscframe.analysis.targets.check_specification` for ``model``."""
    modes = classify_modes(model, spec.band_hz, spec.area_share, spec.machine_share)
    _, vectors = scipy.linalg.eig(model.A)
    bounds, decay, roles = [], [], []
    for mode in modes:
        targets = [t for t in spec.targets if t.selector.selects(mode)]
        if targets:
            bounds.append(max(t.min_damping_ratio for t in targets))
            decay.append(max((t.min_decay_rate or 0.0) for t in targets))
            roles.append("target")
        else:
            need = mode.damping_ratio - spec.others_max_loss
            if spec.others_floor is not None and mode.damping_ratio >= spec.others_floor:
                need = max(need, spec.others_floor)
            bounds.append(need)
            decay.append(0.0)
            roles.append("other")
    # classify_modes indexes scipy's eigenvalue order: the same order here
    inverse = np.linalg.inv(vectors / np.linalg.norm(vectors, axis=0))
    return JudgedModes(np.array([m.eigenvalue for m in modes], complex), inverse,
                       tuple(m.index for m in modes), np.array(bounds), np.array(decay),
                       tuple(roles),
                       np.array([m.frequency_hz for m in modes]),
                       np.asarray(rigid_body_modes(model).eigenvalues, complex))


class SpecificationProblem:
    """Margins of the engineer's specification of a structured controller at several models
    (module docstring). ``theta`` is the structure's parameter vector."""

    def __init__(self, models, structure: Structure, spec: EngineerSpecification,
                 region: Region, penalty: float):
        self.structure = structure
        self.layout = structure.layout
        self.region = region
        self.penalty = penalty
        self.spec = spec
        self.plants = tuple(LoopPlant.of(m, structure.inputs, structure.outputs)
                            for m in models)
        self.judged = tuple(judged_modes(m, spec) for m in models)
        #: closed-loop evaluations so far (each: every model's eigen-decomposition)
        self.evaluations = 0
        lowest = min((t.min_damping_ratio for t in spec.targets), default=0.0)
        self.controller_floor = spec.others_floor if spec.others_floor is not None else lowest

    def step_scales(self, x, reference) -> np.ndarray:
        """Every parameter is already of order one (bounded maps, see :mod:`.structure`)."""
        return np.ones_like(x)

    def _model_pieces(self, plant: LoopPlant, judged: JudgedModes, A_cl, eigenvalues, right):
        """``[(margin, eigenvalue index, kind)]`` with kind ``"zeta"`` or ``"decay"``, and the
        indices of the eigenvalues that must be stable."""
        n = plant.A.shape[0]
        rigid = rigid_body_mask_of(eigenvalues, judged.rigid)
        oscillatory = np.flatnonzero((eigenvalues.imag > 1e-8 * np.abs(eigenvalues)) & ~rigid)
        zeta = -eigenvalues.real / np.maximum(np.abs(eigenvalues), 1e-300)
        pieces, taken = [], set()
        if judged.bounds.size and oscillatory.size:
            similarity = modal_shares(judged.inverse, judged.indices, right[:n, oscillatory])
            from scipy.optimize import linear_sum_assignment  # here: a slow import

            rows, cols = linear_sum_assignment(-similarity)
            for r, c in zip(rows, cols):
                j = int(oscillatory[c])
                taken.add(j)
                pieces.append((zeta[j] - judged.bounds[r], j, "zeta"))
                if judged.decay[r] > 0:
                    pieces.append(((-eigenvalues[j].real - judged.decay[r])
                                   / self.region.rate_scale, j, "decay"))
        low, high = self.spec.band_hz
        for j in oscillatory:
            hz = eigenvalues[j].imag / (2 * np.pi)
            if j not in taken and low <= hz <= high:
                pieces.append((zeta[j] - self.controller_floor, int(j), "zeta"))
        return pieces, np.flatnonzero(~rigid)

    def evaluate(self, theta, gradients: bool = False, active_band: float = 0.02,
                 constraint_band: float = 0.05) -> Evaluation:
        region = self.region
        self.evaluations += 1
        blocks = self.structure.matrices(theta)
        J = self.structure.jacobian(theta) if gradients else None
        F, worst, worst_eig, violation = np.inf, "", 0j, -np.inf
        zeta_vals, zeta_rows, con_vals, con_rows = [], [], [], []
        for plant, judged in zip(self.plants, self.judged):
            A_cl = closed_loop_matrix(plant, blocks)
            eigenvalues, right = np.linalg.eig(A_cl)
            if not np.all(np.isfinite(eigenvalues)):
                return Evaluation(-np.inf, np.inf, -np.inf, plant.name, complex(np.nan))
            pieces, stable = self._model_pieces(plant, judged, A_cl, eigenvalues, right)
            for margin, j, _kind in pieces:
                if margin < F:
                    F, worst, worst_eig = float(margin), plant.name, complex(eigenvalues[j])
            real_con = (eigenvalues[stable].real + region.decay_rate) / region.rate_scale
            if real_con.size:
                violation = max(violation, float(real_con.max()))
            if not gradients:
                continue
            wanted = {j for m, j, _ in pieces if m <= F + active_band} | \
                {int(stable[i]) for i in np.flatnonzero(real_con >= -constraint_band)}
            if not wanted:
                continue
            order = sorted(wanted)
            left = left_vectors(right, order)
            grads = dict(zip(order, eigen_gradients(A_cl, plant, self.layout, order,
                                                    eigenvalues, left, right) @ J))
            for margin, j, kind in pieces:
                if j in grads and margin <= F + active_band:
                    zeta_vals.append(margin)
                    zeta_rows.append(damping_gradient(complex(eigenvalues[j]), grads[j])
                                     if kind == "zeta" else -grads[j].real / region.rate_scale)
            for i in np.flatnonzero(real_con >= -constraint_band):
                con_vals.append(real_con[i])
                con_rows.append(grads[int(stable[i])].real / region.rate_scale)
        violation = max(violation, self._controller_pieces(blocks[0], J, constraint_band,
                                                           con_vals, con_rows))
        if not np.isfinite(F):
            F = 1.0
        evaluation = Evaluation(F, violation, F - self.penalty * max(0.0, violation), worst,
                                worst_eig)
        if gradients:
            N = theta.size
            evaluation.pieces = Pieces(np.array(zeta_vals), np.array(zeta_rows).reshape(-1, N),
                                       np.array(con_vals), np.array(con_rows).reshape(-1, N))
        return evaluation

    def _controller_pieces(self, Ac, J, band, values, rows) -> float:
        """The controller's own poles: ``Re <= -alpha_c`` and ``|s| <= r``; returns the largest
        constraint value (the gradient rows are appended when ``J`` is given)."""
        region = self.region
        k = Ac.shape[0]
        if k == 0:
            return -np.inf
        eigs, right = np.linalg.eig(Ac)
        cons = [(np.abs(eigs) - region.controller_max_magnitude)
                / region.controller_max_magnitude]
        if region.controller_decay_rate is not None:
            cons.append((eigs.real + region.controller_decay_rate) / region.rate_scale)
        worst = max(float(c.max()) for c in cons)
        if J is None:
            return worst
        left = np.linalg.inv(right).conj().T
        J_ac = J[:k * k]
        for j, s in enumerate(eigs):
            d_ac = np.outer(left[:, j].conj(), right[:, j]).ravel() @ J_ac
            if cons[0][j] >= -band:
                values.append(cons[0][j])
                rows.append((np.conj(s) * d_ac).real / max(abs(s), 1e-300)
                            / region.controller_max_magnitude)
            if len(cons) > 1 and cons[1][j] >= -band:
                values.append(cons[1][j])
                rows.append(d_ac.real / region.rate_scale)
        return worst


def left_vectors(right: np.ndarray, indices) -> np.ndarray:
    """Left eigenvectors ``w_j`` with ``w_j^H v_j = 1`` (the conjugated rows ``j`` of
    ``inv(right)``) in the columns ``indices`` of an otherwise zero matrix: one LU
    factorisation and a solve for the few modes whose gradients are wanted, instead of the
    whole inverse (a tenth of a 68-bus design's time)."""
    lu = scipy.linalg.lu_factor(right, check_finite=False)
    picks = np.zeros((right.shape[0], len(indices)), right.dtype)
    picks[list(indices), np.arange(len(indices))] = 1.0
    left = np.zeros_like(right)
    # row j of inv(V) solves V^T z = e_j
    left[:, list(indices)] = scipy.linalg.lu_solve(lu, picks, trans=1,
                                                   check_finite=False).conj()
    return left


def rigid_body_mask_of(eigenvalues: np.ndarray, rigid: np.ndarray) -> np.ndarray:
    """The eigenvalue nearest each open-loop rigid-body eigenvalue (a washed-out controller
    leaves them in place; :func:`tcscframe.analysis.rigid_body.rigid_body_mask`'s rule)."""
    mask = np.zeros(eigenvalues.shape, bool)
    for lam in rigid:
        distance = np.where(mask, np.inf, np.abs(eigenvalues - lam))
        mask[int(np.argmin(distance))] = True
    return mask


__all__ = ["JudgedModes", "SpecificationProblem", "judged_modes", "left_vectors",
           "rigid_body_mask_of"]


def smooth_merit(problem: SpecificationProblem, theta, sharpness: float, penalty: float,
                 band: float):
    """``(-merit, -gradient)`` of the smooth merit ``softmin_beta(margins) - rho sum max(0,
    c)^2`` for :func:`scipy.optimize.minimize` (minimises): the log-sum-exp soft minimum
    ``-log(sum exp(-beta m_i)) / beta`` of the margins within ``band`` of the smallest (the
    others weigh less than ``exp(-beta band)``), and a quadratic penalty on the pole-region
    constraints. A smooth surrogate of the bundle's max-min: quasi-Newton steps see every
    nearly active margin at once (Kreisselmeier & Steinhauser 1979 for the aggregate)."""
    evaluation = problem.evaluate(np.asarray(theta, float), True, band, 0.0)
    if evaluation.pieces is None:  # a non-finite closed loop
        return 1e3, np.zeros(np.size(theta))
    pieces = evaluation.pieces
    m, g = pieces.zeta, pieces.zeta_grad
    if m.size:
        low = float(np.min(m))
        weights = np.exp(-sharpness * (m - low))
        total = float(weights.sum())
        value = low - np.log(total) / sharpness
        gradient = (weights / total) @ g
    else:  # no oscillatory mode left to judge: every margin is that of a real pole
        value, gradient = evaluation.objective, np.zeros(np.size(theta))
    c, cg = pieces.con, pieces.con_grad
    positive = np.maximum(c, 0.0)
    value -= penalty * float(np.sum(positive ** 2))
    gradient = gradient - 2 * penalty * (positive @ cg) if c.size else gradient
    return -value, -gradient


__all__ += ["smooth_merit"]
