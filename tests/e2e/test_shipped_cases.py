"""Every shipped case run to its documented outcome (the cases not covered by test_cases.py,
test_alternative_cases.py and test_pst_cases.py), with the numbers the docs quote for it checked
against the run, so that neither can go stale without a failure."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from tcscframe.cli import main
from tcscframe.modelio import read_models

from support.docs import markdown_table, percent
from support.independent import frequency_response
from support.results import read_result

REPO = Path(__file__).resolve().parents[2]
CASES = REPO / "cases"


#: docs/synthesisers.md's table of the alternative synthesisers on the paper case
SYNTHESISERS = markdown_table("synthesisers.md", "synthesiser | order |")


def _run(case, out):
    status = main(["run", str(CASES / case), "--out", str(out)])
    return status, read_result(out)


def test_every_shipped_case_has_an_end_to_end_test():
    """Each file in cases/ and cases/studies/ is named by a test module of tests/e2e (the
    modules that run the cases), so a new case without a test fails here."""
    tests = "".join(p.read_text(encoding="utf-8") for p in (REPO / "tests" / "e2e").glob("*.py"))
    shipped = sorted(CASES.glob("*.yaml")) + sorted((CASES / "studies").glob("*.yaml"))
    assert len(shipped) >= 19
    missing = [p.name for p in shipped if f'"{p.name}"' not in tests]
    assert missing == []


# ------------------------------------------- 68-bus single-device designs (test fixtures) ----
FIXTURES = Path(__file__).resolve().parent / "data"


@pytest.mark.slow
@pytest.mark.parametrize("case, unreachable", [("pst-68bus-single-pss.yaml", 1),
                                               ("pst-68bus-single-tcsc-pod.yaml", 17)])
def test_68_bus_single_device_designs_end_at_the_preflight_naming_the_unreachable_modes(
        tmp_path, case, unreachable):
    """docs/pst-cases.md section 7: for one PSS on G9, or a TCSC POD on tie 1-30, with one
    region for every pole, the pre-flight diagnosis proves the design infeasible before any LMI
    (exit 3, record written, no controller): modes below 5 % that no controller from this input
    and output can move. Each mode it names is an open-loop eigenvalue of its operating point as
    the modal analysis of the same run found it (a second computation)."""
    out = tmp_path / "out"
    status = main(["run", str(FIXTURES / case), "--out", str(out)])
    result = read_result(out)
    assert status == 3 and result["status"] == "infeasible"
    design = result["design"]
    assert design["order"] is None and design["diagnostics"]["failed_stage"] == "pre-flight"
    assert "infeasible before any LMI" in design["message"]
    assert f"{unreachable} mode(s) below zeta_0 = 0.05 cannot be moved" in design["message"]
    assert not any(name.startswith("controller") for name in result["files"])
    fixed = [m for m in design["diagnostics"]["preflight"]["modes"]
             if m["structurally_fixed"] and not m["rigid_body"] and m["damping_ratio"] < 0.05]
    assert len(fixed) == unreachable
    for mode in fixed:
        s = complex(mode["real"], mode["imag"])
        assert f"{mode['vertex']}: {s:.4g}" in design["message"]
        assert mode["damping_ratio"] == pytest.approx(-s.real / abs(s), abs=1e-12)
        open_loop = result["operating_points"][mode["vertex"]]["open_loop"]["modes"]
        assert min(abs(complex(m["real"], m["imag"]) - s) for m in open_loop) < 1e-6 * abs(s)


# --------------------------------------------------------------------------------- H-inf ----
@pytest.mark.slow
def test_hinf_case_needs_slycot(tmp_path):
    """docs/synthesisers.md: the H-infinity case needs slycot (GPL-2.0, the ``slicot``
    extra). Without it the case is refused at validation in one line (exit 2) naming the
    synthesiser and the missing package; with it, the documented outcome: a full-order (24)
    controller meeting 5 % on the design vertices, not certified, 1.21 % on the full model."""
    if importlib.util.find_spec("slycot") is None:
        assert main(["validate", str(CASES / "kundur-tcsc-2007-hinf.yaml")]) == 2
        pytest.skip("slycot (GPL-2.0, the `slicot` extra) is not installed: the H-infinity "
                    "case is only validated, and refused as it must be")
    status, result = _run("kundur-tcsc-2007-hinf.yaml", tmp_path / "out")
    assert status == 0
    [row] = [r for r in SYNTHESISERS if r[0].startswith("`hinf-mixed-sensitivity`")]
    full = result["verification"]["controllers"]["full"]
    assert result["design"]["order"] == int(row[1]) and full["certified"] is False
    assert full["min_damping_ratio"] == pytest.approx(percent(row[2]), abs=5e-5)
    assert full["validation_min_damping_ratio"] == pytest.approx(percent(row[4]), abs=5e-5)


def test_hinf_case_without_slycot_is_one_line_naming_the_package(capsys):
    if importlib.util.find_spec("slycot") is not None:
        pytest.skip("slycot is installed: the case validates")
    assert main(["validate", str(CASES / "kundur-tcsc-2007-hinf.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"{CASES / 'kundur-tcsc-2007-hinf.yaml'}:")
    assert "synthesis.name" in err[0] and "needs slycot" in err[0]


# ------------------------------------------------------------------------------- LQG ----
@pytest.mark.slow
def test_lqg_case_is_certified_on_the_polytope_and_unstable_on_the_full_model(tmp_path):
    """docs/synthesisers.md: the LQG design on the base case (order 23) meets 5 % on the
    design polytope with a quadratic certificate but is unstable on the full model (-0.24 %);
    reduced to order 8 it stays certified and unstable there. The table's numbers are the
    run's, to the table's two decimals."""
    status, result = _run("kundur-tcsc-2007-lqg.yaml", tmp_path / "out")
    assert status == 0
    [row] = [r for r in SYNTHESISERS if r[0].startswith("`lqg`")]
    assert result["design"]["order"] == int(row[1]) and result["reduction"]["order"] == 8
    controllers = result["verification"]["controllers"]
    full = controllers["full"]
    assert full["certified"] is True and row[3].startswith("yes, quadratic")
    assert full["certificate_condition"] == "quadratic-d-stability"
    assert full["min_damping_ratio"] == pytest.approx(percent(row[2]), abs=5e-5)
    assert full["validation_min_damping_ratio"] == pytest.approx(percent(row[4]), abs=5e-5)
    reduced = controllers["reduced"]
    assert reduced["certified"] is True and reduced["min_damping_ratio"] >= 0.05
    assert reduced["validation_min_damping_ratio"] < 0
    assert full["meets_specification_everywhere"] is False
    assert _peak_gain(tmp_path / "out" / "controller-full.npz") == pytest.approx(
        float(row[5]), abs=5e-5)


def _peak_gain(path) -> float:
    """Peak |K(j 2 pi f)| over 0.1-2 Hz of a saved controller, by numpy (the table's column)."""
    [controller] = read_models(path)
    return float(np.abs(frequency_response(
        controller, 2 * np.pi * np.linspace(0.1, 2.0, 2000))).max())


# ------------------------------------------------------------------------- fixed order ----
@pytest.mark.slow
def test_fixed_order_case_as_shipped_meets_the_documented_numbers(tmp_path):
    """docs/synthesisers.md: the order-4 fixed-order design on the design polytope (the case
    as shipped, all its random starts) is certified with 10.86 % on the polytope and keeps
    6.30 % on the full model at the 17 points; peak |K| 0.0188 over 0.1-2 Hz."""
    status, result = _run("kundur-tcsc-2007-fixed-order.yaml", tmp_path / "out")
    assert status == 0
    [row] = [r for r in SYNTHESISERS if r[0] == "`fixed-order` k = 4, on the design polytope"]
    full = result["verification"]["controllers"]["full"]
    assert result["design"]["order"] == int(row[1]) == 4
    assert full["certified"] is True and full["certificate_condition"] == "quadratic-d-stability"
    assert "eigenvalues of" in full["certificate_checked_by"]   # decided by eigenvalues
    assert min(full["min_damping_ratio"], full["validation_min_damping_ratio"]) >= 0.05
    if not result["design"]["diagnostics"]["deterministic"]:
        return  # a start was cut by the case's wall-time limit (a loaded machine)
    assert full["min_damping_ratio"] == pytest.approx(percent(row[2]), abs=5e-5)
    assert full["validation_min_damping_ratio"] == pytest.approx(percent(row[4]), abs=5e-5)
    assert _peak_gain(tmp_path / "out" / "controller-full.npz") == pytest.approx(
        float(row[5]), abs=5e-5)


@pytest.mark.slow
def test_fixed_order_case_on_the_full_model_meets_the_documented_numbers(tmp_path):
    """docs/synthesisers.md: the order-4 fixed-order design directly on the full model's 17
    points (the polytope's vertices) is certified (quadratic) with 7.75 % at the 17 points
    (the table's 7.37 % "on the polytope" is the paper's 5-vertex design polytope, which this
    case does not check: its uncertainty set is the 17 full-model points, so its two figures
    are both the 17 points' 7.75 %)."""
    status, result = _run("kundur-tcsc-2007-fixed-order-full-model.yaml", tmp_path / "out")
    assert status == 0, result["design"]["message"]
    [row] = [r for r in SYNTHESISERS if "fixed-order-full-model.yaml" in r[0]]
    full = result["verification"]["controllers"]["full"]
    assert result["design"]["order"] == int(row[1]) == 4
    assert len(full["vertices"]) == 17 and full["certified"] is True
    # strongly feasible, once refused because its solve ended optimal_inaccurate: the
    # certificate is decided by eigenvalues, whatever the solver's status
    assert "eigenvalues of" in full["certificate_checked_by"]
    # the specification holds everywhere; the optimiser's starts are seeded but cut by a
    # wall-time limit, so the documented optimum is reproduced to 0.1 point, not exactly
    assert min(full["min_damping_ratio"], full["validation_min_damping_ratio"]) >= 0.05
    assert full["min_damping_ratio"] == pytest.approx(percent(row[4]), abs=1e-3)
    assert full["validation_min_damping_ratio"] == pytest.approx(percent(row[4]), abs=1e-3)


# -------------------------------------------------------------------------------- maps ----
@pytest.mark.slow
def test_map_case_meets_the_table_of_docs_studies(tmp_path):
    """docs/studies.md, "The shipped map": worst damping, its frequency and place, and the
    share of the 21 x 21 grid meeting 5 %, per loop, are the run's (recounted here from the
    grid); the vertex marks are the five design points."""
    status, result = _run("kundur-tcsc-2007-map.yaml", tmp_path / "out")
    assert status == 0
    record = result["maps"]["loads"]
    assert record["n_points"] == 441 and record["failed_points"] == []
    rows = markdown_table("studies.md", "loop | worst damping (%)")
    labels = {"open loop": "open loop", "full (order 23)": "full",
              "reduced (order 4)": "reduced"}
    assert [labels[r[0]] for r in rows] == list(record["worst"])
    for row in rows:
        label = labels[row[0]]
        grid = np.asarray(record["min_damping_ratio"][label])
        worst = record["worst"][label]
        assert worst["min_damping_ratio"] == pytest.approx(grid.min(), abs=1e-15)
        assert grid.min() == pytest.approx(percent(row[1]), abs=5e-5), label
        assert worst["frequency_hz"] == pytest.approx(float(row[2]), rel=5e-3), label
        assert (worst["L7"], worst["L9"]) == (float(row[3]), float(row[4])), label
        assert np.mean(grid >= 0.05) == pytest.approx(percent(row[5]), abs=5e-4), label
    assert [v["coordinates"] for v in record["vertices"]] == [
        [1.0, 1.0], [1.1, 1.1], [0.9, 0.9], [1.1, 0.9], [0.9, 1.1]]


# ------------------------------------------------------------ the published controller ----
@pytest.mark.slow
def test_published_controller_read_literally_changes_nothing(tmp_path):
    """docs/paper-replica.md: read literally, the appendix's controller has a gain of about
    5e-8 pu/pu at 0.5-0.8 Hz and changes nothing: not certified, and the closed loop's
    damping at each of the five points on the full model and in the nonlinear response is the open
    loop's (1.24 % at the base case)."""
    status, result = _run("kundur-tcsc-2007-published-literal.yaml", tmp_path / "out")
    assert status == 0
    [controller] = read_models(tmp_path / "out" / "controller-full.npz")
    gain = np.abs(frequency_response(controller, 2 * np.pi * np.linspace(0.5, 0.8, 31)))
    assert gain.max() < 1e-6
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is False
    open_loop = result["verification"]["open_loop"]
    assert len(full["validation_model"]) == len(open_loop) == 5
    for name, point in full["validation_model"].items():
        assert point["min_damping_ratio"] == pytest.approx(
            min(m["damping_ratio"] for m in open_loop[name]["modes"]), abs=1e-5), name
    runs = result["simulation"]["runs"]
    base = runs["open loop"]["dominant_mode"]["damping_ratio"]
    assert base == pytest.approx(0.0124, abs=5e-5)
    assert runs["closed loop (full)"]["dominant_mode"]["damping_ratio"] == pytest.approx(
        base, abs=1e-5)


@pytest.mark.slow
def test_published_controller_with_unit_constant_terms_is_unstable(tmp_path):
    """docs/paper-replica.md: read with unit-constant-term quadratics the loop is unstable at
    every vertex (a real pole in the right half plane: damping -1); the nonlinear simulation
    is stopped by its 30 s wall-time limit and the report says so."""
    status, result = _run("kundur-tcsc-2007-published.yaml", tmp_path / "out")
    assert status == 0
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is False and full["meets_specification_everywhere"] is False
    assert [v["min_damping_ratio"] for v in full["vertices"].values()] == [-1.0] * 5
    closed = result["simulation"]["runs"]["closed loop (full)"]
    assert closed["diagnostics"]["status"] == "failed"
    assert "max_wall_time = 30 s" in closed["diagnostics"]["message"]
    report = (tmp_path / "out" / "report.md").read_text()
    assert "the full controller does NOT meet the specification" in report
    assert "the closed loop (full) simulation stopped early" in report


# ------------------------------------------------------------------------------ studies ----
def test_comparison_study_validates_and_lists_its_combinations(capsys):
    """The shipped study (`cases/studies/kundur-tcsc-2007-comparison.yaml`) is valid and its
    dry run lists what docs/studies.md says: the LMI design per installed SDP backend (the
    three permissive ones at least), each reducer at orders 3 to 8, and every other synthesiser
    (never dstab-lmi itself, which the other two sweeps run)."""
    path = CASES / "studies" / "kundur-tcsc-2007-comparison.yaml"
    assert main(["study", str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    rows = [line.split(None, 2) for line in out if line[:1] == "c" and line[1:4].isdigit()]
    assert [r[0] for r in rows] == [f"c{k:03d}" for k in range(len(rows))]
    assert out[-1] == f"{path}: ok, {len(rows)} combinations"
    values = {sweep: [r[2] for r in rows if r[1] == sweep]
              for sweep in ("backend", "reducer", "synthesiser")}
    assert sum(map(len, values.values())) == len(rows)
    assert {"synthesis.solver=ipm", "synthesis.solver=clarabel",
            "synthesis.solver=scs"} <= set(values["backend"])
    reducers = {}
    for value in values["reducer"]:
        name, order = (part.split("=")[1] for part in value.split(", "))
        reducers.setdefault(name, []).append(int(order))
    assert {"balanced-truncation", "residualisation"} <= set(reducers)
    assert all(orders == [3, 4, 5, 6, 7, 8] for orders in reducers.values())
    synthesisers = {value.split("=")[1] for value in values["synthesiser"]}
    assert "dstab-lmi" not in synthesisers
    assert {"fixed-order", "lqg", "residue-lead-lag"} <= synthesisers


@pytest.mark.slow
def test_comparison_study_on_a_reduced_axis_set_gives_its_documented_row(tmp_path):
    """The shipped study with its reducer sweep cut to balanced truncation at order 4 (every
    other setting as shipped): one combination, and its row is docs/studies.md's c005 (CVXOPT
    there; with the default ipm the same to 0.07 points, docs/paper-replica.md)."""
    import yaml

    from tcscframe.study.study import run_study

    study = yaml.safe_load((CASES / "studies" / "kundur-tcsc-2007-comparison.yaml").read_text())
    study["base"] = str(CASES / "kundur-tcsc-2007.yaml")
    [reducer] = [s for s in study["sweeps"] if s["label"] == "reducer"]
    reducer["axes"] = {"reduction.name": ["balanced-truncation"], "reduction.order": [4]}
    study["sweeps"] = [reducer]
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(study), encoding="utf-8")
    [row] = run_study(path, tmp_path / "out", stream=None)
    [documented] = [r for r in markdown_table("studies.md", "id | sweep | values")
                    if r[2] == "balanced-truncation, 4"]
    assert row["status"] == "ok" == documented[3]
    assert row["order"] == int(documented[4]) == 4
    assert row["certified"] is True and documented[5] == "yes"
    assert row["zeta_vertices"] == pytest.approx(percent(documented[6]), abs=7e-4)
    assert row["zeta_validation"] == pytest.approx(percent(documented[8]), abs=7e-4)


# ------------------------------------------------------- 68-bus coordinated PSS design ----
def _lead_lag_controller(parameters, inputs, outputs):
    """The decentralised controller from the recorded gains and time constants, each block
    realised here from its factors K * Tw s/(1 + Tw s) * prod (1 + T1 s)/(1 + T2 s) with
    python-control (not the synthesiser's cascade)."""
    import control

    blocks = []
    for block in parameters:
        tw = block["washout_time_constant_s"]
        tf = control.tf([block["gain"] * tw, 0], [tw, 1])
        for t1, t2 in zip(block["T1_s"], block["T2_s"]):
            tf = tf * control.tf([t1, 1], [t2, 1])
        blocks.append((inputs.index(block["reads"][0]), outputs.index(block["drives"][0]),
                       control.ss(tf)))
    k = sum(b[2].nstates for b in blocks)
    A, B = np.zeros((k, k)), np.zeros((k, len(inputs)))
    C, D = np.zeros((len(outputs), k)), np.zeros((len(outputs), len(inputs)))
    row = 0
    for i, o, ss in blocks:
        n = ss.nstates
        A[row:row + n, row:row + n] = ss.A
        B[row:row + n, i] = np.ravel(ss.B)
        C[o, row:row + n] = np.ravel(ss.C)
        D[o, i] = ss.D[0, 0]
        row += n
    return A, B, C, D


@pytest.mark.slow
def test_68_bus_coordinated_pss_case_reaches_its_documented_outcome(tmp_path):
    """docs/pst-cases.md section 8: three decentralised PSSs (G9, G5, G8: the sites the run's
    own siting stage proposes) meet the engineer's specification at the four conditions. The
    controller file the run writes is closed here around a separate linearisation of each
    condition and judged with numpy eigenvalues: the target modes (found here as the
    closed-loop poles nearest the record's) at >= 5 %, nothing unstable but the speed-drift
    mode, and every closed-loop eigenvalue the record states is one of these poles; the
    recorded lead-lag parameters, realised from their factors with python-control, are the
    same controller."""
    from tcscframe import api
    from tcscframe.schema import load_experiment

    out = tmp_path / "out"
    status, result = _run("pst-68bus-coordinated-damping.yaml", out)
    assert status == 0 and result["status"] == "ok"
    proposed = [s["input"] for s in result["siting"]["proposed"]]
    assert proposed == ["G9.Vref", "G5.Vref", "G8.Vref"]
    design = result["design"]
    assert "meets the engineer's specification at 4 models" in design["message"]
    diagnostics = design["diagnostics"]
    assert diagnostics["order"] == 9 and diagnostics["deterministic"]
    bounds = diagnostics["peak_gain_bounds"]
    assert set(bounds) == {"G9.Vref", "G5.Vref", "G8.Vref"}
    assert all(b <= 400.0 for b in bounds.values())
    saved = np.load(out / "controller-full.npz")
    Ac, Bc, Cc, Dc = (saved[k] for k in "ABCD")
    inputs, outputs = list(saved["input_names"]), list(saved["output_names"])
    assert inputs == ["G9.omega", "G5.omega", "G8.omega"]
    # block diagonal: each PSS reads its own machine's speed only
    for o in range(3):
        assert all(np.all(Bc[3 * b:3 * b + 3, o] == 0) for b in range(3) if b != o)
        assert all(np.all(Cc[o, 3 * b:3 * b + 3] == 0) for b in range(3) if b != o)
    assert np.allclose(Dc - Cc @ np.linalg.solve(Ac, Bc), 0, atol=1e-9)  # washout
    assert np.all(np.linalg.eigvals(Ac).real < 0)                        # stable controller
    A2, B2, C2, D2 = _lead_lag_controller(diagnostics["parameters"], inputs, outputs)
    for w in (0.5, 3.0, 8.0):   # the recorded parameters are this controller
        K1 = Cc @ np.linalg.solve(1j * w * np.eye(9) - Ac, Bc) + Dc
        K2 = C2 @ np.linalg.solve(1j * w * np.eye(9) - A2, B2) + D2
        assert np.allclose(K1, K2, rtol=1e-9, atol=1e-9)
        for o, label in enumerate(outputs):  # the gain bound of each PSS holds
            assert abs(K1[o, o]) <= bounds[label] * (1 + 1e-12)
    # the lead-lag export: one device per PSS, each its own channel of this controller
    export = json.loads((out / "controller-full-leadlag.json").read_text(encoding="utf-8"))
    assert [d["input"] for d in export["devices"]] == [[name] for name in inputs]
    assert [d["output"] for d in export["devices"]] == [[name] for name in outputs]
    rows = [line for line in (out / "controller-full-pss_con.txt").read_text(
        encoding="utf-8").splitlines() if line and not line.startswith("%")]
    assert len(rows) == 3
    loaded = load_experiment(CASES / "pst-68bus-coordinated-damping.yaml")
    plant = api.plant("pst-case", **loaded.experiment.plant.parameters)
    verdicts = diagnostics["engineer_specification"]["modes"]
    assert diagnostics["engineer_specification"]["passed"]
    lowest_inter_area = []
    for point in loaded.experiment.operating_points:
        _, model = api.linearise(plant, point)
        rows = [model.output_names.index(n) for n in inputs]
        cols = [model.input_names.index(n) for n in outputs]
        B, C = model.B[:, cols], model.C[rows, :]
        poles = np.linalg.eigvals(np.block([[model.A + B @ Dc @ C, B @ Cc], [Bc @ C, Ac]]))
        drift = np.argmin(np.abs(poles))
        assert abs(poles[drift]) < 1e-9 and np.all(np.delete(poles, drift).real < 0)
        here = [v for v in verdicts if v["point"] == point.name]
        for v in here:
            s = complex(*v["closed_loop"])
            p = poles[np.argmin(np.abs(poles - s))]
            assert abs(p - s) < 1e-8 * abs(s)
            if v["role"] == "target":
                assert -p.real / abs(p) >= 0.05
            elif v["role"] == "other":
                assert -p.real / abs(p) >= v["open_loop_damping_ratio"] - 0.005 - 1e-12
        low = [v for v in here if v["role"] == "target" and v["frequency_hz"] < 0.45
               and v["open_loop_damping_ratio"] < 0.4]
        assert len(low) == 1
        lowest_inter_area.append(low[0]["closed_loop_damping_ratio"])
    # the documented range of the 0.37-0.41 Hz inter-area mode (docs/pst-cases.md section 8)
    [row] = [r for r in markdown_table("pst-cases.md", "mode (open loop, worst condition)")
             if r[0].startswith("0.37–0.41 Hz")]
    low_doc, high_doc = (percent(x) for x in row[1].replace(" %", "").split("–"))
    assert min(lowest_inter_area) == pytest.approx(low_doc, abs=5e-5)
    assert max(lowest_inter_area) == pytest.approx(high_doc, abs=5e-4)
    assert diagnostics["smallest_margin"] == pytest.approx(0.0007, abs=5e-4)
    verified = result["verification"]["controllers"]["full"]["engineer_specification"]
    assert verified["passed"]
    assert result["deployment"]["full"]["checks"]["has_washout"]
    assert result["deployment"]["full"]["checks"]["stable"]


# ------------------------------------------------ 68-bus coordinated TCSC and PSS design ----
def _closed_loop_poles(model, controller, inputs, outputs):
    """Poles of ``model`` with the controller ``(Ac, Bc, Cc, Dc)`` from the plant outputs
    ``inputs`` to the plant inputs ``outputs`` (numpy only)."""
    Ac, Bc, Cc, Dc = controller
    rows = [model.output_names.index(n) for n in inputs]
    cols = [model.input_names.index(n) for n in outputs]
    B, C = model.B[:, cols], model.C[rows, :]
    return np.linalg.eigvals(np.block([[model.A + B @ Dc @ C, B @ Cc], [Bc @ C, Ac]]))


@pytest.mark.slow
def test_68_bus_coordinated_tcsc_case_reaches_its_documented_outcome(tmp_path):
    """docs/pst-cases.md section 8.2: a TCSC on line 42-41 (from the line's power) and PSSs on
    G9 and G8 meet the engineer's specification with every inter-area mode a target. The
    siting table shows why a TCSC: no exciter reaches the 0.79 Hz mode, the TCSC's line does.
    The controller file is closed here around a separate linearisation of each condition
    (numpy eigenvalues): every inter-area target at >= 5 %, the other electromechanical modes
    within 0.5 points of open loop (or at >= 4 %), nothing unstable but the speed-drift mode;
    block diagonal, washed out, stable, within each device's bound; the documented ranges."""
    from tcscframe import api
    from tcscframe.schema import load_experiment

    out = tmp_path / "out"
    status, result = _run("pst-68bus-coordinated-tcsc.yaml", out)
    assert status == 0 and result["status"] == "ok"
    siting = result["siting"]
    assert [s["input"] for s in siting["proposed"]] == ["G9.Vref", "line41-40.B", "G8.Vref"]
    slow = [m for m in siting["measures"] if m["mode"].startswith("0.791")]
    exciters = [m for m in slow if m["input"].endswith(".Vref")]
    assert len(exciters) == 9 and max(m["controllability"] for m in exciters) < 1.1e-6
    [line] = [m for m in slow if m["input"] == "line42-41.B"]
    assert line["residue"] > 1e4 * max(m["residue"] for m in exciters)
    diagnostics = result["design"]["diagnostics"]
    bounds = diagnostics["peak_gain_bounds"]
    assert bounds["TCSC1.B"] <= 40.0 and bounds["G9.Vref"] <= 400 and bounds["G8.Vref"] <= 400
    saved = np.load(out / "controller-full.npz")
    controller = tuple(saved[k] for k in "ABCD")
    Ac, Bc, Cc, Dc = controller
    inputs, outputs = list(saved["input_names"]), list(saved["output_names"])
    assert inputs == ["line42-41.P", "G9.omega", "G8.omega"]
    assert outputs == ["TCSC1.B", "G9.Vref", "G8.Vref"]
    for o in range(3):    # block diagonal: each device reads its own signal only
        assert all(np.all(Bc[3 * b:3 * b + 3, o] == 0) for b in range(3) if b != o)
        assert all(np.all(Cc[o, 3 * b:3 * b + 3] == 0) for b in range(3) if b != o)
    assert np.allclose(Dc - Cc @ np.linalg.solve(Ac, Bc), 0, atol=1e-9)   # washout
    assert np.all(np.linalg.eigvals(Ac).real < 0)                         # stable
    A2, B2, C2, D2 = _lead_lag_controller(diagnostics["parameters"], inputs, outputs)
    for w in (0.5, 3.0, 8.0):
        K1 = Cc @ np.linalg.solve(1j * w * np.eye(9) - Ac, Bc) + Dc
        K2 = C2 @ np.linalg.solve(1j * w * np.eye(9) - A2, B2) + D2
        assert np.allclose(K1, K2, rtol=1e-9, atol=1e-9)
        for o, label in enumerate(outputs):
            assert abs(K1[o, o]) <= bounds[label] * (1 + 1e-12)
    loaded = load_experiment(CASES / "pst-68bus-coordinated-tcsc.yaml")
    plant = api.plant("pst-case", **loaded.experiment.plant.parameters)
    verdicts = diagnostics["engineer_specification"]["modes"]
    targets = []          # (open-loop frequency Hz, closed-loop damping) of every target
    for point in loaded.experiment.operating_points:
        _, model = api.linearise(plant, point)
        poles = _closed_loop_poles(model, controller, inputs, outputs)
        drift = np.argmin(np.abs(poles))
        assert abs(poles[drift]) < 1e-9 and np.all(np.delete(poles, drift).real < 0)
        open_loop = np.linalg.eigvals(model.A)
        open_loop = open_loop[open_loop.imag > 0]
        for v in (v for v in verdicts if v["point"] == point.name):
            s = complex(*v["closed_loop"])
            p = poles[np.argmin(np.abs(poles - s))]
            assert abs(p - s) < 1e-8 * abs(s)
            zeta = -p.real / abs(p)
            if v["role"] == "target":
                assert v["kind"] == "inter-area" and zeta >= 0.05
                lam = open_loop[np.argmin(np.abs(-open_loop.real / np.abs(open_loop)
                                                 - v["open_loop_damping_ratio"]))]
                targets.append((lam.imag / (2 * np.pi), zeta))
            elif v["role"] == "other":
                floor = 0.04 if v["open_loop_damping_ratio"] >= 0.04 else -np.inf
                assert zeta >= min(v["open_loop_damping_ratio"] - 0.005, floor) - 1e-12
                assert v["kind"] != "inter-area"   # every inter-area mode is a target
    # the documented closed-loop range of each inter-area mode (docs/pst-cases.md 8.2), the
    # modes found by their open-loop frequency
    table = markdown_table("pst-cases.md", "inter-area mode (open loop, worst condition)")
    assert len(table) == 7
    for row in table:
        band = [float(f) for f in row[0].split(" Hz")[0].split("–")]
        found = [z for f, z in targets if band[0] - 1e-2 <= f <= band[-1] + 1e-2]
        assert len(found) >= 2, row[0]
        low, high = (percent(x) for x in row[2].replace(" %", "").split("–"))
        assert min(found) == pytest.approx(low, abs=5e-5), row[0]
        assert max(found) == pytest.approx(high, abs=5e-5), row[0]
    assert diagnostics["smallest_margin"] > 0
    verified = result["verification"]["controllers"]["full"]["engineer_specification"]
    assert verified["passed"]
    assert result["deployment"]["full"]["checks"]["has_washout"]
    assert result["deployment"]["full"]["checks"]["stable"]


@pytest.mark.slow
def test_68_bus_pss_versus_tcsc_study_tabulates_both_designs_mode_by_mode(tmp_path):
    """cases/studies/pst-68bus-pss-vs-tcsc.yaml: both 68-bus designs meet their
    specifications, and study.md's mode table holds, for every operating point and
    inter-area mode, the open-loop damping and each combination's closed loop as its own
    record states them (the verdicts of result.json, read here); the PSS-only design leaves
    the 0.79 Hz mode within 0.5 points of open loop, the TCSC design raises it to >= 5 %."""
    from tcscframe.study.study import run_study

    out = tmp_path / "out"
    rows = run_study(CASES / "studies" / "pst-68bus-pss-vs-tcsc.yaml", out, stream=None)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    text = (out / "study.md").read_text(encoding="utf-8")
    lines = text[text.index("## Modes per operating point"):].splitlines()
    table = [[c.strip() for c in line.strip("|").split("|")] for line in lines
             if line.startswith("| ") and "---" not in line]
    assert table[0][3:5] == ["c000", "c001"]
    checked = 0
    for k, row in enumerate(rows):
        folder = next((out / "combinations").glob(f"{row['id']}-*"))
        result = read_result(folder)
        spec = result["verification"]["controllers"]["full"]["engineer_specification"]
        for v in spec["modes"]:
            if v["kind"] != "inter-area" or v["role"] not in ("target", "other"):
                continue
            cells = [r for r in table if r[0] == v["point"] and "inter-area" in r[1]
                     and r[2] == f"{100 * v['open_loop_damping_ratio'] + 0.0:.2f}"]
            assert len(cells) == 1, (v["point"], v["frequency_hz"])
            closed = cells[0][3 + k]
            assert closed.split()[0] == f"{100 * v['closed_loop_damping_ratio'] + 0.0:.2f}"
            assert closed.endswith(" T") == (v["role"] == "target")
            checked += 1
    slow = [r for r in table if r[1] == "0.791 Hz inter-area"]
    assert len(slow) >= 2
    for r in slow:
        assert abs(float(r[3]) - float(r[2])) <= 0.5 and not r[3].endswith("T")
        assert float(r[4].split()[0]) >= 5.0 and r[4].endswith("T")
    assert checked >= 40
    efforts = [r for r in table if r[0] == "c001"]
    assert {r[1] for r in efforts} == {"TCSC1.B", "G9.Vref", "G8.Vref"}
