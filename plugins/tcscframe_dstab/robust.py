"""Synthesisers that succeed where the paper's two-stage design does not.

``robust-dstab`` is the two-stage design of the paper with every remedy as an option:

=============================  ==========================================================
``ordering``                   ``state-feedback-first`` (the paper: ``Cc``, then ``Ac, Bc``)
                               or ``output-injection-first`` (``Bc`` first, then ``Ac, Cc``:
                               the same stages on the transposed polytope)
``stage1_min_damping_ratio``   ``zeta_1`` aimed at by stage 1 (default: the specification's);
                               a stricter ``zeta_1 > zeta_0`` leaves stage 2 room
``stage1_objective``           ``trace`` (of the Lyapunov matrix), ``min-gain`` or
                               ``feasibility`` (:class:`tcscframe_dstab.stages.StageOptions`)
``stage1_max_pole_magnitude``  disk on the stage-1 closed loop (bounds its speed, rad/s)
``refinement``                 ``none`` or ``alternating`` (coordinate descent on the
                               bilinear problem from the two-stage result)
``condition``                  Lyapunov structure of the refinement and of the final
                               certificate: ``quadratic`` or ``vertex-dependent``
``maximise_damping``           after meeting the specification, raise ``zeta`` while it
                               stays certified (monotone), and report the guaranteed ``zeta``
=============================  ==========================================================

``dstab-lmi-dual``, ``dstab-lmi-alternating`` and ``dstab-lmi-vertex`` are the same class with
other defaults. The final certificate is always computed afresh by
:mod:`tcscframe.analysis.certificates` on the closed-loop vertices in original coordinates.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from pydantic import Field

from tcscframe.interfaces import StrictParameters, Synthesiser
from tcscframe.analysis.certificates import (closed_loop_matrices, verify_less_conservative,
                                             verify_quadratic)
from tcscframe.lti.polytope import check_design_models
from tcscframe_dstab.stages import (ScaledPolytope, StageOptions,
                                    controller_dynamics_stage, state_feedback_stage)
from tcscframe.types import (DesignResult, DesignStatus, LinearModel, SolveReport, SolverStatus,
                             Specification, StageReport, damping_ratio)

from .alternating import AlternationOptions, climb, refine
from .dual import dual_models, transpose_controller


class RobustParameters(StrictParameters):
    """Options of the robust two-stage synthesiser (see the module docstring)."""

    ordering: Literal["state-feedback-first", "output-injection-first"] = "state-feedback-first"
    stage1_min_damping_ratio: float | None = Field(
        None, ge=0.0, lt=1.0, description="zeta_1 of stage 1 (default: the specification's)")
    stage1_objective: Literal["trace", "min-gain", "feasibility"] = "trace"
    stage1_max_pole_magnitude: float | None = Field(
        None, gt=0.0, description="disk radius (rad/s) on the stage-1 closed-loop poles")
    controller_max_pole_magnitude: float | None = Field(
        None, gt=0.0, description="disk radius (rad/s) on the controller's poles (stage 2)")
    refinement: Literal["none", "alternating"] = "none"
    condition: Literal["quadratic", "vertex-dependent"] = "quadratic"
    maximise_damping: bool = False
    max_iterations: int = Field(6, gt=0, description="alternation rounds per target")
    max_rounds: int = Field(8, gt=0, description="targets tried when maximising damping")
    vertex_iterations: int = Field(3, gt=0, description="rounds per target of the "
                                   "vertex-dependent phase (each costs two large SDPs)")
    vertex_rounds: int = Field(4, gt=0, description="targets tried by the vertex-dependent "
                               "phase when maximising damping")
    margin: float = Field(1e-3, gt=0.0, description="strictness of the stage LMIs (scaled)")
    balance: bool = True


class RobustDStab(Synthesiser):
    """Polytopic D-stability design with remedies for the conservatism of the two-stage LMI."""

    name = "robust-dstab"
    Parameters = RobustParameters
    summary = ("two-stage polytopic D-stability LMI with remedies: stage-1 objectives, dual "
               "ordering, alternating refinement, vertex-dependent Lyapunov matrices")

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        return [{}]

    # -------------------------------------------------------------------------------------
    def synthesise(self, uncertainty, specification: Specification, backend) -> DesignResult:
        start = time.perf_counter()
        p = self.parameters
        models = tuple(uncertainty.vertices() if hasattr(uncertainty, "vertices")
                       else uncertainty)
        check_design_models(models, self.name)
        stages: list[StageReport] = []
        controller, two_stage_ok, note = self._two_stage(models, specification, backend, stages)
        diagnostics = {"ordering": p.ordering, "refinement": p.refinement,
                       "condition": p.condition, "two_stage_feasible": two_stage_ok}
        if controller is None:
            return self._result(specification, None, None, stages, DesignStatus.INFEASIBLE, note,
                                diagnostics, start)
        scaled = ScaledPolytope.from_models(models, p.balance)
        certified_controller = controller if two_stage_ok else None
        if p.refinement == "alternating":
            controller, certified_now, report = self._refine(scaled, controller, specification,
                                                             backend, two_stage_ok)
            stages.append(report)
            certified_controller = controller if certified_now else certified_controller
            diagnostics["alternation"] = dict(report.diagnostics)
        if certified_controller is None:
            return self._result(specification, None, None, stages, DesignStatus.INFEASIBLE,
                                note + "; the refinement did not reach the specification"
                                if p.refinement != "none" else note, diagnostics, start)
        controller = certified_controller
        guaranteed = diagnostics.get("alternation", {}).get("guaranteed_min_damping_ratio")
        certificate = None
        if guaranteed is not None and guaranteed > specification.min_damping_ratio:
            # certify the stronger region the climb reached; fall back to the specification
            stronger = Specification(guaranteed, specification.min_decay_rate,
                                     specification.max_pole_magnitude)
            certificate = self._final_certificate(models, controller, stronger, backend)
        if certificate is None or not certificate.feasible:
            certificate = self._final_certificate(models, controller, specification, backend)
        stages.append(StageReport("certificate", certificate.solve, certificate,
                                  diagnostics={"condition": certificate.condition}))
        if not certificate.feasible:
            return self._result(specification, None, certificate, stages, DesignStatus.INACCURATE,
                                "the design's own LMI held but the independent certificate "
                                f"did not: {certificate.message}", diagnostics, start)
        diagnostics.update(controller_summary(models, controller))
        return self._result(specification, controller, certificate, stages, DesignStatus.FEASIBLE,
                            "certified by " + certificate.condition, diagnostics, start)

    # -------------------------------------------------------------------------------------
    def _two_stage(self, models, specification, backend, stages):
        """The paper's two stages, in the chosen ordering. Returns ``(controller, certified,
        message)``; the controller is the best-margin stage-2 one when stage 2 failed."""
        p = self.parameters
        dual = p.ordering == "output-injection-first"
        design_models = dual_models(models) if dual else models
        scaled = ScaledPolytope.from_models(design_models, p.balance)
        zeta1 = specification.min_damping_ratio if p.stage1_min_damping_ratio is None \
            else p.stage1_min_damping_ratio
        stage1_region = Specification(max(zeta1, specification.min_damping_ratio),
                                      specification.min_decay_rate,
                                      p.stage1_max_pole_magnitude or
                                      specification.max_pole_magnitude)
        label = "output-injection" if dual else "state-feedback"
        first = state_feedback_stage(
            scaled, stage1_region, backend,
            StageOptions(margin=p.margin, objective=p.stage1_objective, diagnose=False),
            name=f"stage-1 ({label})")
        stages.append(first.report)
        if not first.ok:
            return None, False, first.report.certificate.message
        # stage 2 with the core's default (feasibility) objective; on failure its best-margin
        # point is the alternating refinement's start
        second = controller_dynamics_stage(
            scaled, first.scaled["Cc"], specification, backend,
            StageOptions(margin=p.margin, best_effort=p.refinement != "none"),
            controller_max_pole_magnitude=p.controller_max_pole_magnitude, name="stage-2")
        stages.append(second.report)
        v = second.scaled if second.ok else second.best_effort
        if not v:
            return None, False, second.report.certificate.message
        controller = scaled.controller(v["Ac"], v["Bc"], v["Cc"], self.name)
        if dual:
            controller = transpose_controller(controller, self.name)
        return controller, second.ok, (second.report.certificate.message if not second.ok
                                       else "two-stage design certified")

    def _refine(self, scaled: ScaledPolytope, controller: LinearModel, specification, backend,
                already_certified: bool):
        """Alternating refinement. With ``condition="vertex-dependent"`` the cheap quadratic
        iteration runs first and the vertex-dependent one continues from its result: the
        extended test certifies whatever the quadratic one does, so the guaranteed damping
        can only grow, and the expensive iteration starts close to its goal."""
        p = self.parameters
        start = time.perf_counter()
        conditions = ["quadratic"] + (["vertex-dependent"] if p.condition == "vertex-dependent"
                                      else [])
        best = scaled.scaled_controller(controller)
        certified_now, zeta, solve_time = already_certified, None, 0.0
        history, bracket = [], None
        for condition in conditions:
            quadratic = condition == "quadratic"
            options = AlternationOptions(condition=condition, max_iterations=(
                p.max_iterations if quadratic else p.vertex_iterations))
            rounds = p.max_rounds if quadratic else p.vertex_rounds
            if not certified_now:
                result = refine(scaled, best, specification, backend, options)
                solve_time += result.solve_time_s
                history.append({"condition": condition,
                                "target": specification.min_damping_ratio,
                                "certified": result.certified,
                                "best_margin": result.best_margin,
                                "rounds": len(result.history)})
                best = result.controller
                certified_now = result.certified
            if certified_now:
                zeta = specification.min_damping_ratio if zeta is None else zeta
                if p.maximise_damping:
                    climbed = climb(scaled, best, specification, backend, zeta_certified=zeta,
                                    zeta_max=0.95, options=options, max_rounds=rounds)
                    solve_time += climbed.solve_time_s
                    history += [{"condition": condition, **h} for h in climbed.history]
                    best, zeta, bracket = climbed.controller, climbed.zeta, climbed.bracket
        diagnostics = {"target_history": history, "guaranteed_min_damping_ratio": zeta}
        if bracket is not None:
            diagnostics["bracket"] = list(bracket)
        status = SolverStatus.OPTIMAL if certified_now else SolverStatus.INFEASIBLE
        report = StageReport(f"alternating ({p.condition})",
                             SolveReport("alternation", status, solve_time_s=solve_time),
                             wall_time_s=time.perf_counter() - start, diagnostics=diagnostics)
        return scaled.controller(*best, self.name), certified_now, report

    def _final_certificate(self, models, controller, specification, backend):
        if self.parameters.condition == "vertex-dependent":
            return verify_less_conservative(controller, models, specification, backend)
        return verify_quadratic(controller, models, specification, backend)

    def _result(self, specification, controller, certificate, stages, status, message,
                diagnostics, start):
        diagnostics = {**diagnostics, "wall_time_s": time.perf_counter() - start}
        return DesignResult(self.name, specification, controller, certificate, tuple(stages),
                            status, message, diagnostics)


def controller_summary(models, controller: LinearModel) -> dict:
    """Minimum damping on the vertices, the controller's peak gain (H-infinity norm on a
    frequency grid), norms of its matrices and its fastest pole."""
    closed = closed_loop_matrices(controller, models)
    vertex = min(float(damping_ratio(np.linalg.eigvals(A)).min()) for A in closed.values())
    return {"vertex_min_damping_ratio": vertex,
            "controller_peak_gain": peak_gain(controller),
            "controller_fastest_pole": float(np.max(np.abs(controller.poles()))),
            "norm_Bc": float(np.linalg.norm(controller.B, 2)),
            "norm_Cc": float(np.linalg.norm(controller.C, 2))}


def peak_gain(model: LinearModel, points: int = 400) -> float:
    """Largest singular value of ``C (jw I - A)^-1 B + D`` over a log grid 1e-3..1e5 rad/s
    plus a refinement around the peak; a lower bound on the H-infinity norm (exact up to the
    grid), which is what "controller gain" means in the trade-off tables."""
    def gain(w):
        response = model.C @ np.linalg.solve(1j * w * np.eye(model.n_states) - model.A,
                                             model.B) + model.D
        return float(np.linalg.svd(response, compute_uv=False)[0])

    grid = np.logspace(-3, 5, points)
    values = np.array([gain(w) for w in grid])
    k = int(np.argmax(values))
    fine = np.logspace(np.log10(grid[max(k - 1, 0)]), np.log10(grid[min(k + 1, points - 1)]), 50)
    return float(max(values[k], max(gain(w) for w in fine)))


# --------------------------------------------------------------------------------------------
# The same synthesiser with other defaults
# --------------------------------------------------------------------------------------------
class DualParameters(RobustParameters):
    ordering: Literal["state-feedback-first", "output-injection-first"] = \
        "output-injection-first"


class AlternatingParameters(RobustParameters):
    refinement: Literal["none", "alternating"] = "alternating"


class VertexParameters(RobustParameters):
    refinement: Literal["none", "alternating"] = "alternating"
    condition: Literal["quadratic", "vertex-dependent"] = "vertex-dependent"


class DualDStab(RobustDStab):
    """The dual ordering: output-injection gain ``Bc`` first, then ``Ac`` and ``Cc``."""

    name = "dstab-lmi-dual"
    Parameters = DualParameters
    summary = "two-stage polytopic D-stability LMI, output injection Bc first, then Ac, Cc"


class AlternatingDStab(RobustDStab):
    """Two-stage design refined by alternating Lyapunov and controller steps."""

    name = "dstab-lmi-alternating"
    Parameters = AlternatingParameters
    summary = "two-stage design refined by coordinate descent on the bilinear problem"


class VertexDStab(RobustDStab):
    """Alternating refinement with vertex-dependent Lyapunov matrices (extended LMIs)."""

    name = "dstab-lmi-vertex"
    Parameters = VertexParameters
    summary = ("two-stage design refined with vertex-dependent Lyapunov matrices and slack "
               "variables (Peaucelle et al. 2000)")


SYNTHESISERS = [RobustDStab, DualDStab, AlternatingDStab, VertexDStab]
