"""The two stages of the polytopic D-stability design, as replaceable building blocks.

Stage 1 (:func:`state_feedback_stage`) finds ``Cc`` from the sector LMI on ``A_i Y + B_i L``;
stage 2 (:func:`controller_dynamics_stage`) finds ``Ac, Bc`` with ``Cc`` fixed, with the
closed-loop Lyapunov matrix block diagonal in the coordinates ``(x, e = xc - x)``. Both work on a
:class:`ScaledPolytope` (one common balancing of every vertex), return a :class:`StageOutcome`
whose certificate was checked by eigenvalues in the original coordinates, and never return a
gain whose certificate fails that check (whatever the solver's status). Synthesisers recombine
them (``dstab-lmi`` runs them in order; ``robust-dstab`` reorders, alternates, or starts a
refinement from a failed stage's best-margin point): they live in the core so that every
synthesiser plugin shares one implementation.

The derivation is in ``docs/lmi-synthesis.md``. References: Chilali & Gahinet, IEEE TAC 1996;
Ramos, Alberto & Bretas, IEEE Trans. Power Systems 2004; Kuiava, Ramos & Bretas, IEEE PES GM
2007 (eqs. (22)-(35)).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from tcscframe.lmi.problem import LmiProblem, bmat, scalar_times, solve_lmi
from tcscframe.lmi.regions import (CERTIFICATE_TOLERANCE, certificate_check, condition_number,
                                   disk_block, region_blocks, region_certificate_margins)
from tcscframe.lti.scaling import PolytopeScaling, scale_models
from tcscframe.types import (CLOSED_LOOP_LYAPUNOV, Certificate, DesignStatus, LinearModel,
                             SolveReport, SolverStatus, Specification, StageReport)


@dataclass(frozen=True)
class ScaledPolytope:
    """The vertices, their scaled matrices ``(A_s, B_s, C_s)`` and the scaling that undoes it."""

    models: tuple[LinearModel, ...]
    scaling: PolytopeScaling
    matrices: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]

    @classmethod
    def from_models(cls, models: Sequence[LinearModel], balance: bool = True):
        models = tuple(models)
        scaling, matrices = scale_models(models, balance)
        return cls(models, scaling, tuple(matrices))

    @property
    def sizes(self) -> tuple[int, int, int]:
        """``(n states, m inputs, q outputs)`` of the plant."""
        first = self.models[0]
        return first.n_states, first.n_inputs, first.n_outputs

    def scaled_region(self, specification: Specification):
        """``(zeta, alpha_s, radius_s)``: rates in scaled time (the cone does not change)."""
        return (specification.min_damping_ratio, self.scaling.rate(specification.min_decay_rate),
                self.scaling.rate(specification.max_pole_magnitude))

    def closed_loops(self, Ac, Bc, Cc, scaled: bool = True) -> dict[str, np.ndarray]:
        """``{vertex: [[A, B Cc], [Bc C, Ac]]}`` in scaled (or original) coordinates."""
        out = {}
        for model, (A_s, B_s, C_s) in zip(self.models, self.matrices):
            A, B, C = (A_s, B_s, C_s) if scaled else (model.A, model.B, model.C)
            out[model.name] = np.block([[A, B @ Cc], [Bc @ C, Ac]])
        return out

    def controller(self, Ac_s, Bc_s, Cc_s, name: str) -> LinearModel:
        """The controller in original coordinates as a model ``y -> u`` (states ``xc0..``)."""
        Ac, Bc, Cc = self.scaling.controller(Ac_s, Bc_s, Cc_s)
        first = self.models[0]
        return LinearModel(Ac, Bc, Cc, state_names=tuple(f"xc{k}" for k in range(len(Ac))),
                           input_names=first.output_names, output_names=first.input_names,
                           name=name)

    def scaled_controller(self, controller: LinearModel):
        """``(Ac_s, Bc_s, Cc_s)`` of a controller given in original coordinates (inverse of
        :meth:`controller`; the controller's order must equal the plant's)."""
        T, w = self.scaling.state, self.scaling.frequency
        Ac = (controller.A / T[:, None]) * T[None, :] / w
        Bc = (controller.B / T[:, None]) * self.scaling.output[None, :] / w
        Cc = (controller.C / self.scaling.input[:, None]) * T[None, :]
        return Ac, Bc, Cc


@dataclass(frozen=True)
class StageOptions:
    """Numerical choices shared by the stages.

    Parameters
    ----------
    margin : float
        Strictness: every region block ``<= -margin I`` in scaled coordinates, where the
        Lyapunov matrices are normalised by ``>= I``.
    objective : str
        ``"trace"`` (minimise the trace of the Lyapunov matrices: keeps them bounded),
        ``"feasibility"`` (no objective; Lyapunov matrices bounded by ``lyapunov_bound``) or
        ``"bounded-gains"`` (trace plus ``gain_weight`` times a bound on the gain unknowns).
    gain_weight : float
    lyapunov_bound : float
        ``"min-gain"`` is ``bounded-gains`` with the weights the other way round (the gain
        bound plus ``1e-3`` trace: minimising the gain alone was ill-posed in the early trials).
    gain_weight : float
    lyapunov_bound : float
        Bound on the Lyapunov matrices and the gain unknowns under ``"feasibility"``, and on
        every unknown of the best-margin problem.
    diagnose : bool
        On failure, solve the best-margin problem to say how far from feasible the stage was.
    best_effort : bool
        On failure, solve the best-margin problem and keep its point in
        :attr:`StageOutcome.best_effort` (a starting point for a refinement); if its point
        passes the eigenvalue check, the stage succeeds with it.
    verbose : bool
    """

    margin: float = 1e-3
    objective: str = "feasibility"
    gain_weight: float = 1e-2
    lyapunov_bound: float = 1e4
    diagnose: bool = True
    best_effort: bool = False
    verbose: bool = False

    def objective_and_weight(self) -> tuple[str, float]:
        """``(objective, gain_weight)`` with ``min-gain`` spelled as ``bounded-gains``."""
        if self.objective == "min-gain":
            return "bounded-gains", 1e3
        return self.objective, self.gain_weight


@dataclass(frozen=True)
class StageOutcome:
    """A stage's report plus, when certified, its results in scaled and original coordinates;
    ``best_effort`` holds the best-margin point of a failed stage (scaled, with the recovered
    gains) when :attr:`StageOptions.best_effort` asked for it."""

    report: StageReport
    ok: bool
    scaled: Mapping[str, np.ndarray] = field(default_factory=dict)
    original: Mapping[str, np.ndarray] = field(default_factory=dict)
    best_effort: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def status(self) -> DesignStatus:
        """How the stage ended, as the design's status."""
        if self.ok:
            return DesignStatus.FEASIBLE
        status = self.report.solve.status
        if status in (SolverStatus.INFEASIBLE, SolverStatus.INFEASIBLE_INACCURATE):
            return DesignStatus.INFEASIBLE
        if status.solved:
            return DesignStatus.INACCURATE
        return DesignStatus.ERROR


def _add_objective(problem, lyapunov_terms, gain_terms, options: StageOptions):
    """Objective and bounds per :class:`StageOptions`."""
    objective_name, gain_weight = options.objective_and_weight()
    if objective_name not in ("trace", "feasibility", "bounded-gains"):
        raise ValueError(f"unknown objective {options.objective!r}")
    if objective_name == "feasibility":
        for name, term in lyapunov_terms.items():
            problem.require_negative(f"{name}<=bound", term - options.lyapunov_bound *
                                     np.eye(term.shape[0]), kind="bound")
        for name, term in gain_terms.items():
            rows, cols = term.shape
            bound = options.lyapunov_bound
            problem.require_positive(f"|{name}|<=bound", bmat(
                [[bound * np.eye(rows), term], [term.T, bound * np.eye(cols)]]), kind="bound")
        return
    terms = list(lyapunov_terms.values())
    objective = terms[0].trace()
    for term in terms[1:]:
        objective = objective + term.trace()
    if objective_name == "bounded-gains":
        bound = problem.scalar("gain-bound")
        for name, term in gain_terms.items():
            rows, cols = term.shape
            problem.require_positive(f"|{name}|<=gain-bound", bmat(
                [[scalar_times(bound, np.eye(rows)), term],
                 [term.T, scalar_times(bound, np.eye(cols))]]), kind="bound")
        objective = objective + bound * gain_weight
    problem.minimise(objective)


def run_stage(name: str, problem: LmiProblem, backend, check: Callable, options: StageOptions,
              construction_time: float, region: Specification) -> StageOutcome:
    """Solve ``problem``; ``check(values) -> (margins, condition_numbers, lyapunov, original,
    message)`` verifies the point in original coordinates (and adds the recovered gains to
    ``values``). Failure is reported with the solver's status and message, the worst margin
    and (``options.diagnose`` or ``options.best_effort``) the best margin reached."""
    start = time.perf_counter()
    if options.objective_and_weight()[0] == "feasibility":
        # a feasibility stage needs a point that passes the check, not an optimum: a backend
        # that can (ipm) stops at the first iterate that does (early termination)
        problem.accept_when(lambda values: certificate_check(check(values)[0]).holds)
    solution = solve_lmi(problem, backend, verbose=options.verbose)
    diagnostics = {"construction_time_s": construction_time, **problem.size_summary()}
    margins, conditions, lyapunov, original, message = {}, {}, {}, {}, ""
    values = solution.values
    if solution.x is not None:
        margins, conditions, lyapunov, original, message = check(values)
        worst = max(solution.max_eigenvalues.items(), key=lambda kv: kv[1])
        diagnostics["solver_worst_block"] = {"name": worst[0], "max_eigenvalue": worst[1]}
    ok = _certified_point(solution, margins)
    best_effort = {}
    if not ok:
        message = _failure_message(name, solution.report, margins, message)
        if options.objective_and_weight()[0] == "feasibility" and \
                solution.report.status is SolverStatus.INFEASIBLE:
            message += (f"; infeasible with the unknowns bounded by lyapunov_bound = "
                        f"{options.lyapunov_bound:g} (scaled coordinates): a larger bound or "
                        "another objective may find a point")
        if options.diagnose or options.best_effort:
            relaxed, slack = problem.with_slack(bound=options.lyapunov_bound)
            relaxed_solution = solve_lmi(relaxed, backend)
            best = None if relaxed_solution.x is None else \
                float(slack.value(relaxed_solution.x)[0, 0])
            diagnostics["best_margin"] = best
            message += f"; best margin reached {best:.3g} (scaled, > 0 means infeasible)" \
                if best is not None else "; best-margin problem not solved either"
            if options.best_effort and relaxed_solution.x is not None:
                best_effort = dict(relaxed_solution.values)
                relaxed_check = check(best_effort)
                if _certified_point(relaxed_solution, relaxed_check[0]):
                    # the bounded best-margin form is certified although the primary solve
                    # was not: a design like any other, checked like any other
                    solution, values, ok, message = relaxed_solution, best_effort, True, ""
                    margins, conditions, lyapunov, original, _ = relaxed_check
    check = certificate_check(margins if solution.x is not None else {})
    certificate = Certificate(ok, f"{name}: quadratic-d-stability",
                              region, margins, conditions, lyapunov,
                              solution.report, message or "certified", check.describe())
    wall = time.perf_counter() - start + construction_time
    report = StageReport(name, solution.report, certificate, wall, diagnostics)
    return StageOutcome(report, ok, dict(values) if ok else {}, original if ok else {},
                        best_effort)


def _certified_point(solution, margins) -> bool:
    """The stage's point yields gains when it passes the eigenvalue check in the original
    coordinates (:func:`tcscframe.lmi.regions.certificate_check`), whatever the solver's
    status: the check, not the solver's word, is the proof."""
    return solution.x is not None and certificate_check(margins).holds


def _failure_message(name, report: SolveReport, margins, extra):
    parts = [f"{name} failed: solver {report.backend} status {report.status.value}"]
    if report.message:
        parts.append(f"({report.message})")
    if margins:
        worst = max(margins.items(), key=lambda kv: kv[1])
        parts.append(f"; worst certificate block {worst[0]} has relative margin "
                     f"{worst[1]:.3g} (needs < {CERTIFICATE_TOLERANCE:g})")
    if report.status is not SolverStatus.OPTIMAL and margins:
        parts.append("; the solve stopped short of the solver's tolerances at a point that "
                     "fails the eigenvalue check (another backend or other solver options "
                     "may find one that passes)")
    if extra:
        parts.append(f"; {extra}")
    return " ".join(parts)


# --------------------------------------------------------------------------------------------
# Stage 1: state feedback
# --------------------------------------------------------------------------------------------
def state_feedback_stage(polytope: ScaledPolytope, region: Specification, backend,
                         options: StageOptions = StageOptions(),
                         name: str = "stage-1") -> StageOutcome:
    """Find ``Cc = L Y^-1`` placing every ``A_i + B_i Cc`` in ``region`` with one ``Y``.

    LMIs (scaled coordinates): ``Y >= I``; for every vertex the region blocks of
    ``N_i = A_i Y + B_i L`` (paper eq. (23)) ``<= -margin I``.

    Returns
    -------
    StageOutcome
        ``original["Cc"]`` and ``scaled["Cc"]`` when certified.
    """
    start = time.perf_counter()
    n, m, _q = polytope.sizes
    zeta, alpha, radius = polytope.scaled_region(region)
    problem = LmiProblem(name)
    Y = problem.symmetric("Y", n)
    L = problem.matrix("L", m, n)
    for model, (A, B, _C) in zip(polytope.models, polytope.matrices):
        N = A @ Y + B @ L
        for block_name, block in region_blocks(N, Y, zeta, alpha, radius,
                                               prefix=f"{model.name}:").items():
            problem.require_negative(block_name, block, options.margin)
    problem.require_positive("Y>=I", Y, 1.0)
    _add_objective(problem, {"Y": Y}, {"L": L}, options)
    construction = time.perf_counter() - start

    def check(values):
        T, scaling = polytope.scaling.state, polytope.scaling
        Y_s, L_s = values["Y"], values["L"]
        Cc_s = np.linalg.solve(Y_s.T, L_s.T).T
        Cc = scaling.controller(np.zeros((n, n)), np.zeros((n, _q)), Cc_s)[2]
        Y_o = Y_s * T[:, None] * T[None, :]
        closed = {model.name: model.A + model.B @ Cc for model in polytope.models}
        margins = region_certificate_margins(closed, Y_o, region, form="X")
        conditions = {"Y": condition_number(Y_o), "Y (scaled)": condition_number(Y_s)}
        values["Cc"] = Cc_s
        return margins, conditions, {"Y": Y_o}, {"Cc": Cc}, ""

    return run_stage(name, problem, backend, check, options, construction, region)


# --------------------------------------------------------------------------------------------
# Stage 2: controller dynamics with Cc fixed
# --------------------------------------------------------------------------------------------
def controller_dynamics_stage(polytope: ScaledPolytope, gain_scaled: np.ndarray,
                              region: Specification, backend,
                              options: StageOptions = StageOptions(), *,
                              controller_max_pole_magnitude: float | None = None,
                              fixed_state_lyapunov: np.ndarray | None = None,
                              name: str = "stage-2") -> StageOutcome:
    """Find ``Ac, Bc`` with ``Cc`` (scaled, ``gain_scaled``) fixed.

    In the coordinates ``(x, e = xc - x)`` the closed loop is
    ``[[A + B Cc, B Cc], [Bc C + Ac - A - B Cc, Ac - B Cc]]``; with the Lyapunov matrix
    ``diag(P, W)`` (dual form ``N = P_cl A_cl``) and ``G = W Ac``, ``H = W Bc``::

        N_i = [[P (A_i + B_i Cc),                 P B_i Cc    ],
               [H C_i + G - W (A_i + B_i Cc),     G - W B_i Cc]]

    is linear in ``(P, W, G, H)``. This is the paper's stage with ``X = P + W``,
    ``U = -W`` (docs/lmi-synthesis.md). Recovery: ``Ac = W^-1 G``, ``Bc = W^-1 H``.

    Parameters
    ----------
    controller_max_pole_magnitude : float, optional
        Disk ``|eig(Ac)| <= r`` (rad/s) on the controller's own poles, through
        ``[[-r W, G], [G^T, -r W]] <= 0``: keeps the controller implementable.
    fixed_state_lyapunov : ndarray, optional
        If given (scaled coordinates), ``P = tau * P0`` with one scalar ``tau`` instead of a
        free ``P``: fewer unknowns, more conservative (``P0 = Y^-1`` of stage 1 fits).
    """
    start = time.perf_counter()
    n, m, q = polytope.sizes
    zeta, alpha, radius = polytope.scaled_region(region)
    Cc = np.asarray(gain_scaled, float)
    problem = LmiProblem(name)
    if fixed_state_lyapunov is None:
        P = problem.symmetric("P", n)
    else:
        P0 = 0.5 * (fixed_state_lyapunov + fixed_state_lyapunov.T)
        P0 = P0 / np.linalg.eigvalsh(P0)[0]
        tau = problem.scalar("tau")
        P = scalar_times(tau, P0)
    W = problem.symmetric("W", n)
    G = problem.matrix("G", n, n)
    H = problem.matrix("H", n, q)
    lyapunov = bmat([[P, None], [None, W]])
    for model, (A, B, C) in zip(polytope.models, polytope.matrices):
        A_sf, BK = A + B @ Cc, B @ Cc
        N = bmat([[P @ A_sf, P @ BK], [H @ C + G - W @ A_sf, G - W @ BK]])
        for block_name, block in region_blocks(N, lyapunov, zeta, alpha, radius,
                                               prefix=f"{model.name}:").items():
            problem.require_negative(block_name, block, options.margin)
    controller_radius = polytope.scaling.rate(controller_max_pole_magnitude)
    if controller_radius is not None:
        problem.require_negative("controller:disk", disk_block(G, W, controller_radius),
                                 options.margin)
    problem.require_positive("P>=I", P, 1.0)
    problem.require_positive("W>=I", W, 1.0)
    _add_objective(problem, {"P": P, "W": W}, {"G": G, "H": H}, options)
    construction = time.perf_counter() - start

    def check(values):
        scaling, T = polytope.scaling, polytope.scaling.state
        P_s = values["P"] if "P" in values else float(values["tau"][0, 0]) * P0
        W_s = values["W"]
        Ac_s = np.linalg.solve(W_s, values["G"])
        Bc_s = np.linalg.solve(W_s, values["H"])
        Ac, Bc, Cc_o = scaling.controller(Ac_s, Bc_s, Cc)
        P_o = P_s / T[:, None] / T[None, :]
        W_o = W_s / T[:, None] / T[None, :]
        identity, zeros = np.eye(n), np.zeros((n, n))
        to_error = np.block([[identity, zeros], [identity, identity]])  # [x; xc] = Te [x; e]
        from_error = np.block([[identity, zeros], [-identity, identity]])
        closed = {}
        for model in polytope.models:
            A_cl = np.block([[model.A, model.B @ Cc_o], [Bc @ model.C, Ac]])
            closed[model.name] = from_error @ A_cl @ to_error
        lyapunov_o = np.block([[P_o, zeros], [zeros, W_o]])
        margins = region_certificate_margins(closed, lyapunov_o, region, form="P")
        if controller_max_pole_magnitude is not None:
            disk = region_certificate_margins(
                {"controller": Ac}, W_o, Specification(0.0, None, controller_max_pole_magnitude),
                form="P")
            margins["controller:disk"] = disk["controller:disk"]
            margins["W>0"] = disk["lyapunov>0"]
        P_cl = from_error.T @ lyapunov_o @ from_error
        conditions = {"P": condition_number(P_o), "W": condition_number(W_o),
                      "P_cl": condition_number(P_cl), "W (scaled)": condition_number(W_s)}
        values.update({"Ac": Ac_s, "Bc": Bc_s, "Cc": Cc, "P": P_s})
        return margins, conditions, {"P": P_o, "W": W_o, CLOSED_LOOP_LYAPUNOV: P_cl}, \
            {"Ac": Ac, "Bc": Bc, "Cc": Cc_o}, ""

    return run_stage(name, problem, backend, check, options, construction, region)


