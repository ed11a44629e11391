"""Stage 5, ``verify``: every controller on the uncertainty set (LMI certificate, vertices,
interior samples) and on the validation model at every operating point (closed-loop modes)."""

from __future__ import annotations

from dataclasses import replace
from functools import partial

import numpy as np

from ..analysis.modal import mode_records
from ..lmi.regions import certificate_check, condition_number, region_certificate_margins
from ..lti.loops import closed_loop
from ..types import (CLOSED_LOOP_LYAPUNOV, Certificate, LinearModel, Specification,
                     damping_ratio)
from .linearise import linearise_points
from .state import (ClosedLoopPoint, ControllerKind, ControllerVerification, RunContext,
                    UncertaintyOutcome, VerificationOutcome)


def min_damping(model: LinearModel) -> float:
    """The smallest damping ratio over every pole of ``model`` but its rigid-body modes (NaN
    without states).

    A rigid-body mode (the equal-angle null vector, the speed drift of constant mechanical
    power: :func:`tcscframe.analysis.rigid_body.rigid_body_modes`, found from the model's
    structure) sits at the origin up to rounding, so its damping ratio is -1 or +1 by the
    sign of a 1e-15; it says nothing about damping and is reported where it is removed."""
    from ..analysis.rigid_body import rigid_body_mask, rigid_body_modes

    poles = model.poles()
    if not poles.size:
        return float("nan")
    # the poles are A's own eigenvalues: the structural test need not compute them again
    modes = rigid_body_modes(model, eigenvalues=poles)
    kept = poles[~rigid_body_mask(model, poles, modes)]
    return float(min(damping_ratio(kept))) if kept.size else float("nan")


def verification_backend(context: RunContext, design_backend):
    """The backend of the verification LMI: the validation section's own, else the design's,
    else the preferred installed one; None when the LMI is switched off."""
    spec = context.experiment.validation
    if not spec.lmi:
        return None
    if spec.solver is not None:
        return context.registry.create_backend(spec.solver.name, spec.solver.options)
    if design_backend is not None:
        return design_backend
    return context.registry.create_backend()


def verify_controller(context: RunContext, controller: LinearModel,
                      uncertainty: UncertaintyOutcome, specification: Specification,
                      design_backend, samples: int | None = None, lmi: bool = True):
    """:func:`tcscframe.analysis.verify` with the validation section's settings; with
    ``lmi_condition: vertex-dependent-if-needed`` the vertex-dependent test replaces a failed
    quadratic certificate. ``lmi=False``: the eigenvalue checks only (``certificate=None``)."""
    from ..analysis.certificates import verify_vertex_dependent
    from ..analysis.verification import verify

    spec = context.experiment.validation
    backend = verification_backend(context, design_backend) if lmi else None
    checked = verify(controller, uncertainty.uncertainty, specification, backend,
                     interior_samples=spec.interior_samples if samples is None else samples,
                     seed=spec.seed)
    if (backend is not None and spec.lmi_condition == "vertex-dependent-if-needed"
            and not checked.certificate.feasible):
        context.progress("quadratic test failed; trying the vertex-dependent test")
        checked = replace(checked, certificate=verify_vertex_dependent(
            controller, uncertainty.uncertainty, specification, backend))
    return checked


def validation_models(context: RunContext) -> tuple[LinearModel, ...]:
    """Linear models of the validation plant at every design and validation point."""
    experiment = context.experiment
    if experiment.plant is None:
        return ()
    plant = context.plant(experiment.validation.plant_parameters)
    points = list(experiment.operating_points) + list(experiment.validation.operating_points)
    models, _ = linearise_points(context, plant, points, "validation model")
    return models


def verification_tasks(context: RunContext, controllers, uncertainty: UncertaintyOutcome,
                       specification: Specification, design_backend,
                       design_certificate: Certificate | None = None,
                       design_verdict: bool = False, models=None):
    """``(validation models, {role: task})``: one zero-argument task per controller the
    validation section asks for, each returning its :class:`ControllerVerification`. The tasks
    are independent (the runner may run them side by side, :mod:`tcscframe.run.concurrent`);
    the validation models are linearised here, once, for all of them (``models``: those of
    an earlier call, for tasks of further controllers). ``design_verdict``: the design's
    certificate is already the verification LMI's verdict on the designed controller
    (``diagnostics["certificate_is_verification"]``), reused instead of solved again."""
    models = validation_models(context) if models is None else models
    wanted = context.experiment.validation.controllers  # labels; None: every controller
    tasks = {}
    for role, controller in controllers.items():
        if wanted is not None and role.label not in wanted:
            continue
        offered = design_certificate if role.kind is ControllerKind.FULL else None
        tasks[role] = partial(verify_one, context, role, controller, models, uncertainty,
                              specification, design_backend, offered,
                              design_verdict and role.kind is ControllerKind.FULL)
    return models, tasks


def verify_one(context: RunContext, role, controller: LinearModel, models, uncertainty,
               specification: Specification, design_backend,
               design_certificate: Certificate | None = None,
               design_verdict: bool = False) -> ControllerVerification:
    """One controller on the uncertainty set and on every validation model.

    For the designed controller, the design's own closed-loop Lyapunov matrix
    (:func:`design_lyapunov_certificate`) is tried before any LMI is solved: re-checked by
    eigenvalues on the closed loops built here, it is as much a certificate as the one the
    verification LMI would find, at the cost of a few eigenvalue decompositions instead of an
    SDP (7.8 of the paper run's 20 s went into re-solving for the order-23 controller)."""
    context.progress(f"verifying the {role.label} controller (order {controller.order})")
    reused = None
    if design_certificate is not None and context.experiment.validation.lmi:
        reused = design_lyapunov_certificate(controller, uncertainty, specification,
                                             design_certificate)
        if reused is None and design_verdict:
            # the design certified (or failed to certify) this very controller on this
            # polytope: its verdict stands, the same LMI is not solved twice
            reused = replace(design_certificate, message=design_certificate.message
                             + " (the design's certification of this controller; not solved "
                             "again)")
    if reused is not None and design_verdict and not reused.feasible and \
            context.experiment.validation.lmi_condition == "vertex-dependent-if-needed":
        from ..analysis.certificates import verify_vertex_dependent

        checked = verify_controller(context, controller, uncertainty, specification, None,
                                    lmi=False)
        checked = replace(checked, certificate=verify_vertex_dependent(
            controller, uncertainty.uncertainty, specification,
            verification_backend(context, design_backend)))
    elif reused is not None:
        checked = verify_controller(context, controller, uncertainty, specification, None,
                                    lmi=False)
        checked = replace(checked, certificate=reused)
    else:
        checked = verify_controller(context, controller, uncertainty, specification,
                                    design_backend)
    points = {}
    for model in models:
        loop = closed_loop(model, controller)
        points[model.name] = ClosedLoopPoint(tuple(mode_records(loop)), min_damping(loop),
                                             specification.contains(loop.poles()))
    return ControllerVerification(role, controller, checked, points,
                                  engineer_check(context, controller, uncertainty, models))


def engineer_check(context: RunContext, controller: LinearModel, uncertainty, models):
    """The engineer's specification (``validation.modes``) by exact eigenvalues at every vertex
    of the uncertainty set and every validation model, or None when not asked for."""
    from ..analysis.targets import check_specification

    modes = context.experiment.validation.modes
    if modes is None:
        return None
    plants = list(uncertainty.uncertainty.vertices()) + list(models)
    return check_specification(plants, [closed_loop(p, controller) for p in plants],
                               modes.build())


def design_lyapunov_certificate(controller: LinearModel, uncertainty: UncertaintyOutcome,
                                specification: Specification,
                                design_certificate: Certificate) -> Certificate | None:
    """The design's closed-loop Lyapunov matrix (``lyapunov[CLOSED_LOOP_LYAPUNOV]`` of its
    certificate, dual form ``P A_cl``) checked on this controller's closed loops with every
    vertex of the uncertainty set: a :class:`Certificate` when every region block is negative
    definite by eigenvalues (:func:`tcscframe.lmi.regions.certificate_check`), else ``None`` (the
    verification LMI then decides)."""
    P = design_certificate.lyapunov.get(CLOSED_LOOP_LYAPUNOV)
    if P is None or not design_certificate.feasible:
        return None
    loops = {v.name: np.asarray(closed_loop(v, controller).A, float)
             for v in uncertainty.uncertainty.vertices()}
    if any(A.shape != P.shape for A in loops.values()):
        return None
    margins = region_certificate_margins(loops, P, specification, form="P")
    check = certificate_check(margins)
    if not check.holds:
        return None
    return Certificate(True, "quadratic-d-stability", specification, margins,
                       {"P": condition_number(P)}, {"P": np.asarray(P)}, None,
                       "certified by the design's closed-loop Lyapunov matrix, re-checked by "
                       "eigenvalues on every vertex's closed loop (worst block margin "
                       f"{max(margins.values()):.3g}); no LMI solved",
                       checked_by=f"the design's P_cl on this controller's closed loops: "
                       f"{check.describe()}")


def verification_outcome(specification: Specification, models, verified
                         ) -> VerificationOutcome:
    """The ``verify`` stage's output from the results of :func:`verification_tasks`."""
    return VerificationOutcome(specification, models,
                               {m.name: tuple(mode_records(m)) for m in models}, verified)
