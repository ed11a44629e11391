"""Short text and HTML summaries of the framework's results, for consoles and notebooks.

A design of a 10-state case printed with the dataclasses' default ``repr`` is some 30 000
characters of matrices; the types of :mod:`tcscframe.types` (and the record of a run,
:class:`tcscframe.record.RunRecord`) use these instead: ``repr`` is one line, ``_repr_html_``
(what Jupyter shows) a small table of the numbers a person reads first. The arrays stay on the
objects.
"""

from __future__ import annotations

import html
from typing import Any, Iterable

import numpy as np

#: ``repr`` lists at most this many names (states, inputs, outputs) before "...".
MAX_NAMES = 4


def percent(ratio: float | None, digits: int = 2) -> str:
    """A damping ratio as a percentage for a person: ``0.0985`` -> ``"9.85 %"``; ``-0.0``
    prints as ``0.00 %`` and a missing or non-finite value as ``-``."""
    if ratio is None or not np.isfinite(ratio):
        return "-"
    value = round(100.0 * float(ratio), digits)
    return f"{value + 0.0:.{digits}f} %"  # + 0.0 turns -0.0 into 0.0


def names(items: Iterable[str], limit: int = MAX_NAMES) -> str:
    """``[a, b]``, or for more than ``limit`` names the first ones, ``...`` and the count."""
    items = list(items)
    if len(items) <= limit:
        return "[" + ", ".join(items) + "]"
    return "[" + ", ".join(items[:limit]) + f", ...] ({len(items)})"


def html_table(title: str, rows: Iterable[tuple[str, Any]]) -> str:
    """A two-column HTML table (item, value) under a bold title."""
    body = "".join(f"<tr><th style='text-align:left'>{html.escape(str(k))}</th>"
                   f"<td style='text-align:left'>{html.escape(str(v))}</td></tr>"
                   for k, v in rows)
    return f"<table><caption><b>{html.escape(title)}</b></caption>{body}</table>"


# -- one summary per type: rows (item, value) and a one-line repr -----------------------------
def model_rows(model) -> list[tuple[str, Any]]:
    from .types import damping_ratio

    poles = model.poles()
    if poles.size:
        stable = "yes" if np.all(poles.real < 0) else "NO"
        least = percent(float(np.min(damping_ratio(poles))))
    else:
        stable, least = "static gain", "-"
    return [("states", model.n_states), ("inputs", names(model.input_names)),
            ("outputs", names(model.output_names)), ("stable", stable),
            ("minimum damping of its poles", least)]


def model_repr(model) -> str:
    return (f"LinearModel({model.name!r}, {model.n_states} states, inputs "
            f"{names(model.input_names)}, outputs {names(model.output_names)})")


def design_rows(design) -> list[tuple[str, Any]]:
    rows = [("synthesiser", design.synthesiser), ("status", str(design.status)),
            ("specification", f"damping >= {percent(design.specification.min_damping_ratio)}"),
            ("controller order", design.controller.order if design.controller is not None
             else "none")]
    if design.certificate is not None:
        rows.append(("certified", "yes" if design.certificate.feasible else "NO"))
    if design.stages:
        rows.append(("stages", ", ".join(f"{s.name} ({s.solve.backend}, {s.wall_time_s:.2f} s)"
                                         for s in design.stages)))
    if design.message:
        rows.append(("message", design.message))
    return rows


def design_repr(design) -> str:
    order = design.controller.order if design.controller is not None else None
    wall = sum(s.wall_time_s for s in design.stages)
    return (f"DesignResult({design.synthesiser!r}, {design.status}, controller order "
            f"{order}, {len(design.stages)} stages, {wall:.2f} s)")


def reduction_rows(reduction) -> list[tuple[str, Any]]:
    bound = "-" if reduction.error_bound is None else f"{reduction.error_bound:.4g}"
    return [("method", reduction.method),
            ("order", f"{reduction.original_order} -> {reduction.order}"),
            ("a priori error bound", bound),
            ("measured H-infinity error", f"{reduction.hinf_error:.4g}"),
            ("unstable states kept", reduction.unstable_order)]


def reduction_repr(reduction) -> str:
    return (f"ReductionResult({reduction.method!r}, order {reduction.original_order} -> "
            f"{reduction.order}, H-infinity error {reduction.hinf_error:.3g})")


def _certified(verification) -> str:
    if verification.certificate is None:
        return "not run"
    return "yes" if verification.certificate.feasible else "NO"


def verification_rows(verification) -> list[tuple[str, Any]]:
    kinds: dict[str, int] = {}
    for point in verification.points:
        kinds[point.kind] = kinds.get(point.kind, 0) + 1
    worst = min(verification.points, key=lambda p: p.min_damping_ratio, default=None)
    return [("specification",
             f"damping >= {percent(verification.specification.min_damping_ratio)}"),
            ("minimum damping", percent(verification.min_damping_ratio)),
            ("at", "-" if worst is None else f"{worst.name} ({worst.kind})"),
            ("points checked", ", ".join(f"{n} {k}" for k, n in kinds.items()) or "none"),
            ("every point in the region", "yes" if verification.all_points_in_region else "NO"),
            ("LMI certificate", _certified(verification)),
            ("meets the specification", "yes" if verification.meets_specification else "NO")]


def verification_repr(verification) -> str:
    return (f"VerificationResult(min damping {percent(verification.min_damping_ratio)} on "
            f"{len(verification.points)} points, certified {_certified(verification)}, meets "
            f"specification {'yes' if verification.meets_specification else 'NO'})")


def point_repr(point) -> str:
    return (f"PointCheck({point.name!r}, {point.kind}, {point.eigenvalues.size} eigenvalues, "
            f"min damping {percent(point.min_damping_ratio)}, in region "
            f"{'yes' if point.in_region else 'NO'})")


def certificate_repr(certificate) -> str:
    margin = certificate.worst_margin
    return (f"Certificate({certificate.condition!r}, feasible={certificate.feasible}, worst "
            f"margin {margin:.3g}, matrices {sorted(certificate.lyapunov)})")


def simulation_rows(simulation) -> list[tuple[str, Any]]:
    t = simulation.t
    rows = [("duration", f"{t[-1] - t[0]:.4g} s" if t.size else "-"), ("samples", t.size),
            ("outputs", names(simulation.output_names)),
            ("closed loop", "yes" if simulation.xc.size else "no"),
            ("events", "; ".join(f"t = {e.time:g} s {e.label}".strip()
                                 for e in simulation.events) or "none")]
    status = simulation.diagnostics.get("status")
    if status:
        rows.append(("integration", status))
    return rows


def simulation_repr(simulation) -> str:
    t = simulation.t
    span = f"{t[-1] - t[0]:.4g} s" if t.size else "empty"
    return (f"SimulationResult({span}, {t.size} samples, outputs "
            f"{names(simulation.output_names)}, "
            f"{'closed' if simulation.xc.size else 'open'} loop)")


__all__ = ["html_table", "percent"]
