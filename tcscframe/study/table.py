"""The comparison table of a study: one row per combination, read from its ``result.json``.

Columns (damping ratios are fractions in ``study.json`` and ``study.csv``, percentages in
``study.md``, the table a person reads; times in seconds, gains in the controller's output unit
per input unit, e.g. pu of TCSC reactance per pu of tie-line power on 100 MVA):

- the axis values; ``status`` (``ok``, ``infeasible``, ``error``, ``time limit``, ``memory
  limit``, ``crashed (signal N)``, ``crashed (exit N)``) and ``exit_class`` (``ok``,
  ``infeasible``, ``configuration``, ``error``, ``bug``, ``time limit``, ``memory limit``,
  ``crashed``);
- ``design_status`` and ``solver_status`` (the last design stage's shared solver status);
- ``controller`` (``reduced`` when the combination reduces, else ``full``) and its ``order``;
- ``certified`` and ``certificate`` (the LMI test that decided: quadratic or vertex-dependent);
- ``zeta_target``: the specification's minimum damping ratio;
- ``zeta_vertices``, ``zeta_interior``, ``zeta_validation``: minimum damping of the closed loop
  on the design polytope's vertices, on sampled interior points, and on the validation model;
- ``peak_gain``: the controller's peak gain over frequency (its H-infinity norm);
- ``design_time_s``, ``total_time_s`` (the pipeline's), ``wall_time_s`` (with process start);
- ``settling_time_s`` of the chosen simulation output and ``peak_effort`` (largest actuator
  deviation from its initial value) in the closed-loop simulation of the tabulated controller.

With an engineer's specification (``validation.modes``) ``study.md`` also compares the
combinations mode by mode and lists each device's peak-gain bound (:mod:`.modes`; the rows'
``modes`` and ``device_peak_gain_bounds`` in ``study.json``).
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from tcscframe.record import GivenDesign, RunRecord
from tcscframe.results import to_jsonable, write_json

from .modes import comparison_markdown, mode_columns

METRICS = ["status", "exit_class", "design_status", "solver_status", "controller", "order",
           "certified", "certificate", "zeta_target", "zeta_vertices", "zeta_interior", "zeta_validation",
           "peak_gain", "design_time_s", "total_time_s", "wall_time_s", "settling_time_s",
           "peak_effort", "error"]


def _tabulated_controller(result: RunRecord) -> str | None:
    controllers = result.verification.controllers if result.verification else {}
    for label in ("reduced", "full"):
        if label in controllers:
            return label
    return ("reduced" if result.reduction is not None
            else "full" if result.design is not None else None)


def _simulation_metrics(result: RunRecord, label: str | None, output: str | None) -> dict:
    runs = result.simulation.runs if result.simulation is not None else {}
    run = runs.get(f"closed loop ({label})") if label else None
    if run is None:
        return {"settling_time_s": None, "peak_effort": None}
    name = output if output in run.outputs else next(iter(run.outputs), None)
    return {"settling_time_s": run.outputs[name].settling_time_s if name else None,
            "settling_output": name,
            "peak_effort": max((v.max_abs_deviation for v in run.inputs.values()),
                               default=None)}


def row_from_result(result: RunRecord, settling_output: str | None = None) -> dict:
    """The table's columns for one combination, from its record."""
    design = result.design
    stages = getattr(design, "stages", [])
    label = _tabulated_controller(result)
    verification = result.verification
    entry = verification.controllers.get(label) if verification else None
    by_kind = entry.min_damping_ratio_by_kind if entry else {}
    order = (result.reduction.order if label == "reduced" and result.reduction is not None
             else design.order if design is not None else None)
    return {
        "status": result.status,
        "design_status": (None if design is None
                          else design.source if isinstance(design, GivenDesign)
                          else design.status),
        "solver_status": stages[-1].status if stages else None,
        "controller": label, "order": order,
        "certified": entry.certified if entry else None,
        "certificate": entry.certificate_condition if entry else None,
        "zeta_target": verification.specification.min_damping_ratio if verification else None,
        "zeta_vertices": by_kind.get("vertex"), "zeta_interior": by_kind.get("interior"),
        "zeta_validation": entry.validation_min_damping_ratio if entry else None,
        "peak_gain": entry.peak_gain.value if entry and entry.peak_gain else None,
        "design_time_s": result.timings_s.get("design"),
        "total_time_s": result.timings_s.get("total"),
        "error": None,
        **_simulation_metrics(result, label, settling_output),
        **mode_columns(result, label),
    }


def columns(axis_paths: list[str]) -> list[str]:
    return ["id", "sweep", *axis_paths, *METRICS]


def flat_row(row: dict, axis_paths: list[str]) -> dict:
    values = row.get("values", {})
    out = {"id": row["id"], "sweep": row.get("sweep", "")}
    out.update({p: values.get(p, "") for p in axis_paths})
    out.update({m: row.get(m) for m in METRICS})
    return out


def _cell(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}" if np.isfinite(value) else "-"
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True)
    return str(value)


def _percent_column(column: str) -> bool:
    return column.startswith("zeta_")


def _md_header(column: str) -> str:
    return f"{column} (%)" if _percent_column(column) else column


def _md_cell(column: str, value) -> str:
    """A cell of ``study.md``: damping ratios in % (two decimals, never ``-0.00``)."""
    if _percent_column(column) and isinstance(value, (int, float)) and not isinstance(
            value, bool) and np.isfinite(value):
        return f"{round(100.0 * value, 2) + 0.0:.2f}"
    return _cell(value)


#: the table's sort key: rows that meet more and damp more come first
def rank_key(row: dict):
    worst = [row.get(k) for k in ("zeta_vertices", "zeta_interior", "zeta_validation")]
    worst = [v for v in worst if v is not None]
    failed = row.get("status") not in ("ok",)
    return (failed, not row.get("certified"), -(min(worst) if worst else -np.inf))


def write_tables(folder: Path, study, rows: list[dict], meta: dict) -> list[Path]:
    """``study.json`` (every row in full, plus ``meta``), ``study.csv``, ``study.md`` and the
    ranking figure ``study-ranking.png``. Returns the paths written."""
    axis_paths = study.axis_paths
    cols = columns(axis_paths)
    flat = [flat_row(r, axis_paths) for r in rows]
    write_json(folder / "study.json", {"study": study.spec.name, "meta": meta,
                                       "columns": cols, "rows": rows})
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=cols, lineterminator="\n")
    writer.writeheader()
    for row in flat:
        writer.writerow({k: ("" if v is None else to_jsonable(v)) for k, v in row.items()})
    (folder / "study.csv").write_text(buffer.getvalue(), encoding="utf-8")
    figure = folder / "study-ranking.png"
    ranking_figure(rows, figure, study.spec.name)
    lines = [f"# Study {study.spec.name}", ""]
    if study.spec.description:
        lines += [study.spec.description.strip(), ""]
    lines += [f"{len(rows)} combinations; executor {meta.get('executor')} "
              f"({meta.get('workers')} workers); wall time {meta.get('wall_time_s', 0):.1f} s.",
              "", "| " + " | ".join(_md_header(c) for c in cols) + " |",
              "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_md_cell(c, row[c]).replace("|", "/") for c in cols) + " |"
              for row in flat]
    lines += ["", f"![ranking]({figure.name})", ""]
    lines += comparison_markdown(rows)
    (folder / "study.md").write_text("\n".join(lines), encoding="utf-8")
    return [folder / "study.json", folder / "study.csv", folder / "study.md", figure]


def ranking_figure(rows: list[dict], path: Path, title: str) -> None:
    """Horizontal bars: each combination's worst damping over every verified point, best
    first; hatched when not certified, grey with the failure when it did not finish."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ranked = sorted(rows, key=rank_key)
    fig, ax = plt.subplots(figsize=(8, 0.32 * len(ranked) + 1.4))
    for k, row in enumerate(ranked):
        values = [row.get(c) for c in ("zeta_vertices", "zeta_interior", "zeta_validation")]
        values = [v for v in values if v is not None]
        name = f"{row['id']} " + ", ".join(f"{_cell(v)}" for v in row.get("values", {}).values())
        if row.get("status") != "ok" or not values:
            ax.barh(k, 0, color="0.6")
            ax.text(0, k, f"  {row.get('status')}: {(row.get('error') or '')[:50]}",
                    va="center", fontsize=7, color="0.3")
        else:
            ax.barh(k, 100 * min(values), color="tab:green" if row.get("certified")
                    else "tab:orange", hatch=None if row.get("certified") else "//")
        if row.get("zeta_target") is not None:
            ax.plot([100 * row["zeta_target"]] * 2, [k - 0.4, k + 0.4], color="k", lw=1.5)
        ax.text(-0.02, k, name[:60], transform=ax.get_yaxis_transform(), ha="right",
                va="center", fontsize=7)
    ax.set_yticks([])
    ax.invert_yaxis()
    ax.set_xlabel("worst closed-loop damping over every verified point (%)")
    ax.set_title(f"{title}: green certified, orange hatched not certified, grey failed; "
                 "black tick: the specification", fontsize=9)
    ax.grid(True, axis="x", alpha=0.3)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
