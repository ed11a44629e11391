"""The shipped 39-bus coordinated PSS case run to its documented outcome (docs/pst-cases.md
section 9), and its controller checked outside the run: closed around a separate linearisation
of each condition and judged with numpy eigenvalues and participation factors computed here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tcscframe.cli import main

from support.docs import markdown_table, percent
from support.results import read_result

REPO = Path(__file__).resolve().parents[2]
CASE = REPO / "cases" / "pst-39bus-coordinated-damping.yaml"
PSS = ["G9", "G7", "G3"]
#: washout + three lead-lag stages per PSS
ORDER = 4
#: the targets' band: every electromechanical mode below 1 Hz, the governors' (about 0.08 Hz)
#: included
BAND_HZ = (0.05, 1.0)

#: docs/pst-cases.md section 9's outcome table
OUTCOME = markdown_table("pst-cases.md", "condition | modes below 1 Hz")


def _electromechanical_modes(A, state_names, band_hz):
    """Oscillatory eigenvalues of ``A`` in ``band_hz`` with at least 10 % of their
    participation (``|v_ik w_ki|``, ``W = V^-1``; Perez-Arriaga et al. 1982) in the machines'
    angle and speed states, and every eigenvalue with that share."""
    lam, V = np.linalg.eig(A)
    P = np.abs(np.linalg.inv(V).T * V)
    rows = [i for i, n in enumerate(state_names) if n.endswith((".delta", ".omega"))]
    share = P[rows].sum(axis=0) / P.sum(axis=0)
    hz = lam.imag / (2 * np.pi)
    keep = (lam.imag > 0) & (hz >= band_hz[0]) & (hz <= band_hz[1]) & (share >= 0.1)
    return lam[keep], lam


def _zeta(s):
    return -np.real(s) / np.abs(s)


@pytest.mark.slow
def test_39_bus_coordinated_pss_case_reaches_its_documented_outcome(tmp_path):
    """Three decentralised PSSs (G9, G7, G3: the run's own siting proposal, up to three sites
    per mode) meet the engineer's specification at the four conditions, the plant with its
    turbine-governors. The written controller, closed here around a separate linearisation of
    each condition: nothing unstable (the governors leave no speed-drift zero); as many
    target verdicts as electromechanical open-loop modes below 1 Hz found here, each recorded
    open- and closed-loop eigenvalue an eigenvalue of the loops built here, targets >= 5 %, the
    others within 0.5 points (and 4 % when they had it); every closed-loop pole below 1 Hz
    at >= 4 %; the controller block diagonal, washed out, stable, within its gain bounds; the
    docs' outcome table equal to the run's; and a nonlinear ring-down with the controller in
    the loop agrees with the linear closed loop."""
    from tcscframe import api
    from tcscframe.schema import load_experiment

    out = tmp_path / "out"
    status = main(["run", str(CASE), "--out", str(out)])
    result = read_result(out)
    assert status == 0 and result["status"] == "ok"
    siting = result["siting"]
    assert [s["input"] for s in siting["proposed"]] == [f"{g}.Vref" for g in PSS]
    assert siting["sites_per_mode"] == 3 and siting["unreachable"] == []
    design = result["design"]
    assert "meets the engineer's specification at 4 models" in design["message"]
    diagnostics = design["diagnostics"]
    assert diagnostics["order"] == 3 * ORDER and diagnostics["controller_stable"]
    assert diagnostics["smallest_margin"] > 0
    bounds = diagnostics["peak_gain_bounds"]
    assert set(bounds) == {f"{g}.Vref" for g in PSS} and max(bounds.values()) <= 400.0

    saved = np.load(out / "controller-full.npz")
    Ac, Bc, Cc, Dc = (saved[k] for k in "ABCD")
    inputs, outputs = list(saved["input_names"]), list(saved["output_names"])
    assert inputs == [f"{g}.omega" for g in PSS] and outputs == [f"{g}.Vref" for g in PSS]
    for o in range(3):   # block diagonal: each PSS reads its own machine's speed only
        assert all(np.all(Bc[ORDER * b:ORDER * (b + 1), o] == 0) for b in range(3) if b != o)
        assert all(np.all(Cc[o, ORDER * b:ORDER * (b + 1)] == 0) for b in range(3) if b != o)
    assert np.allclose(Dc - Cc @ np.linalg.solve(Ac, Bc), 0, atol=1e-9)   # washout
    assert np.all(np.linalg.eigvals(Ac).real < 0)                         # stable
    for w in np.geomspace(0.01, 1000, 400):    # |K(jw)| of each PSS within its bound
        K = Cc @ np.linalg.solve(1j * w * np.eye(3 * ORDER) - Ac, Bc) + Dc
        for o, label in enumerate(outputs):
            assert abs(K[o, o]) <= bounds[label] * (1 + 1e-12)
    export = json.loads((out / "controller-full-leadlag.json").read_text(encoding="utf-8"))
    assert [d["input"] for d in export["devices"]] == [[name] for name in inputs]

    loaded = load_experiment(CASE)
    plant = api.plant("pst-case", **loaded.experiment.plant.parameters)
    verdicts = diagnostics["engineer_specification"]["modes"]
    worst = {}
    for point in loaded.experiment.operating_points:
        _, model = api.linearise(plant, point)
        B = model.B[:, [model.input_names.index(n) for n in outputs]]
        C = model.C[[model.output_names.index(n) for n in inputs], :]
        closed = np.block([[model.A + B @ Dc @ C, B @ Cc], [Bc @ C, Ac]])
        poles = np.linalg.eigvals(closed)
        assert np.all(poles.real < 0)
        below, open_poles = _electromechanical_modes(model.A, model.state_names, BAND_HZ)
        here = [v for v in verdicts if v["point"] == point.name]
        targets = [v for v in here if v["role"] == "target"]
        assert len(targets) == len(below) >= 2
        for v in here:
            s = complex(*v["closed_loop"])
            p = poles[np.argmin(np.abs(poles - s))]
            assert abs(p - s) < 1e-8 * abs(s)
            if v["role"] == "controller":
                continue
            # the recorded open-loop damping is that of an open-loop mode found here
            assert np.min(np.abs(_zeta(open_poles) - v["open_loop_damping_ratio"])) < 1e-9
            if v["role"] == "target":
                assert _zeta(p) >= 0.05
            else:
                zeta0 = v["open_loop_damping_ratio"]
                floor = max(zeta0 - 0.005, 0.04) if zeta0 >= 0.04 else zeta0 - 0.005
                assert _zeta(p) >= floor - 1e-12
        for lam in below:   # each open-loop mode below 1 Hz is one of the targets
            assert min(abs(_zeta(lam) - v["open_loop_damping_ratio"]) for v in targets) < 1e-9
        oscillatory = poles[(poles.imag > 0) & (poles.imag / (2 * np.pi) <= 1.0)
                            & (poles.imag / (2 * np.pi) >= BAND_HZ[0])]
        assert np.all(_zeta(oscillatory) >= 0.04)
        worst[point.name] = (min(_zeta(below)), min(_zeta(p) for p in (
            complex(*v["closed_loop"]) for v in targets)))
    # the documented outcome: open- and closed-loop worst damping below 1 Hz per condition
    documented = {row[0]: (percent(row[1]), percent(row[2])) for row in OUTCOME}
    assert set(documented) == set(worst)
    for name, (zeta_open, zeta_closed) in worst.items():
        assert documented[name][0] == pytest.approx(zeta_open, abs=6e-5)
        assert documented[name][1] == pytest.approx(zeta_closed, abs=2e-3)
    verified = result["verification"]["controllers"]["full"]["engineer_specification"]
    assert verified["passed"]
    checks = result["deployment"]["full"]["checks"]
    assert checks["has_washout"] and checks["stable"]
    _nonlinear_ring_down_agrees(loaded, saved)


def _nonlinear_ring_down_agrees(loaded, saved):
    """The written controller in the loop of the nonlinear DAE (scipy-dae) at line 1-39 out:
    a 100 ms, 10 % load pulse at bus 20, 40 s of ring-down; the matrix-pencil fits of G10's
    and G1's speeds in 0.3-0.45 Hz and of G1's and G9's in 0.8-1.0 Hz each give a pole of the
    linear closed loop in that band (the nearest in frequency) within 5 mHz and 0.5 points of
    damping, and in each band some signal gives its least damped pole (docs/pst-cases.md
    section 9)."""
    from tcscframe import api
    from tcscframe.analysis.identification import dominant_mode
    from tcscframe.types import Event, LinearModel, OperatingPoint

    parameters = dict(loaded.experiment.plant.parameters)
    parameters["outputs"] = [f"{g}.omega" for g in PSS] + ["G10.omega", "G1.omega"]
    plant = api.plant("pst-case", **parameters)
    controller = LinearModel(saved["A"], saved["B"], saved["C"], saved["D"], name="pss",
                             input_names=tuple(saved["input_names"]),
                             output_names=tuple(saved["output_names"]))
    line_out = {"lines_out": ["1-39"]}
    equilibrium, model = api.linearise(plant, OperatingPoint("line-1-39-out", line_out))
    poles = api.closed_loop(model, controller).poles()
    pulse = [Event(0.5, {**line_out, "loads": {"20": {"p": 1.1}}}), Event(0.6, line_out)]
    response = api.simulate(plant, equilibrium, controller, pulse, 40.0)
    resolution_hz = 1.0 / (40.0 - 3.0)   # Rayleigh: modes closer than 1/T are one beat
    for band, signals in (((0.3, 0.45), ("G10.omega", "G1.omega")),
                          ((0.8, 1.0), ("G1.omega", "G9.omega"))):
        inside = poles[(poles.imag > 2 * np.pi * band[0]) & (poles.imag < 2 * np.pi * band[1])]
        least = inside[np.argmin(_zeta(inside))]
        found_least = False
        for signal in signals:
            fit = dominant_mode(response.t, response.signal(signal), t_start=3.0,
                                min_frequency_hz=band[0], max_frequency_hz=band[1])
            nearest = min(inside, key=lambda p: abs(p.imag / (2 * np.pi) - fit.frequency_hz))
            assert abs(fit.frequency_hz - nearest.imag / (2 * np.pi)) < 5e-3, signal
            # a second pole as lightly damped (within a point) and closer in frequency than
            # the window resolves: one fitted mode sees the beat of the two, not either's
            twins = [p for p in inside if p != nearest and abs(_zeta(p) - _zeta(nearest)) < 0.01
                     and abs(p.imag - nearest.imag) / (2 * np.pi) < resolution_hz]
            if not twins:
                assert abs(fit.damping_ratio - _zeta(nearest)) < 5e-3, signal
            found_least |= nearest == least
        assert found_least, band


def test_39_bus_sites_one_per_mode_is_g9_alone_and_three_per_mode_adds_g7_and_g3(tmp_path,
                                                                                 capsys):
    """docs/pst-cases.md section 9: G9 is the best exciter for both modes below 1 Hz, so the
    cover of one site per mode stops there; the case's `siting:` section (up to three per
    mode) adds the next two for the inter-area mode, G7 and G3. Every site of the ranking
    is one of the nine exciters with its own speed; the proposal is that of the ranking."""
    runs = {}
    for label, extra in (("case", []), ("one", ["--per-mode", "1"])):
        out = tmp_path / f"{label}.json"
        assert main(["sites", str(CASE), "--out", str(out)] + extra) == 0
        runs[label] = json.loads(out.read_text(encoding="utf-8"))
    case, one = runs["case"], runs["one"]
    assert [s["input"] for s in case["proposed"]] == [f"{g}.Vref" for g in PSS]
    assert [s["input"] for s in one["proposed"]] == ["G9.Vref"]
    assert case["sites_per_mode"] == 3 and one["sites_per_mode"] == 1
    assert len(case["modes"]) == 2 and case["unreachable"] == []
    inter_area = sorted((m for m in case["measures"] if "inter-area" in m["mode"]),
                        key=lambda m: -m["joint"])
    assert [m["input"] for m in inter_area[:3]] == [f"{g}.Vref" for g in PSS]
    assert {m["input"].split(".")[0] for m in inter_area} == {f"G{k}" for k in range(1, 10)}
    assert all(m["output"] == m["input"].replace("Vref", "omega") for m in inter_area)
    assert "up to 3 per mode" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("line", ["1-39", "16-17"])
def test_39_bus_line_trip_from_all_lines_integrates(line):
    """docs/pst-cases.md section 9: the trip of line 1-39 (and of 16-17) from the all-lines
    equilibrium is integrated through the switching instant, open loop. Checked here: the
    run completes; on recorded samples after the trip scipy's root (not the simulator's
    Newton) solves the tripped plant's network at the recorded states and inputs, and the
    pre-trip network's residual there is not zero (the event did change the plant); G10's
    speed swings."""
    from scipy.optimize import root

    from tcscframe import api
    from tcscframe.schema import load_experiment
    from tcscframe.types import Event

    loaded = load_experiment(CASE)
    plant = api.plant("pst-case", **loaded.experiment.plant.parameters)
    point = loaded.experiment.operating_points[0]
    assert point.name == "all-lines"
    equilibrium = plant.equilibrium(point)
    trip = {"lines_out": [line]}
    response = api.simulate(plant, equilibrium, None, [Event(1.0, trip)], 4.0)
    assert response.diagnostics["status"] == "completed"
    assert response.t[-1] == pytest.approx(4.0)
    before = plant.at(equilibrium)
    after = before.perturbed(trip)
    z = np.array(equilibrium.z)
    for k in np.flatnonzero(response.t > 1.0)[::100]:
        x, u = response.x[k], response.u[k]
        solved = root(lambda w: after.g(x, w, u), z, tol=1e-12)
        # the residual, not hybr's flag: at 7e-14 it may still report "not making good
        # progress" towards its step tolerance
        assert np.max(np.abs(after.g(x, solved.x, u))) < 1e-9
        assert np.max(np.abs(before.g(x, solved.x, u))) > 1e-4
        z = solved.x
    omega = response.signal("G10.omega")[response.t > 1.0]
    assert np.ptp(omega) > 1e-5
