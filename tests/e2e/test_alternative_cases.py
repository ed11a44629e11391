"""The shipped cases of the alternative synthesisers, end to end (slow: Kundur linearisations,
LMI verification, nonlinear simulations)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tcscframe.cli import main
from support.results import read_result

CASES = Path(__file__).resolve().parents[2] / "cases"


def _run(path, out):
    status = main(["run", str(path), "--out", str(out)])
    return status, read_result(out)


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
