"""The ``coordinated`` synthesiser: several devices designed together for the engineer's
specification. Every verdict is recomputed here with numpy eigenvalues of closed loops built in
the test, not with the synthesiser's own helpers."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.analysis.targets import EngineerSpecification, ModeSelector, ModeTarget
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.types import LinearModel, Specification

alternatives = pytest.importorskip("tcscframe_alternatives")
from tcscframe_alternatives.coordinated import Coordinated  # noqa: E402
from tcscframe_alternatives.structure import (Block, LeadLagForm,  # noqa: E402
                                              StateSpaceForm, Structure)


class Hull(VertexPolytope):
    name = "test-hull"


def two_machines(coupling: float, name: str) -> LinearModel:
    """Two oscillators (0.5 Hz at 1 %, 0.9 Hz at 2 %), each driven by its own input and
    measured by its own velocity output, coupled through their positions: device 1 reaches
    mostly mode 1, device 2 mostly mode 2."""
    w1, w2 = 2 * np.pi * 0.5, 2 * np.pi * 0.9
    A = np.array([[0, 1, 0, 0],
                  [-w1 ** 2, -2 * 0.01 * w1, coupling, 0],
                  [0, 0, 0, 1],
                  [coupling, 0, -w2 ** 2, -2 * 0.02 * w2]], float)
    B = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], float)
    C = np.array([[0, 1, 0, 0], [0, 0, 0, 1]], float)
    return LinearModel(A, B, C, name=name, input_names=("D1.u", "D2.u"),
                       output_names=("D1.y", "D2.y"), state_names=("x1", "v1", "x2", "v2"))


def closed_loop_poles(model: LinearModel, controller: LinearModel) -> np.ndarray:
    """Eigenvalues of ``x' = A x + B u, u = Cc xc + Dc y, xc' = Ac xc + Bc y`` (``y = C x``),
    written out here for the test."""
    rows = [model.output_names.index(n) for n in controller.input_names]
    cols = [model.input_names.index(n) for n in controller.output_names]
    B, C = model.B[:, cols], model.C[rows, :]
    A_cl = np.block([[model.A + B @ controller.D @ C, B @ controller.C],
                     [controller.B @ C, controller.A]])
    return np.linalg.eigvals(A_cl)


def min_damping(poles) -> float:
    """Smallest ``-Re(s)/|s|`` over every pole (1 for a real stable pole)."""
    return float(np.min(-poles.real / np.abs(poles)))


TARGETS = EngineerSpecification((ModeTarget(ModeSelector((0.3, 1.2)), 0.08),),
                                others_max_loss=0.005, band_hz=(0.1, 2.5))
DEVICES = [{"input": "D1.y", "output": "D1.u"}, {"input": "D2.y", "output": "D2.u"}]


def polytope():
    return Hull(models=[two_machines(0.4, "weak"), two_machines(1.2, "strong")])


def test_decentralised_lead_lag_keeps_its_block_structure_and_meets_the_target():
    synthesiser = Coordinated(Coordinated.Parameters(
        devices=DEVICES, block={"stages": 1, "max_peak_gain": 20.0}, max_iterations=60))
    result = synthesiser.synthesise(polytope(), Specification(0.05), None, modes=TARGETS)
    assert result.feasible, result.message
    K = result.controller
    assert K.order == 4  # two blocks of washout + one stage
    i1, i2 = K.input_names.index("D1.y"), K.input_names.index("D2.y")
    o1, o2 = K.output_names.index("D1.u"), K.output_names.index("D2.u")
    # block 1 owns states 0-1, block 2 states 2-3: every cross entry is exactly zero
    assert np.all(K.A[:2, 2:] == 0) and np.all(K.A[2:, :2] == 0)
    assert np.all(K.B[:2, i2] == 0) and np.all(K.B[2:, i1] == 0)
    assert np.all(K.C[o1, 2:] == 0) and np.all(K.C[o2, :2] == 0)
    assert K.D[o1, i2] == 0 and K.D[o2, i1] == 0
    for model in polytope().vertices():
        poles = closed_loop_poles(model, K)
        assert np.all(poles.real < 0)
        assert min_damping(poles) >= 0.08
    # washout: zero DC gain; stable controller; the peak-gain bound holds on a dense grid
    assert np.allclose(K.D - K.C @ np.linalg.solve(K.A, K.B), 0, atol=1e-12)
    assert np.all(np.linalg.eigvals(K.A).real < 0)
    w = np.geomspace(1e-3, 1e4, 3000)
    for o, i, label in ((o1, i1, "D1.u"), (o2, i2, "D2.u")):
        gains = [abs((K.C[o] @ np.linalg.solve(1j * x * np.eye(K.order) - K.A, K.B[:, i]))
                     + K.D[o, i]) for x in w]
        assert max(gains) <= result.diagnostics["peak_gain_bounds"][label] * (1 + 1e-9)
        assert result.diagnostics["peak_gain_bounds"][label] <= 20.0


def test_wide_area_state_space_block_meets_the_target():
    synthesiser = Coordinated(Coordinated.Parameters(
        devices=DEVICES, structure="wide-area", block={"form": "state-space", "order": 4},
        max_iterations=80))
    result = synthesiser.synthesise(polytope(), Specification(0.05), None, modes=TARGETS)
    assert result.feasible, result.message
    K = result.controller
    assert K.order == 4 and K.n_inputs == 2 and K.n_outputs == 2
    assert np.allclose(K.D - K.C @ np.linalg.solve(K.A, K.B), 0, atol=1e-9)
    assert np.all(np.linalg.eigvals(K.A).real < 0)
    for model in polytope().vertices():
        poles = closed_loop_poles(model, K)
        assert np.all(poles.real < 0)
        assert min_damping(poles) >= 0.08


def test_successive_halving_refines_two_starts_and_polishes_one():
    """Three starts, ``refine_starts: 2``, ``polish_starts: 1``: two starts get the sharper
    L-BFGS run, one of them the bundle polish, and that one is the design's, with a margin at
    least every other start's; the evaluations of the runs add up to at most the design's."""
    synthesiser = Coordinated(Coordinated.Parameters(
        devices=DEVICES, block={"stages": 1, "max_peak_gain": 20.0}, max_iterations=30,
        random_starts=2, polish_iterations=10, refine_starts=2, polish_starts=1))
    result = synthesiser.synthesise(polytope(), Specification(0.05), None, modes=TARGETS)
    runs = result.diagnostics["runs"]
    refined = [r for r in runs if "; " in r["stop"]]
    polished = [r for r in runs if "bundle polish" in r["stop"]]
    assert len(runs) == 3 and len(refined) == 2 and len(polished) == 1
    assert polished[0] in refined
    assert result.diagnostics["chosen_start"] == polished[0]["start"]
    others = [r["margin"] for r in runs if r is not polished[0]]
    assert polished[0]["margin"] >= max(others)
    starts = sum(r["evaluations"] for r in runs)
    assert 0 < starts <= result.diagnostics["evaluations"]


def test_a_run_stopped_by_its_wall_time_records_the_iterations_it_completed(monkeypatch):
    """The clock of the synthesiser jumps past its wall time at the 5th merit evaluation, in
    the first L-BFGS run: the run records the iterations it completed (not 0) and ends at their
    last iterate, which scipy's own L-BFGS-B stopped at that many iterations reproduces."""
    import time
    import types

    from scipy.optimize import minimize

    import tcscframe_alternatives.coordinated as coordinated

    offset, calls = [0.0], []
    monkeypatch.setattr(coordinated, "time", types.SimpleNamespace(
        perf_counter=lambda: time.perf_counter() + offset[0]))
    merit = coordinated.smooth_merit

    def counted_merit(problem, theta, *args):
        calls.append((problem, np.array(theta, float), args))
        if len(calls) == 5:
            offset[0] = 1e6
        return merit(problem, theta, *args)

    monkeypatch.setattr(coordinated, "smooth_merit", counted_merit)
    synthesiser = Coordinated(Coordinated.Parameters(
        devices=DEVICES, block={"stages": 1, "max_peak_gain": 20.0}, max_iterations=60,
        refine_starts=1, polish_iterations=0))
    result = synthesiser.synthesise(polytope(), Specification(0.05), None, modes=TARGETS)
    (run,) = result.diagnostics["runs"]
    assert run["stop"] == "wall-time limit; wall-time limit"
    assert 1 <= run["iterations"] < 5 and run["evaluations"] >= 5
    assert result.diagnostics["deterministic"] is False
    problem, theta0, args = calls[0]
    reference = minimize(lambda x: merit(problem, x, *args), theta0, jac=True,
                         method="L-BFGS-B", options={"maxiter": run["iterations"]})
    assert reference.nit == run["iterations"]
    assert run["margin"] == pytest.approx(problem.evaluate(reference.x).objective, rel=1e-9,
                                          abs=1e-12)


def test_an_unreachable_target_gives_no_controller_and_says_which_mode():
    """Device 2 alone, no coupling: mode 1 cannot move, its 1 % stays below the 8 % asked."""
    models = [two_machines(0.0, "decoupled")]
    synthesiser = Coordinated(Coordinated.Parameters(devices=DEVICES[1:], max_iterations=20))
    result = synthesiser.synthesise(Hull(models=models), Specification(0.05), None, modes=TARGETS)
    assert not result.feasible and result.controller is None
    assert "0.500 Hz" in result.message and "needs 8.00%" in result.message


def test_lead_lag_block_realises_its_transfer_function():
    """Against the product of the factors evaluated directly."""
    form = LeadLagForm(stages=2, washout_time_constant_s=10.0, max_peak_gain=30.0)
    theta = np.array([0.3, 0.2, 0.5, -0.4, -0.7])
    gain, t1, t2 = form.values(theta)
    A, B, C, D = form.matrices(theta, 1, 1)
    for w in (0.1, 1.0, 10.0):
        s = 1j * w
        got = (C @ np.linalg.solve(s * np.eye(3) - A, B) + D)[0, 0]
        want = gain * 10 * s / (1 + 10 * s) * np.prod([(1 + s * a) / (1 + s * b)
                                                       for a, b in zip(t1, t2)])
        assert abs(got - want) <= 1e-12 * abs(want)
    assert np.allclose(form.parameters_for(gain, t1, t2), theta)


def test_structure_jacobian_matches_central_differences():
    structure = Structure((Block(("a",), ("u",), LeadLagForm(stages=1)),
                           Block(("b",), ("v",), StateSpaceForm(3)),
                           Block(("a", "b"), ("w",), StateSpaceForm(4))))
    theta = np.random.default_rng(0).standard_normal(structure.size)
    J = structure.jacobian(theta)
    h = 1e-6
    fd = np.array([(structure.vector(theta + h * e) - structure.vector(theta - h * e)) / (2 * h)
                   for e in np.eye(theta.size)]).T
    assert np.allclose(J, fd, atol=1e-7)


def test_left_vectors_are_left_eigenvectors_normalised_against_the_right_ones():
    """``w_j^H A = lambda_j w_j^H`` and ``w_j^H v_j = 1`` for the columns asked, zero
    elsewhere."""
    from tcscframe_alternatives.targeted import left_vectors

    A = np.random.default_rng(1).standard_normal((12, 12))
    lam, right = np.linalg.eig(A)
    picked = [0, 3, 7]
    left = left_vectors(right, picked)
    for j in picked:
        w = left[:, j]
        assert np.allclose(w.conj() @ A, lam[j] * w.conj(), atol=1e-10)
        assert abs(np.vdot(w, right[:, j]) - 1) < 1e-10
    assert not np.any(np.delete(left, picked, axis=1))


def test_wide_area_needs_a_state_space_block():
    with pytest.raises(ValueError, match="state-space"):
        Coordinated.Parameters(devices=DEVICES, structure="wide-area")
    with pytest.raises(ValueError, match="same plant input"):
        Coordinated.Parameters(devices=[DEVICES[0], DEVICES[0]])


def test_a_wrong_field_in_the_yaml_names_the_file_line_and_field(tmp_path, capsys):
    from pathlib import Path

    from tcscframe.cli import main

    case = Path(__file__).resolve().parents[2] / "cases" / "pst-68bus-coordinated-damping.yaml"
    text = case.read_text(encoding="utf-8")
    assert "structure: decentralised" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("structure: decentralised", "structure: central"),
                   encoding="utf-8")
    assert main(["validate", str(bad)]) == 2
    line = next(i for i, row in enumerate(text.splitlines(), 1) if "structure: decentralised"
                in row)
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{bad}:{line}: synthesis.parameters.structure: Input should be "
                   "'decentralised' or 'wide-area'"]
