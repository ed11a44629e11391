"""Stage 3, ``design``: synthesis on the uncertainty set, or the experiment's given controller."""

from __future__ import annotations

import numpy as np

from ..schema import LoadedExperiment
from ..types import LinearModel, Specification
from .state import DesignOutcome, RunContext, UncertaintyOutcome


def design(context: RunContext, uncertainty: UncertaintyOutcome,
           specification: Specification) -> DesignOutcome:
    experiment = context.experiment
    if experiment.controller is not None:
        controller = given_controller(context.loaded, uncertainty.uncertainty.nominal)
        return DesignOutcome(controller, given_label=experiment.controller.label)
    spec = experiment.synthesis
    synthesiser = context.registry.create("synthesiser", spec.name, spec.parameters)
    backend = context.registry.create_backend(spec.solver.name, spec.solver.options)
    context.progress(f"synthesis {spec.name!r} with backend {backend.name!r} "
                     f"(zeta_0 = {specification.min_damping_ratio:g})")
    extra = {}
    if synthesiser.takes_engineer_specification:
        modes = experiment.validation.modes if experiment.validation is not None else None
        extra["modes"] = modes.build() if modes is not None else None
    result = synthesiser.synthesise(uncertainty.uncertainty, specification, backend, **extra)
    context.progress(f"synthesis: {result.status}"
                     + (f", controller of order {result.controller.order}"
                        if result.controller is not None else f" ({result.message})"))
    return DesignOutcome(result.controller if result.feasible else None, result, backend)


def given_controller(loaded: LoadedExperiment, nominal: LinearModel) -> LinearModel:
    """Build the experiment's fixed controller (file or transfer-function factors)."""
    spec = loaded.experiment.controller
    input_name = spec.input_name or nominal.output_names[0]
    output_name = spec.output_name or nominal.input_names[0]
    from ..errors import ConfigurationError
    from ..yamlio import line_of

    if spec.file is not None:
        from ..modelio import check_controller_signals, read_controller_file

        path = loaded.resolve_path(spec.file)
        try:
            controller = read_controller_file(path, input_name, output_name)
            check_controller_signals(controller, path, nominal.output_names,
                                     nominal.input_names)
        except ConfigurationError as exc:  # say where the YAML names the file, too
            raise ConfigurationError(
                [(str(loaded.path), line_of(loaded.lines, ("controller", "file")),
                  "controller.file", f"{file}: {message}" if file else message)
                 for file, _, _, message in exc.issues]) from None
        return controller
    import control

    try:
        system = control.tf([spec.gain], [1.0])
        for factor in spec.factors:
            system = system * control.tf(factor.num, factor.den)
        realised = control.ss(system)
    except ValueError as exc:  # the schema refuses zero and improper factors; a safety net
        raise ConfigurationError([(str(loaded.path),
                                   line_of(loaded.lines, ("controller", "factors")),
                                   "controller.factors", str(exc))]) from None
    return LinearModel(np.asarray(realised.A), np.asarray(realised.B), np.asarray(realised.C),
                       np.asarray(realised.D), input_names=(input_name,),
                       output_names=(output_name,),
                       state_names=tuple(f"xc{k}" for k in range(realised.nstates)),
                       name=spec.label)
