"""The two stages of the polytopic design, with the options that remedy their conservatism.

This is our own implementation of the method of ``docs/robust-design.md`` (DESIGN.md sec. 2),
written here because plugins never import each other: the ``dstab-lmi`` plugin has its own.
What is new is what stage 1 aims at (a stricter damping ``zeta_1``, a bound on the closed-loop
speed, a minimum-norm gain), the bounded "best-margin" form of stage 2 (which yields a starting
point for :mod:`.alternating` when stage 2 is infeasible), and the dual ordering, which is the
same two stages applied to the transposed polytope (:func:`dual_models`).

Every stage works in the balanced coordinates of :func:`tcscframe.lmi.scale_models` and checks
its own certificate by eigenvalues after mapping it back to the original coordinates.

References: Chilali & Gahinet, IEEE TAC 1996; Kuiava, Ramos & Bretas, IEEE PES GM 2007;
Ramos, Alberto & Bretas, IEEE Trans. Power Systems 2004.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from tcscframe.lmi import (LmiProblem, PolytopeScaling, bmat, certified, condition_number,
                           disk_block, region_blocks, region_certificate_margins, scalar_times,
                           scale_models, solve_lmi)
from tcscframe.types import (Certificate, LinearModel, SolveReport, Specification,
                             StageReport)


@dataclass(frozen=True)
class Scaled:
    """The vertices, their balanced matrices ``(A_s, B_s, C_s)`` and the scaling."""

    models: tuple[LinearModel, ...]
    scaling: PolytopeScaling
    matrices: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]

    @classmethod
    def from_models(cls, models: Sequence[LinearModel], balance: bool = True) -> "Scaled":
        models = tuple(models)
        if balance:
            scaling, matrices = scale_models(models)
        else:
            first = models[0]
            scaling = PolytopeScaling(np.ones(first.n_states), 1.0, np.ones(first.n_inputs),
                                      np.ones(first.n_outputs))
            matrices = [scaling.model(m.A, m.B, m.C) for m in models]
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
        """The controller in original coordinates as a model ``y -> u``."""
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


def dual_models(models: Sequence[LinearModel]) -> tuple[LinearModel, ...]:
    """The transposed plants ``(A^T, C^T, B^T)``: the closed loop of the dual plant with the
    dual controller ``(Ac^T, Cc^T, Bc^T)`` is the transpose of the original closed loop, so
    both have the same eigenvalues and a design for one is a design for the other."""
    return tuple(LinearModel(m.A.T, m.C.T, m.B.T, m.D.T, state_names=m.state_names,
                             input_names=m.output_names, output_names=m.input_names,
                             name=m.name, metadata=m.metadata) for m in models)


def transpose_controller(controller: LinearModel, name: str) -> LinearModel:
    """``(Ac^T, Cc^T, Bc^T)`` with inputs and outputs swapped (see :func:`dual_models`)."""
    return LinearModel(controller.A.T, controller.C.T, controller.B.T, controller.D.T,
                       state_names=controller.state_names,
                       input_names=controller.output_names,
                       output_names=controller.input_names, name=name)


@dataclass(frozen=True)
class StageResult:
    """A stage's report, whether it is certified, and its matrices (scaled coordinates)."""

    report: StageReport
    ok: bool
    values: dict


def _certificate(ok, name, specification, margins, conditions, lyapunov, report, message):
    return Certificate(ok, f"{name}: quadratic-d-stability", specification, margins, conditions,
                       lyapunov, report, message or ("certified" if ok else "not certified"))


def _failure(name, report: SolveReport, margins):
    text = f"{name} failed: solver {report.backend} status {report.status.value}"
    if margins:
        worst = max(margins, key=margins.get)
        text += f"; worst block {worst} has relative margin {margins[worst]:.3g}"
    return text


# --------------------------------------------------------------------------------------------
# Stage 1: state feedback
# --------------------------------------------------------------------------------------------
def state_feedback_stage(scaled: Scaled, region: Specification, backend, *,
                         objective: str = "trace", margin: float = 1e-3,
                         name: str = "stage-1") -> StageResult:
    """``Cc = L Y^-1`` placing every ``A_i + B_i Cc`` in ``region`` with one ``Y >= I``.

    Parameters
    ----------
    region : Specification
        What stage 1 aims at: ``zeta_1`` (a stricter damping than the final ``zeta_0`` leaves
        stage 2 room), and optionally the disk ``|s| <= r`` that bounds the closed-loop speed.
    objective : {"trace", "min-gain"}
        ``"trace"`` minimises ``trace(Y)``; ``"min-gain"`` minimises a bound ``kappa`` on
        ``||L||`` (with ``Y >= I`` this bounds ``||Cc|| <= kappa`` in scaled coordinates) plus
        ``1e-3 trace(Y)`` to keep ``Y`` bounded (minimising ``||L||`` alone was ill-posed,
        DESIGN.md sec. 4).
    """
    if objective not in ("trace", "min-gain"):
        raise ValueError(f"unknown stage-1 objective {objective!r}")
    start = time.perf_counter()
    n, m, _q = scaled.sizes
    zeta, alpha, radius = scaled.scaled_region(region)
    problem = LmiProblem(name)
    Y = problem.symmetric("Y", n)
    L = problem.matrix("L", m, n)
    for model, (A, B, _C) in zip(scaled.models, scaled.matrices):
        for block_name, block in region_blocks(A @ Y + B @ L, Y, zeta, alpha, radius,
                                               prefix=f"{model.name}:").items():
            problem.require_negative(block_name, block, margin)
    problem.require_positive("Y>=I", Y, 1.0)
    if objective == "trace":
        problem.minimise(Y.trace())
    else:
        kappa = problem.scalar("kappa")
        problem.require_positive("|L|<=kappa", bmat(
            [[scalar_times(kappa, np.eye(m)), L], [L.T, scalar_times(kappa, np.eye(n))]]),
            kind="bound")
        problem.minimise(kappa + Y.trace() * 1e-3)
    solution = solve_lmi(problem, backend)
    values, margins, lyapunov, conditions = {}, {}, {}, {}
    if solution.x is not None:
        Y_s, L_s = solution.values["Y"], solution.values["L"]
        Cc_s = np.linalg.solve(Y_s.T, L_s.T).T
        Cc = scaled.scaling.controller(np.zeros((n, n)), np.zeros((n, _q)), Cc_s)[2]
        T = scaled.scaling.state
        Y_o = Y_s * T[:, None] * T[None, :]
        closed = {model.name: model.A + model.B @ Cc for model in scaled.models}
        margins = region_certificate_margins(closed, Y_o, region, form="X")
        values = {"Cc": Cc_s, "Y": Y_s}
        lyapunov = {"Y": Y_o}
        conditions = {"Y": condition_number(Y_o)}
    ok = solution.x is not None and solution.report.status.solved and certified(margins)
    message = "" if ok else _failure(name, solution.report, margins)
    report = StageReport(name, solution.report, _certificate(
        ok, name, region, margins, conditions, lyapunov, solution.report, message),
        time.perf_counter() - start, {**problem.size_summary(), "objective": objective})
    return StageResult(report, ok, values)


# --------------------------------------------------------------------------------------------
# Stage 2: controller dynamics with Cc fixed
# --------------------------------------------------------------------------------------------
def _error_coordinates(n):
    identity, zeros = np.eye(n), np.zeros((n, n))
    to_error = np.block([[identity, zeros], [identity, identity]])  # [x; xc] = Te [x; e]
    from_error = np.block([[identity, zeros], [-identity, identity]])
    return to_error, from_error


def controller_dynamics_stage(scaled: Scaled, gain_scaled: np.ndarray,
                              region: Specification, backend, *, margin: float = 1e-3,
                              controller_max_pole_magnitude: float | None = None,
                              best_effort: bool = True, bound: float = 1e4,
                              name: str = "stage-2") -> StageResult:
    """``Ac, Bc`` with ``Cc`` fixed (DESIGN.md sec. 2).

    In the coordinates ``(x, e = xc - x)`` with the Lyapunov matrix ``diag(P, W)`` (dual
    form) and ``G = W Ac``, ``H = W Bc``, the matrix
    ``N_i = [[P (A_i + B_i Cc), P B_i Cc], [H C_i + G - W (A_i + B_i Cc), G - W B_i Cc]]`` is
    linear in ``(P, W, G, H)``; ``Ac = W^-1 G``, ``Bc = W^-1 H``.

    Parameters
    ----------
    controller_max_pole_magnitude : float, optional
        Disk ``|eig(Ac)| <= r`` (rad/s) on the controller's own poles.
    best_effort : bool
        When the stage is not certified, solve its best-margin form (minimise ``t`` with every
        region block ``<= t I``, unknowns bounded by ``bound``) and return that controller in
        ``values`` (``ok`` stays false) as a starting point for the alternating refinement.
    """
    start = time.perf_counter()
    problem, handles = _stage2_problem(scaled, gain_scaled, region, margin,
                                       controller_max_pole_magnitude, name)
    problem.minimise(handles["P"].trace() + handles["W"].trace())
    solution = solve_lmi(problem, backend)
    result = _stage2_check(scaled, gain_scaled, region, solution, controller_max_pole_magnitude)
    ok, values, margins, lyapunov, conditions = result
    diagnostics = problem.size_summary()
    if not ok and best_effort:
        relaxed, slack = problem.with_slack(bound=bound)
        relaxed_solution = solve_lmi(relaxed, backend)
        if relaxed_solution.x is not None:
            diagnostics["best_margin"] = float(slack.value(relaxed_solution.x)[0, 0])
            relaxed_check = _stage2_check(scaled, gain_scaled, region, relaxed_solution,
                                          controller_max_pole_magnitude)
            values = relaxed_check[1]
            if relaxed_check[0]:
                # the bounded form is certified although the primary solve was not (a
                # numerical failure of the latter): keep it, it is checked like any other
                ok, values, margins, lyapunov, conditions = relaxed_check
                solution = relaxed_solution
    message = "" if ok else _failure(name, solution.report, margins) + (
        f"; best margin {diagnostics['best_margin']:.3g} (scaled, > 0 means infeasible)"
        if "best_margin" in diagnostics else "")
    report = StageReport(name, solution.report, _certificate(
        ok, name, region, margins, conditions, lyapunov, solution.report, message),
        time.perf_counter() - start, diagnostics)
    return StageResult(report, ok, values)


def _stage2_problem(scaled, Cc, region, margin, controller_radius, name):
    n, _m, q = scaled.sizes
    zeta, alpha, radius = scaled.scaled_region(region)
    problem = LmiProblem(name)
    P = problem.symmetric("P", n)
    W = problem.symmetric("W", n)
    G = problem.matrix("G", n, n)
    H = problem.matrix("H", n, q)
    lyapunov = bmat([[P, None], [None, W]])
    for model, (A, B, C) in zip(scaled.models, scaled.matrices):
        A_sf, BK = A + B @ Cc, B @ Cc
        N = bmat([[P @ A_sf, P @ BK], [H @ C + G - W @ A_sf, G - W @ BK]])
        for block_name, block in region_blocks(N, lyapunov, zeta, alpha, radius,
                                               prefix=f"{model.name}:").items():
            problem.require_negative(block_name, block, margin)
    radius_s = scaled.scaling.rate(controller_radius)
    if radius_s is not None:
        problem.require_negative("controller:disk", disk_block(G, W, radius_s), margin)
    problem.require_positive("P>=I", P, 1.0)
    problem.require_positive("W>=I", W, 1.0)
    return problem, {"P": P, "W": W}


def _stage2_values(values, Cc):
    W = values["W"]
    return {"Ac": np.linalg.solve(W, values["G"]), "Bc": np.linalg.solve(W, values["H"]),
            "Cc": np.asarray(Cc, float), "P": values["P"], "W": W}


def _stage2_check(scaled, Cc_s, region, solution, controller_radius):
    if solution.x is None:
        return False, {}, {}, {}, {}
    values = _stage2_values(solution.values, Cc_s)
    n = scaled.sizes[0]
    T = scaled.scaling.state
    to_error, from_error = _error_coordinates(n)
    Ac, Bc, Cc = scaled.scaling.controller(values["Ac"], values["Bc"], Cc_s)
    closed = {name: from_error @ A_cl @ to_error
              for name, A_cl in scaled.closed_loops(Ac, Bc, Cc, scaled=False).items()}
    P_o = values["P"] / T[:, None] / T[None, :]
    W_o = values["W"] / T[:, None] / T[None, :]
    zeros = np.zeros((n, n))
    lyapunov_o = np.block([[P_o, zeros], [zeros, W_o]])
    margins = region_certificate_margins(closed, lyapunov_o, region, form="P")
    if controller_radius is not None:
        disk = region_certificate_margins({"controller": Ac}, W_o,
                                          Specification(0.0, None, controller_radius), form="P")
        margins["controller:disk"] = disk["controller:disk"]
    P_cl = from_error.T @ lyapunov_o @ from_error
    ok = solution.report.status.solved and certified(margins)
    return ok, values, margins, {"P_cl": P_cl}, {"P": condition_number(P_o),
                                                 "W": condition_number(W_o)}
