"""Stage 6, ``simulate``: nonlinear time responses, open loop and with each primary controller."""

from __future__ import annotations

from functools import partial

import numpy as np

from ..errors import at_operating_point
from ..types import Event, OperatingPoint
from .state import ControllerKind, RunContext, SimulationOutcome


def simulation_tasks(context: RunContext, controllers) -> dict:
    """``{run label: task}``: open loop, then closed loop with the full and the chosen reduced
    controller (not the comparison reductions), at the simulation's operating point (default:
    the first). Each zero-argument task returns its :class:`~tcscframe.types.SimulationResult`;
    they are independent (the runner may run them side by side)."""
    experiment = context.experiment
    spec = experiment.simulation
    plant = context.plant(spec.plant_parameters)
    names = [op.name for op in experiment.operating_points]
    point = experiment.operating_points[names.index(spec.operating_point)
                                        if spec.operating_point else 0]
    with at_operating_point(point.name):
        equilibrium = plant.equilibrium(OperatingPoint(point.name, point.parameters))
    simulator = context.registry.create("simulator", spec.name, spec.parameters)
    events = [Event(e.time, e.changes, e.label) for e in spec.events]
    runs = simulation_runs(controllers)

    def task(label, controller):
        context.progress(f"simulating {label} for {spec.duration:g} s")
        return simulator.simulate(plant, equilibrium, controller, events, spec.duration)

    return {label: partial(task, label, controller) for label, controller in runs.items()}


def simulation_runs(controllers) -> dict:
    """``{run label: controller}`` of the simulations: the open loop (None), then the full and
    the chosen reduced controller of ``controllers`` (by role; not the comparison
    reductions)."""
    runs = {"open loop": None}
    for kind in (ControllerKind.FULL, ControllerKind.REDUCED):
        for role, controller in controllers.items():
            if role.kind is kind and not role.compared:
                runs[f"closed loop ({role.label})"] = controller
    return runs


def simulation_outcome(context: RunContext, simulations, controllers) -> SimulationOutcome:
    """The ``simulate`` stage's output from the results of :func:`simulation_tasks` (run with
    ``controllers``), with the ring-downs compared with the linear model
    (:func:`tcscframe.run.ringdown.ring_down_comparisons`)."""
    from .ringdown import ring_down_comparisons

    spec = context.experiment.simulation
    summary = simulation_summary(simulations, spec)
    rings = ring_down_comparisons(context, simulations, simulation_runs(controllers))
    for label, comparisons in rings.items():
        summary["runs"][label]["ring_downs"] = comparisons
    return SimulationOutcome(simulations, summary)


#: settling band: a fraction of the peak deviation after the last event (5 %, the usual band of
#: power-system oscillation studies; 2 % is common in control textbooks)
SETTLING_BAND = 0.05


def _settling_time(t, deviation, last_event: float) -> float | None:
    """Time (s) from the last event until the deviation stays within :data:`SETTLING_BAND` of
    its largest excursion around the final value (:func:`tcscframe.analysis.identification.
    settling_time`); ``None`` when it has not settled by the end of the run."""
    from ..analysis.identification import settling_time

    if np.count_nonzero(t >= last_event) < 2:
        return None
    settled = settling_time(t, deviation, SETTLING_BAND, t_start=last_event)
    return float(settled - last_event) if np.isfinite(settled) else None


def simulation_summary(simulations, spec) -> dict:
    """Numbers behind the time-response figures: per run, peak deviation and final deviation
    of each output, settling time, and the dominant oscillation identified from the first
    output after the last event."""
    from ..analysis.identification import dominant_mode

    summary = {"duration_s": spec.duration, "events": [e.model_dump() for e in spec.events],
               "settling_band": SETTLING_BAND, "runs": {}}
    last_event = max((e.time for e in spec.events), default=0.0)
    for label, sim in simulations.items():
        run = {"diagnostics": dict(sim.diagnostics), "outputs": {}}
        for k, name in enumerate(sim.output_names):
            y = sim.y[:, k] - sim.y[0, k]
            run["outputs"][name] = {"max_abs_deviation": float(np.max(np.abs(y))),
                                    "final_deviation": float(y[-1]),
                                    "settling_time_s": _settling_time(sim.t, y, last_event)}
        run["inputs"] = {name: {"max_abs_deviation": float(np.max(np.abs(
            sim.u[:, k] - sim.u[0, k])))} for k, name in enumerate(sim.input_names)}
        window = sim.t > last_event + 0.2
        identified = (spec.signals or list(sim.output_names))[:1]
        if np.count_nonzero(window) > 20 and identified:
            try:
                # the electromechanical band: 0.1-2 Hz (inter-area and local modes)
                mode = dominant_mode(sim.t[window], sim.signal(identified[0])[window],
                                     min_frequency_hz=0.1, max_frequency_hz=2.0)
                run["dominant_mode_signal"] = identified[0]
                run["dominant_mode"] = {"frequency_hz": mode.frequency_hz,
                                        "damping_ratio": mode.damping_ratio,
                                        "amplitude": mode.amplitude,
                                        "fit_residual": mode.residual}
            except Exception as exc:  # noqa: BLE001 - identification is advisory
                run["dominant_mode"] = {"error": str(exc)}
        summary["runs"][label] = run
    return summary
