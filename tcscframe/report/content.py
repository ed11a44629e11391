"""What the report says, section by section (rendering is in :mod:`tcscframe.report.document`)."""

from __future__ import annotations

import numpy as np

from ..lti.transfer import factored_transfer_function
from .document import Report, fmt


def _modes_rows(points: dict, label: str):
    rows = []
    for name, entry in points.items():
        for mode in entry["modes"]:
            rows.append([name, label, mode.get("kind", ""), fmt(mode["real"]),
                         fmt(mode["imag"]), fmt(mode["frequency_hz"]),
                         fmt(100 * mode["damping_ratio"], 3)])
    return rows


MODE_HEADER = ["operating point", "loop", "mode", "real (1/s)", "imag (rad/s)",
               "frequency (Hz)", "damping (%)"]


def build_report(state, result: dict, figures: dict) -> Report:
    """The report of a finished run from its state and its record (``result.json``)."""
    exp = state.experiment
    report = Report(f"tcscframe report: {exp.name}")
    if exp.description:
        report.paragraph(exp.description)
    _summary(report, result)
    _damping_overview(report, result)
    if "operating_points" in result:
        _operating_points(report, result)
    if "design" in result:
        _design(report, result, state)
    if "reduction" in result:
        _reduction(report, result, state)
    if "verification" in result:
        _verification(report, result, figures)
    elif "eigenvalues_open_loop" in figures:
        report.figure(figures["eigenvalues_open_loop"], "Open-loop eigenvalues")
    if "simulation" in result:
        _simulation(report, result, figures)
    if "maps" in result:
        from ..study.maps import map_report

        map_report(report, result, figures)
    report.heading("Wall time per stage")
    report.table(["stage", "time (s)"], [[k, fmt(v, 3)] for k, v in result["timings_s"].items()])
    report.heading("Software")
    software = result.get("software", {})
    report.table(["package", "version"], [[k, v] for k, v in software.items() if k != "plugins"])
    report.table(["plugin kind", "name", "source", "version"],
                 [[p["kind"], p["name"], p["source"], p["version"]]
                  for p in software.get("plugins", [])])
    _mode_tables(report, result)
    return report


def _damping_overview(report, result):
    """Minimum damping ratio over every mode, per operating point (rows) and loop (columns):
    the validation model when there is one, else the design model."""
    verification = result.get("verification")
    if verification and verification["open_loop"]:
        points = {name: entry["min_damping_ratio"]
                  for name, entry in verification["open_loop"].items()}
        loops = {label: {name: p["min_damping_ratio"]
                         for name, p in entry["validation_model"].items()}
                 for label, entry in verification["controllers"].items() if ":" not in label}
        zeta0 = verification["specification"].min_damping_ratio
        source = "validation model"
    elif "operating_points" in result:
        points = {name: entry["open_loop"]["min_damping_ratio"]
                  for name, entry in result["operating_points"].items()}
        loops, zeta0, source = {}, None, "design model"
    else:
        return
    report.heading(f"Minimum damping per operating point ({source}, %)", 3)

    def cell(value):
        if value is None:
            return "-"
        text = fmt(100 * value, 3)
        return text + (" (below target)" if zeta0 is not None and value < zeta0 else "")

    report.table(["operating point", "open loop", *(f"{label} controller" for label in loops)],
                 [[name, cell(value), *(cell(loop.get(name)) for loop in loops.values())]
                  for name, value in points.items()])


def _summary(report, result):
    report.heading("Summary")
    rows = []
    if "design" in result:
        design = result["design"]
        rows.append(["design", design.get("status", design.get("source", ""))])
        if design.get("stages"):
            rows.append(["design wall time (s)",
                         fmt(sum(s["wall_time_s"] for s in design["stages"]), 3)])
    verification = result.get("verification", {})
    zeta0 = None
    if verification:
        zeta0 = verification["specification"].min_damping_ratio
        for label, entry in verification["controllers"].items():
            worst = min(v for v in (entry.get("min_damping_ratio"),
                                    entry.get("validation_min_damping_ratio")) if v is not None)
            rows.append([f"{label} controller: minimum damping over every verified point",
                         f"{100 * worst:.2f} %"])
            rows.append([f"{label} controller: LMI certificate",
                         fmt(entry.get("certified")) if entry.get("certified") is not None
                         else "not run"])
            if entry.get("message"):
                report.paragraph(entry["message"])
            violated = worst < zeta0 or not entry.get("all_points_in_region", True)
            if not entry["meets_specification_everywhere"] and violated:
                report.paragraph(f"**WARNING: the {label} controller does NOT meet the "
                                 f"specification zeta >= {100 * zeta0:.1f} % everywhere** "
                                 f"(minimum {100 * worst:.2f} %; see the verification section).")
            elif not entry["meets_specification_everywhere"]:
                report.paragraph(f"**WARNING: the {label} controller is NOT CERTIFIED**: every "
                                 f"checked point meets zeta >= {100 * zeta0:.1f} % (minimum "
                                 f"{100 * worst:.2f} %) but the LMI test failed: "
                                 f"{entry.get('certificate_message')}")
    if result.get("status") == "infeasible":
        report.paragraph(f"**WARNING: the design is infeasible: {result['design']['message']}**")
    rows.append(["total wall time (s)", fmt(result["timings_s"].get("total"), 3)])
    report.table(["item", "value"], rows)


def _operating_points(report, result):
    report.heading("Operating points and open-loop modes (design model)")
    points = result["operating_points"]
    quantities = list(dict.fromkeys(q for entry in points.values() for q in entry["summary"]))
    rows = []
    for name, entry in points.items():
        rows.append([name, str(entry["parameters"]) or "base",
                     *(fmt(entry["summary"].get(q)) for q in quantities),
                     fmt(100 * entry["open_loop"]["min_damping_ratio"], 3)])
    report.table(["operating point", "parameters", *quantities,
                  "min damping, all modes (%)"], rows)
    least = sorted(((mode["damping_ratio"], name, mode) for name, entry in points.items()
                    for mode in entry["open_loop"]["modes"]), key=lambda item: item[0])[:3]
    if least:
        report.paragraph("The least-damped open-loop modes and the states that participate "
                         "most in them (participation factors, Perez-Arriaga, Verghese & "
                         "Schweppe 1982):")
        report.table(["operating point", "mode", "frequency (Hz)", "damping (%)",
                      "participation (largest first)"],
                     [[name, mode.get("kind", ""), fmt(mode["frequency_hz"]),
                       fmt(100 * zeta, 3), ", ".join(f"{state} {fmt(value, 2)}" for state, value
                                                     in mode.get("dominant", [])[:4])]
                      for zeta, name, mode in least])


def _design(report, result, state):
    design = result["design"]
    report.heading("Design")
    if design.get("source") == "given":
        report.paragraph(f"Given controller: {design['label']} (order {design['order']}).")
    else:
        report.paragraph(f"Synthesiser `{design['synthesiser']}`, backend `{design['backend']}`, "
                         f"status **{design['status']}**. {design.get('message', '')}")
        report.table(["stage", "status", "backend", "setup (s)", "solve (s)", "wall (s)",
                      "worst LMI margin"],
                     [[s["name"], s["status"], s["backend"], fmt(s["setup_time_s"], 3),
                       fmt(s["solve_time_s"], 3), fmt(s["wall_time_s"], 3),
                       fmt((s.get("certificate") or {}).get("worst_margin"))]
                      for s in design["stages"]])
        cert = design.get("certificate")
        if cert:
            report.paragraph("Certificate margins (largest eigenvalue of each LMI block after "
                             "unscaling; negative = satisfied):")
            report.table(["block", "margin"], [[k, fmt(v)] for k, v in cert["margins"].items()])
            report.table(["matrix", "condition number"],
                         [[k, fmt(v)] for k, v in cert["condition_numbers"].items()])
    for role, controller in state.controllers().items():
        if role.compared:
            continue
        label = role.label
        report.heading(f"Controller ({label}, order {controller.order})", 3)
        report.code("F(s) = " + factored_transfer_function(controller))
        if controller.order <= 8:
            with np.printoptions(precision=5, linewidth=120, suppress=False):
                report.code(f"Ac =\n{controller.A}\nBc =\n{controller.B}\nCc =\n"
                            f"{controller.C}\nDc =\n{controller.D}")
        else:
            report.paragraph("State-space matrices in controller-"
                             f"{label}.npz / .mat (order {controller.order}).")


def _reduction(report, result, state):
    red = result["reduction"]
    report.heading("Order reduction")
    report.paragraph(f"Method `{red['method']}`: order {red['original_order']} -> "
                     f"{red['order']}; a priori error bound {fmt(red['error_bound'])}, measured "
                     f"H-infinity error {fmt(red['hinf_error'])}; unstable part kept: "
                     f"{red['unstable_order']} states. {red.get('notes', '')}")
    hsv = red["hankel_singular_values"]
    report.table(["k", "Hankel singular value"], [[k + 1, fmt(v)] for k, v in
                                                    enumerate(np.asarray(hsv).tolist())])
    if "order_selection" in result:
        report.paragraph(f"Order selection: {result['order_selection']}")
    comparison = state.reduction.comparison
    if comparison:
        report.table(["reducer", "order", "error bound", "H-inf error"],
                     [[name, r.order, fmt(r.error_bound), fmt(r.hinf_error)]
                      for name, r in comparison.items()])


def _verification(report, result, figures):
    verification = result["verification"]
    zeta0 = verification["specification"].min_damping_ratio
    report.heading("Verification")
    rows = []
    for label, entry in verification["controllers"].items():
        rows.append([label, fmt(entry.get("certified")), fmt(entry.get("certificate_margin")),
                     fmt(100 * entry["min_damping_ratio"], 3) if entry.get("min_damping_ratio")
                     is not None else "-",
                     fmt(100 * entry["validation_min_damping_ratio"], 3)
                     if entry.get("validation_min_damping_ratio") is not None else "-",
                     fmt(entry["meets_specification_everywhere"])])
    report.table(["controller", "LMI certified", "LMI margin",
                  "min damping on uncertainty set (%)", "min damping, validation model (%)",
                  f"meets zeta >= {100 * zeta0:g} %"], rows)
    report.paragraph("The uncertainty-set column covers the vertices and the sampled interior "
                     "points of the design polytope; the validation-model column the "
                     "validation plant (its parameters: "
                     f"{verification['validation_model']['parameters'] or 'as designed'}) at every "
                     "design and validation operating point.")
    for key in figures:
        if key.startswith("eigenvalues"):
            report.figure(figures[key], key.replace("_", " "))
    if "bode" in figures:
        report.figure(figures["bode"], "Frequency response, full vs reduced controller")


def _mode_tables(report, result):
    """The appendix: every mode table of the run."""
    if "operating_points" not in result and "verification" not in result:
        return
    report.heading("Appendix: mode tables")
    if "operating_points" in result:
        report.heading("Design model, open loop", 3)
        report.table(MODE_HEADER, _modes_rows({k: v["open_loop"] for k, v in
                                               result["operating_points"].items()}, "open"))
    verification = result.get("verification")
    if verification:
        report.heading("Validation model", 3)
        rows = _modes_rows(verification["open_loop"], "open")
        for label, entry in verification["controllers"].items():
            rows += _modes_rows(entry["validation_model"], f"closed ({label})")
        report.table(MODE_HEADER, rows)


def _simulation(report, result, figures):
    sim = result["simulation"]
    report.heading("Nonlinear time simulation")
    report.paragraph(f"Duration {sim['duration_s']} s; events: " + "; ".join(
        f"t = {e['time']} s {e['label'] or ''} {e['changes']}" for e in sim["events"]))
    rows = []
    for label, run in sim["runs"].items():
        mode = run.get("dominant_mode") or {}
        for name, values in run["outputs"].items():
            rows.append([label, name, fmt(values["max_abs_deviation"]),
                         fmt(values["final_deviation"]), fmt(mode.get("frequency_hz")),
                         fmt(100 * mode["damping_ratio"], 3) if "damping_ratio" in mode
                         else "-"])
    report.table(["run", "output", "max |deviation|", "final deviation",
                  "dominant mode (Hz)", "dominant damping (%)"], rows)
    for label, run in sim["runs"].items():
        diagnostics = run.get("diagnostics", {})
        if diagnostics.get("status") == "failed":  # a truncated run must not pass unnoticed
            report.paragraph(f"**WARNING: the {label} simulation stopped early**: "
                             f"{diagnostics.get('message', '')}")
    for key in figures:
        if key.startswith("time_"):
            report.figure(figures[key], key[5:])
