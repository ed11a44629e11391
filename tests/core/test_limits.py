"""Bounded work: a run whose expensive steps would exceed the experiment's ``limits:`` is
refused before the work, saying what it would cost; ``--limit`` raises a limit for one run;
``max_wall_time`` stops a plain experiment in any stage."""

from __future__ import annotations

import time

import numpy as np
import pytest
import yaml

from tcscframe.cli import main
from tcscframe.modelio import write_model
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.types import LinearModel


def _controller(order: int, model) -> LinearModel:
    """A stable controller of ``order`` states with the plant's signals (swapped)."""
    rng = np.random.default_rng(0)
    A = -np.diag(1.0 + rng.random(order))
    return LinearModel(A, rng.standard_normal((order, 1)) * 0.01,
                       rng.standard_normal((1, order)) * 0.01, np.zeros((1, 1)),
                       input_names=model.output_names, output_names=model.input_names,
                       name="given")


@pytest.fixture()
def given(tmp_path):
    models = synthetic_polytope(n_states=3, n_vertices=2, seed=1)
    for model in models:
        write_model(model, tmp_path / f"{model.name}.npz")

    def write(order: int, **sections):
        write_model(_controller(order, models[0]), tmp_path / "K.npz")
        document = {"name": "given", "uncertainty": {"name": "statespace", "parameters": {
            "files": [f"{m.name}.npz" for m in models]}},
            "controller": {"file": "K.npz"},
            "validation": {"lmi": True, "interior_samples": 0,
                           "specification": {"min_damping_ratio": 0.0}},
            "outputs": {"figures": False, "report": False, "controller_formats": ["npz"]},
            **sections}
        path = tmp_path / "given.yaml"
        path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
        return path
    return write


def _error_lines(capsys):
    return [line for line in capsys.readouterr().err.splitlines() if not line.startswith("[")]


def test_an_lmi_beyond_the_limit_is_refused_before_it_is_solved(given, tmp_path, capsys):
    """What was seen: a given controller of order 300 with ``lmi: true`` ran for 580 s (75 s
    per interior-point iteration, 1.46 GB) with no warning. Order 250 on a 3-state plant: the
    modal certificate's region blocks have 2 * 253 = 506 rows > 500."""
    path = given(250)
    started = time.perf_counter()
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert time.perf_counter() - started < 60
    [line] = _error_lines(capsys)
    assert "506 x 506 block" in line and "flops per interior-point iteration" in line
    assert "--limit lmi_block_size=" in line
    assert not (tmp_path / "out").exists()


def test_too_many_unknowns_are_refused_as_they_are_declared():
    from tcscframe.limits import Limits, WorkLimitError, applied
    from tcscframe.lmi.problem import LmiProblem

    with applied(Limits(lmi_unknowns=20_000)):
        problem = LmiProblem("dense")
        started = time.perf_counter()
        with pytest.raises(WorkLimitError, match="20706 scalar unknowns.*3.4 GB"):
            problem.symmetric("P", 203)  # 203 * 204 / 2
        assert time.perf_counter() - started < 1 and problem.n_unknowns == 0


def test_the_limit_is_raised_in_the_experiment_or_with_a_flag(given, tmp_path, capsys):
    path = given(2, limits={"lmi_unknowns": 10})  # (3+2)(3+2+1)/2 = 15 > 10
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "15 scalar unknowns" in _error_lines(capsys)[0]
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--limit",
                 "lmi_unknowns=1000"]) == 0
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--limit",
                 "lmi_unknown=1000"]) == 2  # a misspelt limit is named
    assert "lmi_unknown" in _error_lines(capsys)[-1]


def test_max_wall_time_stops_a_plain_experiment(given, tmp_path, capsys, monkeypatch):
    """``limits.max_wall_time`` holds for every stage of a plain experiment (not only study
    combinations): a stage that would run for 60 s is stopped, nothing is written."""
    import tcscframe.run.uncertainty as uncertainty

    def slow(*args, **kwargs):
        time.sleep(60)
    monkeypatch.setattr("tcscframe.pipeline.build_uncertainty", slow)
    path = given(2, limits={"max_wall_time": 1.0})
    started = time.perf_counter()
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    assert time.perf_counter() - started < 20
    [line] = _error_lines(capsys)
    assert "stopped after 1 s (limits.max_wall_time) in stage 'uncertainty'" in line
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
    assert not (tmp_path / "out").exists()
    del uncertainty


def test_a_simulation_beyond_the_limit_is_refused_before_any_work(tmp_path, capsys):
    """A nonlinear simulation of 10^5 s at the default 0.01 s output step is 10^7 steps: it
    is refused before the plant is even linearised, with the count the simulator gives."""
    from conftest import REPO

    document = yaml.safe_load((REPO / "cases" / "kundur-tcsc-2007-published.yaml").read_text())
    document["simulation"]["duration"] = 1e5
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    started = time.perf_counter()
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert time.perf_counter() - started < 30
    [line] = _error_lines(capsys)
    assert "10000001 time steps" in line and "--limit simulation_steps=" in line
    assert not (tmp_path / "out").exists()


def test_validate_refuses_known_sizes_at_the_line_of_their_field(tmp_path, capsys):
    """The sizes the file alone gives (a map's points from its axes, a simulation's steps from
    its duration and step) are refused by ``validate`` with the message ``run`` gives, at the
    YAML line of ``maps`` / ``simulation.duration``, exit 2; the experiment's own ``limits:``
    section lets them through."""
    from conftest import REPO

    document = yaml.safe_load((REPO / "cases" / "kundur-tcsc-2007-published.yaml").read_text())
    document["simulation"]["duration"] = 1e5
    document["maps"] = [{"name": "loads", "grid": {
        "L7": {"set": ["loads.L7.p", "loads.L7.q"], "from": 0.9, "to": 1.1, "num": 200,
               "unset": 1.0},
        "L9": {"set": ["loads.L9.p", "loads.L9.q"], "from": 0.9, "to": 1.1, "num": 51,
               "unset": 1.0}}}]
    path = tmp_path / "big.yaml"
    text = yaml.safe_dump(document, sort_keys=False)
    path.write_text(text, encoding="utf-8")
    rows = text.splitlines()
    maps_line = rows.index("maps:") + 1
    duration_line = rows.index("  duration: 100000.0") + 1
    started = time.perf_counter()
    assert main(["validate", str(path)]) == 2
    assert time.perf_counter() - started < 10
    lines = _error_lines(capsys)
    assert len(lines) == 2
    assert lines[0].startswith(f"{path}:{duration_line}: simulation.duration: a simulation of")
    assert "10000001 time steps" in lines[0] and "--limit simulation_steps=" in lines[0]
    assert lines[1].startswith(f"{path}:{maps_line}: maps: the robustness maps")
    assert "10200 operating points" in lines[1] and "--limit map_points=" in lines[1]
    document["limits"] = {"map_points": 10200, "simulation_steps": 10000001}
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    assert main(["validate", str(path)]) == 0
    document["limits"] = {"map_points": 10199, "simulation_steps": 10000001}
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    assert main(["validate", str(path)]) == 2
    [line] = _error_lines(capsys)
    assert "10200 operating points" in line
