"""The PST cases end to end (``tcscframe run``), and the linear 68-bus model against a
nonlinear simulation of a small disturbance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tcscframe.cli import main
from tcscframe.types import Event, OperatingPoint
from support.docs import markdown_table, percent
from support.results import read_result

CASES = Path(__file__).resolve().parents[2] / "cases"


def _run(case, out):
    status = main(["run", str(CASES / case), "--out", str(out)])
    return status, read_result(out)


def _modes(result, point):
    return result["operating_points"][point]["open_loop"]["modes"]


def test_68_bus_open_loop_case(tmp_path):
    status, result = _run("pst-68bus-open-loop.yaml", tmp_path / "out")
    assert status == 0
    assert result["design_model"]["n_states"] == 122
    for point in ("all-lines", "line-8-9-out"):
        inter_area = [m for m in _modes(result, point) if 0.35 < m["frequency_hz"] < 0.8]
        assert len(inter_area) == 4, point
    slowest = {p: min(_modes(result, p), key=lambda m: m["frequency_hz"])
               for p in ("all-lines", "line-8-9-out")}
    # Taking line 8-9 out lowers the slowest inter-area mode and removes its damping.
    assert slowest["line-8-9-out"]["frequency_hz"] < slowest["all-lines"]["frequency_hz"]
    assert slowest["line-8-9-out"]["damping_ratio"] < 0 < slowest["all-lines"]["damping_ratio"]
    generators = result["operating_points"]["all-lines"]["equilibrium"]["generators"]
    assert generators["G1"]["p_mw"] == pytest.approx(250.0)          # bus 53's schedule


def test_39_bus_open_loop_case(tmp_path):
    status, result = _run("pst-39bus-open-loop.yaml", tmp_path / "out")
    assert status == 0
    modes = _modes(result, "base")
    assert len(modes) == 9                          # ten machines, nine swing modes
    # 0.59 Hz: the slowest swing mode, confirmed by a second method (the nonlinear ring-down
    # of test_the_39_bus_inter_area_mode_is_that_of_a_nonlinear_ring_down)
    assert min(m["frequency_hz"] for m in modes) == pytest.approx(0.59, abs=0.01)


@pytest.mark.slow
def test_linear_model_matches_a_nonlinear_ring_down_68_bus():
    """A 100 ms, 10 % load pulse at bus 20, then 19 s of free ring-down simulated on the
    nonlinear DAE (scipy-dae); the matrix-pencil fit of G1's speed in 0.3-0.45 Hz gives the
    linear model's least damped inter-area mode (-0.0048 + j2.459 1/s, 0.19 % damping)."""
    from tcscframe.analysis.identification import dominant_mode
    from tcscframe.registry import get_registry
    from tcscframe_linearisers.linearise import eliminate_algebraic
    from tcscframe_pst.plant import PstCasePlant, dc1_exciters

    plant = PstCasePlant({"file": "data16m",
                          "overrides": {"exc_con": dc1_exciters(range(1, 10), 30.0),
                                        "pss_con": []},
                          "inputs": ["G9.Vref"], "outputs": ["G1.omega", "G14.omega"]})
    eq = plant.equilibrium(OperatingPoint("base"))
    ev = np.linalg.eigvals(eliminate_algebraic(plant.jacobians(eq))[0])
    slowest = max((e for e in ev if 2 * np.pi * 0.3 < e.imag < 2 * np.pi * 0.45),
                  key=lambda e: e.real)                   # the least damped in the band
    simulator = get_registry().create("simulator", "scipy-dae", {})
    result = simulator.simulate(plant.at(eq), eq, None,
                                [Event(0.5, {"loads": {"20": {"p": 1.1}}}), Event(0.6, {})],
                                20.0)
    for signal in ("G1.omega", "G14.omega"):
        fit = dominant_mode(result.t, result.signal(signal), t_start=1.0,
                            min_frequency_hz=0.3, max_frequency_hz=0.45)
        assert abs(fit.frequency_hz - slowest.imag / 2 / np.pi) < 2e-3, signal
        assert abs(fit.damping_ratio - (-slowest.real / abs(slowest))) < 1e-3, signal


@pytest.mark.slow
def test_kundur_pss_design_on_the_generic_plant(tmp_path):
    """The LMI design, verification and report on a pst-case plant: feasible, and every
    verified point (vertices and interior samples) at 5 % damping or more."""
    status, result = _run("pst-kundur-pss-design.yaml", tmp_path / "out")
    assert status == 0
    assert result["design"]["status"] == "feasible"
    opened = min(result["operating_points"][p]["open_loop"]["min_damping_ratio"]
                 for p in ("base", "load+5%"))
    assert opened < 0
    full = result["verification"]["controllers"]["full"]
    assert full["all_points_in_region"] and full["min_damping_ratio"] >= 0.05
    assert full["points_checked"] == {"vertex": 3, "interior": 20}


@pytest.mark.slow
def test_the_39_bus_inter_area_mode_is_that_of_a_nonlinear_ring_down():
    """The 0.59 Hz of ``test_39_bus_open_loop_case`` (docs/pst-cases.md) by a second method:
    a 100 ms, 10 % load pulse at bus 20 on the nonlinear DAE of PST's datane.m (the case's
    machine models, exciters and Q limits; scipy-dae), then the matrix-pencil fit of G1's
    speed in 0.45-0.75 Hz. Its frequency and damping must be the linear model's slowest
    swing mode."""
    from tcscframe.analysis.identification import dominant_mode
    from tcscframe.registry import get_registry
    from tcscframe_linearisers.linearise import eliminate_algebraic
    from tcscframe_pst.plant import PstCasePlant

    plant = PstCasePlant({"file": "datane", "q_limits": True, "inputs": ["G1.Vref"],
                          "outputs": ["G1.omega", "G5.omega"]})
    eq = plant.equilibrium(OperatingPoint("base"))
    ev = np.linalg.eigvals(eliminate_algebraic(plant.jacobians(eq))[0])
    slowest = min((e for e in ev if 2 * np.pi * 0.45 < e.imag < 2 * np.pi * 0.75),
                  key=lambda e: e.imag)
    assert slowest.imag / 2 / np.pi == pytest.approx(0.59, abs=0.01)
    simulator = get_registry().create("simulator", "scipy-dae", {})
    result = simulator.simulate(plant.at(eq), eq, None,
                                [Event(0.5, {"loads": {"20": {"p": 1.1}}}), Event(0.6, {})],
                                20.0)
    for signal in ("G1.omega", "G5.omega"):
        fit = dominant_mode(result.t, result.signal(signal), t_start=1.0,
                            min_frequency_hz=0.45, max_frequency_hz=0.75)
        assert abs(fit.frequency_hz - slowest.imag / 2 / np.pi) < 5e-3, signal
        assert abs(fit.damping_ratio - (-slowest.real / abs(slowest))) < 5e-3, signal


def _own_matrix_pencil(t, y, tolerance=1e-5, max_order=30):
    """Every pole of ``y`` (one signal, or the columns of ``(N, m)`` fitted jointly) with
    ``omega > 0``, by a matrix pencil written here with numpy alone (Hua & Sarkar 1990: SVD
    of the Hankel matrix, the columns' Hankel matrices stacked, pencil parameter N/3, poles of
    the truncated pencil)."""
    y = np.reshape(y, (len(t), -1))
    dt, y = t[1] - t[0], y - np.mean(y, axis=0)
    n = len(t)
    pencil = n // 3
    hankel = np.vstack([np.array([column[i:i + pencil + 1] for i in range(n - pencil)])
                        for column in y.T])
    _, sv, vh = np.linalg.svd(hankel, full_matrices=False)
    order = min(max_order, int(np.sum(sv > tolerance * sv[0])))
    basis = vh[:order].T
    z = np.linalg.eigvals(np.linalg.lstsq(basis[:-1], basis[1:], rcond=None)[0])
    s = np.log(z.astype(complex)) / dt
    return s[s.imag > 0]


def _window_signals(recorded, names, ring):
    """The window's fitted signals as the record names them: ``signal`` and
    ``with_signals``, each minus the mean of ``reference``."""
    def column(name):
        return recorded["x"][:, names.index(name)]

    data = np.column_stack([column(n) for n in [ring["signal"], *ring.get("with_signals", [])]])
    if ring.get("reference"):
        data = data - np.mean([column(n) for n in ring["reference"]], axis=0)[:, None]
    return data


def _trajectory_poles(plant, start_point, run, ring, controller, lines_out=("8-9",),
                      span=None):
    """The post-trip plant linearised on the simulated trajectory, computed here: the
    all-lines equilibrium's plant with ``lines_out`` out, the states and inputs averaged over
    ``span`` (default one period of the band's lower frequency) from the window's start, the
    network solved by scipy's root, central differences (not the plant's analytic Jacobians)
    at that point."""
    from scipy.optimize import root

    from tcscframe.types import Equilibrium
    from tcscframe_linearisers.plugin import CentralDifferenceLineariser

    t, x, u = run["t"], run["x"], run["u"]
    start = ring["window_s"][0]
    span = 1 / ring["band_hz"][0] if span is None else span
    inside = (t >= start - 1e-9) & (t <= start + span + 1e-9)
    x_mean, u_mean = x[inside].mean(axis=0), u[inside].mean(axis=0)
    equilibrium = plant.equilibrium(start_point)
    after = plant.at(equilibrium).perturbed({"lines_out": list(lines_out)})
    solved = root(lambda z: after.g(x_mean, z, u_mean), np.array(equilibrium.z), tol=1e-12)
    assert solved.success and np.max(np.abs(after.g(x_mean, solved.x, u_mean))) < 1e-9
    point = Equilibrium(start_point, x_mean, solved.x, u_mean,
                        after.h(x_mean, solved.x, u_mean),
                        {"setpoints": after.setpoints.as_dict()})
    model = CentralDifferenceLineariser().linearise(after, point)
    return _closed_loop_poles(model, controller)


def _closed_loop_poles(model, controller):
    """Eigenvalues of the plant with the controller file's PSSs (``u = Cc xc + Dc y``)."""
    if controller is None:
        return np.linalg.eigvals(model.A)
    Ac, Bc, Cc, Dc, inputs, outputs = controller
    rows = [model.output_names.index(n) for n in inputs]
    cols = [model.input_names.index(n) for n in outputs]
    B, C = model.B[:, cols], model.C[rows, :]
    return np.linalg.eigvals(np.block([[model.A + B @ Dc @ C, B @ Cc], [Bc @ C, Ac]]))


def _compared_modes(out, runs, plant, start_point, controllers, poles_at, lines_out,
                    specs=None):
    """Every mode of every recorded ring-down window, recomputed by the test: the linear pole
    from the test's own model (``poles_at(label, operating_point)``, or the post-event plant
    linearised on the recorded trajectory, averaged over the window's
    ``trajectory_average_s`` in ``specs``, the case's windows), checked to be the record's
    prediction, and, for an observed mode, the nearest mode of the test's own matrix pencil
    of the window (its signals fitted jointly). Yields ``(label, ring, mode, pole, nearest or
    None, the window's poles)``."""
    arrays = np.load(out / "simulations.npz")
    for k, (label, run) in enumerate(runs.items()):
        assert str(arrays[f"run{k}_label"]) == label
        assert run["diagnostics"]["status"] == "completed"
        recorded = {key: arrays[f"run{k}_{key}"] for key in ("t", "x", "u")}
        t, names = recorded["t"], list(arrays[f"run{k}_state_names"])
        for index, ring in enumerate(run["ring_downs"]):
            if ring["operating_point"] == "trajectory":
                span = None if specs is None else specs[index].trajectory_average_s
                ev = _trajectory_poles(plant, start_point, recorded, ring, controllers[label],
                                       lines_out=lines_out, span=span)
            else:
                ev = poles_at(label, ring["operating_point"])
            window = (t >= ring["window_s"][0] - 1e-9) & (t <= ring["window_s"][1] + 1e-9)
            own = _own_matrix_pencil(t[window][::2],
                                     _window_signals(recorded, names, ring)[window][::2])
            for mode in ring["modes"]:
                linear = complex(*mode["linear"]["eigenvalue"])
                mine = ev[np.argmin(np.abs(ev - linear))]
                # the record's prediction is this separate model's pole (central differences
                # against the analytic Jacobians on the trajectory: 1e-4 of |s|)
                assert abs(mine - linear) < 1e-4 * abs(linear), (label, ring["label"], mode)
                nearest = own[np.argmin(np.abs(own - mine))] if mode["observed"] else None
                yield label, ring, mode, mine, nearest, ev


def _ring_down_case(case, controller_file, out):
    """Run a shipped ring-down case and return what both ring-down tests recompute from: its
    result's simulation runs, its experiment, its plant, the shipped controller of each run
    (None: open loop) and its operating points by name."""
    from tcscframe import api
    from tcscframe.schema import load_experiment

    status, result = _run(case, out)
    assert status == 0
    # the shipped controller still meets the design case's specification
    assert result["verification"]["controllers"]["full"]["engineer_specification"]["passed"]
    runs = result["simulation"]["runs"]
    assert list(runs) == ["open loop", "closed loop (full)"]
    loaded = load_experiment(CASES / case)
    plant = api.plant("pst-case", **loaded.experiment.plant.parameters)
    saved = np.load(CASES / "data" / controller_file)
    controller = (*(saved[k] for k in "ABCD"), list(saved["input_names"]),
                  list(saved["output_names"]))
    controllers = {"open loop": None, "closed loop (full)": controller}
    points = {p.name: p for p in loaded.experiment.operating_points}
    return runs, loaded, plant, controllers, points


@pytest.mark.slow
def test_68_bus_coordinated_ring_downs_against_the_linear_model(tmp_path):
    """docs/pst-cases.md section 8.1: the coordinated PSSs in nonlinear simulations of a
    load pulse (all lines) and of the trip of line 8-9, open and closed loop. Computed here,
    independently of the run, for every mode the record compares: the linear prediction (a
    separate linearisation at the condition, or on the trajectory by central differences
    (_trajectory_poles), the controller file closed around it, numpy eigenvalues) and the
    identified mode nearest to it (the matrix pencil above, on every second recorded sample,
    a window's signals stacked). Each row of the section's table is checked against these:
    the linear and identified damping as documented, and "within 0.5" as they say. The
    documented outcome: after the pulse the open loop's 0.39 and 0.63 Hz modes and the closed
    loop's 0.65 Hz mode agree within half a point, the closed loop's 0.41 Hz mode (11.9 %)
    does not; after the trip the open loop's growing 0.37 Hz swing agrees with the
    trajectory's model, G13-G16's 0.50 and 0.54 Hz modes (their four speeds fitted jointly)
    agree on the trajectory open and closed loop from 15.5 s, the closed loop's 0.54 Hz mode
    from 20 s does not, and the closed loop's 0.41 Hz mode (21 %) is not identified."""
    from tcscframe import api

    out = tmp_path / "out"
    runs, loaded, plant, controllers, points = _ring_down_case(
        "pst-68bus-coordinated-ringdown.yaml", "pst-68bus-coordinated-pss.npz", out)
    poles = {}
    for name in ("all-lines", "line-8-9-out"):
        _, model = api.linearise(plant, points[name])
        for label, k in controllers.items():
            poles[(label, name)] = _closed_loop_poles(model, k)
    found = {}
    for label, ring, mode, mine, nearest, _ in _compared_modes(
            out, runs, plant, points["all-lines"], controllers,
            lambda label, point: poles[(label, point)], lines_out=("8-9",),
            specs=loaded.experiment.simulation.ring_downs):
        if nearest is None:
            continue
        key = (label, ring["signal"], ring["operating_point"], ring["window_s"][0],
               round(mode["linear"]["frequency_hz"], 4))
        paired = abs(nearest - mine) <= 0.1 * abs(mine)
        found[key] = (mine, nearest if paired else None)
        assert ("identified" in mode) == paired, key
        if paired:
            assert mode["agrees"] == (abs(mode["damping_difference"]) <= 0.005)
    # the documented outcome (docs/pst-cases.md section 8.1, row by row), by the test's own
    # identification and eigenvalues
    open_, closed = "open loop", "closed loop (full)"
    rows = markdown_table("pst-cases.md", "run | ring-down, signal, band")
    assert len(rows) == 19
    matched = set()
    for run_cell, ring_cell, point_cell, linear_cell, identified_cell, _, within_cell in rows:
        label = open_ if run_cell == "open loop" else closed
        signal = "G9.omega" if ", G9," in ring_cell else "G14.omega"
        start = 1.3 if ring_cell.startswith("pulse") else (
            20.0 if "from 20 s" in ring_cell else 15.5)
        point = {"all lines": "all-lines"}.get(point_cell, point_cell)
        frequency = float(linear_cell.split(" Hz")[0])
        [key] = [k for k in found if k[:4] == (label, signal, point, start)
                 and abs(found[k][0].imag / (2 * np.pi) - frequency) < 5e-4]
        matched.add(key)
        mine, nearest = found[key]
        assert -mine.real / abs(mine) == pytest.approx(percent(linear_cell.split(", ")[1]),
                                                       abs=2e-4), key
        if identified_cell.startswith("none"):
            assert nearest is None, key
            continue
        ours = -nearest.real / abs(nearest)
        # a lightly damped mode to a tenth of a point; the closed loop's 11.9 % mode, gone
        # within two cycles, moves by half a point with the samples fitted
        spread = 1e-3 if -mine.real / abs(mine) < 0.1 else 1e-2
        assert ours == pytest.approx(percent(identified_cell.split(", ")[1]), abs=spread), key
        difference = ours + mine.real / abs(mine)
        assert (abs(difference) <= 0.005) == within_cell.startswith("yes"), (key, difference)
    # every window's compared modes are in the table but the closed loop's 0.41 Hz mode
    # against line-8-9-out (not identified either, in the text)
    assert {k[:4] for k in set(found) - matched} == {(closed, "G9.omega", "line-8-9-out", 15.5)}
    # ... and the same verdicts in the record: a window agrees when all its modes do
    verdicts = {(label, r["signal"], r["operating_point"], r["window_s"][0], r["band_hz"][0]):
                r["agrees"] for label, run in runs.items() for r in run["ring_downs"]}
    assert verdicts[(open_, "G9.omega", "all-lines", 1.3, 0.3)]
    assert verdicts[(open_, "G9.omega", "all-lines", 1.3, 0.55)]
    assert verdicts[(closed, "G9.omega", "all-lines", 1.3, 0.55)]
    assert verdicts[(open_, "G9.omega", "trajectory", 15.5, 0.3)]
    assert verdicts[(open_, "G14.omega", "trajectory", 15.5, 0.45)]
    assert verdicts[(closed, "G14.omega", "trajectory", 15.5, 0.45)]
    assert verdicts[(open_, "G14.omega", "line-8-9-out", 15.5, 0.45)]
    assert not verdicts[(closed, "G9.omega", "all-lines", 1.3, 0.3)]
    assert not verdicts[(closed, "G9.omega", "trajectory", 15.5, 0.3)]
    assert not verdicts[(closed, "G14.omega", "trajectory", 20.0, 0.45)]
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "| closed loop (full) | line 8-9 trip | G9.omega | 15.5-35 |" in report
    assert ("| open loop | line 8-9 trip | G14.omega with G13.omega, G15.omega, G16.omega | "
            "20-35 |") in report
    assert (out / "time-G9-omega.png").exists()


@pytest.mark.slow
def test_39_bus_coordinated_line_1_39_trip_against_the_linear_model(tmp_path):
    """docs/pst-cases.md section 9: the coordinated PSSs (G9, G7, G3) in nonlinear simulations
    of the trip of line 1-39 from all lines, open and closed loop, the plant with its
    turbine-governors, 30 s. Computed here as in the 68-bus test above: the linear prediction
    (a separate linearisation at line-1-39-out, or on the trajectory by central differences,
    the controller file closed around it, numpy eigenvalues) and the identified mode nearest
    to it (the matrix pencil above). The documented outcome: both runs complete the 30 s; the
    local 0.9-1.0 Hz mode (G1's speed) agrees within half a point in open and closed loop, on
    both linear models; G10's slow swing is identified more damped than predicted (its least
    damped linear mode: open loop by more than half a point, closed loop by 0.3-2 points),
    the closed loop's at least at the design's 5 %; the closed loop linearised on the
    trajectory is stable in the swing's band."""
    from tcscframe import api

    out = tmp_path / "out"
    runs, loaded, plant, controllers, points = _ring_down_case(
        "pst-39bus-coordinated-ringdown.yaml", "pst-39bus-coordinated-pss.npz", out)
    arrays = np.load(out / "simulations.npz")
    assert all(arrays[f"run{k}_t"][-1] == pytest.approx(30.0) for k in range(2))
    _, model = api.linearise(plant, points["line-1-39-out"])
    poles = {label: _closed_loop_poles(model, k) for label, k in controllers.items()}
    found, trajectory = {}, {}
    for label, ring, mode, mine, nearest, ev in _compared_modes(
            out, runs, plant, points["all-lines"], controllers,
            lambda label, point: poles[label], lines_out=("1-39",)):
        if ring["operating_point"] == "trajectory":
            trajectory[label] = ev
        if nearest is None:
            continue
        key = (label, ring["signal"], ring["operating_point"])
        paired = abs(nearest - mine) <= 0.1 * abs(mine)
        identified = -nearest.real / abs(nearest)
        found.setdefault(key, []).append(
            (-mine.real / abs(mine), 100 * (identified + mine.real / abs(mine)) if paired
             else None, identified))
    open_, closed = "open loop", "closed loop (full)"
    for label in (open_, closed):
        for point in ("line-1-39-out", "trajectory"):
            local = found[(label, "G1.omega", point)]
            assert local and all(d is not None and abs(d) <= 0.5 for _, d, _ in local), found
            # G10's least damped linear mode in 0.3-0.45 Hz, and its identified partner
            _, d, identified = min(found[(label, "G10.omega", point)])
            assert d is not None, found
            if label == open_:
                assert d > 0.5, found
            else:
                assert 0.3 < d < 2.0 and identified >= 0.05, found
    # the closed loop linearised on the trajectory is stable in the swing's band
    ev = trajectory[closed]
    band = ev[(ev.imag > 2 * np.pi * 0.3) & (ev.imag < 2 * np.pi * 0.45)]
    assert band.size and np.all(band.real < 0), band / (2 * np.pi)
