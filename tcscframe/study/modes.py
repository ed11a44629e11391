"""The modes of a study's combinations side by side: the engineer's specification of each
combination's tabulated controller, per operating point and mode, against the open loop.

Combinations whose designs differ (other devices, other targets) but share the plant's
open-loop modes -- the 68-bus system with generator PSSs only and with a TCSC as well
(``cases/studies/pst-68bus-pss-vs-tcsc.yaml``) -- are compared mode by mode: each verdict of
``validation.modes`` (:class:`tcscframe.record.verification.ModeVerdict`) names its operating
point and its open-loop damping, and the open-loop mode of that damping in the record's
open-loop modes at that point gives its open-loop frequency, the key shared by the
combinations. Inter-area modes are listed one by one; the other electromechanical modes of
each kind as their least-damped one. Each combination's controller effort is the peak-gain
bound of each device (``design.diagnostics.peak_gain_bounds``, output unit per input unit at
every frequency) where the synthesiser states one.
"""

from __future__ import annotations

from tcscframe.record import RunRecord

#: verdict roles compared (a controller's own modes have no open loop to compare with)
_ROLES = ("target", "other")


def _open_loop_frequency(result: RunRecord, point: str, damping: float) -> float | None:
    """The frequency (Hz) of the open-loop mode of ``damping`` at ``point``."""
    loops = result.verification.open_loop if result.verification else {}
    modes = loops[point].modes if point in loops else []
    if not modes:
        return None
    best = min(modes, key=lambda m: abs(m.damping_ratio - damping))
    return best.frequency_hz if abs(best.damping_ratio - damping) < 1e-6 else None


def mode_columns(result: RunRecord, label: str | None) -> dict:
    """``modes`` (one entry per judged open-loop mode and point: point, kind, role, open-loop
    frequency and damping, closed-loop damping) and ``device_peak_gain_bounds`` of a
    combination, for :func:`comparison_markdown`; empty without an engineer's specification."""
    controllers = result.verification.controllers if result.verification else {}
    entry = controllers.get(label) if label else None
    spec = entry.engineer_specification if entry is not None else None
    modes = []
    for v in spec.modes if spec is not None else []:
        if v.role not in _ROLES or v.open_loop_damping_ratio is None:
            continue
        modes.append({"point": v.point, "kind": v.kind, "role": v.role,
                      "open_loop_frequency_hz": _open_loop_frequency(
                          result, v.point, v.open_loop_damping_ratio),
                      "open_loop_damping_ratio": v.open_loop_damping_ratio,
                      "closed_loop_damping_ratio": v.closed_loop_damping_ratio})
    diagnostics = result.design.diagnostics if result.design is not None else {}
    bounds = diagnostics.get("peak_gain_bounds") if isinstance(diagnostics, dict) else None
    return {"modes": modes, "device_peak_gain_bounds": dict(bounds or {})}


def _key(mode: dict):
    frequency = mode["open_loop_frequency_hz"]
    return (mode["point"], None if frequency is None else round(frequency, 3),
            round(mode["open_loop_damping_ratio"], 4))


def _percent(value) -> str:
    return "-" if value is None else f"{round(100.0 * value, 2) + 0.0:.2f}"


def comparison_markdown(rows: list[dict]) -> list[str]:
    """The section of ``study.md`` comparing the combinations mode by mode (module
    docstring), and their devices' peak-gain bounds; no lines when no combination has an
    engineer's specification."""
    rows = [r for r in rows if r.get("modes")]
    if not rows:
        return []
    names = [r["id"] for r in rows]
    points = list(dict.fromkeys(m["point"] for r in rows for m in r["modes"]))
    lines = ["## Modes per operating point", "",
             "Damping ratios (%) of the engineer's specification's modes: the open loop and "
             "each combination's closed loop (T: a target of that combination). Inter-area "
             "modes one by one, the other modes of each kind by their least-damped one.", "",
             "| point | mode | open loop | " + " | ".join(names) + " |",
             "|" + "---|" * (3 + len(names))]
    for point in points:
        by_key: dict = {}
        for k, row in enumerate(rows):
            for m in row["modes"]:
                if m["point"] == point:
                    by_key.setdefault(_key(m), {})[k] = m
        inter = sorted((key for key, found in by_key.items()
                        if next(iter(found.values()))["kind"] == "inter-area"),
                       key=lambda key: (key[1] is None, key[1] or 0.0))
        for key in inter:
            found = by_key[key]
            cells = [(_percent(found[k]["closed_loop_damping_ratio"])
                      + (" T" if found[k]["role"] == "target" else "")) if k in found else "-"
                     for k in range(len(rows))]
            open_loop = next(iter(found.values()))["open_loop_damping_ratio"]
            # the record lists the lightly damped open-loop modes: a well-damped one has no
            # frequency there
            mode = (f"{key[1]:.3f} Hz inter-area" if key[1] is not None
                    else "inter-area, well damped in open loop")
            lines.append(f"| {point} | {mode} | {_percent(open_loop)} | " + " | ".join(cells)
                         + " |")
        kinds = sorted({m["kind"] for found in by_key.values() for m in found.values()}
                       - {"inter-area"})
        for kind in kinds:
            keys = [key for key, found in by_key.items()
                    if next(iter(found.values()))["kind"] == kind]
            cells = []
            for k in range(len(rows)):
                closed = [by_key[key][k]["closed_loop_damping_ratio"] for key in keys
                          if k in by_key[key]]
                cells.append(_percent(min(closed)) if closed else "-")
            open_loop = min(m["open_loop_damping_ratio"] for key in keys
                            for m in by_key[key].values())
            lines.append(f"| {point} | {kind}, {len(keys)} modes, least damped | "
                         f"{_percent(open_loop)} | " + " | ".join(cells) + " |")
    lines += ["", "Controller effort: each device's peak-gain bound (its output unit per input "
              "unit, at every frequency).", "", "| combination | device | peak-gain bound |",
              "|---|---|---|"]
    for row in rows:
        for device, bound in row.get("device_peak_gain_bounds", {}).items():
            lines.append(f"| {row['id']} | {device} | {bound:.4g} |")
    return lines + [""]


__all__ = ["comparison_markdown", "mode_columns"]
