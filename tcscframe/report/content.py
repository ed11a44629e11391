"""What the report says, section by section (rendering is in :mod:`tcscframe.report.document`)."""

from __future__ import annotations

import numpy as np

from ..display import percent
from ..lti.transfer import factored_transfer_function
from ..record import GivenDesign, RunRecord
from .deployment import deployment_section
from .document import Report, fmt


def _modes_rows(points: dict, label: str):
    """One row per mode of every loop in ``points`` (name -> :class:`~tcscframe.record.Loop`)."""
    rows = []
    for name, entry in points.items():
        for mode in entry.modes:
            rows.append([name, label, mode.kind, fmt(mode.real), fmt(mode.imag),
                         fmt(mode.frequency_hz), fmt(100 * mode.damping_ratio, 3)])
    return rows


MODE_HEADER = ["operating point", "loop", "mode", "real (1/s)", "imag (rad/s)",
               "frequency (Hz)", "damping (%)"]


def build_report(state, result: RunRecord, figures: dict) -> Report:
    """The report of a finished run from its state and its record (``result.json``'s
    :class:`~tcscframe.record.RunRecord`)."""
    exp = state.experiment
    report = Report(f"tcscframe report: {exp.name}")
    if exp.description:
        report.paragraph(exp.description)
    _summary(report, result, _validation_plant(state))
    _damping_overview(report, result)
    if result.operating_points is not None:
        _operating_points(report, result)
    elif result.uncertainty is not None and result.uncertainty.open_loop is not None:
        _vertices_open_loop(report, result)
    if "eigenvalues_open_loop" in figures:
        of = ("validation model" if result.verification and result.verification.open_loop
              else "design model" if result.operating_points is not None else "vertices")
        report.figure(figures["eigenvalues_open_loop"], f"Open-loop eigenvalues ({of})")
    if result.siting is not None:
        _siting(report, result.siting, state.experiment.siting.top)
        if "siting" in figures:
            report.figure(figures["siting"], "Worst-case joint measure of every candidate "
                          "site for every target mode (* proposed)")
    if result.design is not None:
        _design(report, result, state)
    if result.reduction is not None:
        _reduction(report, result, state)
    if result.verification is not None:
        _verification(report, result, figures, _validation_plant(state))
    deployment_section(report, result)
    if result.simulation is not None:
        _simulation(report, result, figures)
    if result.maps is not None:
        map_section(report, result, figures)
    report.heading("Wall time per stage")
    report.table(["stage", "time (s)"], [[k, fmt(v, 3)] for k, v in result.timings_s.items()])
    report.heading("Software")
    software = result.software
    report.table(["package", "version"],
                 [["python", software.python], ["platform", software.platform],
                  ["tcscframe", software.tcscframe], *software.libraries.items()])
    report.table(["plugin kind", "name", "source", "version"],
                 [[p.kind, p.name, p.source, p.version] for p in software.plugins])
    _mode_tables(report, result)
    return report


def _siting(report, siting, top: int) -> None:
    """The best ``top`` sites of every target mode and the proposed set (docs/siting.md)."""
    report.heading("Siting: candidate actuators and signals")
    report.paragraph(f"Worst case over {len(siting.points)} operating point(s); joint = "
                     "geometric controllability x observability (balanced coordinates), "
                     "residue of the site's transfer function at the mode.")
    rows = []
    for mode in siting.modes:
        ranked = sorted((m for m in siting.measures if m.mode == mode.label),
                        key=lambda m: (-m.joint, -m.residue))
        for k, m in enumerate(ranked[:top], 1):
            rows.append([mode.label, _percent_cell(mode.worst_damping_ratio), str(k),
                         f"{m.input} <- {m.output}", fmt(m.controllability, 3),
                         fmt(m.observability, 3), fmt(m.joint, 3), fmt(m.residue, 3),
                         f"{m.residue_angle_deg:.0f}", m.worst_point])
    report.table(["mode", "worst damping (%)", "rank", "site", "ctrb", "obsv", "joint",
                  "|residue|", "angle (deg)", "worst at"], rows)
    proposed = ", ".join(f"{p.input} <- {p.output}" for p in siting.proposed)
    cover = f", up to {siting.sites_per_mode} per mode" if siting.sites_per_mode > 1 else ""
    report.paragraph(f"Proposed sites (reach {siting.reach_fraction:g} of the best{cover}): "
                     f"{proposed or 'none'}."
                     + (f" Reached by no candidate: {', '.join(siting.unreachable)}."
                        if siting.unreachable else ""))


def _damping_overview(report, result):
    """Minimum damping ratio over every mode, per operating point (rows) and loop (columns):
    the validation model when there is one, else the design model."""
    verification = result.verification
    compared = _compared_labels(result)
    if verification and verification.open_loop:
        points = {name: entry.min_damping_ratio
                  for name, entry in verification.open_loop.items()}
        loops = {label: {name: p.min_damping_ratio
                         for name, p in entry.validation_model.items()}
                 for label, entry in verification.controllers.items() if label not in compared}
        zeta0 = verification.specification.min_damping_ratio
        source = "validation model"
    elif result.operating_points is not None:
        points = {name: entry.open_loop.min_damping_ratio
                  for name, entry in result.operating_points.items()}
        loops, zeta0, source = {}, None, "design model"
    elif result.uncertainty is not None and result.uncertainty.open_loop is not None:
        points = {name: entry.min_damping_ratio
                  for name, entry in result.uncertainty.open_loop.items()}
        controllers = verification.controllers if verification else {}
        loops = {label: {name: p.min_damping_ratio for name, p in entry.vertices.items()}
                 for label, entry in controllers.items() if label not in compared}
        zeta0 = verification.specification.min_damping_ratio if verification else None
        source = "vertices of the uncertainty set"
    else:
        return
    first = "vertex" if source.startswith("vertices") else "operating point"
    report.heading(f"Minimum damping per {first} ({source}, %)", 3)

    def cell(value):
        if value is None:
            return "-"
        text = fmt(100 * value, 3)
        return text + (" (below target)" if zeta0 is not None and value < zeta0 else "")

    report.table([first, "open loop", *(f"{label} controller" for label in loops)],
                 [[name, cell(value), *(cell(loop.get(name)) for loop in loops.values())]
                  for name, value in points.items()])


def _compared_labels(result: RunRecord) -> set[str]:
    """The labels of the controllers reduced only to compare reducers (``reduced:<reducer>``),
    from the record's own reduction comparison rather than by parsing labels."""
    comparison = result.reduction_comparison or {}
    return {label for label in (result.verification.controllers if result.verification else {})
            if any(label == f"reduced:{name}" for name in comparison)}


def _validation_plant(state) -> str | None:
    """What the validation model is, for a person: the plant and its parameters."""
    exp = state.experiment
    if exp.plant is None or exp.validation is None:
        return None
    overrides = dict(exp.validation.plant_parameters)
    return f"the plant `{exp.plant.name}`" + (f" with {overrides}" if overrides else
                                                " as designed")


def _worst_validation_point(entry):
    """The validation operating point where a controller damps least and its worst mode
    (None without modes), or None without a validation model."""
    points = entry.validation_model
    if not points:
        return None
    name = min(points, key=lambda k: points[k].min_damping_ratio)
    modes = points[name].modes
    return name, (min(modes, key=lambda m: m.damping_ratio) if modes else None)


def _verdict(label, entry, zeta0, validation_plant) -> str:
    """Why a controller does not meet the specification everywhere, in words: where it fails
    (design uncertainty set or validation model), by how much, and what that means."""
    on_set, on_plant = entry.min_damping_ratio, entry.validation_min_damping_ratio
    worst = min(v for v in (on_set, on_plant) if v is not None)
    head = (f"**WARNING: the {label} controller does NOT meet the specification "
            f"zeta >= {percent(zeta0, 1)} everywhere** (minimum {percent(worst)}).")
    if on_set is not None and on_set >= zeta0 and on_plant is not None and on_plant < zeta0:
        where = _worst_validation_point(entry)
        mode = where[1] if where else None
        at = (f" at operating point {where[0]}" if where else "") + (
            f" (its {mode.kind} mode at {fmt(mode.frequency_hz, 3)} Hz)" if mode else "")
        certified = ("LMI-certified and " if entry.certified else "")
        model = validation_plant or "the validation plant"
        return (head + f" On the design model it does: it is {certified}damped at "
                f"least {percent(on_set)} over the uncertainty set's vertices and interior "
                f"samples. On the validation model ({model}), a more detailed model of the "
                f"same system, it damps only {percent(on_plant)}{at}. A certificate covers "
                "the models the design saw and nothing else: what the design model leaves out "
                "moved this mode by more than "
                "the design's margin. The table below shows which controllers meet the target "
                "on the validation model; a higher design target or a design on the validation "
                "model are the usual remedies.")
    return head + " See the verification section for the points that fail."


def _summary(report, result, validation_plant=None):
    report.heading("Summary")
    rows = []
    design = result.design
    if isinstance(design, GivenDesign):
        rows.append(["design", design.source])
    elif design is not None:
        rows.append(["design", design.status])
        if design.stages:
            rows.append(["design wall time (s)",
                         fmt(sum(s.wall_time_s for s in design.stages), 3)])
    verification = result.verification
    if verification:
        zeta0 = verification.specification.min_damping_ratio
        for label, entry in verification.controllers.items():
            worst = min(v for v in (entry.min_damping_ratio,
                                    entry.validation_min_damping_ratio) if v is not None)
            rows.append([f"{label} controller: minimum damping over every verified point",
                         percent(worst)])
            rows.append([f"{label} controller: LMI certificate",
                         fmt(entry.certified) if entry.certified is not None else "not run"])
            if entry.message:
                report.paragraph(entry.message)
            violated = worst < zeta0 or not entry.all_points_in_region
            if not entry.meets_specification_everywhere and violated:
                report.paragraph(_verdict(label, entry, zeta0, validation_plant))
            elif not entry.meets_specification_everywhere:
                report.paragraph(f"**WARNING: the {label} controller is NOT CERTIFIED**: every "
                                 f"checked point meets zeta >= {percent(zeta0, 1)} (minimum "
                                 f"{percent(worst)}) but the LMI test failed: "
                                 f"{entry.certificate_message}")
    if result.status == "infeasible":
        report.paragraph(f"**WARNING: the design is infeasible: {design.message}**")
    rows.append(["total wall time (s)", fmt(result.timings_s.get("total"), 3)])
    report.table(["item", "value"], rows)


def _operating_points(report, result):
    report.heading("Operating points and open-loop modes (design model)")
    points = result.operating_points
    quantities = list(dict.fromkeys(q for entry in points.values() for q in entry.summary))
    rows = []
    for name, entry in points.items():
        rows.append([name, str(entry.parameters) if entry.parameters else "as given",
                     *(fmt(entry.summary.get(q)) for q in quantities),
                     _percent_cell(entry.open_loop.min_damping_ratio)])
    report.table(["operating point", "parameters", *quantities,
                  "min damping, all modes (%)"], rows)
    _least_damped(report, {name: entry.open_loop for name, entry in points.items()},
                  "operating points", "operating point")


def _least_damped(report, entries: dict, what: str, column: str) -> None:
    """The three least-damped modes over ``entries`` (name -> :class:`~tcscframe.record.Loop`)
    with the states that participate most in them."""
    least = sorted(((mode.damping_ratio, name, mode) for name, entry in entries.items()
                    for mode in entry.modes), key=lambda item: item[0])[:3]
    if not least:
        return
    report.paragraph(f"The least-damped open-loop modes of the {what} and the states that "
                     "participate most in them (participation factors, Perez-Arriaga, Verghese "
                     "& Schweppe 1982):")
    report.table([column, "mode",
                  "frequency (Hz)", "damping (%)", "participation (largest first)"],
                 [[name, mode.kind, fmt(mode.frequency_hz),
                   fmt(100 * zeta, 3), ", ".join(f"{state} {fmt(value, 2)}" for state, value
                                                 in mode.dominant[:4])]
                  for zeta, name, mode in least])


def _vertices_open_loop(report, result):
    """The open-loop analysis of models given as such (files, generated): no plant, no
    operating points, but the same modes and damping per vertex."""
    uncertainty = result.uncertainty
    report.heading("Open-loop modes of the uncertainty set's vertices")
    report.paragraph(f"Uncertainty set `{uncertainty.name}`: {len(uncertainty.vertices)} "
                     f"vertices of {uncertainty.n_states} states (given models, no plant).")
    entries = uncertainty.open_loop
    report.table(["vertex", "oscillatory modes", "min damping, all modes (%)"],
                 [[name, len(entry.modes), _percent_cell(entry.min_damping_ratio)]
                  for name, entry in entries.items()])
    _least_damped(report, entries, "vertices", "vertex")


def _design(report, result, state):
    design = result.design
    report.heading("Design")
    if isinstance(design, GivenDesign):
        report.paragraph(f"Given controller: {design.label} (order {design.order}).")
    else:
        report.paragraph(f"Synthesiser `{design.synthesiser}`, backend `{design.backend}`, "
                         f"status **{design.status}**. {design.message}")
        report.table(["stage", "status", "backend", "setup (s)", "solve (s)", "wall (s)",
                      "worst LMI margin"],
                     [[s.name, s.status, s.backend, fmt(s.setup_time_s, 3),
                       fmt(s.solve_time_s, 3), fmt(s.wall_time_s, 3),
                       fmt(s.certificate.worst_margin if s.certificate else None)]
                      for s in design.stages])
        cert = design.certificate
        if cert:
            report.paragraph("Certificate margins (largest eigenvalue of each LMI block after "
                             "unscaling; negative = satisfied):")
            report.table(["block", "margin"], [[k, fmt(v)] for k, v in cert.margins.items()])
            report.table(["matrix", "condition number"],
                         [[k, fmt(v)] for k, v in cert.condition_numbers.items()])
    for role, controller in state.controllers().items():
        if role.compared:
            continue
        label = role.label
        report.heading(f"Controller ({label}, order {controller.order})", 3)
        report.code("F(s) = " + factored_transfer_function(controller), wrap=True)
        if controller.order <= 8:
            with np.printoptions(precision=5, linewidth=120, suppress=False):
                report.code(f"Ac =\n{controller.A}\nBc =\n{controller.B}\nCc =\n"
                            f"{controller.C}\nDc =\n{controller.D}")
        else:
            report.paragraph("State-space matrices in controller-"
                             f"{label}.npz / .mat (order {controller.order}).")


def _reduction(report, result, state):
    red = result.reduction
    report.heading("Order reduction")
    report.paragraph(f"Method `{red.method}`: order {red.original_order} -> "
                     f"{red.order}; a priori error bound {fmt(red.error_bound)}, measured "
                     f"H-infinity error {fmt(red.hinf_error)}; unstable part kept: "
                     f"{red.unstable_order} states. {red.notes}")
    report.table(["k", "Hankel singular value"],
                 [[k + 1, fmt(v)] for k, v in enumerate(red.hankel_singular_values)])
    if result.order_selection is not None:
        _order_selection(report, result.order_selection)
    comparison = result.reduction_comparison
    if comparison:
        report.table(["reducer", "order", "error bound", "H-inf error"],
                     [[name, r.order, fmt(r.error_bound), fmt(r.hinf_error)]
                      for name, r in comparison.items()])


def _order_selection(report, selection) -> None:
    """The orders tried (:class:`~tcscframe.record.OrderSelection`): per order, whether it met
    the criterion and what it measured or lost."""
    report.paragraph(f"Order selection ({selection.criterion}): "
                     + (f"order {selection.selected_order}. " if selection.selected_order
                        is not None else "no order met it. ") + selection.message)
    if any(c.lost is not None for c in selection.candidates):
        report.table(["order", "keeps the engineer's specification", "what it loses"],
                     [[c.order, fmt(c.passed), _lost(c)] for c in selection.candidates])
        return
    report.table(["order", "meets the criterion", "H-inf error", "min damping (%)", "note"],
                 [[c.order, fmt(c.passed), fmt(c.hinf_error),
                   _percent_cell(c.min_damping_ratio), c.message]
                  for c in selection.candidates])


def _lost(candidate) -> str:
    """The modes a candidate order loses, in words (an order the reducer refused: why)."""
    if candidate.lost is None:
        return candidate.message
    return "; ".join(f"{r.point}: {r.role} {fmt(r.frequency_hz, 3)} Hz at "
                     f"{_percent_cell(r.damping_ratio)} % (required "
                     f"{_percent_cell(r.required_damping_ratio)} %)"
                     for r in candidate.lost) or "nothing"


def _verification(report, result, figures, validation_plant=None):
    verification = result.verification
    zeta0 = verification.specification.min_damping_ratio
    with_model = bool(verification.open_loop)
    report.heading("Verification")
    rows = []
    for label, entry in verification.controllers.items():
        row = [label, fmt(entry.certified), fmt(entry.certificate_margin),
               _percent_cell(entry.min_damping_ratio)]
        if with_model:
            row.append(_percent_cell(entry.validation_min_damping_ratio))
        rows.append(row + [fmt(entry.meets_specification_everywhere)])
    header = ["controller", "LMI certified", "LMI margin", "min damping on uncertainty set (%)"]
    if with_model:
        header.append("min damping, validation model (%)")
    report.table(header + [f"meets zeta >= {100 * zeta0:g} %"], rows)
    text = ("The uncertainty-set column covers the vertices and the sampled interior points of "
            "the design's uncertainty set.")
    if with_model:
        model = validation_plant or "the validation model"
        text += (f" The validation-model column covers {model} linearised at every design "
                 "and validation operating point.")
    else:
        text += (" There is no validation model: without a plant the given models are all "
                 "there is to check against.")
    report.paragraph(text)
    for label, entry in verification.controllers.items():
        if entry.engineer_specification is not None:
            _engineer_specification(report, label, entry.engineer_specification)
    for key in figures:
        if key.startswith("eigenvalues_closed_loop"):
            report.figure(figures[key], key.replace("_", " "))
    if "bode" in figures:
        report.figure(figures["bode"], "Frequency response, full vs reduced controller")


def _engineer_specification(report, label, check):
    """The engineer's specification (validation.modes) of one controller: per mode class, then
    per mode and operating point."""
    verdict = "met" if check.passed else "NOT met"
    report.paragraph(f"Engineer's specification, {label} controller: **{verdict}** "
                     "(targets at their damping; other electromechanical modes not worse than "
                     "open loop by more than the tolerance; controller modes; nothing "
                     "unstable; by exact eigenvalues).")
    report.table(["mode class", "min closed-loop damping (%)", "passed"],
                 [[role, _percent_cell(v.min_damping_ratio), fmt(v.passed)]
                  for role, v in check.by_role.items()])
    report.table(["operating point", "class", "kind", "f (Hz)", "open loop (%)",
                  "closed loop (%)", "required (%)", "passed"],
                 [[m.point, m.role, m.kind, fmt(m.frequency_hz, 3),
                   _percent_cell(m.open_loop_damping_ratio),
                   _percent_cell(m.closed_loop_damping_ratio),
                   _percent_cell(m.required_damping_ratio), fmt(m.passed)]
                  for m in check.modes])


def _percent_cell(ratio) -> str:
    return "-" if ratio is None else fmt(100 * ratio, 3)


def _mode_tables(report, result):
    """The appendix: every mode table of the run."""
    vertices = result.uncertainty.open_loop if result.uncertainty is not None else None
    verification = result.verification
    if result.operating_points is None and not vertices and not (
            verification and verification.open_loop):
        return
    report.heading("Appendix: mode tables")
    if result.operating_points is not None:
        report.heading("Design model, open loop", 3)
        report.table(MODE_HEADER, _modes_rows({k: v.open_loop for k, v in
                                               result.operating_points.items()}, "open"),
                     empty="No oscillatory mode.")
    elif vertices:
        report.heading("Vertices of the uncertainty set, open loop", 3)
        report.table(["vertex", *MODE_HEADER[1:]], _modes_rows(vertices, "open"),
                     empty="No oscillatory mode.")
    if verification and verification.open_loop:
        report.heading("Validation model", 3)
        rows = _modes_rows(verification.open_loop, "open")
        for label, entry in verification.controllers.items():
            rows += _modes_rows(entry.validation_model, f"closed ({label})")
        report.table(MODE_HEADER, rows)


def _simulation(report, result, figures):
    sim = result.simulation
    report.heading("Nonlinear time simulation")
    report.paragraph(f"Duration {sim.duration_s} s; events: " + "; ".join(
        f"t = {e.time} s {e.label} {e.changes}" for e in sim.events))
    rows = []
    for label, run in sim.runs.items():
        mode = run.dominant_mode
        for name, values in run.outputs.items():
            rows.append([label, name, fmt(values.max_abs_deviation),
                         fmt(values.final_deviation), fmt(mode and mode.frequency_hz),
                         _percent_cell(mode and mode.damping_ratio)])
    report.table(["run", "output", "max |deviation|", "final deviation",
                  "dominant mode (Hz)", "dominant damping (%)"], rows)
    _ring_downs(report, sim)
    for label, run in sim.runs.items():
        if run.stopped_early:  # a truncated run must not pass unnoticed
            report.paragraph(f"**WARNING: the {label} simulation stopped early**: "
                             f"{run.diagnostic_message}")
    for key in figures:
        if key.startswith("time_"):
            report.figure(figures[key], key[5:])


def _ring_downs(report, sim) -> None:
    """The table of ``simulation.ring_downs``: per run and window, each linear mode in the
    band the signal observes against the identified mode paired with it."""
    rows = []
    for label, run in sim.runs.items():
        for c in run.ring_downs:
            signal = c.signal + (f" with {', '.join(c.with_signals)}" if c.with_signals
                                 else "")
            if c.reference:
                signal += f" minus the mean of {', '.join(c.reference)}"
            head = [label, c.label, signal, f"{fmt(c.window_s[0])}-{fmt(c.window_s[1])}",
                    f"{fmt(c.band_hz[0])}-{fmt(c.band_hz[1])}", c.operating_point]
            if not c.modes:
                rows.append(head + ["", "", "", "", "", f"no: {c.error}"])
            for m in c.modes:
                if not m.observed:
                    continue
                found = m.identified
                rows.append(head + [
                    fmt(found and found.frequency_hz, 4),
                    _percent_cell(found and found.damping_ratio),
                    fmt(m.linear.frequency_hz, 4), _percent_cell(m.linear.damping_ratio),
                    fmt(None if m.damping_difference is None else 100 * m.damping_difference,
                        3),
                    "yes" if m.agrees else ("no" if found else "no: not identified")])
    if not rows:
        return
    report.paragraph("Ring-downs: each eigenvalue in the band of the linear prediction (at "
                     "the named condition, or on the trajectory) that the signal observes, "
                     "the run's controller in the loop, against the identified mode (matrix "
                     "pencil of the window) paired with it; agreement within the window's "
                     "tolerance of damping.")
    report.table(["run", "disturbance", "signal", "window (s)", "band (Hz)", "linear model at",
                  "identified (Hz)", "identified damping (%)", "linear (Hz)",
                  "linear damping (%)", "difference (points)", "agrees"], rows)


def map_section(report, result: RunRecord, figures: dict) -> None:
    """The robustness maps' section of an experiment's report (``result.maps``)."""
    report.heading("Robustness maps")
    for name, record in result.maps.items():
        first, second = record.axes
        report.paragraph(
            f"Map {name!r}: {record.n_points} operating points, {first.name} "
            f"({', '.join(first.set)}) from {fmt(first.values[0])} to "
            f"{fmt(first.values[-1])} by {second.name} ({', '.join(second.set)}) "
            f"from {fmt(second.values[0])} to {fmt(second.values[-1])}; "
            f"{record.wall_time_s:.1f} s on {record.executor} ({record.workers} "
            f"workers); {len(record.failed_points)} points without an equilibrium.")
        rows = []
        for label, worst in record.worst.items():
            if worst is None:
                continue
            rows.append([label, f"{100 * worst.min_damping_ratio:.2f}",
                         fmt(worst.frequency_hz, 3), fmt(worst.coordinates.get(first.name), 3),
                         fmt(worst.coordinates.get(second.name), 3),
                         f"{100 * record.share_meeting_specification[label]:.1f}"])
        report.table(["loop", "worst damping (%)", "its frequency (Hz)", f"at {first.name}",
                      f"at {second.name}", "share of the map meeting the spec (%)"], rows)
        if f"map_{name}" in figures:
            report.figure(figures[f"map_{name}"], f"Minimum damping ratio over map {name!r}")
