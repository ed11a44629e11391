"""Maximising the smallest closed-loop damping ratio over a set of plants: a nonsmooth,
nonconvex problem in the controller's matrices.

``F(x) = min_{models, complex eigenvalues} zeta_j(x)`` is the minimum of smooth functions
(where eigenvalues are simple), so it is not differentiable where two of them tie — which is
exactly where its maximiser tends to sit. The method is a sequential QP over a *bundle* of the
nearly active pieces (Curtis, Mitchell & Overton, "A BFGS-SQP method for nonsmooth, nonconvex,
constrained optimization and its evaluation using relative minimization profiles", Optim.
Methods Softw. 2017; the gradient-sampling idea of Burke, Lewis & Overton 2005): every damping
ratio within ``active_band`` of the minimum, at the current point and at a few points sampled
near it, enters the QP as a linear piece, so the step improves all of them together instead of
zig-zagging between them.

Constraints (the pole region): every closed-loop eigenvalue ``Re(s) <= -alpha`` (which also
keeps the real poles stable: they are not in ``F``, whose ``zeta`` would jump from +1 to -1 as
a real pole crosses zero), the controller's own poles ``|s| <= r`` and, optionally,
``Re(s) <= -alpha_c``. They enter as an exact penalty ``rho * max(0, c)`` (elastic mode), so
an infeasible start is driven into the region.

Subproblem, in scaled steps ``d`` (``x + S d``)::

    max  t - rho s - mu/2 |d|^2
    s.t. zeta_j + g_j' S d >= F + t      (bundle of nearly active damping ratios)
         c_i + h_i' S d <= s,  s >= 0     (nearly active constraints)
         |d|_inf <= Delta                 (trust region)

solved by PIQP (:mod:`.qp`). A step is taken only when the true merit ``F - rho max(0, c)``
rises by at least a tenth of the predicted rise; the trust region grows or shrinks with that
ratio. So the merit never decreases along the iterations: the result is never worse than the
start.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .eigengrad import (Layout, LoopPlant, closed_loop_matrix, damping_gradient,
                        eig_with_vectors, eigen_gradients)
from .qp import QP_SOLVERS


@dataclass(frozen=True)
class Region:
    """The pole region: closed loop ``Re(s) <= -decay_rate`` (1/s); controller poles
    ``|s| <= controller_max_magnitude`` (rad/s) and, when ``controller_decay_rate`` is not
    ``None``, ``Re(s) <= -controller_decay_rate`` (1/s). ``rate_scale`` (rad/s) turns the
    real-part constraints into numbers comparable with damping ratios."""

    decay_rate: float
    controller_max_magnitude: float
    controller_decay_rate: float | None
    rate_scale: float


@dataclass(frozen=True)
class Pieces:
    """Values and real gradients (rows) of the damping pieces and the constraints."""

    zeta: np.ndarray
    zeta_grad: np.ndarray
    con: np.ndarray
    con_grad: np.ndarray


@dataclass
class Evaluation:
    """``F`` (min damping over complex closed-loop eigenvalues of all models), the largest
    constraint value ``violation`` (<= 0 inside the region), the merit and where ``F`` sits."""

    objective: float
    violation: float
    merit: float
    worst_model: str
    worst_eigenvalue: complex
    pieces: Pieces | None = None


@dataclass(frozen=True)
class Options:
    """Optimiser options (see the module docstring)."""

    max_iterations: int = 200
    wall_time_s: float = 60.0
    penalty: float = 10.0
    active_band: float = 0.02
    constraint_band: float = 0.05
    gradient_samples: int = 2
    sample_radius: float = 0.1
    initial_radius: float = 0.1
    min_radius: float = 1e-7
    proximal_weight: float = 1e-3
    max_pieces: int = 80
    qp_solver: str = "piqp"


@dataclass
class Trace:
    """What one run did: merits per accepted step, counts, why it stopped."""

    merits: list[float] = field(default_factory=list)
    iterations: int = 0
    accepted: int = 0
    qp_solves: int = 0
    qp_failures: int = 0
    qp_time_s: float = 0.0
    stop: str = ""


class MinDampingProblem:
    """``F`` and the region constraints for a fixed controller layout and a set of plants."""

    def __init__(self, plants: Sequence[LoopPlant], layout: Layout, region: Region,
                 penalty: float):
        self.plants = tuple(plants)
        self.layout = layout
        self.region = region
        self.penalty = penalty

    def evaluate(self, x: np.ndarray, gradients: bool = False, active_band: float = 0.02,
                 constraint_band: float = 0.05) -> Evaluation:
        blocks = self.layout.blocks(x)
        region = self.region
        F, worst, worst_eig = np.inf, "", 0j
        violation = -np.inf
        zeta_rows, zeta_vals, con_rows, con_vals = [], [], [], []
        per_model = []
        for plant in self.plants:
            A_cl = closed_loop_matrix(plant, blocks)
            if gradients:
                eigenvalues, left, right = eig_with_vectors(A_cl)
            else:
                eigenvalues, left, right = np.linalg.eigvals(A_cl), None, None
            if not np.all(np.isfinite(eigenvalues)):
                return Evaluation(-np.inf, np.inf, -np.inf, plant.name, complex(np.nan))
            magnitude = np.abs(eigenvalues)
            oscillatory = eigenvalues.imag > 1e-8 * np.maximum(magnitude, 1e-12)
            zeta = np.where(oscillatory, -eigenvalues.real / np.maximum(magnitude, 1e-300),
                            np.inf)
            real_con = (eigenvalues.real + region.decay_rate) / region.rate_scale
            if zeta.size and zeta.min() < F:
                j = int(np.argmin(zeta))
                F, worst, worst_eig = float(zeta[j]), plant.name, complex(eigenvalues[j])
            violation = max(violation, float(real_con.max()))
            per_model.append((plant, A_cl, eigenvalues, left, right, zeta, real_con))
        Ac = blocks[0]
        if Ac.size == 0:  # a static controller has no poles of its own
            ctrl_eigs, ctrl_left, ctrl_right = np.zeros(0, complex), None, None
        elif gradients:
            ctrl_eigs, ctrl_left, ctrl_right = eig_with_vectors(Ac)
        else:
            ctrl_eigs, ctrl_left, ctrl_right = np.linalg.eigvals(Ac), None, None
        ctrl_cons = [(np.abs(ctrl_eigs) - region.controller_max_magnitude)
                     / region.controller_max_magnitude]
        if region.controller_decay_rate is not None:
            ctrl_cons.append((ctrl_eigs.real + region.controller_decay_rate)
                             / region.rate_scale)
        for values in ctrl_cons:
            if values.size:
                violation = max(violation, float(values.max()))
        if not np.isfinite(F):
            F = 1.0  # no oscillatory pole anywhere: every damping ratio is 1
        merit = F - self.penalty * max(0.0, violation)
        evaluation = Evaluation(F, violation, merit, worst, worst_eig)
        if not gradients:
            return evaluation
        for plant, A_cl, eigenvalues, left, right, zeta, real_con in per_model:
            near = np.flatnonzero(zeta <= F + active_band)
            if near.size:
                grads = eigen_gradients(A_cl, plant, self.layout, near, eigenvalues, left,
                                        right)
                for row, j in zip(grads, near):
                    zeta_vals.append(zeta[j])
                    zeta_rows.append(damping_gradient(complex(eigenvalues[j]), row))
            near = np.flatnonzero(real_con >= -constraint_band)
            if near.size:
                grads = eigen_gradients(A_cl, plant, self.layout, near, eigenvalues, left,
                                        right)
                for row, j in zip(grads, near):
                    con_vals.append(real_con[j])
                    con_rows.append(row.real / region.rate_scale)
        self._controller_pieces(x, ctrl_eigs, ctrl_left, ctrl_right, ctrl_cons,
                                constraint_band, con_vals, con_rows)
        N = self.layout.size
        evaluation.pieces = Pieces(np.array(zeta_vals), np.array(zeta_rows).reshape(-1, N),
                                   np.array(con_vals), np.array(con_rows).reshape(-1, N))
        return evaluation

    def step_scales(self, x: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """Per-parameter scale of the optimiser's steps (:func:`_scales`)."""
        return _scales(self.layout, x, reference)

    def _controller_pieces(self, x, eigs, left, right, cons, band, values, rows):
        """Constraints on the controller's own poles: they depend on ``Ac`` only."""
        k = self.layout.order
        region = self.region
        for j, s in enumerate(eigs):
            scale = np.vdot(left[:, j], right[:, j])
            if abs(scale) < 1e-12:
                scale = 1e-12
            d_ac = np.outer(left[:, j].conj(), right[:, j]).ravel() / scale
            grad = np.zeros(self.layout.size, dtype=complex)
            grad[:k * k] = d_ac
            if cons[0][j] >= -band:
                values.append(cons[0][j])
                magnitude = max(abs(s), 1e-300)
                rows.append((np.conj(s) * grad).real / magnitude
                            / region.controller_max_magnitude)
            if len(cons) > 1 and cons[1][j] >= -band:
                values.append(cons[1][j])
                rows.append(grad.real / region.rate_scale)


def _scales(layout: Layout, x: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Per-parameter scale of the steps: the entry's magnitude, at least a tenth of its
    block's largest entry now or at the start ``reference`` (the controller's realisation
    mixes 1/s, gains and couplings of very different sizes; a step in relative terms is what a
    trust region can compare, and the floor lets an entry cross zero)."""
    scales = np.empty_like(x)
    i = 0
    k, p, m = layout.order, layout.n_in, layout.n_out
    for size in (k * k, k * p, m * k) + ((m * p,) if layout.feedthrough else ()):
        block = x[i:i + size]
        floor = max(0.1 * float(np.max(np.abs(block))) if size else 0.0,
                    0.1 * float(np.max(np.abs(reference[i:i + size]))) if size else 0.0, 1e-8)
        scales[i:i + size] = np.maximum(np.abs(block), floor)
        i += size
    return scales


def _bundle(problem, x, evaluation, options, rng, radius, scales):
    """Pieces at ``x`` plus those at sampled nearby points, linearised at ``x``."""
    zeta, zg, con, cg = [evaluation.pieces.zeta], [evaluation.pieces.zeta_grad], \
        [evaluation.pieces.con], [evaluation.pieces.con_grad]
    for _ in range(options.gradient_samples):
        offset = scales * rng.uniform(-1, 1, x.size) * options.sample_radius * radius
        near = problem.evaluate(x + offset, True, options.active_band, options.constraint_band)
        if near.pieces is None:
            continue
        # a piece sampled at y = x + offset, linearised at x: value(y) - g(y)' offset
        zeta.append(near.pieces.zeta - near.pieces.zeta_grad @ offset)
        zg.append(near.pieces.zeta_grad)
        con.append(near.pieces.con - near.pieces.con_grad @ offset)
        cg.append(near.pieces.con_grad)
    zeta, zg, con, cg = (np.concatenate(zeta), np.vstack(zg), np.concatenate(con),
                         np.vstack(cg))
    if zeta.size > options.max_pieces:
        keep = np.argsort(zeta)[:options.max_pieces]
        zeta, zg = zeta[keep], zg[keep]
    if con.size > options.max_pieces:
        keep = np.argsort(-con)[:options.max_pieces]
        con, cg = con[keep], cg[keep]
    return zeta, zg, con, cg


def _subproblem(evaluation, bundle, scales, radius, options):
    """The QP of the module docstring in ``z = [d, t, s]``; returns ``(d, predicted rise)``."""
    zeta, zg, con, cg = bundle
    N = scales.size
    F, rho = evaluation.objective, options.penalty
    rows, rhs = [], []
    for value, grad in zip(zeta, zg):  # t - g'S d <= zeta_j - F
        rows.append(np.concatenate([-grad * scales, [1.0, 0.0]]))
        rhs.append(value - F)
    for value, grad in zip(con, cg):  # h'S d - s <= -c_i
        rows.append(np.concatenate([grad * scales, [0.0, -1.0]]))
        rhs.append(-value)
    G = np.array(rows).reshape(-1, N + 2)
    h = np.array(rhs)
    P = np.zeros((N + 2, N + 2))
    P[:N, :N] = options.proximal_weight * np.eye(N)
    P[N, N] = P[N + 1, N + 1] = 1e-9
    q = np.zeros(N + 2)
    q[N], q[N + 1] = -1.0, rho
    lb = np.concatenate([np.full(N, -radius), [-2.0, 0.0]])
    ub = np.concatenate([np.full(N, radius), [2.0, 1e6]])
    if G.shape[0] == 0:
        G, h = np.zeros((1, N + 2)), np.zeros(1)
    solution = QP_SOLVERS[options.qp_solver](P, q, G, h, lb, ub)
    if solution.z is None:
        return None, 0.0, solution.status
    d, t, s = solution.z[:N], solution.z[N], solution.z[N + 1]
    predicted = t - rho * s + rho * max(0.0, evaluation.violation)
    return d, float(predicted), solution.status


def maximise_min_damping(problem: MinDampingProblem, x0: np.ndarray, options: Options,
                         seed: int = 0, deadline: float | None = None):
    """Run the bundle SQP from ``x0``; return ``(x, evaluation, trace)``. Deterministic for a
    seed (the sampled points come from ``numpy.random.default_rng(seed)``)."""
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    deadline = deadline if deadline is not None else start + options.wall_time_s
    x = np.array(x0, float)
    current = problem.evaluate(x, True, options.active_band, options.constraint_band)
    trace = Trace(merits=[current.merit])
    if not np.isfinite(current.merit):
        trace.stop = "non-finite start"
        return x, current, trace
    radius = options.initial_radius
    while trace.iterations < options.max_iterations:
        if time.perf_counter() > deadline:
            trace.stop = "wall-time limit"
            break
        if radius < options.min_radius:
            trace.stop = "trust region below min_radius (stationary to that resolution)"
            break
        trace.iterations += 1
        scales = problem.step_scales(x, x0)
        bundle = _bundle(problem, x, current, options, rng, radius, scales)
        t0 = time.perf_counter()
        d, predicted, status = _subproblem(current, bundle, scales, radius, options)
        trace.qp_time_s += time.perf_counter() - t0
        trace.qp_solves += 1
        if d is None:
            trace.qp_failures += 1
            radius *= 0.25
            continue
        if predicted <= 1e-10:
            radius *= 0.25
            continue
        trial_x = x + scales * d
        trial = problem.evaluate(trial_x, False)
        ratio = (trial.merit - current.merit) / predicted
        if np.isfinite(trial.merit) and ratio >= 0.1:
            x = trial_x
            current = problem.evaluate(x, True, options.active_band, options.constraint_band)
            trace.accepted += 1
            trace.merits.append(current.merit)
            if ratio > 0.75 and np.max(np.abs(d)) > 0.9 * radius:
                radius = min(2 * radius, 1.0)
        else:
            radius *= 0.25
    else:
        trace.stop = "iteration limit"
    return x, current, trace


__all__ = ["Evaluation", "MinDampingProblem", "Options", "Region", "Trace",
           "maximise_min_damping"]
