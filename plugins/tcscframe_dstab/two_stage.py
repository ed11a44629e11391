"""The ``dstab-lmi`` synthesiser: full-order dynamic output feedback placing the poles of every
model of a polytope in an LMI region, with one Lyapunov matrix (quadratic D-stability).

Kuiava, Ramos & Bretas, "Robust design of a TCSC supplementary controller to damp inter-area
oscillations", IEEE PES General Meeting 2007, sec. IV; Chilali & Gahinet, IEEE TAC 1996.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from tcscframe.analysis.diagnosis import diagnose
from tcscframe.interfaces import StrictParameters, Synthesiser
from tcscframe.lti.polytope import check_design_models
from tcscframe_dstab.stages import (ScaledPolytope, StageOptions,
                                    controller_dynamics_stage, state_feedback_stage)
from tcscframe.types import DesignResult, DesignStatus, LinearModel, Specification


class DStabilityParameters(StrictParameters):
    """Options of ``dstab-lmi`` (YAML ``synthesiser: {name: dstab-lmi, parameters: ...}``)."""

    stage1_min_damping_ratio: float | None = Field(
        None, ge=0, lt=1, description="damping ratio aimed at by stage 1; default zeta_0 + "
        "stage1_damping_boost (stage 1 must aim above the target to leave stage 2 room); "
        "see automatic_stage1")
    stage1_damping_boost: float = Field(0.05, ge=0, lt=1)
    automatic_stage1: bool = Field(
        True, description="when stage 1 fails at zeta_0 + boost (or the given damping), "
        "retry it at what the weakly controllable modes allow (pre-flight diagnosis, "
        "tcscframe.analysis.diagnosis), then half-way down to zeta_0; cases feasible at zeta_0 + "
        "boost are designed as before")
    margin: float = Field(1e-3, gt=0, description="strictness of every region LMI (scaled)")
    balance: bool = Field(True, description="common diagonal balancing and time scaling")
    # Feasibility by default, in both stages: with an objective the optimum is degenerate (a
    # face of optimal gains) and the normal equations lose definiteness near it; CVXOPT then
    # stopped short of its tolerances ("singular KKT matrix", optimal_inaccurate) after 25 to
    # 30 iterations on stage 1 of the 20-state stand-in and stage 2 of the paper's polytope and
    # of an 8-state one, whereas the bounded feasibility problem converged in 12 to 18
    # iterations to an interior point with residuals below 1e-8 on every case we measured.
    # Its "infeasible" means infeasible within lyapunov_bound, and the message says so (the
    # 23-state stand-in with seed 1 needs 1e6). The paper's solver (the LMI Control Toolbox's
    # feasp) solves a feasibility problem too.
    stage1_objective: Literal["trace", "feasibility", "bounded-gains"] = Field(
        "feasibility", description="stage 1: no objective, the Lyapunov matrix and the gain "
        "bounded by lyapunov_bound (feasibility); minimise trace(Y) (trace); or trace(Y) plus "
        "gain_weight times a bound on the gain (bounded-gains)")
    stage2_objective: Literal["trace", "feasibility", "bounded-gains"] = Field(
        "feasibility", description="stage 2 objective, as stage1_objective (P, W, G, H)")
    gain_weight: float = Field(1e-2, gt=0, description="weight of the gain bound "
                               "(objective bounded-gains)")
    # 1e4: at 1e3 stage 2 of the 8-state, 3-vertex stand-in was infeasible (best margin +2.0),
    # at 1e4 and 1e5 feasible in the same number of iterations
    lyapunov_bound: float = Field(1e4, gt=0, description="bound on the Lyapunov matrices "
                                  "and on the norm of every gain unknown (scaled "
                                  "coordinates) under the feasibility objective")
    controller_max_pole_magnitude: float | None = Field(
        None, gt=0, description="disk |eig(Ac)| <= r, rad/s, on the controller's own poles; "
        "default pole_bound_factor times the fastest plant pole")
    pole_bound_factor: float | None = Field(
        10.0, gt=0, description="default disks, as a multiple of the fastest vertex pole: on "
        "the stage-1 closed loop (unless the specification has a disk) and on the controller's"
        " poles. They keep the unknowns bounded (without them high-gain directions make the "
        "optimum drift to infinity and interior-point solvers diverge) and the controller "
        "implementable. None switches them off")
    stage2_state_lyapunov: Literal["free", "from-stage-1"] = Field(
        "free", description="free P in stage 2, or P = tau * Y^-1 from stage 1 (fewer "
        "unknowns, more conservative)")
    diagnose: bool = Field(True, description="on failure, solve the best-margin problem")
    verbose: bool = False
    design_order: int | Literal["auto"] | None = Field(
        None, description="reduce-then-design: design on a reduced polytope of this "
        "order (one projection for every vertex), then certify the controller on the "
        "full-order vertices (docs/scaling.md); 'auto': the smallest order that keeps every "
        "poorly damped and electromechanical mode, then 1.5 and 2 times it until a controller "
        "is found (the orders tried in diagnostics['design_orders_tried']); None designs on "
        "the full polytope")
    model_reduction: Literal["modal", "balanced"] = Field(
        "modal", description="reduction of the polytope for design_order: modal truncation "
        "keeping the least damped modes, or balanced truncation with Gramians summed over "
        "the vertices")
    controller_order: int | None = Field(
        None, ge=1, description="with design_order: reduce the designed controller to this "
        "order (balanced truncation) before certifying it on the full polytope")
    design_margin: float = Field(
        0.0, ge=0, lt=0.5, description="with design_order: design on the reduced polytope "
        "for zeta_0 + design_margin, leaving room for the neglected dynamics")
    controller_reducer: str = Field(
        "balanced-truncation", description="with controller_order: the reducer (by name) "
        "applied to the designed controller")
    certification_samples: int = Field(
        50, ge=0, description="with design_order: interior points of the full polytope "
        "checked by eigenvalues besides the LMI certificate")
    automatic_lyapunov_bound: bool = Field(
        True, description="when a stage is infeasible under the feasibility objective, whose "
        "unknowns lyapunov_bound bounds, solve it once more with 100 times the bound (the "
        "bounds tried in diagnostics['lyapunov_bounds_tried'])")

    @field_validator("design_order")
    @classmethod
    def _positive_order(cls, value):
        if isinstance(value, int) and value < 1:
            raise ValueError("design_order must be at least 1 (or 'auto')")
        return value


def automatic_design_orders(models, method: str = "modal") -> tuple[tuple[int, ...], str]:
    """The design orders ``design_order: auto`` tries, and why: the smallest that keeps every
    mode the modal reduction must keep (:func:`required_design_order`), then 1.5 and 2 times
    it, each below the full order; with the modal reduction each the order it really gives
    (whole modes: one below when a complex pair does not fit), none twice."""
    from tcscframe.reduction.reduced_design import modal_reduced_order, required_design_order

    required = required_design_order(models)
    n = models[0].n_states
    orders = []
    for factor in (1.0, 1.5, 2.0):
        order = min(int(np.ceil(factor * required.order)), n - 1)
        if order >= 1 and method == "modal":
            order = modal_reduced_order(models, order)
        if order >= 1 and order not in orders:
            orders.append(order)
    return tuple(orders), required.explain()


def _automatic_design_order(attempt, models, name, specification,
                            method: str = "modal") -> DesignResult:
    from dataclasses import replace

    orders, why = automatic_design_orders(models, method)
    tried, result = [], None
    for order in orders:
        result = attempt(order)
        # the order the reduction gave (the modal one keeps whole modes: it can be one below)
        tried.append({"requested_design_order": order,
                      "design_order": result.diagnostics.get("design_order", order),
                      "status": str(result.status),
                      "verdict": result.diagnostics.get("verdict"),
                      "failed_stage": result.diagnostics.get("failed_stage")})
        # a controller, or a verdict no larger order changes (the pre-flight's)
        if result.controller is not None or \
                result.diagnostics.get("failed_stage") == "pre-flight":
            break
    if result is None:
        return DesignResult(name, specification, None, None, (), DesignStatus.INFEASIBLE,
                            f"design_order auto: no order below the full {models[0].n_states} "
                            f"states ({why}); design on the full polytope (no design_order)")
    diagnostics = {**dict(result.diagnostics), "design_orders_tried": tried,
                   "design_order_rule": why}
    message = result.message
    if result.controller is None and len(tried) > 1:
        message += (f" (design_order auto tried {[t['design_order'] for t in tried]}; "
                    f"{why})")
    return replace(result, diagnostics=diagnostics, message=message)


def _hardest(preflight, stage: str) -> str:
    """The modes of the pre-flight diagnosis that most likely make ``stage`` infeasible."""
    modes = preflight.hardest_modes(stage)
    if not modes:
        return ""
    measure = "controllability" if stage == "stage-1" else "min(controllability, observability)"
    return (f"; hardest modes outside the {'stage-1' if stage == 'stage-1' else 'target'} "
            f"region (smallest {measure}): " + "; ".join(m.describe() for m in modes))


def _fastest_pole(models) -> float:
    """Largest eigenvalue magnitude over the vertices (rad/s), at least 1e-6."""
    return max(1e-6, max(float(np.max(np.abs(m.poles()))) for m in models))


class DStabilityLmi(Synthesiser):
    """Two-stage polytopic D-stability LMI design (state feedback, then controller dynamics).

    Stage 1 finds ``Cc`` with the sector LMI on ``A_i Y + B_i L`` at a damping ratio above the
    target; stage 2 finds ``Ac, Bc`` with ``Cc`` fixed and a common closed-loop Lyapunov matrix.
    A stage that fails stops the design: no controller, a status and a message naming the stage,
    the solver's status and residuals and the best margin reached.
    """

    name = "dstab-lmi"
    Parameters = DStabilityParameters
    summary = "polytopic D-stability LMI output feedback (Kuiava, Ramos & Bretas 2007)"

    def options(self, stage: int) -> StageOptions:
        """The :class:`StageOptions` of stage 1 or 2."""
        p = self.parameters
        objective = p.stage1_objective if stage == 1 else p.stage2_objective
        return StageOptions(margin=p.margin, objective=objective, gain_weight=p.gain_weight,
                            lyapunov_bound=p.lyapunov_bound, diagnose=p.diagnose,
                            verbose=p.verbose)

    def stage1_region(self, specification: Specification, models,
                      zeta: float | None = None) -> Specification:
        """Stage 1's region: ``zeta`` (default: ``stage1_min_damping_ratio`` or ``zeta_0 +
        boost``) with the specification's strip and a disk (its own or the default one)."""
        p = self.parameters
        if zeta is None:
            zeta = p.stage1_min_damping_ratio
        if zeta is None:
            zeta = min(specification.min_damping_ratio + p.stage1_damping_boost, 0.99)
        radius = specification.max_pole_magnitude
        if radius is None and p.pole_bound_factor is not None:
            radius = p.pole_bound_factor * _fastest_pole(models)
        return Specification(zeta, specification.min_decay_rate, radius)

    def preflight(self, models, specification: Specification):
        """The pre-flight diagnosis (:func:`tcscframe.analysis.diagnosis.diagnose`) with this
        synthesiser's stage-1 choice: given, automatic, or ``zeta_0 + boost``."""
        p = self.parameters
        requested = p.stage1_min_damping_ratio
        if requested is None and not p.automatic_stage1:
            requested = min(specification.min_damping_ratio + p.stage1_damping_boost, 0.99)
        return diagnose(models, specification, stage1_damping_ratio=requested,
                        boost=p.stage1_damping_boost, balance=p.balance)

    def controller_pole_bound(self, models) -> float | None:
        p = self.parameters
        if p.controller_max_pole_magnitude is not None:
            return p.controller_max_pole_magnitude
        if p.pole_bound_factor is not None:
            return p.pole_bound_factor * _fastest_pole(models)
        return None

    def synthesise(self, uncertainty, specification: Specification, backend) -> DesignResult:
        models = tuple(uncertainty.vertices())
        check_design_models(models, self.name)
        if self.parameters.design_order is not None:
            from tcscframe.reduction.reduced_design import reduce_then_design

            from tcscframe.registry import get_registry

            p = self.parameters
            # the registry that created this synthesiser (the run's), the process-wide one
            # only for a synthesiser instantiated directly
            registry = self.registry or get_registry()
            reducer = None if p.controller_order is None else \
                registry.create("reducer", p.controller_reducer)

            def attempt(order):
                return reduce_then_design(
                    lambda reduced, spec: self.design(reduced, spec, backend), uncertainty,
                    specification, backend, order=order, method=p.model_reduction,
                    controller_order=p.controller_order, controller_reducer=reducer,
                    design_margin=p.design_margin, interior_samples=p.certification_samples,
                    name=self.name)

            if p.design_order != "auto":
                return attempt(p.design_order)
            return _automatic_design_order(attempt, models, self.name, specification,
                                           p.model_reduction)
        return self.design(models, specification, backend)

    def design(self, models, specification: Specification, backend) -> DesignResult:
        """Both stages on the polytope of ``models`` (after the pre-flight diagnosis)."""
        start = time.perf_counter()
        models = tuple(models)
        preflight = self.preflight(models, specification)
        diagnostics = {"backend": getattr(backend, "name", type(backend).__name__),
                       "n_states": models[0].n_states, "n_vertices": len(models),
                       "preflight": preflight.as_dict()}
        if preflight.blocking:
            diagnostics["wall_time_s"] = time.perf_counter() - start
            diagnostics["failed_stage"] = "pre-flight"
            message = ("infeasible before any LMI: no controller from this input and output "
                       "can move " + "; ".join(m.describe() for m in preflight.blocking)
                       + ". " + " ".join(preflight.advice))
            return DesignResult(self.name, specification, None, None, (), DesignStatus.INFEASIBLE,
                                message, diagnostics)
        polytope = ScaledPolytope.from_models(models, balance=self.parameters.balance)
        diagnostics["time_scale_rad_s"] = polytope.scaling.frequency

        first, tried, bounds = self._stage1(polytope, specification, models, preflight,
                                            backend)
        diagnostics["lyapunov_bounds_tried"] = {"stage-1": bounds}
        diagnostics["stage1_damping_ratios_tried"] = tried
        diagnostics["stage1_damping_ratio"] = tried[-1] if first.ok else None
        if not first.ok:
            return self._failed(specification, first, (first.report,), diagnostics, start,
                                _hardest(preflight, "stage-1"))
        fixed = None
        if self.parameters.stage2_state_lyapunov == "from-stage-1":
            fixed = np.linalg.inv(first.scaled["Y"])
        second, bounds = self._bounded(lambda options: controller_dynamics_stage(
            polytope, first.scaled["Cc"], specification, backend, options,
            controller_max_pole_magnitude=self.controller_pole_bound(models),
            fixed_state_lyapunov=fixed), self.options(2))
        diagnostics["lyapunov_bounds_tried"]["stage-2"] = bounds
        stages = (first.report, second.report)
        if not second.ok:
            return self._failed(specification, second, stages, diagnostics, start,
                                _hardest(preflight, "specification"))

        plant = models[0]
        result = second.original
        controller = LinearModel(
            result["Ac"], result["Bc"], result["Cc"], np.zeros((plant.n_inputs,
                                                                plant.n_outputs)),
            state_names=tuple(f"xc{k}" for k in range(plant.n_states)),
            input_names=plant.output_names, output_names=plant.input_names,
            name=self.name, metadata={"synthesiser": self.name,
                                      "backend": diagnostics["backend"],
                                      "min_damping_ratio": specification.min_damping_ratio})
        diagnostics.update(self._vertex_check(models, controller, specification))
        diagnostics["wall_time_s"] = time.perf_counter() - start
        return DesignResult(self.name, specification, controller, second.report.certificate,
                            stages, DesignStatus.FEASIBLE, "both stages certified", diagnostics)

    def _stage1(self, polytope, specification, models, preflight, backend):
        """Stage 1 at ``zeta_0 + boost`` (or the given damping); with the automatic choice,
        when that fails, again at what the weakly controllable modes allow (the pre-flight
        cap), then half-way down to ``zeta_0``. Returns ``(outcome, dampings tried)``: cases
        that are feasible at ``zeta_0 + boost`` are designed exactly as before."""
        p = self.parameters
        zeta0 = specification.min_damping_ratio
        default = p.stage1_min_damping_ratio
        if default is None:
            default = min(zeta0 + p.stage1_damping_boost, 0.99)
        candidates = [default]
        if preflight.automatic:
            lower = preflight.stage1_damping_ratio if preflight.capping else \
                0.5 * (default + zeta0)
            for zeta in (lower, 0.5 * (lower + zeta0)):
                if zeta - zeta0 > 2e-3 and zeta < candidates[-1] - 2e-3:
                    candidates.append(zeta)
        tried, bounds = [], [self.parameters.lyapunov_bound]
        for k, zeta in enumerate(candidates):
            last = k == len(candidates) - 1
            options = self.options(1)
            if not last:  # the best-margin diagnosis only for the attempt that is reported
                from dataclasses import replace

                options = replace(options, diagnose=False)
            tried.append(zeta)
            region = self.stage1_region(specification, models, zeta)

            def solve(options, region=region):
                return state_feedback_stage(polytope, region, backend, options)

            # the larger bound only for the last damping: the retry is the costly part
            outcome, bounds = self._bounded(solve, options) if last else \
                (solve(options), bounds)
            if outcome.ok:
                break
        return outcome, tried, bounds

    def _bounded(self, solve, options):
        """``solve(options)``; when it is infeasible under the feasibility objective (the
        unknowns bounded by ``lyapunov_bound``) and ``automatic_lyapunov_bound``, once more
        with 100 times the bound. Returns ``(outcome, bounds tried)``: the last attempt's
        outcome, whose message names its bound."""
        from dataclasses import replace

        from tcscframe.types import SolverStatus

        outcome = solve(options)
        bounds = [options.lyapunov_bound]
        solve_report = outcome.report.certificate.solve
        if (outcome.ok or not self.parameters.automatic_lyapunov_bound
                or options.objective_and_weight()[0] != "feasibility"
                or solve_report is None or solve_report.status is not SolverStatus.INFEASIBLE):
            return outcome, bounds
        larger = replace(options, lyapunov_bound=100 * options.lyapunov_bound)
        bounds.append(larger.lyapunov_bound)
        return solve(larger), bounds

    def _failed(self, specification, outcome, stages, diagnostics, start, hardest=""):
        diagnostics["wall_time_s"] = time.perf_counter() - start
        diagnostics["failed_stage"] = outcome.report.name
        message = outcome.report.certificate.message + hardest
        return DesignResult(self.name, specification, None, outcome.report.certificate, stages,
                            outcome.status, message, diagnostics)

    @staticmethod
    def _vertex_check(models, controller, specification):
        """Closed-loop eigenvalues of every vertex, as a second, independent check."""
        from tcscframe.lti.loops import closed_loop
        from tcscframe.types import damping_ratio

        damping = {}
        inside = True
        for model in models:
            eigenvalues = np.linalg.eigvals(closed_loop(model, controller).A)
            damping[model.name] = float(np.min(damping_ratio(eigenvalues)))
            inside = inside and specification.contains(eigenvalues)
        return {"vertex_min_damping_ratio": damping, "vertices_in_region": inside,
                "controller_poles_max_magnitude": float(np.max(np.abs(controller.poles())))}
