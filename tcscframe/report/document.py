"""Report writing: ``result.json``, controller files, figures, ``report.md`` and ``report.html``.

The report is built once as a list of blocks (heading, paragraph, table, figure, code) and
rendered twice, to Markdown and to self-contained HTML (figures inlined as base64 PNG), so the
two never disagree.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Mapping

import numpy as np

from ..modelio import write_model
from ..results import write_json
from ..run.deploy import deployment_files, write_deployment
from ..run.state import FULL
from ..types import LinearModel


# -------------------------------------------------------------------------------- blocks ----
class Report:
    def __init__(self, title: str):
        self.title = title
        self.blocks: list[tuple] = []

    def heading(self, text, level=2):
        self.blocks.append(("heading", level, text))

    def paragraph(self, text):
        self.blocks.append(("paragraph", text))

    def table(self, header, rows, empty: str | None = None):
        """A table; without rows none at all (a header alone tells nothing), or the
        paragraph ``empty`` when the absence is worth saying."""
        rows = [list(r) for r in rows]
        if rows:
            self.blocks.append(("table", list(header), rows))
        elif empty:
            self.paragraph(empty)

    def figure(self, path: Path, caption: str):
        if path is not None and Path(path).exists():
            self.blocks.append(("figure", Path(path), caption))

    def code(self, text, wrap: bool = False):
        """A preformatted block: ``wrap`` for a long formula (it wraps in HTML), else a
        matrix whose columns must stay aligned (it scrolls in its own box)."""
        self.blocks.append(("code", text, wrap))

    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for block in self.blocks:
            kind = block[0]
            if kind == "heading":
                out += ["#" * block[1] + " " + block[2], ""]
            elif kind == "paragraph":
                out += [block[1], ""]
            elif kind == "table":
                out.append("| " + " | ".join(_cell(h) for h in block[1]) + " |")
                out.append("|" + "---|" * len(block[1]))
                out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in block[2]]
                out.append("")
            elif kind == "figure":
                out += [f"![{block[2]}]({block[1].name})", "", f"*{block[2]}*", ""]
            elif kind == "code":
                out += ["```", block[1], "```", ""]
        return "\n".join(out)

    def html(self) -> str:
        out = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
               "<meta name='viewport' content='width=device-width, initial-scale=1'>",
               f"<title>{html.escape(self.title)}</title><style>{STYLE}</style></head><body>",
               f"<h1>{inline_html(self.title)}</h1>"]
        for block in self.blocks:
            kind = block[0]
            if kind == "heading":
                out.append(f"<h{block[1]}>{inline_html(block[2])}</h{block[1]}>")
            elif kind == "paragraph":
                css = " class='warn'" if block[1].startswith("**WARNING") else ""
                out.append(f"<p{css}>{inline_html(block[1])}</p>")
            elif kind == "table":
                out.append("<div class='table'><table><tr>"
                           + "".join(f"<th>{inline_html(h)}</th>" for h in block[1]) + "</tr>")
                out += ["<tr>" + "".join(f"<td>{inline_html(str(c))}</td>" for c in row)
                        + "</tr>" for row in block[2]]
                out.append("</table></div>")
            elif kind == "figure":
                data = base64.b64encode(block[1].read_bytes()).decode("ascii")
                out.append(f"<figure><img src='data:image/png;base64,{data}' "
                           f"alt='{html.escape(block[2])}'><figcaption>"
                           f"{inline_html(block[2])}</figcaption></figure>")
            elif kind == "code":
                css = " class='wrap'" if block[2] else ""
                out.append(f"<pre{css}>{html.escape(block[1])}</pre>")
        out.append("</body></html>")
        return "\n".join(out)


#: The report's page style: long formulas wrap, wide tables scroll inside their own box, so
#: that nothing runs off the page.
STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:auto;padding:0 1em}"
         "div.table{overflow-x:auto;margin:0.6em 0}table{border-collapse:collapse}"
         "td,th{border:1px solid #bbb;padding:2px 6px;font-size:90%;vertical-align:top}"
         "img{max-width:100%;height:auto}figure{margin:1em 0}"
         "pre{overflow-x:auto;background:#f6f6f6;padding:6px}"
         "pre.wrap{white-space:pre-wrap;overflow-wrap:anywhere}"
         "p,td{overflow-wrap:anywhere}code{background:#f2f2f2;padding:0 2px}"
         ".warn{color:#b00}")

_CODE = re.compile(r"`([^`]+)`")
_STRONG = re.compile(r"\*\*(.+?)\*\*")


def inline_html(text: str) -> str:
    """The inline Markdown the report writes (`` `code` `` and ``**strong**``) as HTML, the
    rest escaped."""
    parts = _CODE.split(str(text))
    out = []
    for k, part in enumerate(parts):
        if k % 2:
            out.append(f"<code>{html.escape(part)}</code>")
        else:
            out.append(_STRONG.sub(r"<strong>\1</strong>", html.escape(part)))
    return "".join(out)


def _cell(value) -> str:
    """A Markdown table cell: ``|`` escaped (``max |deviation|``), one line."""
    return str(value).replace("|", "\\|").replace("\n", " ")


# -------------------------------------------------------------------------- formatting ----
def fmt(value, digits=4):
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "NO"
    if isinstance(value, (int, np.integer)):
        return str(value)
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not np.isfinite(value):
        return "-"
    text = f"{value:.{digits}g}"
    return "0" if text == "-0" else text  # a value that rounds to zero has no sign


# ------------------------------------------------------------------------------ writer ----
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
        if _map_models(state):
            figures["eigenvalues_open_loop"] = "eigenvalues-open-loop.png"
            for role in controllers:
                if not role.compared:
                    figures[f"eigenvalues_closed_loop_{role.label}"] = \
                        f"eigenvalues-closed-loop-{role.label}.png"
        if FULL in controllers and len(controllers) > 1:
            figures["bode"] = "bode-full-vs-reduced.png"
        if state.simulation is not None:
            for signal in _signals(state):
                figures[f"time_{_safe(signal)}"] = f"time-{_safe(signal)}.png"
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


def write_outputs(state, record: dict, folder: Path, workers: int | None = None) -> None:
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
        write_deployment(controller, record["deployment"][role.label], role.label, _stem(role),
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
            arrays[f"run{k}_state_names"] = np.array(sim.state_names, dtype=str)
            arrays[f"run{k}_output_names"] = np.array(sim.output_names, dtype=str)
            arrays[f"run{k}_input_names"] = np.array(sim.input_names, dtype=str)
        np.savez(folder / "simulations.npz", **arrays)
    write_json(folder / "result.json", record)
    if state.experiment.outputs.report:
        from .content import build_report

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


#: The smallest window of the eigenvalue maps: the electromechanical band (as the paper's Figs. 5
#: and 7); fast exciter and TCSC poles (-100 1/s) would otherwise squash it. It grows to show
#: every electromechanical mode (:func:`tcscframe.report.figures.map_window`).
MAP_RANGES = {"real_range": (-1.5, 0.3), "imag_range": (0.0, 10.0)}

#: The damping ratio drawn on the eigenvalue maps of a run without a specification (an
#: open-loop study): the usual 5 % target, for orientation only.
REFERENCE_DAMPING_RATIO = 0.05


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


def _draw_figures(state, figures: Mapping[str, Path], workers: int | None = None) -> None:
    """Draw every figure of ``figures``; each is an independent task (it writes its own file),
    so they are drawn side by side (:func:`tcscframe.run.concurrent.run_tasks`): on the paper
    case nine figures, 3.8 s one after the other."""
    if not figures:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401 - imported once here, not in every worker

    from ..run.concurrent import run_tasks

    run_tasks(_figure_tasks(state, figures), workers)


def _figure_tasks(state, figures: Mapping[str, Path]) -> list:
    from ..analysis.modal import mode_records
    from ..lti.loops import closed_loop
    from .figures import bode_comparison_figure, eigenvalue_map, map_window

    zeta0 = (state.specification.min_damping_ratio if state.specification is not None
             else REFERENCE_DAMPING_RATIO)
    open_models = _map_models(state)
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
        tasks.append(partial(draw_map, "eigenvalues_open_loop",
                             "Electromechanical modes, open loop", None))
        for role, controller in controllers.items():
            key = f"eigenvalues_closed_loop_{role.label}"
            if key in figures:
                tasks.append(partial(
                    draw_map, key,
                    f"Electromechanical modes, closed loop ({role.label} controller)",
                    controller))
    if "bode" in figures:
        tasks.append(partial(bode_comparison_figure, controllers[FULL],
                             {role.label: c for role, c in controllers.items()
                              if role != FULL}, figures["bode"]))
    if state.simulation is not None:
        tasks += [partial(_time_response_figure, state, signal, figures)
                  for signal in _signals(state)]
    for name, record in (state.maps or {}).items():
        from ..study.maps import map_figure

        tasks.append(partial(map_figure, record, figures[f"map_{name}"]))
    if "siting" in figures:
        tasks.append(partial(_siting_figure, state.siting.as_dict(), figures["siting"]))
    return tasks


def _siting_figure(record: dict, path: Path) -> None:
    from .figures import save
    from .plots import plot_siting

    save(plot_siting(record), path, dpi=110)


def _time_response_figure(state, signal: str, figures: Mapping[str, Path]) -> None:
    from .figures import save
    from .plots import plot_simulation

    models = state.linearisation.models if state.linearisation is not None else ()
    units = dict(models[0].metadata.get("units", {})) if models else {}
    save(plot_simulation(state.simulation.runs, [signal], units),
         figures[f"time_{_safe(signal)}"], dpi=110)
