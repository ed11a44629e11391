"""Coordinate descent on the bilinear D-stability problem, from a two-stage result.

The full-order design problem "find ``(Ac, Bc, Cc)`` and a Lyapunov certificate such that every
closed-loop vertex ``A_cl,i = [[A_i, B_i Cc], [Bc C_i, Ac]]`` has its poles in D" is bilinear:
``A_cl,i`` is affine in the controller, the region blocks are affine in the Lyapunov matrices,
and the products couple them. With either factor fixed the other is an LMI, so we alternate
(the classical "P-K iteration"; e.g. El Ghaoui & Balakrishnan 1994):

* ``condition="quadratic"``: one closed-loop Lyapunov matrix ``P``; step A finds ``P`` for the
  current controller, step B the controller for that ``P`` (``P A_cl,i`` is affine in it).
* ``condition="vertex-dependent"``: the extended LMI of :mod:`tcscframe.analysis.certificates`;
  step A finds the vertex Lyapunov matrices ``P_i`` and the slacks ``(F, F1, G)`` for the current
  controller, step B the controller *and* the ``P_i`` for fixed slacks (the slacks multiply the
  dynamics, the ``P_i`` enter alone, so step B keeps them free: more room than step B of the
  quadratic iteration).

Each step minimises the same quantity, ``t`` with every region block ``<= t I`` over one
bounded set (Lyapunov matrices in ``[I, bound I]``, slacks and controller matrices of spectral
norm ``<= bound``, ``t >= -bound``). The previous point is feasible for the next step, so ``t``
never increases, and ``t < 0`` checked by eigenvalues is a certificate of the target region.
:func:`climb` raises the target damping only after a certified step, so the guaranteed damping
it reports is monotone.

Everything here works in the balanced coordinates of :class:`tcscframe_dstab.stages.ScaledPolytope`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tcscframe.lmi.problem import LmiProblem, bmat, scalar_times, solve_lmi
from tcscframe.lmi.regions import block_margins, certified, region_blocks
from tcscframe.analysis.certificates import extended_region_block, region_characteristics
from tcscframe_dstab.stages import ScaledPolytope
from tcscframe.types import Specification


CONDITIONS = ("quadratic", "vertex-dependent")


@dataclass(frozen=True)
class AlternationOptions:
    """Choices of the coordinate descent.

    Parameters
    ----------
    condition : {"quadratic", "vertex-dependent"}
    max_iterations : int
        Rounds (step A + step B) per target damping.
    stall_tolerance : float
        Stop a target when a round lowers ``t`` by less than this (absolute, scaled).
    bound : float
        Bound on Lyapunov matrices and slacks (scaled coordinates; ``P >= I``).
    gain_bound : float or None
        Bound on the spectral norms of ``Ac``, ``Bc``, ``Cc`` (scaled); ``None`` uses
        ``max(1e3, 2 * largest norm of the starting controller)``.
    """

    condition: str = "quadratic"
    max_iterations: int = 6
    stall_tolerance: float = 1e-4
    bound: float = 1e3
    gain_bound: float | None = None


@dataclass
class RefinementResult:
    """The controller (scaled) after a descent at one target, and its record."""

    controller: tuple[np.ndarray, np.ndarray, np.ndarray]
    certified: bool
    best_margin: float
    history: list = field(default_factory=list)
    solve_time_s: float = 0.0


def _bounded_norm(problem, name, matrix, bound):
    rows, cols = matrix.shape
    problem.require_positive(f"|{name}|<=bound", bmat(
        [[bound * np.eye(rows), matrix], [matrix.T, bound * np.eye(cols)]]), kind="bound")


def _closed_loop_affine(scaled: ScaledPolytope, problem: LmiProblem, gain_bound: float):
    n, m, q = scaled.sizes
    Ac = problem.matrix("Ac", n, n)
    Bc = problem.matrix("Bc", n, q)
    Cc = problem.matrix("Cc", m, n)
    for name, matrix in (("Ac", Ac), ("Bc", Bc), ("Cc", Cc)):
        _bounded_norm(problem, name, matrix, gain_bound)
    closed = {model.name: bmat([[A, B @ Cc], [Bc @ C, Ac]])
              for model, (A, B, C) in zip(scaled.models, scaled.matrices)}
    return closed


def _margin_problem(name, bound):
    problem = LmiProblem(name)
    t = problem.scalar("t")
    problem.require_positive("t>=-bound", t + bound, kind="bound")
    problem.minimise(t)
    return problem, t


def _require_region(problem, t, name, block):
    problem.require_negative(name, block - scalar_times(t, np.eye(block.shape[0])))


def _lyapunov_unknown(problem, name, size, bound):
    P = problem.symmetric(name, size)
    problem.require_positive(f"{name}>=I", P, 1.0)
    problem.require_negative(f"{name}<=bound", P - bound * np.eye(size), kind="bound")
    return P


def _require_regions(problem, t, closed: dict, region: Specification, scaled: ScaledPolytope,
                     condition: str, fixed: dict, bound: float) -> None:
    """Every region block of every closed loop ``<= t I``, for both steps: the Lyapunov matrix
    ``P`` (quadratic) or the slacks ``F, G, F1`` (vertex-dependent) are taken from ``fixed``
    when there (the controller step) and are unknowns of ``problem`` otherwise (the Lyapunov
    step); the vertex-dependent ``P_i`` are always unknowns."""
    size = next(iter(closed.values())).shape[0]
    if condition == "quadratic":
        zeta, alpha, radius = scaled.scaled_region(region)
        P = fixed["P"] if "P" in fixed else _lyapunov_unknown(problem, "P", size, bound)
        for name, M in closed.items():
            for block_name, block in region_blocks(P @ M, P, zeta, alpha, radius,
                                                   prefix=f"{name}:").items():
                _require_region(problem, t, block_name, block)
        return
    for piece, (R11, R12) in region_characteristics(region, scaled.scaling.frequency).items():
        slacks = {}
        for slack_name, needed in (("F", True), ("G", True), ("F1", R11.shape[0] > 1)):
            key = f"{slack_name}[{piece}]"
            if key in fixed or not needed:
                slacks[slack_name] = fixed.get(key)
            else:
                slacks[slack_name] = problem.matrix(key, size, size)
                _bounded_norm(problem, key, slacks[slack_name], bound)
        for name, M in closed.items():
            P = _lyapunov_unknown(problem, f"P[{piece}][{name}]", size, bound)
            _require_region(problem, t, f"{name}:{piece}", extended_region_block(
                P, slacks["F"], slacks["G"], M, R11, R12, slacks["F1"]))


def lyapunov_step(scaled: ScaledPolytope, controller, region: Specification, backend,
                  options: AlternationOptions):
    """Step A: the certificate for a fixed (scaled) controller. Returns ``(t, data, seconds)``
    with ``data`` the Lyapunov matrices (and slacks) or ``None`` when the solver failed."""
    problem, t = _margin_problem("alternation: Lyapunov step", options.bound)
    _require_regions(problem, t, scaled.closed_loops(*controller), region, scaled,
                     options.condition, {}, options.bound)
    solution = solve_lmi(problem, backend)
    seconds = solution.report.setup_time_s + solution.report.solve_time_s
    if solution.x is None:
        return None, None, seconds
    return float(solution.values["t"][0, 0]), solution.values, seconds


def controller_step(scaled: ScaledPolytope, lyapunov: dict, region: Specification, backend,
                    options: AlternationOptions, gain_bound: float):
    """Step B: the controller for fixed Lyapunov matrix (quadratic) or fixed slacks
    (vertex-dependent). Returns ``(t, (Ac, Bc, Cc), values, seconds)``."""
    problem, t = _margin_problem("alternation: controller step", options.bound)
    fixed = {key: value for key, value in lyapunov.items() if not key.startswith("P[")}
    _require_regions(problem, t, _closed_loop_affine(scaled, problem, gain_bound), region,
                     scaled, options.condition, fixed, options.bound)
    solution = solve_lmi(problem, backend)
    seconds = solution.report.setup_time_s + solution.report.solve_time_s
    if solution.x is None:
        return None, None, None, seconds
    # any returned point is a candidate, whatever the solver's status: refine() keeps it only
    # when its t improves or its certificate passes the eigenvalue check
    values = solution.values
    controller = (values["Ac"], values["Bc"], values["Cc"])
    if options.condition == "quadratic":
        values = {"P": lyapunov["P"]}
    else:
        values = {**lyapunov, **{k: v for k, v in values.items() if k.startswith("P[")}}
    return float(solution.values["t"][0, 0]), controller, values, seconds


def check_certificate(scaled: ScaledPolytope, controller, lyapunov: dict, region: Specification,
                      condition: str) -> dict[str, float]:
    """Relative margins (eigenvalues) of the region blocks at a numeric point, scaled
    coordinates: all negative means the pair (controller, certificate) proves the region."""
    closed = scaled.closed_loops(*controller)
    zeta, alpha, radius = scaled.scaled_region(region)
    negative, positive = {}, {}
    if condition == "quadratic":
        P = lyapunov["P"]
        for name, M in closed.items():
            negative.update(region_blocks(P @ M, P, zeta, alpha, radius, prefix=f"{name}:"))
        positive["P"] = P
    else:
        for piece, (R11, R12) in region_characteristics(region,
                                                        scaled.scaling.frequency).items():
            F, G = lyapunov[f"F[{piece}]"], lyapunov[f"G[{piece}]"]
            F1 = lyapunov.get(f"F1[{piece}]")
            for name, M in closed.items():
                P = lyapunov[f"P[{piece}][{name}]"]
                negative[f"{name}:{piece}"] = extended_region_block(P, F, G, M, R11, R12, F1)
                positive[f"P[{piece}][{name}]"] = P
    return block_margins(negative, positive)


def _gain_bound(controller, options: AlternationOptions) -> float:
    if options.gain_bound is not None:
        return float(options.gain_bound)
    largest = max(np.linalg.norm(np.asarray(M), 2) for M in controller)
    return max(1e3, 2.0 * float(largest))


def refine(scaled: ScaledPolytope, controller, region: Specification, backend,
           options: AlternationOptions = AlternationOptions(), *,
           gain_bound: float | None = None, stop_when_certified: bool = True
           ) -> RefinementResult:
    """Alternate steps A and B at one target region from a (scaled) controller.

    Stops when certified (``stop_when_certified``), when a round improves ``t`` by less than
    ``options.stall_tolerance``, after ``options.max_iterations`` rounds, or when a solver
    fails (the best point so far is kept).
    """
    if options.condition not in CONDITIONS:
        raise ValueError(f"unknown condition {options.condition!r}; known: {CONDITIONS}")
    gain_bound = _gain_bound(controller, options) if gain_bound is None else gain_bound
    best_controller, best_t, best_certified = tuple(controller), np.inf, False
    history, seconds, previous = [], 0.0, np.inf
    for iteration in range(options.max_iterations):
        t_a, lyapunov, time_a = lyapunov_step(scaled, best_controller, region, backend, options)
        seconds += time_a
        if t_a is None:
            history.append({"iteration": iteration, "step": "lyapunov", "t": None})
            break
        history.append({"iteration": iteration, "step": "lyapunov", "t": t_a})
        margins = check_certificate(scaled, best_controller, lyapunov, region, options.condition)
        if certified(margins):
            best_t, best_certified = min(best_t, t_a), True
            if stop_when_certified:
                break
        t_b, new_controller, values, time_b = controller_step(
            scaled, lyapunov, region, backend, options, gain_bound)
        seconds += time_b
        history.append({"iteration": iteration, "step": "controller", "t": t_b})
        if t_b is None:
            break
        margins = check_certificate(scaled, new_controller, values, region, options.condition)
        if t_b <= min(t_a, best_t) + 1e-12 or certified(margins):
            best_controller, best_t = new_controller, min(t_b, best_t)
            best_certified = best_certified or certified(margins)
        if best_certified and stop_when_certified:
            break
        if previous - t_b < options.stall_tolerance:
            break
        previous = t_b
    return RefinementResult(best_controller, best_certified, float(best_t), history, seconds)


@dataclass
class ClimbResult:
    """The best certified controller found while raising the target damping."""

    controller: tuple[np.ndarray, np.ndarray, np.ndarray]
    zeta: float | None
    bracket: tuple[float, float]
    history: list = field(default_factory=list)
    solve_time_s: float = 0.0


def climb(scaled: ScaledPolytope, controller, region: Specification, backend, *,
          zeta_certified: float | None, zeta_max: float,
          options: AlternationOptions = AlternationOptions(), step: float = 0.02,
          tol: float = 2e-3, max_rounds: int = 10) -> ClimbResult:
    """Raise the target damping ratio above ``zeta_certified`` (the level at which
    ``controller`` is already certified, with the other region pieces of ``region``) by
    :func:`refine` at each target: accept a target only when certified (so the guaranteed
    damping never decreases), then lengthen the step by 1.5; on failure halve it. Stops when
    the step falls below ``tol``, at ``zeta_max`` or after ``max_rounds`` targets. ``bracket``
    is (best certified, smallest target that failed)."""
    gain_bound = _gain_bound(controller, options)
    best = tuple(controller)
    zeta = zeta_certified if zeta_certified is not None else region.min_damping_ratio
    failed_at = zeta_max
    history, seconds = [], 0.0
    for _ in range(max_rounds):
        target = min(zeta + step, zeta_max, failed_at - tol / 2)
        if target - zeta < tol / 2:
            break
        spec = Specification(target, region.min_decay_rate, region.max_pole_magnitude)
        result = refine(scaled, best, spec, backend, options, gain_bound=gain_bound)
        seconds += result.solve_time_s
        history.append({"target": target, "certified": result.certified,
                        "best_margin": result.best_margin, "rounds": len(result.history)})
        if result.certified:
            best, zeta = result.controller, target
            step *= 1.5
        else:
            failed_at = min(failed_at, target)
            step /= 2.0
        if step < tol:
            break
    return ClimbResult(best, zeta, (zeta, failed_at), history, seconds)
