"""Verdicts that keep what works: a controller that meets the specification at every checked
model by exact eigenvalues but has no LMI certificate is returned with that verdict, never
discarded, and no certificate test runs twice."""

import numpy as np
import pytest

from tcscframe.lti.polytope import VertexPolytope
from tcscframe.reduction.reduced_design import (VERDICT_UNCERTIFIED, reduce_then_design)
from tcscframe.types import DesignResult, LinearModel, Specification, damping_ratio
from tcscframe.lti.loops import closed_loop
from support.results import read_result


class Hull(VertexPolytope):
    name = "hull"

    def _load_vertices(self):
        return list(self._input_models)


def no_common_lyapunov_vertices(a=100.0, eps=0.1):
    """Two lightly damped oscillators whose ellipses are turned 90 degrees apart: every convex
    combination has eigenvalues ``-eps +- j w`` (``w`` <= 50.5: damping >= 0.198 %), but
    ``A1 A2`` has negative real eigenvalues, so no common quadratic Lyapunov function exists
    (Shorten & Narendra 2003): no quadratic certificate for any region, whatever the solver."""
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

    calls, backends = [], []
    modal, dense = modal_lmi.modal_certificate, verification.quadratic_certificate

    def counted_modal(*args, structure="blocks", **kwargs):
        calls.append(f"modal-{structure}")
        backends.append(args[2])
        return modal(*args, structure=structure, **kwargs)

    def counted_dense(*args, **kwargs):
        calls.append("balanced")
        backends.append(args[2])
        return dense(*args, **kwargs)

    monkeypatch.setattr(modal_lmi, "modal_certificate", counted_modal)
    monkeypatch.setattr(verification, "quadratic_certificate", counted_dense)
    models = no_common_lyapunov_vertices()
    spec = Specification(0.0015)
    controller = LinearModel(np.array([[-1.0]]), np.zeros((1, 1)), np.zeros((1, 1)),
                             input_names=("y",), output_names=("u",), name="given")

    def design(_models, specification):
        return DesignResult("given", specification, controller, None, (), "feasible", "given")

    backend = registry.create_backend("auto")
    result = reduce_then_design(design, Hull(models=models), spec, backend, order=2,
                                interior_samples=30, seed=1)
    assert result.status == "feasible" and result.controller is not None, result.message
    assert result.synthesiser == "reduced-design" and result.specification == spec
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
    # each with the backend given, and the record says what each said
    assert all(b is backend for b in backends)
    assert result.certificate.message.count("; then quadratic-d-stability") == 2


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


# --------------------------------------------------------------------------------------------
# Parameters chosen by the tool: a refusal says what would work
# --------------------------------------------------------------------------------------------
def _must_keep(models, force_damping=0.1, band_hz=(0.1, 2.5)):
    """Independent count (eigenvalues of the mean vertex, one state per eigenvalue) of the
    states the modal reduction must keep."""
    lam = np.linalg.eigvals(sum(m.A for m in models) / len(models))
    zeta = damping_ratio(lam)
    hz = np.abs(lam.imag) / (2 * np.pi)
    return int(np.sum((zeta < force_damping) | ((hz >= band_hz[0]) & (hz <= band_hz[1])
                                                  & (zeta < 0.3))))


def test_a_too_small_design_order_says_which_order_would_do():
    from tcscframe.errors import ModelError
    from tcscframe.reduction.reduced_design import reduce_polytope, required_design_order
    from tcscframe.testing.synthetic import synthetic_polytope

    models = synthetic_polytope(40, 3, 0.02, seed=1, n_poor_modes=3)
    needed = _must_keep(models)
    assert required_design_order(models).order == needed
    with pytest.raises(ModelError, match=f"needs design_order >= {needed}: "):
        reduce_polytope(models, needed - 1)
    assert reduce_polytope(models, needed).order == needed


def test_automatic_design_order_starts_at_the_required_order_and_records_the_tries(registry):
    from tcscframe.testing.synthetic import synthetic_polytope

    models = synthetic_polytope(30, 2, 0.02, seed=0, n_poor_modes=2)
    needed = _must_keep(models)
    synthesiser = registry.create("synthesiser", "dstab-lmi", {"design_order": "auto"})
    result = synthesiser.synthesise(Hull(models=models), Specification(0.05),
                                    registry.create_backend("auto"))
    tried = result.diagnostics["design_orders_tried"]
    assert tried[0]["design_order"] == needed
    assert f"needs design_order >= {needed}" in result.diagnostics["design_order_rule"]
    assert result.diagnostics["design_order"] == tried[-1]["design_order"]
    if result.controller is None:
        assert len(tried) == 3 or tried[-1]["failed_stage"] == "pre-flight"
    else:
        assert all(t["status"] != "feasible" for t in tried[:-1])


def test_automatic_design_orders_are_the_true_orders_none_twice():
    """Four complex pairs, one below 10 % damping: the modal reduction must keep 2 states; 1.5
    times that asks for 3, which whole modes cannot fill (it gives 2, the first order again),
    so design_order auto tries 2 and 4 only."""
    import scipy.linalg as sla

    from tcscframe_dstab.two_stage import automatic_design_orders

    blocks = []
    for zeta, hz in ((0.02, 3.0), (0.4, 4.0), (0.4, 5.0), (0.4, 6.0)):
        wn = 2 * np.pi * hz
        sigma, wd = -zeta * wn, wn * np.sqrt(1 - zeta ** 2)
        blocks.append(np.array([[sigma, wd], [-wd, sigma]]))
    B = np.zeros((8, 1))
    B[0::2, 0] = 1.0
    model = LinearModel(sla.block_diag(*blocks), B, B.T.copy(), name="pairs")
    orders, why = automatic_design_orders([model])
    assert orders == (2, 4) and "needs design_order >= 2" in why
    assert automatic_design_orders([model], "balanced")[0] == (2, 3, 4)


def test_the_verification_stage_reuses_the_designs_certificate_of_the_controller(
        tmp_path, write_yaml, monkeypatch):
    """reduce-design-certify already solved the certificate of the controller on the full
    polytope: the verification stage records that verdict and solves no LMI of its own."""
    import json

    from tcscframe.analysis import verification
    from tcscframe.cli import main
    from tcscframe.modelio import write_model
    from tcscframe.testing.synthetic import synthetic_polytope

    files = [write_model(m, tmp_path / f"v{k}.npz").name
             for k, m in enumerate(synthetic_polytope(30, 2, 0.02, seed=0, n_poor_modes=2))]
    path = write_yaml(f"""
        name: reuse
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        synthesis: {{name: dstab-lmi, parameters: {{design_order: 8}}}}
        validation: {{interior_samples: 5}}
        outputs: {{figures: false}}
        """)
    # order 8: with ipm's early termination the order-6 design stops at a point whose
    # controller misses 5 % on the full polytope (4.82 %), and the run ends infeasible
    calls = []
    original = verification.quadratic_d_stability

    def counted(loops, *args, **kwargs):
        calls.append(len(loops))
        return original(loops, *args, **kwargs)

    monkeypatch.setattr(verification, "quadratic_d_stability", counted)
    monkeypatch.setenv("TCSCFRAME_WORKERS", "1")   # the count is taken in this process
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    result = read_result(tmp_path / "out")
    entry = result["verification"]["controllers"]["full"]
    assert entry["certified"] is True
    assert "not solved again" in entry["certificate_message"]
    assert result["design"]["diagnostics"]["verdict"] == "certified"
    assert len(calls) == 1          # the design's certification, and nothing after it
