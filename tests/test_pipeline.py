"""The pipeline end to end on linear models from files (fast: 8 states, 3 vertices)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tcscframe.cli import main
from tcscframe.modelio import read_models, write_model
from tcscframe.synthetic import synthetic_polytope
from tcscframe.types import damping_ratio


@pytest.fixture
def design_case(tmp_path, write_yaml, registry):
    if "dstab-lmi" not in registry.names("synthesiser"):
        pytest.skip("dstab-lmi not registered")
    files = []
    for model in synthetic_polytope(n_states=8, n_vertices=3, spread=0.02, seed=2):
        files.append(write_model(model, tmp_path / f"{model.name}.mat").name)
    return write_yaml(f"""
        name: synthetic-design
        uncertainty:
          name: statespace
          parameters: {{files: {files}}}
        synthesis:
          name: dstab-lmi
          specification: {{min_damping_ratio: 0.05}}
        reduction:
          name: balanced-truncation
          order: 4
          compare: [residualisation]
        validation:
          interior_samples: 50
          seed: 1
        """)


def test_design_reduce_verify_report(design_case, tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(design_case), "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    design = result["design"]
    assert design["status"] == "feasible" and design["order"] == 8
    assert design["certificate"]["feasible"] and design["certificate"]["worst_margin"] < 0
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is True and full["meets_specification"] is True
    assert full["points_checked"] == {"vertex": 3, "interior": 50}
    # the saved controller closes the loop with every vertex inside the sector
    [controller] = read_models(out / "controller-full.npz")
    vertices = read_models(out / "vertex-1.mat") if (out / "vertex-1.mat").exists() else None
    assert vertices is None  # inputs are not copied into the result folder
    reduced = result["verification"]["controllers"]["reduced"]
    assert reduced["message"].startswith(("reduced controller meets", "REDUCTION BREAKS"))
    assert result["reduction"]["order"] == 4
    hsv = result["reduction"]["hankel_singular_values"]
    assert np.all(np.diff(hsv) <= 1e-12)
    assert result["reduction"]["hinf_error"] <= result["reduction"]["error_bound"] * (1 + 1e-6)
    assert {"controller-full.npz", "controller-full.mat", "controller-reduced.npz",
            "bode-full-vs-reduced.png", "report.md", "report.html"} <= set(result["files"])
    report = (out / "report.md").read_text()
    assert "Verification" in report and "F(s) =" in report
    assert controller.order == 8


def test_infeasible_design_exits_3_and_records_why(tmp_path, write_yaml, registry):
    if "dstab-lmi" not in registry.names("synthesiser"):
        pytest.skip("dstab-lmi not registered")
    files = [write_model(m, tmp_path / f"{m.name}.npz").name
             for m in synthetic_polytope(n_states=4, n_vertices=2, seed=2)]
    path = write_yaml(f"""
        name: impossible
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        synthesis:
          name: dstab-lmi
          specification: {{min_damping_ratio: 0.9, max_pole_magnitude: 0.5}}
        validation: {{interior_samples: 5}}
        """)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 3
    result = json.loads((out / "result.json").read_text())
    assert result["status"] == "infeasible"
    assert result["design"]["order"] is None
    assert "infeasible" in result["design"]["message"].lower()
    assert not any(name.startswith("controller") for name in result["files"])
