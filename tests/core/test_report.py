"""The report a power engineer reads: every electromechanical mode inside the eigenvalue map,
Markdown tables that render, the overview first and the mode tables in the appendix."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.modelio import write_model
from tcscframe.report.document import Report
from tcscframe.report.figures import map_window
from tcscframe.testing.synthetic import synthetic_polytope
from support.results import read_result


def test_map_window_shows_every_mode_and_keeps_the_paper_window():
    base = ((-1.5, 0.3), (0.0, 10.0))
    assert map_window([], base) == base
    modes = [complex(-3.0, 15.0), complex(0.6, 2.0), complex(-0.5, 6.0)]
    (re_lo, re_hi), (im_lo, im_hi) = map_window(modes, base)
    for s in modes:
        assert re_lo < s.real < re_hi and im_lo <= s.imag < im_hi
    assert re_lo <= -1.5 and re_hi >= 0.3 and im_hi >= 10.0


def test_markdown_cells_are_escaped():
    report = Report("t")
    report.table(["output", "max |deviation|"], [["Ptie", "a|b"]])
    lines = [line for line in report.markdown().splitlines() if line.startswith("|")]
    # three lines of two cells each: an unescaped '|' would add cells
    for line in lines:
        assert len([c for c in line.replace("\\|", "").split("|")[1:-1]]) == 2, line


def test_overview_first_mode_tables_in_the_appendix(tmp_path, write_yaml):
    from tcscframe.cli import main

    files = [write_model(m, tmp_path / f"{m.name}.npz").name
             for m in synthetic_polytope(n_states=4, n_vertices=2, seed=2)]
    path = write_yaml(f"""
        name: report-order
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        synthesis: {{name: dstab-lmi}}
        validation: {{interior_samples: 5}}
        outputs: {{figures: false}}
        """)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    headings = [line for line in (tmp_path / "out" / "report.md").read_text().splitlines()
                if line.startswith("## ")]
    assert headings[0] == "## Summary"
    assert headings[-1] == "## Appendix: mode tables"
    assert np.argmax([h == "## Verification" for h in headings]) < len(headings) - 1


def test_files_keep_signal_names_and_the_feedback_sign(tmp_path, write_yaml):
    """Controller files say how the controller is connected; no simulation here, so the
    signal names of saved time series are checked in tests/e2e (Kundur case)."""
    from tcscframe.cli import main
    from tcscframe.modelio import read_models

    files = [write_model(m, tmp_path / f"{m.name}.npz").name
             for m in synthetic_polytope(n_states=4, n_vertices=2, seed=2)]
    path = write_yaml(f"""
        name: notes
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        synthesis: {{name: dstab-lmi}}
        outputs: {{figures: false, report: false}}
        """)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    saved = np.load(tmp_path / "out" / "controller-full.npz")
    assert "positive feedback u = K(s) y" in str(saved["feedback"])
    [controller] = read_models(tmp_path / "out" / "controller-full.npz")
    assert controller.order == 4


def test_a_users_own_models_get_the_open_loop_analysis(tmp_path, write_yaml):
    """Models from files (no plant): the report has the vertices' open-loop modes, their
    eigenvalue map and mode table, and no validation column or text about a validation
    plant that does not exist; no table is a header alone."""
    import json

    from tcscframe.analysis import mode_records
    from tcscframe.cli import main

    models = synthetic_polytope(n_states=4, n_vertices=2, seed=2)
    files = [write_model(m, tmp_path / f"{m.name}.npz").name for m in models]
    path = write_yaml(f"""
        name: own-models
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        synthesis: {{name: dstab-lmi}}
        validation: {{interior_samples: 5}}
        """)
    assert main(["-q", "run", str(path), "--out", str(tmp_path / "out")]) == 0
    out = tmp_path / "out"
    record = read_result(out)
    open_loop = record["uncertainty"]["open_loop"]
    assert [m["frequency_hz"] for m in open_loop["vertex-1"]["modes"]] == pytest.approx(
        [m["frequency_hz"] for m in mode_records(models[0])])
    text = (out / "report.md").read_text()
    assert "## Open-loop modes of the uncertainty set's vertices" in text
    assert "### Vertices of the uncertainty set, open loop" in text
    assert "eigenvalues-open-loop.png" in text and (out / "eigenvalues-open-loop.png").exists()
    assert "validation plant" not in text and "validation model (%)" not in text
    lines = text.splitlines()
    for k, line in enumerate(lines):
        if line.startswith("|---"):  # a separator must be followed by at least one row
            assert k + 1 < len(lines) and lines[k + 1].startswith("| "), lines[k - 1]
    html = (out / "report.html").read_text()
    assert "<code>statespace</code>" in html and "`" not in html.split("<body>")[1]


def test_the_verdict_says_where_and_why_a_controller_fails():
    """A controller certified on the design set that fails on the validation model: the
    warning gives both numbers, the operating point and its mode, and the reason."""
    from tcscframe.record import ControllerCheck
    from tcscframe.report.content import _verdict

    def mode(kind, frequency_hz, zeta):
        imag = 2 * np.pi * frequency_hz
        return {"kind": kind, "frequency_hz": frequency_hz, "damping_ratio": zeta,
                "real": -zeta * imag / np.sqrt(1 - zeta ** 2), "imag": imag}

    entry = ControllerCheck.model_validate({
        "min_damping_ratio": 0.0985, "validation_min_damping_ratio": 0.0418,
        "certified": True, "meets_specification": True,
        "meets_specification_everywhere": False,
        "validation_model": {
            "base": {"min_damping_ratio": 0.0628, "modes": [], "in_region": True},
            "case-2": {"min_damping_ratio": 0.0418, "in_region": False, "modes": [
                mode("local-area-1", 1.1, 0.09), mode("inter-area", 0.785, 0.0418)]}}})
    text = _verdict("full", entry, 0.05, "the plant `kundur-two-area` with {'variant': 'full'}")
    assert text.startswith("**WARNING: the full controller does NOT meet the specification")
    for part in ("9.85 %", "4.18 %", "case-2", "inter-area mode at 0.785 Hz",
                 "LMI-certified", "kundur-two-area", "covers the models the design saw"):
        assert part in text, part


def test_numbers_never_read_minus_zero():
    from tcscframe.report.document import fmt

    assert fmt(-0.0) == "0" and fmt(-1e-9, 3) == "-1e-09" and fmt(-0.00004, 1) == "-4e-05"
    assert fmt(-0.0004) == "-0.0004"
