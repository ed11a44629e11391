"""The shipped cases, end to end, checked from their ``result.json``.

The paper case (Kuiava, Ramos & Bretas 2007) is slow (about a minute: an SDP design, LMI
verification of three controllers, three nonlinear simulations) and is marked so; CI runs it.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from tcscframe.cli import main

from support.docs import markdown_table, percent
from support.results import read_result

CASES = Path(__file__).resolve().parents[2] / "cases"
MODE_KEYS = {"real", "imag", "frequency_hz", "damping_ratio", "kind"}


def _run(case, out):
    status = main(["run", str(CASES / case), "--out", str(out)])
    return status, read_result(out)


@pytest.fixture(scope="module")
def open_loop(tmp_path_factory):
    status, result = _run("kundur-open-loop.yaml", tmp_path_factory.mktemp("open") / "out")
    assert status == 0
    return result


def test_open_loop_case_writes_mode_table(open_loop):
    points = open_loop["operating_points"]
    assert list(points) == ["base", "case-2", "case-3", "case-4", "case-5"]
    for name, entry in points.items():
        modes = entry["open_loop"]["modes"]
        assert modes and all(MODE_KEYS <= set(m) for m in modes)
        kinds = {m["kind"] for m in modes}
        assert {"inter-area", "local-area-1", "local-area-2"} <= kinds, name
        for mode in modes:  # the records are consistent with each other
            s = complex(mode["real"], mode["imag"])
            assert mode["frequency_hz"] == pytest.approx(abs(s.imag) / (2 * np.pi))
            assert mode["damping_ratio"] == pytest.approx(-s.real / abs(s))
    assert "eigenvalues_open_loop" in open_loop["figures"]


def test_open_loop_pattern_matches_the_paper(open_loop):
    """The paper (Fig. 5): local modes damped above 5 % at every point; the inter-area mode
    poorly damped at the base case and cases 3 and 4, unstable at case 2 (and 5)."""
    points = open_loop["operating_points"]

    def inter_area(name):
        return min(m["damping_ratio"] for m in points[name]["open_loop"]["modes"]
                   if m["kind"] == "inter-area")

    for name, entry in points.items():
        local = [m["damping_ratio"] for m in entry["open_loop"]["modes"]
                 if m["kind"].startswith("local")]
        assert min(local) > 0.05, name
    assert inter_area("case-2") < 0.0
    for name in ("base", "case-3", "case-4", "case-5"):
        assert 0.0 < inter_area(name) < 0.05, name
    # heavier loading of area 2 (more tie-line power) is the less damped direction
    assert inter_area("case-5") < inter_area("base") < inter_area("case-4") < inter_area("case-3")


def test_open_loop_modes_are_the_ones_docs_paper_replica_quotes(open_loop):
    """docs/paper-replica.md's table of the five vertices quotes the open loop's inter-area
    mode (frequency Hz / damping %) on the full model; the case reproduces it to the table's
    digits, and each mode's damping is -Re/|s| of its own eigenvalue."""
    rows = markdown_table("paper-replica.md", "point | open loop: inter-area")
    names = {"base": "base", "case 2": "case-2", "case 3": "case-3", "case 4": "case-4",
             "case 5": "case-5"}
    assert [names[r[0]] for r in rows] == list(open_loop["operating_points"])
    for row in rows:
        modes = open_loop["operating_points"][names[row[0]]]["open_loop"]["modes"]
        inter = min((m for m in modes if m["kind"] == "inter-area"),
                    key=lambda m: m["damping_ratio"])
        frequency, damping = row[1].split(" / ")
        assert inter["frequency_hz"] == pytest.approx(float(frequency), abs=5e-4), row[0]
        assert inter["damping_ratio"] == pytest.approx(percent(damping), abs=5e-5), row[0]


@pytest.mark.slow
def test_paper_case_end_to_end(tmp_path):
    out = tmp_path / "out"
    status, result = _run("kundur-tcsc-2007.yaml", out)
    assert status == 0
    assert result["design_model"]["n_states"] == 23
    design = result["design"]
    assert design["status"] == "feasible" and design["order"] == 23
    assert design["certificate"]["feasible"] and design["certificate"]["worst_margin"] < 0
    full = result["verification"]["controllers"]["full"]
    # the full-order controller: zeta >= 5 % on every vertex, certified by the LMI (18)
    assert full["certified"] is True
    assert all(v["min_damping_ratio"] >= 0.05 for v in full["vertices"].values())
    assert full["points_checked"]["interior"] == 200
    reduced = result["verification"]["controllers"]["reduced"]
    assert result["reduction"]["order"] == 4
    # docs/paper-replica.md: the order-4 controllers are certified and keep 5.87 % (balanced
    # truncation) and 5.94 % (residualisation) on the full model, limited by case 2's local
    # mode of area 2 (the table is CVXOPT's; with ipm "the same numbers to 0.07 points"); the
    # full-order controller's figure with ipm is the page's bold one
    table = {row[0]: row for row in markdown_table("paper-replica.md", "controller | design")}
    for label, row in (("reduced", "balanced truncation, order 4"),
                       ("reduced:residualisation", "residualisation, order 4")):
        entry = result["verification"]["controllers"][label]
        assert entry["certified"] is True, label
        assert entry["validation_min_damping_ratio"] == pytest.approx(
            percent(table[row][4]), abs=5e-4), label
        assert entry["meets_specification_everywhere"] is True, label
        case_2 = entry["validation_model"]["case-2"]
        worst = min(case_2["modes"], key=lambda m: m["damping_ratio"])
        assert worst["kind"] == "local-area-2" and "local area 2" in table[row][4], label
    # the bold figure of docs/paper-replica.md: what the full-order controller keeps with ipm
    page = (CASES.parent / "docs" / "paper-replica.md").read_text(encoding="utf-8")
    kept = re.search(r"full-order controller keeps \*\*([0-9.]+) %\*\*", " ".join(page.split()))
    assert full["validation_min_damping_ratio"] == pytest.approx(float(kept.group(1)) / 100,
                                                                 abs=5e-5)
    assert full["meets_specification_everywhere"] is False
    assert reduced["message"].startswith("reduced controller meets the specification")
    report = (out / "report.md").read_text()
    for label, entry in result["verification"]["controllers"].items():
        if not entry["meets_specification_everywhere"]:
            assert (f"the {label} controller does NOT meet the specification" in report
                    or f"the {label} controller is NOT CERTIFIED" in report)
        for point in entry["validation_model"].values():
            assert point["modes"] and all(MODE_KEYS <= set(m) for m in point["modes"])
    assert len(result["verification"]["open_loop"]) == 5 + 12
    for name in ("controller-full.npz", "controller-full.mat", "controller-reduced.mat",
                 "report.html", "bode-full-vs-reduced.png", "time-Ptie.png"):
        assert (out / name).exists(), name
    assert "data:image/png;base64," in (out / "report.html").read_text()
    # the nonlinear response: closed loops damp the inter-area oscillation faster
    runs = result["simulation"]["runs"]
    open_zeta = runs["open loop"]["dominant_mode"]["damping_ratio"]
    for label in ("closed loop (full)", "closed loop (reduced)"):
        assert runs[label]["dominant_mode"]["damping_ratio"] > 2 * open_zeta, label
        assert abs(runs[label]["outputs"]["Ptie"]["final_deviation"]) < 0.1 * abs(
            runs["open loop"]["outputs"]["Ptie"]["final_deviation"]) + 1e-3, label
    # the saved time series keep their run labels and signal names
    import numpy as np

    saved = np.load(out / "simulations.npz")
    for key, label in result["simulation"]["arrays"].items():
        assert str(saved[f"{key}_label"]) == label
        names = list(saved[f"{key}_output_names"])
        assert "Ptie" in names and saved[f"{key}_y"].shape[1] == len(names)
    controller = np.load(out / "controller-full.npz")
    assert "positive feedback" in str(controller["feedback"]) and "Ptie" in str(
        controller["units"])
    # deployable forms: the paper's controllers read a washed-out tie-line power and have no
    # washout of their own (a DC gain, computed here from the saved matrices)
    for label in ("full", "reduced"):
        for suffix in ("-leadlag.json", "-pss_con.txt", "-discrete.npz"):
            assert (out / f"controller-{label}{suffix}").exists(), (label, suffix)
    checks = result["deployment"]["full"]["checks"]
    A, B, C, D = (controller[k] for k in "ABCD")
    assert checks["dc_gain"] == pytest.approx(abs((D - C @ np.linalg.solve(A, B))[0, 0]),
                                              rel=1e-9)
    assert not checks["has_washout"] and checks["stable"]
    assert "Deployable controllers" in report
    _a_second_run_compares_unchanged(out, tmp_path / "again")


def _a_second_run_compares_unchanged(first, second):
    """The paper case run again, through the Python API, records the same numbers:
    tools/compare_results.py, which reads both files as typed records, reports them unchanged
    and no field new; the record the API returns is the file it wrote, read back."""
    import contextlib
    import importlib.util
    import io

    from tcscframe import api

    record = api.run_experiment(CASES / "kundur-tcsc-2007.yaml", second)
    assert api.load_result(second) == record
    tool = CASES.parent / "tools" / "compare_results.py"
    spec = importlib.util.spec_from_file_location("compare_results", tool)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = module.main([str(first / "result.json"), str(second / "result.json")])
    assert status == 0 and printed.getvalue().startswith(f"{first.name}: same; 0 new fields")


@pytest.mark.slow
def test_designing_for_8_percent_keeps_5_percent_on_the_full_model(tmp_path):
    """The remedy quoted in docs/paper-replica.md: with zeta_0 = 0.08 on the infinite-bus
    design polytope, the full four-machine model keeps zeta >= 5 % at all 17 points."""
    status, result = _run("kundur-tcsc-2007-zeta8.yaml", tmp_path / "out")
    assert status == 0
    # docs/paper-replica.md: 9.66 % and 9.61 % on the design polytope, 5.43 % and 5.78 % on the
    # full model (full and order-4 controllers)
    for label, on_polytope, on_full_model in (("full", 0.0966, 0.0543),
                                              ("reduced", 0.0961, 0.0578)):
        entry = result["verification"]["controllers"][label]
        assert entry["certified"] is True, label
        assert entry["min_damping_ratio"] == pytest.approx(on_polytope, abs=5e-5), label
        assert entry["validation_min_damping_ratio"] == pytest.approx(on_full_model,
                                                                      abs=5e-5), label
        assert len(entry["validation_model"]) == 17


@pytest.mark.slow
def test_designing_on_the_full_model_meets_5_percent_everywhere(tmp_path):
    """The design on the four-machine model itself (29 states, zeta_1 chosen automatically by the
    pre-flight diagnosis, 7.8 %, where zeta_0 + 5 % was infeasible): certified on the
    polytope, and the eigenvalues at all 17 points meet 5 % with the full and the order-4
    controllers; the nonlinear response is damped faster than the open loop's."""
    status, result = _run("kundur-tcsc-2007-full-model.yaml", tmp_path / "out")
    assert status == 0
    assert result["design_model"]["n_states"] == 29
    assert result["design"]["status"] == "feasible"
    assert all(stage["status"] == "optimal" for stage in result["design"]["stages"])
    # docs/paper-replica.md and README: stage 1 is capped by case 2's local mode of area 2
    # (5.78 % open loop, 1.19 Hz), which the pre-flight finds; the retry uses the 7.81 % it
    # allows; that mode is an open-loop eigenvalue of case 2 (the run's modal analysis)
    preflight = result["design"]["diagnostics"]["preflight"]
    assert preflight["stage1_damping_ratio"] == pytest.approx(0.0781, abs=5e-5)
    capping = preflight["capping"][0]
    assert capping["vertex"] == "case-2" and capping["damping_ratio"] == pytest.approx(
        0.0578, abs=5e-5) and capping["frequency_hz"] == pytest.approx(1.19, abs=5e-3)
    s = complex(capping["real"], capping["imag"])
    modes = result["operating_points"]["case-2"]["open_loop"]["modes"]
    assert min(abs(complex(m["real"], m["imag"]) - s) for m in modes) < 1e-6 * abs(s)
    tried = result["design"]["diagnostics"]["stage1_damping_ratios_tried"]
    assert tried == [pytest.approx(0.10), pytest.approx(preflight["stage1_damping_ratio"])]
    documented = {"full": 0.0562, "reduced": 0.0568, "reduced:residualisation": 0.0565}
    for label, zeta in documented.items():
        entry = result["verification"]["controllers"][label]
        assert entry["certified"] is True, label
        assert entry["min_damping_ratio"] == pytest.approx(zeta, abs=5e-5), label
        assert entry["validation_min_damping_ratio"] == pytest.approx(zeta, abs=5e-5), label
        assert len(entry["validation_model"]) == 17
    runs = result["simulation"]["runs"]
    open_zeta = runs["open loop"]["dominant_mode"]["damping_ratio"]
    for label in ("closed loop (full)", "closed loop (reduced)"):
        assert runs[label]["dominant_mode"]["damping_ratio"] > 2 * open_zeta, label


@pytest.mark.slow
def test_synthetic_120_state_case_ends_with_a_certified_low_order_controller(tmp_path):
    """Reduce-then-design at scale (docs/scaling.md): the 120-state, 5-vertex polytope, designed
    at order 20, an order-10 controller certified on the full-order vertices, and verified again
    by the pipeline on 100 interior points."""
    status, result = _run("synthetic-120-reduced-design.yaml", tmp_path / "out")
    assert status == 0
    design = result["design"]
    assert design["status"] == "feasible" and design["order"] == 10
    assert design["diagnostics"]["route"] == "reduce-design-certify"
    assert design["diagnostics"]["n_states"] == 120 and design["diagnostics"]["design_order"] == 20
    assert design["certificate"]["feasible"]
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is True and full["meets_specification"]
    assert full["points_checked"] == {"vertex": 5, "interior": 100}
    assert full["min_damping_ratio"] >= 0.05
