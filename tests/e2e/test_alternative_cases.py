"""The shipped cases of the alternative synthesisers, end to end (slow: Kundur linearisations,
LMI verification, nonlinear simulations)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tcscframe.cli import main

CASES = Path(__file__).resolve().parents[2] / "cases"


def _run(path, out):
    status = main(["run", str(path), "--out", str(out)])
    return status, json.loads((out / "result.json").read_text())


@pytest.mark.slow
def test_lead_lag_case_reports_residues_and_an_uncertified_controller(tmp_path):
    """The lead-lag keeps zeta >= 5 % on the vertices but no common Lyapunov matrix exists:
    the case returns it as "optimised, not certified" and nothing calls it certified."""
    status, result = _run(CASES / "kundur-tcsc-2007-residue-lead-lag.yaml", tmp_path / "out")
    assert status == 0
    design = result["design"]
    assert design["order"] == 3
    assert set(design["diagnostics"]["residues"]) == {"base", "case-2", "case-3", "case-4",
                                                      "case-5"}
    assert design["diagnostics"]["certified"] is False
    assert "optimised, not certified" in design["message"]
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is False
    assert all(v["min_damping_ratio"] >= 0.05 for v in full["vertices"].values())


@pytest.mark.slow
def test_fixed_order_case_is_certified_and_keeps_6_percent_on_the_full_model(tmp_path):
    """The case as shipped (docs/synthesisers.md, row 5): order 4, 7 starts, deterministic for
    its seed; 10.86 % on the design polytope (5 vertices + 200 samples), certified there by
    the quadratic test, 6.30 % on the full model at the 17 points."""
    status, result = _run(CASES / "kundur-tcsc-2007-fixed-order.yaml", tmp_path / "out")
    assert status == 0
    design = result["design"]
    assert design["order"] == 4 and design["status"] == "feasible", design["message"]
    assert design["diagnostics"]["certified"] is True
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is True
    assert "eigenvalues of" in full["certificate_checked_by"]
    assert len(full["validation_model"]) == 17
    assert full["min_damping_ratio"] >= 0.05 and full["validation_min_damping_ratio"] >= 0.05
    if design["diagnostics"]["deterministic"]:  # no start cut by the wall time (load)
        assert round(full["min_damping_ratio"], 4) == 0.1086
        assert round(full["validation_min_damping_ratio"], 4) == 0.0630


@pytest.mark.slow
def test_fixed_order_full_model_case_is_certified_as_documented(tmp_path):
    """The case as shipped (docs/synthesisers.md, row 7): order 4, 7 starts, deterministic
    for its seed; 7.75 % over the 17 full-model points, which are the polytope's vertices, and
    certified there by the quadratic test. Its certification LMI is strongly feasible: the
    certificate is decided by eigenvalues, not by how the solve ended (it once ended
    optimal_inaccurate and was refused)."""
    status, result = _run(CASES / "kundur-tcsc-2007-fixed-order-full-model.yaml",
                          tmp_path / "out")
    assert status == 0
    design = result["design"]
    assert design["order"] == 4 and design["status"] == "feasible", design["message"]
    assert design["diagnostics"]["certified"] is True
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is True and full["certificate_condition"] == "quadratic-d-stability"
    assert "eigenvalues of" in full["certificate_checked_by"]
    assert len(full["vertices"]) == 17 and full["meets_specification"] is True
    if design["diagnostics"]["deterministic"]:  # no start cut by the wall time (load)
        assert round(design["diagnostics"]["objective_min_damping"], 4) == 0.0775
        assert all(v["min_damping_ratio"] >= 0.077 for v in full["vertices"].values())
