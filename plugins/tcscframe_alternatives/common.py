"""What the four alternative synthesisers share: acceptance by eigenvalues, certification by the
core's verification LMIs, and one way of saying what came out.

A synthesiser here designs a controller by its own method (:meth:`AlternativeSynthesiser.design`)
and then hands it to :meth:`AlternativeSynthesiser.synthesise`, which

1. checks the closed-loop eigenvalues of every vertex against the specification's region: a
   controller that misses it is no design (``status="infeasible"``, no controller, the damping
   it reached in the message and diagnostics);
2. certifies the controller on the whole polytope with the verification LMI of the core —
   quadratic D-stability (one Lyapunov matrix, Chilali & Gahinet 1996; Kuiava, Ramos & Bretas
   2007 eq. (18)), then, when that fails, vertex-dependent Lyapunov matrices (the extended LMI
   of :mod:`tcscframe.analysis.certificates`);
3. reports the result. A certificate counts when its LMI blocks, rebuilt from the returned
   matrices after unscaling, pass the eigenvalue check
   (:func:`tcscframe.lmi.regions.certificate_check`), whatever the solver's status: a
   feasible point from an inaccurate solve certifies, a point that misses the check does not.
   A controller that is not certified is, by default, not returned
   (``require_certificate: true``); with ``require_certificate: false`` it is returned as
   "optimised, not certified", its certificate says ``feasible=False`` and the diagnostics
   ``certified: false`` — it is never reported as certified.
"""

from __future__ import annotations

import time
from abc import abstractmethod
from dataclasses import dataclass, field
from typing import Any, Literal, Mapping, Sequence

import numpy as np
from pydantic import Field

from tcscframe.interfaces import StrictParameters, Synthesiser
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import check_design_models
from tcscframe.types import (Certificate, DesignResult, LinearModel, Specification,
                             SolverStatus, StageReport, damping_ratio)

#: The words a result uses for a controller that met the region on the vertices but has no
#: certificate on the polytope.
NOT_CERTIFIED = "optimised, not certified"


class CommonParameters(StrictParameters):
    """Options every alternative synthesiser takes (YAML ``synthesis.parameters``)."""

    certification: Literal["quadratic", "quadratic-then-vertex-dependent"] = Field(
        "quadratic-then-vertex-dependent", description="verification LMI after the design: "
        "quadratic D-stability only, or the vertex-dependent test when the quadratic one fails")
    vertex_dependent_max_states: int = Field(
        20, ge=0, description="run the vertex-dependent test only up to this many closed-loop "
        "states (above about 20 it takes minutes to hours and gigabytes with CVXOPT); larger "
        "loops are left uncertified when the quadratic test fails, and the result says so")
    require_certificate: bool = Field(
        True, description="return only certified controllers; false returns an uncertified "
        "one that meets the region on the vertices as 'optimised, not certified'")


@dataclass(frozen=True)
class Candidate:
    """What a design method produced, before acceptance and certification.

    ``controller`` is ``None`` when the method itself failed (``message`` says why).
    """

    controller: LinearModel | None
    message: str = ""
    diagnostics: Mapping[str, Any] = field(default_factory=dict)
    stages: tuple[StageReport, ...] = ()
    #: the status of a failed method: ``"infeasible"`` when it ran and found nothing that
    #: meets its own constraints, ``"error"`` when it could not run
    status: str = "error"



def vertex_damping(models: Sequence[LinearModel], controller: LinearModel,
                   specification: Specification) -> tuple[dict[str, float], list[str]]:
    """Closed-loop minimum damping ratio per model, and the names of the models whose poles
    leave the specification's region (numpy eigenvalues)."""
    damping, outside = {}, []
    for model in models:
        poles = np.linalg.eigvals(closed_loop(model, controller).A)
        damping[model.name] = float(np.min(damping_ratio(poles)))
        if not specification.contains(poles):
            outside.append(model.name)
    return damping, outside


def make_controller(Ac, Bc, Cc, Dc, plant: LinearModel, inputs: Sequence[str],
                    outputs: Sequence[str], name: str, metadata=None) -> LinearModel:
    """A controller ``y -> u`` reading the plant outputs ``inputs`` and driving the plant
    inputs ``outputs``."""
    Ac = np.atleast_2d(np.asarray(Ac, float))
    k = Ac.shape[0]
    return LinearModel(Ac, np.reshape(Bc, (k, len(inputs))), np.reshape(Cc, (len(outputs), k)),
                       np.reshape(Dc, (len(outputs), len(inputs))),
                       state_names=tuple(f"xc{i}" for i in range(k)),
                       input_names=tuple(inputs), output_names=tuple(outputs), name=name,
                       metadata={"synthesiser": name, **(metadata or {})})


def siso_channel(models: Sequence[LinearModel], input_name: str | None,
                 output_name: str | None, synthesiser: str) -> tuple[int, int]:
    """Indices of the plant input and output a single-loop design uses."""
    from tcscframe.errors import ModelError

    plant = models[0]

    def pick(names, wanted, what):
        if wanted is None:
            if len(names) != 1:
                raise ModelError(f"{synthesiser} designs one loop: the plant has {what}s "
                                 f"{list(names)}; choose one with the parameter {what!r}")
            return 0
        if wanted not in names:
            raise ModelError(f"{synthesiser}: {what} {wanted!r} is not among {list(names)}")
        return names.index(wanted)

    return pick(plant.input_names, input_name, "input"), \
        pick(plant.output_names, output_name, "output")


def certify(controller: LinearModel, uncertainty, specification: Specification, backend,
            condition: str, vertex_dependent_max_states: int | None = None
            ) -> tuple[Certificate, list[Certificate], str]:
    """Verification LMI(s) of a fixed controller on the polytope: the deciding certificate,
    every one tried (quadratic first; vertex-dependent when asked, the first failed and the
    closed loop has at most ``vertex_dependent_max_states`` states) and a note on a skipped
    test."""
    from tcscframe.analysis.certificates import verify_vertex_dependent
    from tcscframe.analysis.verification import quadratic_d_stability

    loops = [closed_loop(v, controller) for v in uncertainty.vertices()]
    tried = [quadratic_d_stability(loops, specification, backend)]
    note = ""
    if not tried[0].feasible and condition == "quadratic-then-vertex-dependent":
        size = loops[0].n_states
        if vertex_dependent_max_states is None or size <= vertex_dependent_max_states:
            tried.append(verify_vertex_dependent(controller, uncertainty, specification,
                                                 backend))
        else:
            note = (f"vertex-dependent test skipped: {size} closed-loop states > "
                    f"vertex_dependent_max_states = {vertex_dependent_max_states}")
    return tried[-1], tried, note


class AlternativeSynthesiser(Synthesiser):
    """Base of the alternative synthesisers: :meth:`design`, then acceptance and certification
    (see the module docstring)."""

    @abstractmethod
    def design(self, uncertainty, models: tuple[LinearModel, ...],
               specification: Specification) -> Candidate:
        """Design a controller for ``models`` (the vertices) by this synthesiser's method."""

    def synthesise(self, uncertainty, specification: Specification, backend) -> DesignResult:
        start = time.perf_counter()
        models = tuple(uncertainty.vertices())
        check_design_models(models, self.name)
        candidate = self.design(uncertainty, models, specification)
        diagnostics = dict(candidate.diagnostics)
        diagnostics["design_wall_time_s"] = time.perf_counter() - start
        stages = list(candidate.stages)

        def result(controller, certificate, status, message):
            diagnostics["wall_time_s"] = time.perf_counter() - start
            return DesignResult(self.name, specification, controller, certificate,
                                tuple(stages), status, message, diagnostics)

        controller = candidate.controller
        if controller is None:
            return result(None, None, candidate.status, candidate.message or "the design failed")
        damping, outside = vertex_damping(models, controller, specification)
        diagnostics.update(vertex_min_damping_ratio=damping, order=controller.order,
                           vertices_in_region=not outside)
        if outside:
            worst = min(damping, key=damping.get)
            return result(None, None, "infeasible", (
                f"{candidate.message}; the controller leaves the region at {outside} "
                f"(closed-loop minimum damping {damping[worst]:.4f} at {worst!r}, "
                f"zeta_0 = {specification.min_damping_ratio:g}): no controller"))
        t0 = time.perf_counter()
        certificate, tried, note = certify(controller, uncertainty, specification, backend,
                                           self.parameters.certification,
                                           self.parameters.vertex_dependent_max_states)
        if note:
            diagnostics["certification_note"] = note
        diagnostics["certification_wall_time_s"] = time.perf_counter() - t0
        diagnostics["certificates_tried"] = {c.condition: c.feasible for c in tried}
        for cert in tried:
            stages.append(StageReport(f"certificate ({cert.condition})", cert.solve, cert,
                                      diagnostics={"condition": cert.condition}))
        diagnostics["certified"] = certificate.feasible
        if certificate.feasible:
            diagnostics["certification"] = f"certified ({certificate.condition})"
            return result(controller, certificate, "feasible",
                          f"{candidate.message}; certified on the polytope by the "
                          f"{certificate.condition} test")
        diagnostics["certification"] = NOT_CERTIFIED
        why = "; ".join([f"{c.condition}: {c.message}" for c in tried] + ([note] if note else []))
        if self.parameters.require_certificate:
            # "inaccurate" when a solve ended short of optimal with a point that failed the
            # check: another backend or other options may do better
            inaccurate = any(c.solve is not None and c.solve.status is not SolverStatus.OPTIMAL
                             and c.solve.status.solved for c in tried)
            return result(None, certificate, "inaccurate" if inaccurate else "infeasible",
                          f"{candidate.message}; {NOT_CERTIFIED} ({why}); no controller "
                          "returned (require_certificate is true)")
        return result(controller, certificate, "feasible",
                      f"{candidate.message}; {NOT_CERTIFIED}: the vertices meet the region "
                      f"but no verification LMI holds ({why})")


__all__ = ["AlternativeSynthesiser", "Candidate", "CommonParameters", "NOT_CERTIFIED",
           "certify", "make_controller", "siso_channel", "vertex_damping"]
