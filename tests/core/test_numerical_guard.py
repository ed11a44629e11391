"""``numerical_guard``: a numerical failure on the data is a NumericalError (exit 4, one line
naming the stage); a bug — a ValueError raised by our own code — keeps its traceback and exits
1 as an internal error (docs/guarantees.md)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import tcscframe.pipeline as pipeline
from tcscframe.cli import main
from tcscframe.errors import NumericalError, PluginError
from tcscframe.modelio import write_model
from tcscframe.pipeline import numerical_guard
from tcscframe.testing.synthetic import synthetic_polytope


def _singular():
    return np.linalg.inv(np.zeros((2, 2)))


def _overflow():
    with np.errstate(over="raise"):
        return np.exp(np.array([1000.0]))


def _non_finite_to_scipy():
    return scipy.linalg.eigvals(np.array([[np.inf, 0.0], [0.0, 1.0]]))


def _non_finite_model():
    from tcscframe.types import LinearModel

    return LinearModel(np.array([[np.nan]]), np.ones((1, 1)), np.ones((1, 1)), name="absurd")


@pytest.mark.parametrize("stage, cause", [(_singular, np.linalg.LinAlgError),
                                          (_overflow, FloatingPointError),
                                          (_non_finite_to_scipy, ValueError),
                                          (_non_finite_model, ValueError)])
def test_numerical_failures_become_one_numerical_error(stage, cause, monkeypatch):
    monkeypatch.delenv(pipeline.DEBUG_ENV, raising=False)
    with pytest.raises(NumericalError, match="stage 'verify' failed numerically") as info:
        numerical_guard("verify", stage)
    assert isinstance(info.value.__cause__, cause)


def test_a_value_error_of_our_own_code_is_not_numerical(monkeypatch):
    monkeypatch.delenv(pipeline.DEBUG_ENV, raising=False)

    def wrong_call():
        raise ValueError("controller inputs ['y0'] not found among ['Ptie']")

    with pytest.raises(ValueError, match="not found among") as info:
        numerical_guard("verify", wrong_call)
    assert not isinstance(info.value, NumericalError)
    def plugin_error():
        raise PluginError("unknown reducer 'x'")

    with pytest.raises(PluginError):  # tcscframe's own errors pass unchanged
        numerical_guard("verify", plugin_error)


def test_a_bug_in_a_stage_is_an_internal_error_with_its_traceback(write_yaml, tmp_path, capsys,
                                                                 monkeypatch):
    for model in synthetic_polytope(n_states=3, n_vertices=2, seed=1):
        write_model(model, tmp_path / f"{model.name}.npz")
    path = write_yaml("""
        name: bug
        uncertainty: {name: statespace, parameters: {files: [vertex-1.npz, vertex-2.npz]}}
        controller: {factors: [{num: [1.0, 0.5], den: [1, 2]}], gain: 0.5}
        validation: {lmi: false, interior_samples: 3, specification: {min_damping_ratio: 0.05}}
        outputs: {figures: false, report: false}
        """)

    def buggy(*args, **kwargs):
        raise ValueError("a wrong call inside the uncertainty stage")

    monkeypatch.setattr(pipeline, "build_uncertainty", buggy)
    monkeypatch.delenv(pipeline.DEBUG_ENV, raising=False)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err
    assert "ValueError: a wrong call inside the uncertainty stage" in err
    assert "tcscframe: internal error" in err and "failed numerically" not in err
    assert not (tmp_path / "out").exists()
