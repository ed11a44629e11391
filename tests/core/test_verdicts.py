"""Verdicts that keep what works: a controller that meets the specification at every checked
model by exact eigenvalues but has no LMI certificate is returned with that verdict, never
discarded, and no certificate test runs twice."""

import numpy as np
import pytest

from tcscframe.lti.polytope import VertexPolytope
from tcscframe.reduction.reduced_design import (VERDICT_UNCERTIFIED, reduce_then_design)
from tcscframe.types import DesignResult, LinearModel, Specification, damping_ratio
from tcscframe.lti.loops import closed_loop


class Hull(VertexPolytope):
    name = "hull"

    def _load_vertices(self):
        return list(self._input_models)


def no_common_lyapunov_vertices(a=100.0, eps=0.1):
    """Two lightly damped oscillators whose ellipses are turned 90 degrees apart: every convex
    combination has eigenvalues ``-eps +- j w`` (``w`` <= 50.5: damping >= 0.198 %), but ``A1 A2`` has negative
    real eigenvalues, so no common quadratic Lyapunov function exists (Shorten & Narendra
    2003): no quadratic certificate for any region, whatever the solver."""
    blocks = (np.array([[-eps, 1.0], [-a, -eps]]), np.array([[-eps, a], [-1.0, -eps]]))
    assert np.any(np.linalg.eigvals(blocks[0] @ blocks[1]).real < 0)
    models = []
    for k, block in enumerate(blocks):
        A = np.zeros((3, 3))
        A[:2, :2], A[2, 2] = block, -5.0
        models.append(LinearModel(A, np.array([[0.0], [1.0], [1.0]]),
                                  np.array([[1.0, 0.0, 1.0]]), input_names=("u",),
                                  output_names=("y",), name=f"vertex-{k + 1}"))
    return models


def test_an_uncertified_controller_meeting_the_specification_is_kept(registry, monkeypatch):
    from tcscframe.analysis import modal_lmi, verification

    calls = []
    modal, dense = modal_lmi.modal_certificate, verification.quadratic_certificate

    def counted_modal(*args, structure="blocks", **kwargs):
        calls.append(f"modal-{structure}")
        return modal(*args, structure=structure, **kwargs)

    def counted_dense(*args, **kwargs):
        calls.append("balanced")
        return dense(*args, **kwargs)

    monkeypatch.setattr(modal_lmi, "modal_certificate", counted_modal)
    monkeypatch.setattr(verification, "quadratic_certificate", counted_dense)
    models = no_common_lyapunov_vertices()
    spec = Specification(0.0015)
    controller = LinearModel(np.array([[-1.0]]), np.zeros((1, 1)), np.zeros((1, 1)),
                             input_names=("y",), output_names=("u",), name="given")

    def design(_models, specification):
        return DesignResult("given", specification, controller, None, (), "feasible", "given")

    result = reduce_then_design(design, Hull(models=models), spec,
                                registry.create_backend("auto"), order=2,
                                interior_samples=30, seed=1)
    assert result.status == "feasible" and result.controller is not None, result.message
    assert not result.certificate.feasible
    assert result.diagnostics["verdict"] == VERDICT_UNCERTIFIED
    assert result.diagnostics["certified"] is False
    assert "meets the specification at 32 models (2 vertices, 30 interior samples)" in \
        result.message and "no LMI certificate" in result.message
    # independent check of the verdict: every vertex's closed loop is in the region
    for model in models:
        poles = np.linalg.eigvals(closed_loop(model, result.controller).A)
        assert np.min(damping_ratio(poles)) >= 0.0015
    # every certificate test ran once: the structured modal one, then the two dense ones
    assert sorted(calls) == ["balanced", "modal-blocks", "modal-full"]


def test_a_controller_missing_the_specification_is_still_refused(registry):
    models = no_common_lyapunov_vertices()
    controller = LinearModel(np.array([[-1.0]]), np.zeros((1, 1)), np.zeros((1, 1)),
                             input_names=("y",), output_names=("u",), name="given")

    def design(_models, specification):
        return DesignResult("given", specification, controller, None, (), "feasible", "given")

    result = reduce_then_design(design, Hull(models=models), Specification(0.02),
                                registry.create_backend("auto"), order=2,
                                interior_samples=5)
    assert result.controller is None and result.status == "infeasible"
    assert "misses the specification" in result.message
    assert result.diagnostics["uncertified_min_damping_ratio"] == pytest.approx(0.002, abs=2e-4)
