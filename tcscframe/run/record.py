"""The record of a run (what ``result.json`` holds), built once from the finished state."""

from __future__ import annotations

import functools
import platform
from importlib import metadata

from .. import __version__
from .. import record as rec
from ..record import RESULT_SCHEMA_VERSION, RunRecord
from ..results import to_jsonable
from ..types import DesignResult
from .state import FULL, RunContext, RunState
from .verify import min_damping


def build_record(context: RunContext, state: RunState, outputs) -> RunRecord:
    """Every JSON-able number of the run, as the typed record :class:`~tcscframe.record.RunRecord`
    (``result.json`` is its JSON form). ``outputs`` is the plan of the files the writer will
    produce (:func:`tcscframe.run.outputs.plan_outputs`), recorded as ``figures`` and
    ``files``."""
    experiment = context.experiment
    sections: dict = {}
    if state.linearisation is not None:
        sections.update(_linearisation(state.linearisation))
    if state.uncertainty is not None:
        sections["uncertainty"] = _uncertainty(experiment, state)
    if state.design is not None:
        outcome = state.design
        if outcome.result is None:
            sections["design"] = rec.GivenDesign(source="given", label=outcome.given_label,
                                                 order=outcome.controller.order)
        else:
            sections["design"] = design_summary(outcome.result, outcome.backend.name)
    if state.reduction is not None:
        sections["order_selection"] = state.reduction.order_selection
        sections["reduction"] = reduction_summary(state.reduction.chosen)
        sections["reduction_comparison"] = {name: reduction_summary(r) for name, r
                                            in state.reduction.comparison.items()}
    if state.verification is not None:
        sections["verification"] = _verification(experiment, state.verification)
    if state.maps is not None:
        sections["maps"] = {name: rec.RobustnessMap.model_validate(outcome.as_dict())
                            for name, outcome in state.maps.items()}
    if state.siting is not None:
        sections["siting"] = rec.Siting.model_validate(state.siting.as_dict())
    if state.simulation is not None:
        sections["simulation"] = rec.Simulation.model_validate(
            {**state.simulation.summary,
             "arrays": {f"run{k}": label for k, label in enumerate(state.simulation.runs)}})
    sections["deployment"] = deployment_summary(experiment.outputs, state) or None
    return RunRecord(
        schema_version=RESULT_SCHEMA_VERSION, experiment=experiment.name,
        description=experiment.description, source=str(context.loaded.path),
        status=state.status.value, timings_s=dict(state.timings_s),
        software=software_versions(context.registry, plugins_used(experiment, state)),
        figures=dict(outputs.figures), files=list(outputs.files), **sections)


def deployment_summary(outputs, state) -> dict[str, rec.Deployment]:
    """The deployability checks, lead-lag forms and discrete-time version of every controller
    the run writes (:mod:`tcscframe.run.deploy`), by label."""
    from .deploy import deployment_tasks

    if state.deployment is not None:  # computed beside the verification (the run's pool)
        return {label: rec.Deployment.model_validate(entry)
                for label, entry in state.deployment.items()}
    return {label: rec.Deployment.model_validate(task())
            for label, task in deployment_tasks(outputs, state).items()}


def _loop(model) -> rec.Loop:
    from ..analysis.modal import mode_records

    return rec.Loop(modes=mode_records(model), min_damping_ratio=min_damping(model))


def _linearisation(linearisation) -> dict:
    first = linearisation.models[0]
    return {
        "design_model": rec.DesignModel(
            n_states=first.n_states, state_names=list(first.state_names),
            inputs=list(first.input_names), outputs=list(first.output_names)),
        "operating_points": {
            m.name: rec.OperatingPointRecord(
                parameters=dict(eq.operating_point.parameters), equilibrium=dict(eq.diagnostics),
                summary=dict(linearisation.plant.summary_quantities(eq)), open_loop=_loop(m))
            for m, eq in zip(linearisation.models, linearisation.equilibria)}}


def _uncertainty(experiment, state) -> rec.UncertaintyRecord:
    vertices = state.uncertainty.vertices
    removed = vertices[0].metadata.get("rigid_body_removed") if vertices else None
    return rec.UncertaintyRecord(
        name=experiment.uncertainty.name, vertices=[v.name for v in vertices],
        n_states=vertices[0].n_states,
        open_loop_min_damping_ratio={v.name: min_damping(v) for v in vertices},
        # the rigid-body / reference modes taken out of the design, reported once
        rigid_body_removed=list(removed) if removed else None,
        # models of the user's own (no plant): their open-loop analysis
        open_loop=({v.name: _loop(v) for v in vertices} if state.linearisation is None
                   else None))


def _specification(specification) -> rec.SpecificationRecord:
    return rec.SpecificationRecord(
        min_damping_ratio=specification.min_damping_ratio,
        min_decay_rate=specification.min_decay_rate,
        max_pole_magnitude=specification.max_pole_magnitude)


def _verification(experiment, outcome) -> rec.Verification:
    models = outcome.validation_models
    controllers = {}
    full = outcome.controllers.get(FULL)
    for role, verified in outcome.controllers.items():
        entry = verification_summary(verified.checked)
        entry["validation_model"] = {name: rec.ClosedLoop(
                                         modes=list(p.modes),
                                         min_damping_ratio=p.min_damping_ratio,
                                         in_region=p.in_region)
                                     for name, p in verified.validation.items()}
        entry["peak_gain"] = controller_peak_gain(verified.controller)
        entry["validation_min_damping_ratio"] = verified.validation_min_damping_ratio
        entry["meets_specification_everywhere"] = verified.meets_specification_everywhere
        if verified.modes is not None:
            entry["engineer_specification"] = verified.modes.as_dict()
        if role != FULL and full is not None:
            entry["message"] = reduction_message(verified, full)
        controllers[role.label] = rec.ControllerCheck(**entry)
    return rec.Verification(
        specification=_specification(outcome.specification),
        validation_model=rec.ValidationModel(
            parameters=dict(experiment.validation.plant_parameters),
            n_states=models[0].n_states if models else None),
        open_loop={m.name: rec.Loop(modes=list(outcome.open_loop_modes[m.name]),
                                    min_damping_ratio=min_damping(m)) for m in models},
        controllers=controllers)


def certificate_record(cert) -> rec.Certificate | None:
    if cert is None:
        return None
    return rec.Certificate(feasible=cert.feasible, condition=cert.condition,
                           margins=dict(cert.margins), worst_margin=cert.worst_margin,
                           condition_numbers=dict(cert.condition_numbers),
                           message=cert.message, checked_by=cert.checked_by)


def design_summary(design: DesignResult, backend: str) -> rec.SynthesisedDesign:
    return rec.SynthesisedDesign(
        synthesiser=design.synthesiser, backend=backend, status=design.status,
        message=design.message, specification=_specification(design.specification),
        order=design.controller.order if design.controller is not None else None,
        certificate=certificate_record(design.certificate),
        stages=[rec.Stage(name=s.name, status=s.solve.status.value, backend=s.solve.backend,
                          setup_time_s=s.solve.setup_time_s,
                          solve_time_s=s.solve.solve_time_s, wall_time_s=s.wall_time_s,
                          iterations=s.solve.iterations, solver_message=s.solve.message,
                          certificate=certificate_record(s.certificate),
                          diagnostics=dict(s.diagnostics)) for s in design.stages],
        diagnostics=dict(design.diagnostics))


def verification_summary(checked) -> dict:
    """The fields of :class:`~tcscframe.record.ControllerCheck` that a
    :class:`~tcscframe.types.VerificationResult` gives (the verification on the uncertainty
    set), by field name."""
    certificate = checked.certificate
    by_kind = {}
    for point in checked.points:
        by_kind.setdefault(point.kind, []).append(point.min_damping_ratio)
    rigid = {p.name: [(lam.real, lam.imag) for lam in p.rigid_body]
             for p in checked.points if p.kind == "vertex" and p.rigid_body}
    return dict(
        certified=None if certificate is None else certificate.feasible,
        certificate_condition=None if certificate is None else certificate.condition,
        certificate_margin=None if certificate is None else certificate.worst_margin,
        certificate_message=None if certificate is None else certificate.message,
        certificate_checked_by=None if certificate is None else certificate.checked_by,
        certificate_backend=(None if certificate is None or certificate.solve is None
                             else certificate.solve.backend),
        min_damping_ratio=checked.min_damping_ratio,
        min_damping_ratio_by_kind={k: min(v) for k, v in by_kind.items()},
        points_checked={k: len(v) for k, v in by_kind.items()},
        all_points_in_region=checked.all_points_in_region,
        meets_specification=checked.meets_specification,
        vertices={p.name: rec.VertexCheck(min_damping_ratio=p.min_damping_ratio,
                                          in_region=p.in_region)
                  for p in checked.points if p.kind == "vertex"},
        # reported once, with the verdict that left them out of the specification
        rigid_body_modes_excluded=rigid or None)


def controller_peak_gain(controller) -> rec.PeakGain:
    """Peak gain of the controller over frequency (its H-infinity norm, output units per input
    unit, e.g. pu of reactance per pu of tie-line power) and where it peaks (Hz): the actuator
    effort a noisy measurement would cause."""
    import numpy as np

    from ..lti.norms import hinf_norm

    try:
        value, omega = hinf_norm(controller, return_frequency=True)
    except Exception:  # noqa: BLE001 - advisory figure (an unstable controller has no norm)
        return rec.PeakGain(value=None, frequency_hz=None)
    return rec.PeakGain(value=float(value), frequency_hz=float(omega) / (2 * np.pi))


def reduction_message(verified, full) -> str:
    """One line on a reduced controller, loud when it breaks the specification where the full
    controller meets it (:func:`tcscframe.reduction.reduction_verdict`)."""
    from ..reduction.core import reduction_verdict

    checked = verified.checked
    worst = min(v for v in (checked.min_damping_ratio, verified.validation_min_damping_ratio)
                if v is not None)
    certified = None if checked.certificate is None else checked.certificate.feasible
    target = checked.specification.min_damping_ratio
    detail = (f"{verified.role.label} controller of order {verified.controller.order}: minimum "
              f"damping {worst:.2%} (target {target:.2%}; full controller "
              f"{full.checked.min_damping_ratio:.2%} on the uncertainty set), LMI certificate "
              f"{'not run' if certified is None else certified}")
    points_in_region = bool(checked.all_points_in_region
                            and all(p.in_region for p in verified.validation.values()))
    return reduction_verdict(verified.meets_specification_everywhere, detail, points_in_region,
                             full_meets_specification=full.meets_specification_everywhere)


def reduction_summary(reduction) -> rec.Reduction:
    return rec.Reduction(method=reduction.method, original_order=reduction.original_order,
                         order=reduction.order,
                         hankel_singular_values=to_jsonable(reduction.hankel_singular_values),
                         error_bound=reduction.error_bound, hinf_error=reduction.hinf_error,
                         unstable_order=reduction.unstable_order, notes=reduction.notes)


def plugins_used(experiment, state: RunState) -> list[tuple[str, str]]:
    used = [(kind, ref.name) for kind, ref in (
        ("plant", experiment.plant), ("lineariser", experiment.lineariser),
        ("uncertainty set", experiment.uncertainty), ("synthesiser", experiment.synthesis),
        ("reducer", experiment.reduction), ("simulator", experiment.simulation))
        if ref is not None]
    if state.backend() is not None:
        used.append(("solver backend", state.backend().name))
    return used


#: Libraries whose versions a result records (the plugins record their own distribution).
CORE_LIBRARIES = ("numpy", "scipy", "cvxpy", "clarabel", "scs", "control", "pydantic",
                  "pluggy", "matplotlib")


@functools.cache
def packages_distributions() -> dict:
    """:func:`importlib.metadata.packages_distributions` (a scan of every installed
    distribution, 0.1 s), once per process like the plugin registry; the runner calls it while
    its workers run, so the record does not wait for it."""
    return metadata.packages_distributions()


def software_versions(registry, used) -> rec.Software:
    """Versions of Python, the core libraries, and the plugins that produced a result (with
    each plugin's distribution and its declared requirements that are installed)."""
    libraries = {}
    for package in CORE_LIBRARIES:
        try:
            libraries[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            pass
    distributions = packages_distributions()  # importable module -> distributions
    plugins = []
    for kind, name in used:
        try:
            entry = registry.entry(kind, name)
        except Exception:  # noqa: BLE001 - a name that did not resolve is reported elsewhere
            continue
        plugins.append(rec.PluginVersion(kind=kind, name=name, source=entry.source,
                                         distribution=entry.distribution,
                                         version=entry.version))
        for module in registry.get(kind, name).requires:
            for package in distributions.get(module.split(".")[0], ()):
                libraries.setdefault(package, metadata.version(package))
    return rec.Software(python=platform.python_version(), platform=platform.platform(),
                        tcscframe=__version__, plugins=plugins, libraries=libraries)
