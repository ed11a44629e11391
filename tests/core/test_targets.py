"""The engineer's specification (tcscframe.analysis.targets): target modes at their damping,
the others not made worse, on an analytic two-mode system with one mode no actuator reaches,
and the participation-based kinds of the 68-bus modes."""

import numpy as np
import pytest

from tcscframe.analysis import (EngineerSpecification, ModeSelector, ModeTarget,
                                check_specification, classify_modes)
from tcscframe.lti.loops import closed_loop
from tcscframe.types import LinearModel, Specification, damping_ratio
from support.results import read_result


def oscillator_block(f_hz, zeta):
    w = 2 * np.pi * f_hz
    return np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]])


def two_modes(reach_second=False):
    """Mode 1: 0.5 Hz at 2 %, driven and seen (velocity); mode 2: 0.8 Hz at 3 %, which the
    input does not reach (unless ``reach_second``: then the output is mode 2's velocity)."""
    A = np.zeros((4, 4))
    A[:2, :2], A[2:, 2:] = oscillator_block(0.5, 0.02), oscillator_block(0.8, 0.03)
    B = np.array([[0.0], [1.0], [0.0], [1.0 if reach_second else 0.0]])
    C = np.array([[0.0, 0.0, 0.0, 1.0]]) if reach_second else np.array([[0.0, 1.0, 0.0, 0.0]])
    return LinearModel(A, B, C, input_names=("u",), output_names=("y",), name="two-modes")


def lag_controller(gain):
    """``u = -gain * y`` through a 0.05 s lag (positive-feedback convention: Cc = -gain)."""
    return LinearModel(np.array([[-20.0]]), np.array([[20.0]]), np.array([[-gain]]),
                       input_names=("y",), output_names=("u",), name="lag")


SPEC = EngineerSpecification(targets=(ModeTarget(ModeSelector(band_hz=(0.4, 0.6)), 0.05),),
                             others_max_loss=0.005)


def mode_near(model, f_hz):
    lam = np.linalg.eigvals(model.A)
    lam = lam[lam.imag > 0]
    return lam[np.argmin(np.abs(lam.imag / (2 * np.pi) - f_hz))]


def test_the_target_is_met_and_the_unreachable_mode_is_reported_unchanged():
    plant = two_modes()
    loop = closed_loop(plant, lag_controller(0.6))
    # one region for every pole cannot be met: the unreachable mode stays at 3 %
    assert not Specification(0.05).contains(np.linalg.eigvals(loop.A))
    check = check_specification([plant], [loop], SPEC)
    assert check.passed, check.summary()
    target = next(v for v in check.verdicts if v.role == "target")
    other = next(v for v in check.verdicts if v.role == "other")
    # independent: the closed loop's eigenvalue near 0.5 Hz, and mode 2 exactly unchanged
    assert target.closed_loop_damping == pytest.approx(
        float(damping_ratio([mode_near(loop, 0.5)])[0]), abs=1e-12)
    assert target.closed_loop_damping >= 0.05 and target.open_loop_damping == \
        pytest.approx(0.02)
    assert other.frequency_hz == pytest.approx(0.8 * np.sqrt(1 - 0.03 ** 2))
    assert other.closed_loop == pytest.approx(mode_near(plant, 0.8), abs=1e-9)
    assert other.closed_loop_damping == pytest.approx(0.03, abs=1e-9)


def test_a_target_missed_fails_on_that_mode():
    plant = two_modes()
    check = check_specification([plant], [closed_loop(plant, lag_controller(0.05))], SPEC)
    assert not check.passed
    assert [v.role for v in check.verdicts if not v.passed] == ["target"]


def test_another_mode_made_worse_than_delta_fails():
    """Positive speed feedback on mode 2 takes damping from it: more than 0.5 points fails,
    less passes."""
    plant = two_modes(reach_second=True)
    for gain, ok in ((-0.02, True), (-0.1, False)):   # u = +|gain| * velocity of mode 2
        loop = closed_loop(plant, lag_controller(gain))
        zeta2 = float(damping_ratio([mode_near(loop, 0.8)])[0])
        spec = EngineerSpecification(targets=(ModeTarget(ModeSelector(band_hz=(0.4, 0.6)),
                                                         0.0),), others_max_loss=0.005)
        check = check_specification([plant], [loop], spec)
        other = next(v for v in check.verdicts if v.role == "other")
        assert other.closed_loop_damping == pytest.approx(zeta2, abs=1e-12)
        assert (0.03 - zeta2 <= 0.005) is ok and other.passed is ok


def test_the_68_bus_inter_area_modes_come_from_participation():
    """The small-signal 68-bus system has four inter-area modes between 0.35 and 0.8 Hz
    (Rogers, Power System Oscillations, 2000; cases/pst-68bus-open-loop.yaml); participation
    factors find those four (0.39 Hz included, which the speed-shape rule calls local-NETS),
    the 0.98 Hz mode local to NETS, and no exciter mode of the band."""
    import yaml

    from tcscframe import api

    case = yaml.safe_load(open("cases/pst-68bus-open-loop.yaml"))
    plant = api.plant(case["plant"]["name"], **case["plant"]["parameters"])
    _eq, model = api.linearise(plant, "base")
    modes = classify_modes(model, band_hz=(0.1, 1.0))
    inter = [m for m in modes if m.kind == "inter-area"]
    assert len([m for m in inter if 0.35 < m.frequency_hz < 0.8]) == 4
    assert not any(0.3 < m.frequency_hz < 0.32 for m in modes)   # the 43 % exciter mode
    assert any(abs(m.frequency_hz - 0.39) < 0.01 for m in inter)
    assert any(m.kind == "local-NETS" and abs(m.frequency_hz - 0.98) < 0.01 for m in modes)
    by_machine = [m for m in modes if ModeSelector(machines=("G9",)).selects(m)]
    assert by_machine and all("G9" in m.machines for m in by_machine)


def test_a_run_reports_the_engineer_specification_per_mode_class(tmp_path, write_yaml):
    """A given controller on the two-mode plant (statespace file, two load levels): one region
    for every pole is not met (the unreachable mode at 3 %), the engineer's specification is,
    in result.json and in the report."""
    import json

    from tcscframe.cli import main
    from tcscframe.modelio import write_model

    plant = two_modes()
    stiffer = plant.A.copy()
    stiffer[1, 0] *= 1.2                              # mode 1 at 0.55 Hz, still a target
    heavy = plant.replace(A=stiffer, name="heavy")
    files = [write_model(m, tmp_path / f"{m.name}.npz").name for m in (plant, heavy)]
    write_model(lag_controller(0.6), tmp_path / "K.npz")
    path = write_yaml(f"""
        name: targeted
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        controller: {{file: K.npz}}
        validation:
          specification: {{min_damping_ratio: 0.05}}
          lmi: false
          interior_samples: 5
          modes:
            targets: [{{band_hz: [0.4, 0.6], min_damping_ratio: 0.05}}]
            others_max_loss: 0.005
        outputs: {{figures: false}}
        """)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    entry = read_result(tmp_path / "out")[
        "verification"]["controllers"]["full"]
    assert entry["meets_specification"] is False
    check = entry["engineer_specification"]
    assert check["passed"] is True
    assert check["by_role"]["target"]["min_damping_ratio"] >= 0.05
    assert check["by_role"]["other"]["min_damping_ratio"] == pytest.approx(0.03, abs=1e-9)
    assert {m["point"] for m in check["modes"]} == {"two-modes", "heavy"}
    report = (tmp_path / "out" / "report.md").read_text()
    assert "Engineer's specification, full controller: **met**" in report
