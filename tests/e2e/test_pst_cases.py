"""The PST cases end to end (``tcscframe run``), and the linear 68-bus model against a
nonlinear simulation of a small disturbance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tcscframe.cli import main
from tcscframe.types import Event, OperatingPoint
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
