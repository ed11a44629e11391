"""Controller reduction that keeps the engineer's specification: the smallest order whose
reduced controller still meets it at every model by exact eigenvalues, or what the best order
loses (which modes, by how much) when none does.

The plant has two reachable modes (0.5 and 0.8 Hz at 2 %, targets at 5 %); the controller is
three band-pass filters (0.5 Hz strong, 0.8 Hz weak, 2 Hz negligible), 6 states. Balanced
truncation drops the weak 0.8 Hz filter before it drops the negligible one's last state, so
the naive smallest orders keep the 0.5 Hz mode and lose the 0.8 Hz one."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.analysis import (EngineerSpecification, ModeSelector, ModeTarget,
                                check_specification)
from tcscframe.lti.loops import closed_loop
from tcscframe.reduction import select_order, specification_criterion
from tcscframe.reduction.core import ReducedControllerWarning
from tcscframe.types import LinearModel

from test_targets import oscillator_block, mode_near

SPEC = EngineerSpecification((ModeTarget(ModeSelector(band_hz=(0.4, 0.9)), 0.05),))


def plant(stiffness=1.0, name="two-reachable"):
    A = np.zeros((4, 4))
    A[:2, :2], A[2:, 2:] = oscillator_block(0.5, 0.02), oscillator_block(0.8, 0.02)
    A[1, 0] *= stiffness
    return LinearModel(A, [[0.0], [1.0], [0.0], [1.0]], [[0.0, 1.0, 0.0, 1.0]],
                       input_names=("u",), output_names=("y",), name=name)


def bandpass_controller():
    """``-sum g 2 z w s / (s^2 + 2 z w s + w^2)`` (velocity feedback near each frequency)."""
    blocks, Bs, Cs = [], [], []
    for f, g, z in ((0.5, 1.0, 0.1), (0.8, 0.3, 0.1), (2.0, 1e-3, 0.5)):
        w = 2 * np.pi * f
        blocks.append(np.array([[0.0, 1.0], [-w * w, -2 * z * w]]))
        Bs.append([[0.0], [1.0]])
        Cs.append([[0.0, -g * 2 * z * w]])
    A = np.zeros((6, 6))
    for k, block in enumerate(blocks):
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = block
    return LinearModel(A, np.vstack(Bs), np.hstack(Cs), input_names=("y",),
                       output_names=("u",), name="K")


def test_the_smallest_order_that_keeps_the_specification_is_chosen(registry):
    plants = [plant(), plant(1.05, "stiffer")]
    controller = bandpass_controller()
    criterion = specification_criterion(plants, SPEC)
    assert criterion(controller).meets_specification        # the full controller meets it
    reducer = registry.create("reducer", "balanced-truncation")
    selection = select_order(reducer, controller, [2, 3, 4, 5], criterion)
    assert selection.order == 4
    trace = selection.trace()
    naive = trace["candidates"][0]
    assert naive["order"] == 2 and naive["passed"] is False
    # independent: the order-2 reduction's closed loop, by numpy, leaves the 0.8 Hz mode
    # below 5 %; the chosen one has both modes at 5 % or more
    reduced2 = reducer.reduce(controller, 2).controller
    loop = closed_loop(plants[0], reduced2)
    zeta_08 = -mode_near(loop, 0.8).real / abs(mode_near(loop, 0.8))
    assert zeta_08 < 0.05
    lost = {(r["point"], round(r["frequency_hz"], 1)) for r in naive["lost"]}
    assert ("two-reachable", 0.8) in lost
    row = next(r for r in naive["lost"] if r["point"] == "two-reachable" and
               round(r["frequency_hz"], 1) == 0.8)
    assert row["damping_ratio"] == pytest.approx(zeta_08, abs=1e-9)
    assert row["short_by_points"] == pytest.approx(100 * (0.05 - zeta_08), abs=1e-7)
    chosen = selection.result.controller
    assert chosen.order == 4
    check = check_specification(plants, [closed_loop(p, chosen) for p in plants], SPEC)
    assert check.passed and trace["candidates"][-1]["lost"] == []


def test_when_no_order_keeps_it_the_record_says_what_is_lost(registry):
    plants = [plant()]
    reducer = registry.create("reducer", "balanced-truncation")
    with pytest.warns(ReducedControllerWarning, match="it loses"):
        selection = select_order(reducer, bandpass_controller(), [2, 3],
                                 specification_criterion(plants, SPEC))
    assert selection.order is None
    assert "at order 3 it loses two-reachable: target 0.8" in selection.message
    assert "points short" in selection.message


def test_a_run_selects_the_order_that_keeps_the_specification(tmp_path, write_yaml):
    import json

    from tcscframe.cli import main
    from tcscframe.modelio import write_model

    files = [write_model(m, tmp_path / f"{m.name}.npz").name
             for m in (plant(), plant(1.05, "stiffer"))]
    write_model(bandpass_controller(), tmp_path / "K.npz")
    path = write_yaml(f"""
        name: reduction-keeps-the-specification
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        controller: {{file: K.npz}}
        reduction:
          name: balanced-truncation
          selection: {{orders: [2, 3, 4, 5], criterion: engineer-specification}}
        validation:
          specification: {{min_damping_ratio: 0.0}}
          lmi: false
          interior_samples: 0
          modes:
            targets: [{{band_hz: [0.4, 0.9], min_damping_ratio: 0.05}}]
        outputs: {{figures: false}}
        """)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    record = json.loads((tmp_path / "out" / "result.json").read_text())
    assert record["reduction"]["order"] == 4
    selection = record["order_selection"]
    assert selection["selected_order"] == 4
    assert [c["passed"] for c in selection["candidates"]] == [False, False, True]
    assert record["verification"]["controllers"]["reduced"]["engineer_specification"][
        "passed"] is True
    report = (tmp_path / "out" / "report.md").read_text()
    assert "keeps the engineer's specification" in report


def test_the_criterion_needs_validation_modes(tmp_path, write_yaml, capsys):
    from tcscframe.cli import main

    path = write_yaml("""
        name: no-modes
        uncertainty: {name: statespace, parameters: {files: [a.npz]}}
        controller: {file: K.npz}
        reduction:
          name: balanced-truncation
          selection: {orders: [2], criterion: engineer-specification}
        validation: {specification: {min_damping_ratio: 0.0}}
        """)
    assert main(["validate", str(path)]) != 0
    assert "validation.modes" in capsys.readouterr().err
