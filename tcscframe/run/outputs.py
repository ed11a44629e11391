"""The run's writer: every file of a finished run in one (staging) folder — controller files
with their deployable forms, figures, time series, ``result.json``, ``report.md`` and
``report.html``. It reads the finished state and record and changes neither; the report
(:mod:`tcscframe.report`) is built from them and imports nothing of the run."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Mapping

import numpy as np

from ..modelio import write_model
from ..record import RunRecord
from ..report.document import MAP_RANGES, REFERENCE_DAMPING_RATIO
from ..results import write_json
from .concurrent import run_tasks
from .deploy import deployment_files, write_deployment
from .state import FULL


@dataclass(frozen=True)
class OutputPlan:
    """The files a run's writer produces, known before anything is written (so that the
    record lists them): controller files by role, figures by key, and every file name."""

    controller_files: tuple  # (role, file name, format)
    figures: Mapping[str, str]
    files: tuple[str, ...]


def _safe(text: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in text)


def _stem(role) -> str:
    """``controller-<label>``: the start of every file name of one controller."""
    return f"controller-{role.label.replace(':', '-')}"


def plan_outputs(state) -> OutputPlan:
    """The output files of a finished run (see :func:`write_outputs`)."""
    outputs = state.experiment.outputs
    controllers = state.controllers()
    controller_files = tuple(
        (role, f"{_stem(role)}.{fmt_name}", fmt_name)
        for role in controllers for fmt_name in outputs.controller_formats)
    figures: dict[str, str] = {}
    if outputs.figures:
        figures.update(_model_figures(state, _map_models(state)))
        figures.update(_simulation_figures(state))
        for name in state.maps or {}:
            figures[f"map_{name}"] = f"map-{_safe(name)}.png"
        if state.siting is not None and state.siting.modes:
            figures["siting"] = "siting.png"
    files = [name for _, name, _ in controller_files] + list(figures.values())
    files += [name for role in controllers for name in deployment_files(_stem(role))]
    if state.simulation is not None:
        files.append("simulations.npz")
    files += ["result.json"] + (["report.md", "report.html"] if outputs.report else [])
    return OutputPlan(controller_files, figures, tuple(sorted(files)))


def _model_figures(state, open_models) -> dict[str, str]:
    """The figures of the open-loop models and the controllers (file name by key): eigenvalue
    maps, open loop and with each primary controller, and the full-vs-reduced Bode plot."""
    controllers = state.controllers()
    figures = {}
    if open_models:
        figures["eigenvalues_open_loop"] = "eigenvalues-open-loop.png"
        for role in controllers:
            if not role.compared:
                figures[f"eigenvalues_closed_loop_{role.label}"] = \
                    f"eigenvalues-closed-loop-{role.label}.png"
    if FULL in controllers and len(controllers) > 1:
        figures["bode"] = "bode-full-vs-reduced.png"
    return figures


def _simulation_figures(state) -> dict[str, str]:
    if state.simulation is None:
        return {}
    return {f"time_{_safe(signal)}": f"time-{_safe(signal)}.png" for signal in _signals(state)}


def figure_tasks(state, keys, open_models=None) -> dict:
    """``{key: task}``: a zero-argument task per figure key of ``keys`` that draws it from
    ``state`` (the eigenvalue maps from ``open_models``, default those of the finished run)
    and returns its PNG bytes. The runner submits them to its pool as soon as their inputs
    exist (the eigenvalue maps and the Bode plot beside the verification, the time
    responses when the simulations are in);
    :func:`write_outputs` writes the bytes and draws only the figures not drawn yet."""
    import io

    buffers = {key: io.BytesIO() for key in keys}
    return {key: partial(_png, task, buffers[key])
            for key, task in _figure_tasks(state, buffers, open_models)}


def model_figure_tasks(state, open_models) -> dict:
    """:func:`figure_tasks` of the eigenvalue maps and the Bode plot (:func:`_model_figures`)
    that ``state`` allows so far, with the validation's ``open_models``; none when the
    experiment asks for no figures."""
    if not state.experiment.outputs.figures:
        return {}
    return figure_tasks(state, list(_model_figures(state, open_models)), open_models)


def simulation_figure_tasks(state) -> dict:
    """:func:`figure_tasks` of the time responses of ``state``'s simulations."""
    if not state.experiment.outputs.figures:
        return {}
    return figure_tasks(state, list(_simulation_figures(state)))


def _png(task, buffer) -> bytes:
    task()
    return buffer.getvalue()


def write_outputs(state, record: RunRecord, folder: Path, workers: int | None = None) -> None:

    """Write every artefact of a finished run into ``folder`` (a staging folder made atomic by
    the caller): controller files, figures, time series, ``result.json``, the reports. Reads
    ``state`` and ``record``; changes neither. ``workers``: processes drawing the figures
    (:func:`tcscframe.run.concurrent.run_tasks`; None: its default, 1: here)."""
    folder = Path(folder)
    plan = plan_outputs(state)
    controllers = state.controllers()
    notes = _controller_notes(state)
    for role, name, _ in plan.controller_files:
        write_model(controllers[role], folder / name, notes)
    for role, controller in controllers.items():
        write_deployment(controller, record.deployment[role.label], role.label, _stem(role),
                         folder)
    figures = {key: folder / name for key, name in plan.figures.items()}
    _draw_figures(state, figures, workers)
    if state.simulation is not None:
        arrays = {}
        for k, (label, sim) in enumerate(state.simulation.runs.items()):
            arrays[f"run{k}_label"] = np.array(label)
            arrays[f"run{k}_t"] = sim.t
            arrays[f"run{k}_x"] = sim.x
            arrays[f"run{k}_y"] = sim.y
            arrays[f"run{k}_u"] = sim.u
            arrays[f"run{k}_xc"] = sim.xc
            arrays[f"run{k}_state_names"] = np.array(sim.state_names, dtype=str)
            arrays[f"run{k}_output_names"] = np.array(sim.output_names, dtype=str)
            arrays[f"run{k}_input_names"] = np.array(sim.input_names, dtype=str)
        np.savez(folder / "simulations.npz", **arrays)
    write_json(folder / "result.json", record.model_dump(mode="json"))
    if state.experiment.outputs.report:
        from ..report.content import build_report

        report = build_report(state, record, figures)
        (folder / "report.md").write_text(report.markdown(), encoding="utf-8")
        (folder / "report.html").write_text(report.html(), encoding="utf-8")


def _controller_notes(state) -> dict[str, str]:
    """What a controller file says about itself: the feedback convention and the units of the
    signals it connects (from the plant's metadata, when it states them)."""
    notes = {"feedback": "positive feedback u = K(s) y: K reads the plant outputs named in "
                         "input_names and adds to the plant inputs named in output_names, both "
                         "as deviations from the equilibrium; time in s"}
    models = state.linearisation.models if state.linearisation is not None else ()
    units = dict(models[0].metadata.get("units", {})) if models else {}
    controller = next(iter(state.controllers().values()), None)
    if controller is not None and units:
        known = [f"{name}: {units[name]}" for name in
                 (*controller.input_names, *controller.output_names) if name in units]
        if known:
            notes["units"] = "; ".join(known)
    return notes




def _map_models(state):
    """The open-loop models of the eigenvalue maps: the validation model's, else the design
    plant's, else (models given as such) the uncertainty set's vertices."""
    if state.verification is not None and state.verification.validation_models:
        return state.verification.validation_models
    if state.linearisation is not None:
        return state.linearisation.models
    return tuple(state.uncertainty.vertices) if state.uncertainty is not None else ()


def _signals(state):
    first = next(iter(state.simulation.runs.values()))
    return state.experiment.simulation.signals or list(first.output_names)


def prepare_figures() -> None:
    """Import matplotlib with its Agg backend (about half a second) once in this process, so
    that the figure tasks forked from it later do not each import it again."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.figure  # noqa: F401
    from matplotlib.backends import backend_agg  # noqa: F401

    from ..report import plots  # noqa: F401


def _draw_figures(state, figures: Mapping[str, Path], workers: int | None = None) -> None:
    """Write every figure of ``figures``: those the run drew already
    (``state.rendered_figures``, PNG bytes), and the others drawn here side by side
    (:func:`tcscframe.run.concurrent.run_tasks`, each an independent task)."""
    if not figures:
        return
    rendered = dict(state.rendered_figures or {})
    missing = [key for key in figures if key not in rendered]
    if missing:
        prepare_figures()
        tasks = figure_tasks(state, missing)
        rendered.update(zip(tasks, run_tasks(list(tasks.values()), workers)[0]))
    for key, path in figures.items():
        path.write_bytes(rendered[key])


def _figure_tasks(state, figures: Mapping, open_models=None) -> list:
    """``[(key, task)]``: a task drawing each figure of ``figures`` (key -> file or binary
    file object) that ``state`` has the data for."""
    from ..analysis.modal import mode_records
    from ..lti.loops import closed_loop
    from ..report.figures import bode_comparison_figure, eigenvalue_map, map_figure, map_window

    zeta0 = (state.specification.min_damping_ratio if state.specification is not None
             else REFERENCE_DAMPING_RATIO)
    open_models = _map_models(state) if open_models is None else open_models
    controllers = state.controllers()
    tasks = []

    def draw_map(key, title, controller):
        models = {m.name: m if controller is None else closed_loop(m, controller)
                  for m in open_models}
        # the window shows every electromechanical mode of the map
        modes = [complex(r["real"], r["imag"]) for m in models.values()
                 for r in mode_records(m)]
        real_range, imag_range = map_window(modes, (MAP_RANGES["real_range"],
                                                    MAP_RANGES["imag_range"]))
        eigenvalue_map(models, zeta0, figures[key], title, real_range=real_range,
                       imag_range=imag_range)

    if "eigenvalues_open_loop" in figures:
        tasks.append(("eigenvalues_open_loop", partial(
            draw_map, "eigenvalues_open_loop", "Electromechanical modes, open loop", None)))
    for role, controller in controllers.items():
        key = f"eigenvalues_closed_loop_{role.label}"
        if key in figures:
            tasks.append((key, partial(
                draw_map, key, f"Electromechanical modes, closed loop ({role.label} controller)",
                controller)))
    if "bode" in figures:
        tasks.append(("bode", partial(bode_comparison_figure, controllers[FULL],
                                      {role.label: c for role, c in controllers.items()
                                       if role != FULL}, figures["bode"])))
    if state.simulation is not None:
        tasks += [(f"time_{_safe(signal)}", partial(_time_response_figure, state, signal,
                                                     figures))
                  for signal in _signals(state) if f"time_{_safe(signal)}" in figures]
    for name, outcome in (state.maps or {}).items():
        if f"map_{name}" in figures:
            tasks.append((f"map_{name}", partial(map_figure, outcome.as_dict(),
                                                 figures[f"map_{name}"])))
    if "siting" in figures:
        tasks.append(("siting", partial(_siting_figure, state.siting.as_dict(),
                                        figures["siting"])))
    return tasks


def _siting_figure(record: dict, path: Path) -> None:
    from ..report.figures import save
    from ..report.plots import plot_siting

    save(plot_siting(record), path, dpi=110)


def _time_response_figure(state, signal: str, figures: Mapping[str, Path]) -> None:
    from ..report.figures import save
    from ..report.plots import plot_simulation

    models = state.linearisation.models if state.linearisation is not None else ()
    units = dict(models[0].metadata.get("units", {})) if models else {}
    save(plot_simulation(state.simulation.runs, [signal], units),
         figures[f"time_{_safe(signal)}"], dpi=110)


__all__ = ["OutputPlan", "figure_tasks", "model_figure_tasks", "plan_outputs", "prepare_figures",
           "simulation_figure_tasks", "write_outputs"]
