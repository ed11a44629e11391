"""The mode-by-mode comparison of a study's combinations (tcscframe.study.modes)."""

from __future__ import annotations

from tcscframe.study.modes import comparison_markdown


def _mode(point, kind, role, f, open_loop, closed):
    return {"point": point, "kind": kind, "role": role, "open_loop_frequency_hz": f,
            "open_loop_damping_ratio": open_loop, "closed_loop_damping_ratio": closed}


def _table(lines):
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines
            if line.startswith("| ") and "---" not in line]


def test_modes_are_paired_by_point_and_open_loop_and_locals_reduced_to_the_least_damped():
    """Two combinations judging the same open-loop modes in different roles: each inter-area
    mode is one row per point with both closed loops (T marks a target), a mode one
    combination does not judge is '-', the local modes of a kind are their least-damped
    closed loop, and each device's bound is listed."""
    pss = {"id": "c000", "device_peak_gain_bounds": {"G9.Vref": 283.0},
           "modes": [_mode("base", "inter-area", "target", 0.391, 0.0019, 0.10),
                     _mode("base", "inter-area", "other", 0.508, 0.022, 0.025),
                     _mode("base", "local-NETS", "other", 1.1, 0.06, 0.058),
                     _mode("base", "local-NETS", "other", 1.5, 0.045, 0.047),
                     _mode("out", "inter-area", "target", 0.370, -0.0125, 0.076),
                     _mode("out", "inter-area", "target", None, 0.43, 0.2)]}
    tcsc = {"id": "c001", "device_peak_gain_bounds": {"TCSC1.B": 9.0, "G9.Vref": 30.0},
            "modes": [_mode("base", "inter-area", "target", 0.391, 0.0019, 0.12),
                      _mode("base", "inter-area", "target", 0.508, 0.022, 0.061),
                      _mode("base", "local-NETS", "other", 1.1, 0.06, 0.052),
                      _mode("base", "local-NETS", "other", 1.5, 0.045, 0.049)]}
    lines = comparison_markdown([pss, tcsc, {"id": "c002", "modes": []}])
    rows = _table(lines)
    assert rows[0] == ["point", "mode", "open loop", "c000", "c001"]
    assert ["base", "0.391 Hz inter-area", "0.19", "10.00 T", "12.00 T"] in rows
    assert ["base", "0.508 Hz inter-area", "2.20", "2.50", "6.10 T"] in rows
    assert ["base", "local-NETS, 2 modes, least damped", "4.50", "4.70", "4.90"] in rows
    assert ["out", "0.370 Hz inter-area", "-1.25", "7.60 T", "-"] in rows
    assert ["out", "inter-area, well damped in open loop", "43.00", "20.00 T", "-"] in rows
    assert ["c001", "TCSC1.B", "9"] in rows and ["c000", "G9.Vref", "283"] in rows
    assert comparison_markdown([{"id": "c000", "modes": []}]) == []
