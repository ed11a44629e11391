"""The dstab-lmi synthesiser: analytic family, seeded synthetic polytope, failure reporting.

Independent checks only: closed-loop eigenvalues (numpy) on every vertex and on 200 interior
points, and the verification LMI (tcscframe.analysis.verification) run on the returned controller.
"""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.errors import ModelError
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.registry import get_registry
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.types import LinearModel, Specification, damping_ratio
from tcscframe.analysis.verification import verify

from conftest import InaccurateBackend

REGISTRY = get_registry()
BACKENDS = REGISTRY.names("solver backend")


class Hull(VertexPolytope):
    name = "test-hull"


def second_order(omega, zeta, gain, name):
    """``y = gain / (s^2 + 2 zeta omega s + omega^2) u``; poles ``-zeta w +- j w sqrt(1-z^2)``."""
    A = np.array([[0.0, 1.0], [-omega ** 2, -2 * zeta * omega]])
    return LinearModel(A, [[0.0], [gain]], [[1.0, 0.0]], name=name,
                       input_names=("u",), output_names=("y",))


def analytic_family():
    # Modest spread on purpose: the two-stage method is conservative (with b varying by 10 %
    # stage 2 is already infeasible, by every backend), see docs/lmi-synthesis.md.
    return Hull(models=[second_order(w, 0.02, b, f"w{w}-b{b}")
                        for w in (2.0, 2.1) for b in (1.0, 1.03)])


def synthesiser(**parameters):
    return REGISTRY.create("synthesiser", "dstab-lmi", parameters)


def backend_or_skip(name):
    entry = REGISTRY.entry("solver backend", name)
    if not entry.available:
        pytest.skip(f"{name} not installed")
    return REGISTRY.create_backend(name)


def assert_in_sector(result, uncertainty, specification, samples=200):
    assert result.feasible and result.controller is not None
    controller = result.controller
    assert controller.input_names == uncertainty.vertices()[0].output_names
    assert controller.output_names == uncertainty.vertices()[0].input_names
    assert controller.order == uncertainty.vertices()[0].n_states
    for model in uncertainty.vertices() + uncertainty.sample(samples, seed=1):
        eigenvalues = np.linalg.eigvals(closed_loop(model, controller).A)
        assert specification.contains(eigenvalues), (model.name, damping_ratio(eigenvalues))
    check = verify(controller, uncertainty, specification, "auto", interior_samples=samples)
    assert check.certificate.feasible, check.certificate.message
    assert check.meets_specification


def test_analytic_family_is_what_it_says():
    for model in analytic_family().vertices():
        np.testing.assert_allclose(np.min(damping_ratio(model.poles())), 0.02, atol=1e-12)


@pytest.mark.parametrize("name", BACKENDS)
def test_analytic_family_every_backend(name):
    backend = backend_or_skip(name)
    uncertainty = analytic_family()
    specification = Specification(0.1)
    result = synthesiser().synthesise(uncertainty, specification, backend)
    assert_in_sector(result, uncertainty, specification)
    assert [s.name for s in result.stages] == ["stage-1", "stage-2"]
    assert all(s.solve.backend == name for s in result.stages)
    assert result.certificate.feasible and result.certificate.worst_margin < 0


def test_stage_certificates_are_checked_after_unscaling():
    uncertainty = analytic_family()
    result = synthesiser().synthesise(uncertainty, Specification(0.1),
                                      REGISTRY.create_backend("auto"))
    second = result.stages[1].certificate
    P_cl = second.lyapunov["P_cl"]
    assert np.linalg.eigvalsh(P_cl)[0] > 0
    # P_cl certifies the closed loop directly: Phi(P_cl A_cl) < 0 on every vertex.
    from tcscframe.lmi.regions import sector_block

    for model in uncertainty.vertices():
        A_cl = closed_loop(model, result.controller).A
        assert np.linalg.eigvalsh(sector_block(P_cl @ A_cl, 0.1))[-1] < 0


def test_options_strip_disk_and_controller_poles():
    # One vertex: with several, the disk and the sector sharing one block-diagonal Lyapunov
    # matrix is very conservative (docs/lmi-synthesis.md), and the test is about the options.
    uncertainty = Hull(models=[second_order(2.0, 0.02, 1.0, "a")])
    specification = Specification(0.1, min_decay_rate=0.3, max_pole_magnitude=60.0)
    result = synthesiser(controller_max_pole_magnitude=40.0).synthesise(
        uncertainty, specification, REGISTRY.create_backend("auto"))
    assert_in_sector(result, uncertainty, specification, samples=50)
    assert np.max(np.abs(result.controller.poles())) <= 40.0 * (1 + 1e-9)
    assert "controller:disk" in result.certificate.margins


@pytest.mark.parametrize("objective", ["feasibility", "bounded-gains", "trace"])
def test_objectives(objective):
    uncertainty = analytic_family()
    result = synthesiser(stage1_objective=objective, stage2_objective=objective).synthesise(
        uncertainty, Specification(0.1), REGISTRY.create_backend("auto"))
    assert_in_sector(result, uncertainty, Specification(0.1), samples=50)


def test_mimo_synthetic():
    models = synthetic_polytope(6, 3, 0.02, seed=4, n_inputs=2, n_outputs=2)
    uncertainty = Hull(models=models)
    result = synthesiser().synthesise(uncertainty, Specification(0.05),
                                      REGISTRY.create_backend("auto"))
    assert_in_sector(result, uncertainty, Specification(0.05), samples=50)


def test_infeasible_specification_returns_no_controller():
    # An uncontrollable mode with zeta = 0.02 cannot be moved: zeta_0 = 0.9 is impossible. The
    # pre-flight diagnosis (PBH test) says so before any LMI; a barely controllable copy of
    # the mode gets through it and stage 1's LMI proves the infeasibility.
    A = np.zeros((3, 3))
    A[:2, :2] = second_order(1.0, 0.02, 1.0, "").A
    A[2, 2] = -1.0
    plant = LinearModel(A, [[0.0], [0.0], [1.0]], [[1.0, 0.0, 1.0]], name="v1")
    shifted = plant.replace(A=A * 1.01, name="v2")
    result = synthesiser().synthesise(Hull(models=[plant, shifted]), Specification(0.9),
                                      REGISTRY.create_backend("auto"))
    assert result.controller is None and not result.feasible
    assert result.status == "infeasible"
    assert result.diagnostics["failed_stage"] == "pre-flight" and result.stages == ()
    assert "no controller from this input and output can move" in result.message
    weak = plant.replace(B=[[1e-4], [0.0], [1.0]])
    result = synthesiser().synthesise(
        Hull(models=[weak, weak.replace(A=A * 1.01, name="v2")]), Specification(0.9),
        REGISTRY.create_backend("auto"))
    assert result.controller is None and result.status == "infeasible"
    assert result.diagnostics["failed_stage"] == "stage-1"
    assert "stage-1 failed" in result.message and "status infeasible" in result.message
    assert "hardest modes outside the stage-1 region" in result.message
    assert len(result.stages) == 1
    best = result.stages[0].diagnostics.get("best_margin")
    assert best is not None and best > 0, result.message


def test_feedthrough_is_a_clear_error():
    plant = second_order(2.0, 0.02, 1.0, "v").replace(D=[[1.0]])
    with pytest.raises(ModelError, match="feedthrough"):
        synthesiser().synthesise(Hull(models=[plant]), Specification(0.1),
                                 REGISTRY.create_backend("auto"))


@pytest.mark.slow
def test_synthetic_23_states_5_vertices():
    models = synthetic_polytope(23, 5, 0.02, seed=0)
    uncertainty = Hull(models=models)
    specification = Specification(0.05)
    result = synthesiser().synthesise(uncertainty, specification,
                                      REGISTRY.create_backend("auto"))
    assert_in_sector(result, uncertainty, specification, samples=200)


def test_an_inaccurate_solve_with_a_checked_point_yields_the_same_controller():
    """The solver's status does not decide: the same points, reported optimal_inaccurate,
    pass the same eigenvalue checks and give the same controller."""
    uncertainty = analytic_family()
    accurate = synthesiser().synthesise(uncertainty, Specification(0.1),
                                        REGISTRY.create_backend("auto"))
    assert accurate.feasible
    result = synthesiser().synthesise(uncertainty, Specification(0.1),
                                      InaccurateBackend(REGISTRY.create_backend("auto")))
    assert result.feasible and result.status == "feasible", result.message
    np.testing.assert_allclose(result.controller.A, accurate.controller.A, rtol=1e-12)
    for stage in result.stages:
        assert stage.solve.status.value == "optimal_inaccurate"
        assert stage.certificate.feasible
        assert "eigenvalues" in stage.certificate.checked_by
        assert "status plays no part" in stage.certificate.checked_by
    assert_in_sector(result, uncertainty, Specification(0.1), samples=50)


def test_feasibility_objective_says_when_its_bound_is_what_fails():
    # Y >= I and Y <= 1.01 I leave almost no Lyapunov matrices: infeasible as posed, and the
    # message says that the bound, not the specification, may be what fails
    uncertainty = analytic_family()
    tight = synthesiser(lyapunov_bound=1.01, diagnose=False,
                        automatic_lyapunov_bound=False).synthesise(
        uncertainty, Specification(0.1), REGISTRY.create_backend("auto"))
    assert tight.controller is None and tight.status == "infeasible"
    assert "lyapunov_bound = 1.01" in tight.message
    assert tight.diagnostics["lyapunov_bounds_tried"] == {"stage-1": [1.01]}
    # chosen by the tool: infeasible under the bound, stage 1 is solved again with 100 times
    # it, and the design goes through; the bounds tried are in the record
    retried = synthesiser(lyapunov_bound=1.01, diagnose=False).synthesise(
        uncertainty, Specification(0.1), REGISTRY.create_backend("auto"))
    assert retried.diagnostics["lyapunov_bounds_tried"]["stage-1"] == [1.01, 101.0]
    assert_in_sector(retried, uncertainty, Specification(0.1), samples=50)
    relaxed = synthesiser().synthesise(uncertainty, Specification(0.1),
                                       REGISTRY.create_backend("auto"))
    assert_in_sector(relaxed, uncertainty, Specification(0.1), samples=50)
