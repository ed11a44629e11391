"""``dstab-lmi-targeted``: the engineer's specification (target modes at their damping, the other
modes no worse than open loop) through the two LMI stages.

The two stages design on the modal subspace of the target modes
(:func:`tcscframe.reduction.targeted.target_projection`), for the targets' damping; the
controller is then certified on the full-order closed loop of every vertex in the floor cone
(:func:`~tcscframe.reduction.targeted.certify_floor`) and judged mode by mode by exact
eigenvalues (:func:`tcscframe.analysis.targets.check_specification`). Why this is sound:
``docs/lmi-synthesis.md`` §9 and :mod:`tcscframe.reduction.targeted`.
"""

from __future__ import annotations

import time

from pydantic import Field, model_validator

from tcscframe.analysis.targets import check_specification
from tcscframe.errors import ModelError
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import check_design_models
from tcscframe.reduction.reduced_design import VERDICT_CERTIFIED, VERDICT_UNCERTIFIED
from tcscframe.reduction.targeted import certify_floor, target_projection, targeted_regions
from tcscframe.schema import ModesSpec
from tcscframe.types import DesignResult, DesignStatus, LinearModel, Specification

from .two_stage import DStabilityLmi, DStabilityParameters


#: ``dstab-lmi``'s reduce-then-design options, which the targeted route replaces.
REDUCE_THEN_DESIGN = frozenset({"design_order", "model_reduction", "controller_order",
                                "controller_reducer", "certification_samples"})


class TargetedParameters(DStabilityParameters):
    """``dstab-lmi``'s options plus the engineer's specification the design is for."""

    modes: ModesSpec = Field(description="the engineer's specification (the same fields as "
                             "validation.modes): target modes, delta, floor, band")
    keep_dominant: int = Field(
        0, ge=0, description="also design on this many dominant other modes already inside "
        "stage 1's cone (actuator, washout poles)")

    design_margin: float = Field(
        0.0, ge=0, lt=0.5, description="design the target modes for their damping plus this, "
        "leaving room for the modes the design model neglects")

    @model_validator(mode="after")
    def _no_reduce_then_design(self):
        given = sorted(REDUCE_THEN_DESIGN & self.model_fields_set)
        if given:
            raise ValueError(f"{', '.join(given)} do(es) not apply: dstab-lmi-targeted designs "
                             "on the target modes' subspace (keep_dominant adds modes to it)")
        return self


class TargetedDStabilityLmi(DStabilityLmi):
    """Two-stage D-stability design for the target modes; the full closed loop certified in
    the floor cone and judged mode by mode (module docstring)."""

    name = "dstab-lmi-targeted"
    Parameters = TargetedParameters
    summary = ("the engineer's specification through the LMI stages: design on the target "
               "modes, the full closed loop certified in the floor cone")

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        # the conformance polytope's 0.32 Hz mode as the target, at the conformance damping
        return [{"modes": {"targets": [{"band_hz": [0.1, 1.0], "min_damping_ratio": 0.1}]}}]

    def synthesise(self, uncertainty, specification: Specification, backend) -> DesignResult:
        start = time.perf_counter()
        models = tuple(uncertainty.vertices())
        check_design_models(models, self.name)
        spec = self.parameters.modes.build()
        controller, failure, stages, diagnostics = self.design_on_targets(
            models, spec, specification, backend)
        if controller is None:
            diagnostics["wall_time_s"] = time.perf_counter() - start
            return failure
        return self.judge(models, controller, spec, specification, backend, stages,
                          diagnostics, start)

    def design_on_targets(self, models, spec, specification: Specification, backend):
        """Steps 1 of the route: the two stages on the target modes' subspace of ``models``.
        Returns ``(controller, None, stages, diagnostics)`` or ``(None, failed DesignResult,
        stages, diagnostics)``."""
        p = self.parameters
        regions = targeted_regions(models, spec)
        design_region = Specification(min(regions.target.min_damping_ratio + p.design_margin,
                                          0.99), regions.target.min_decay_rate,
                                      specification.max_pole_magnitude)
        diagnostics = {"route": "targeted", "n_states": models[0].n_states,
                       "n_vertices": len(models)}
        # a dominant mode joins the design model only when already inside stage 1's cone
        # (above the design damping by the stage-1 boost): stage 1 would have to move it
        stage1 = self.stage1_region(design_region, models).min_damping_ratio
        try:
            projection = target_projection(
                models, spec, keep_dominant=p.keep_dominant,
                design_damping=max(design_region.min_damping_ratio, stage1))
        except ModelError as exc:
            return None, DesignResult(self.name, specification, None, None, (),
                                      DesignStatus.INFEASIBLE, str(exc), diagnostics), (), \
                diagnostics
        diagnostics.update({"design_order": projection.order,
                            "kept_modes": [[lam.real, lam.imag, why] for lam, why in
                                           projection.kept],
                            "design_min_damping_ratio": design_region.min_damping_ratio})
        inner = self.design(projection.models, design_region, backend)
        diagnostics["reduced_design"] = dict(inner.diagnostics)
        if inner.controller is None:
            return None, DesignResult(
                self.name, specification, None, inner.certificate, inner.stages, inner.status,
                f"design on the {projection.order} target-mode states failed: "
                f"{inner.message}", diagnostics), inner.stages, diagnostics
        controller = LinearModel(
            inner.controller.A, inner.controller.B, inner.controller.C, inner.controller.D,
            state_names=inner.controller.state_names, input_names=inner.controller.input_names,
            output_names=inner.controller.output_names, name=self.name,
            metadata={**dict(inner.controller.metadata), "synthesiser": self.name,
                      "design_order": projection.order})
        return controller, None, inner.stages, diagnostics

    def judge(self, models, controller, spec, specification: Specification, backend, stages,
              diagnostics, start) -> DesignResult:
        """Steps 2 and 3: the floor certificate on the full closed loops and each mode by
        exact eigenvalues; the verdict."""
        regions = targeted_regions(models, spec)
        diagnostics.update({"floor_damping_ratio": regions.floor.min_damping_ratio,
                            "floor_set_by": regions.floor_reason})
        check = check_specification(models, [closed_loop(m, controller) for m in models], spec)
        diagnostics["engineer_specification"] = check.as_dict()
        floor = regions.floor.min_damping_ratio
        if not check.passed:
            # no controller whatever a certificate would say: the LMI is not solved
            diagnostics["wall_time_s"] = time.perf_counter() - start
            failing = [v for v in check.verdicts if not v.passed]
            detail = "; ".join(f"{v.point}: {v.role} {v.frequency_hz:.3f} Hz at "
                               f"{v.closed_loop_damping:.2%} (required {v.required:.2%})"
                               for v in failing[:5])
            return DesignResult(self.name, specification, None, None, stages,
                                DesignStatus.INFEASIBLE,
                                f"the controller designed on the target modes misses the "
                                f"engineer's specification at the vertices: {detail}"
                                + (f" and {len(failing) - 5} more" if len(failing) > 5 else "")
                                + "; try design_margin or keep_dominant", diagnostics)
        certificate = certify_floor(controller, models, regions.floor, backend)
        diagnostics["certified"] = bool(certificate.feasible)
        diagnostics["wall_time_s"] = time.perf_counter() - start
        n = len(models)
        if certificate.feasible:
            diagnostics["verdict"] = VERDICT_CERTIFIED
            message = (f"the engineer's specification met at {n} vertices by exact "
                       f"eigenvalues; every closed-loop pole of the polytope certified at "
                       f"damping >= {floor:.2%} (floor set by {regions.floor_reason})")
        else:
            # kept: it meets the specification by exact eigenvalues at every vertex
            diagnostics["verdict"] = VERDICT_UNCERTIFIED
            message = (f"the engineer's specification met at {n} vertices by exact "
                       f"eigenvalues; no LMI certificate of the floor {floor:.2%}: "
                       f"{certificate.message}")
        return DesignResult(self.name, specification, controller, certificate, stages,
                            DesignStatus.FEASIBLE, message, diagnostics)
