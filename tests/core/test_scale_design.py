"""Design at scale: pre-flight diagnosis, reduce-then-design, certification on the full polytope.

Numbers come from properties that must hold (a certificate checked by eigenvalues, an exact
transformation's frequency response, the PBH test on a mode built uncontrollable) or from a
second method (the generic cvxpy formulation of the same LMI).
"""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.analysis.diagnosis import diagnose, remove_reference_mode
from tcscframe.lti.loops import closed_loop
from tcscframe.analysis.modal_lmi import modal_certificate, real_modal_basis
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.reduction.reduced_design import reduce_polytope, reduced_vertices_keep_modes
from tcscframe.lmi.regions import sector_block
from tcscframe.testing.synthetic import lqg_controller, synthetic_polytope
from tcscframe.types import LinearModel, Specification, damping_ratio
from tcscframe.analysis.certificates import quadratic_certificate
from tcscframe.analysis.verification import quadratic_d_stability, verify


class Hull(VertexPolytope):
    name = "test-hull"


def oscillator_block(zeta, omega):
    sigma = zeta * omega
    wd = omega * np.sqrt(1 - zeta ** 2)
    return np.array([[-sigma, wd], [-wd, -sigma]])


def with_mode(models, zeta, omega, b=0.0, c=0.0):
    """Append a decoupled oscillatory mode (damping ``zeta``, ``omega`` rad/s) driven by ``b``
    and seen with ``c``."""
    out = []
    for m in models:
        n = m.n_states
        A = np.zeros((n + 2, n + 2))
        A[:n, :n], A[n:, n:] = m.A, oscillator_block(zeta, omega)
        B = np.vstack([m.B, [[b], [0.0]]])
        C = np.hstack([m.C, [[c, 0.0]]])
        out.append(LinearModel(A, B, C, name=m.name,
                               state_names=m.state_names + ("extra.a", "extra.b")))
    return tuple(out)


# --------------------------------------------------------------------------------------------
# Pre-flight diagnosis
# --------------------------------------------------------------------------------------------
def test_preflight_names_an_uncontrollable_mode_and_the_design_stops_before_any_lmi(registry):
    models = with_mode(synthetic_polytope(8, 2, seed=3), zeta=0.02, omega=3.0, b=0.0, c=1.0)
    report = diagnose(models, Specification(0.05))
    assert report.blocking, report.summary()
    mode = report.blocking[0]
    assert mode.controllability < 1e-12
    assert mode.frequency_hz == pytest.approx(3.0 * np.sqrt(1 - 0.02 ** 2) / (2 * np.pi))
    assert mode.damping_ratio == pytest.approx(0.02)
    assert set(mode.dominant_states[:2]) == {"extra.a", "extra.b"}
    result = registry.create("synthesiser", "dstab-lmi").synthesise(
        Hull(models=models), Specification(0.05), registry.create_backend("auto"))
    assert result.controller is None and result.status == "infeasible"
    assert result.stages == ()  # no LMI was solved
    assert "0.477 Hz" in result.message and "extra.a" in result.message


def test_automatic_stage1_damping_is_the_default_when_nothing_caps_it():
    models = synthetic_polytope(10, 3, seed=0)
    report = diagnose(models, Specification(0.05))
    assert report.stage1_damping_ratio == pytest.approx(0.10)
    assert report.capping == ()
    given = diagnose(models, Specification(0.05), stage1_damping_ratio=0.2)
    assert given.stage1_damping_ratio == 0.2 and not given.automatic


def test_a_weakly_controllable_poorly_damped_mode_caps_stage1():
    # a mode at 6 % (above zeta_0 = 5 %, below zeta_0 + 0.05) barely reachable from the input
    models = with_mode(synthetic_polytope(8, 2, seed=3), zeta=0.06, omega=4.0, b=1e-3, c=1.0)
    report = diagnose(models, Specification(0.05))
    assert report.capping and report.capping[0].damping_ratio == pytest.approx(0.06)
    assert 0.05 <= report.stage1_damping_ratio < 0.062
    assert "stage1_min_damping_ratio" in " ".join(report.advice)


def two_machines():
    """Swing equations of two machines against each other: the absolute angle is a
    rigid-body mode (A v0 = 0 for v0 = equal angles), invisible in the speed difference."""
    K, D = 1.5, 0.1
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-K, K, -D, 0], [K, -K, 0, -D]], float)
    B = np.array([[0.0], [0.0], [1.0], [-0.5]])
    C = np.array([[0.0, 0.0, 1.0, -1.0]])
    return LinearModel(A, B, C, state_names=("G1.delta", "G2.delta", "G1.omega", "G2.omega"),
                       name="two-machines")


def test_reference_mode_removal_is_exact_and_is_diagnosed():
    model = two_machines()
    report = diagnose([model], Specification(0.05))
    assert any(m.rigid_body for m in report.modes)
    assert any("remove_reference_mode" in a for a in report.advice)
    removed = remove_reference_mode([model], reference_state="G2.delta")
    reduced = removed.models[0]
    assert reduced.state_names[0] == "G1.delta-G2.delta"
    assert removed.residuals["two-machines"]["A"] < 1e-14
    full_poles = np.sort_complex(np.linalg.eigvals(model.A))
    kept = np.sort_complex(np.linalg.eigvals(reduced.A))
    # the removed eigenvalue is a zero one; the others are unchanged
    nonzero = full_poles[np.abs(full_poles) > 1e-9]
    np.testing.assert_allclose(np.sort_complex(kept[np.abs(kept) > 1e-9]), nonzero, atol=1e-12)
    for s in (0.3j, 1.0 + 2.0j, 5.0j):
        full = model.C @ np.linalg.solve(s * np.eye(4) - model.A, model.B)
        red = reduced.C @ np.linalg.solve(s * np.eye(3) - reduced.A, reduced.B)
        np.testing.assert_allclose(red, full, rtol=1e-12)


# --------------------------------------------------------------------------------------------
# Polytope reduction
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["modal", "balanced"])
def test_reduced_polytope_keeps_the_poorly_damped_electromechanical_modes(method):
    """Every vertex's modes in 0.1-2.5 Hz below 10 % damping (the ones the design is about)
    have a reduced eigenvalue within 1 % (relative) in the reduced vertex."""
    models = synthetic_polytope(60, 3, 0.02, seed=1, n_poor_modes=3)
    reduction = reduce_polytope(models, 20, method)
    assert reduction.order == 20 and len(reduction.models) == 3
    np.testing.assert_allclose(reduction.W.T @ reduction.V, np.eye(20), atol=1e-8)
    matched = reduced_vertices_keep_modes(models, reduction.models, specification_damping=0.1)
    assert all(rows for rows in matched.values())
    for vertex, rows in matched.items():
        for full, reduced, distance in rows:
            assert distance < 1e-2, (vertex, full, reduced)


def test_one_projection_keeps_the_polytope():
    """The reduced model of an interior point is the same combination of reduced vertices."""
    models = synthetic_polytope(30, 3, 0.05, seed=2)
    reduction = reduce_polytope(models, 10, "modal")
    weights = np.array([0.2, 0.5, 0.3])
    inside = sum(w * m.A for w, m in zip(weights, models))
    combined = sum(w * m.A for w, m in zip(weights, reduction.models))
    np.testing.assert_allclose(reduction.W.T @ inside @ reduction.V, combined, atol=1e-10)


# --------------------------------------------------------------------------------------------
# Reduce, design, certify on the full polytope
# --------------------------------------------------------------------------------------------
def test_controller_designed_on_the_reduced_polytope_is_certified_on_the_full_one(registry):
    models = synthetic_polytope(60, 3, 0.02, seed=0, n_poor_modes=2)
    uncertainty = Hull(models=models)
    spec = Specification(0.05)
    synthesiser = registry.create("synthesiser", "dstab-lmi",
                                  {"design_order": 14, "controller_order": 8})
    result = synthesiser.synthesise(uncertainty, spec, registry.create_backend("auto"))
    assert result.status == "feasible", result.message
    assert result.controller.order == 8
    assert result.certificate.feasible
    # independent check of the certificate on the FULL vertices: the sector block of every
    # closed loop with the returned Lyapunov matrix is negative definite
    X = result.certificate.lyapunov["X"]
    assert np.linalg.eigvalsh(X)[0] > 0
    for model in models:
        A_cl = closed_loop(model, result.controller).A
        assert A_cl.shape == (68, 68)
        block = sector_block(A_cl @ X, 0.05)
        scale = 1 / np.sqrt(np.abs(np.diag(block)))
        assert np.linalg.eigvalsh(block * scale[:, None] * scale[None, :])[-1] < 0
    for sample in uncertainty.sample(20, seed=5):
        poles = np.linalg.eigvals(closed_loop(sample, result.controller).A)
        assert np.min(damping_ratio(poles)) >= 0.05


def test_a_controller_blind_to_a_neglected_mode_is_honestly_not_certified(registry):
    """A 4 % mode that the input barely reaches (not structurally uncontrollable, so the
    pre-flight lets it through) is dropped by balanced truncation; the design on the reduced
    polytope succeeds but the full closed loop keeps the mode at 4 %: no controller."""
    models = with_mode(synthetic_polytope(20, 2, 0.02, seed=0), zeta=0.04, omega=5.0,
                       b=1e-4, c=1e-4)
    synthesiser = registry.create("synthesiser", "dstab-lmi",
                                  {"design_order": 10, "model_reduction": "balanced"})
    result = synthesiser.synthesise(Hull(models=models), Specification(0.05),
                                    registry.create_backend("auto"))
    assert result.controller is None and result.status == "infeasible"
    assert "misses the specification on the full-order polytope" in result.message
    assert result.diagnostics["uncertified_min_damping_ratio"] == pytest.approx(0.04, abs=2e-3)


def test_reduce_then_design_stops_at_the_preflight_verdict(registry):
    models = with_mode(synthetic_polytope(20, 2, 0.02, seed=0), zeta=0.02, omega=5.0, b=0.0,
                       c=1.0)
    result = registry.create("synthesiser", "dstab-lmi", {"design_order": 10}).synthesise(
        Hull(models=models), Specification(0.05), registry.create_backend("auto"))
    assert result.controller is None and result.status == "infeasible"
    assert result.diagnostics["failed_stage"] == "pre-flight" and result.stages == ()
    assert "0.796 Hz" in result.message


# --------------------------------------------------------------------------------------------
# Verification: exact test, structured LMI against the generic formulation
# --------------------------------------------------------------------------------------------
def test_one_model_is_decided_by_the_exact_eigenvalue_test():
    model = synthetic_polytope(12, 1, seed=4)[0]
    controller = lqg_controller(model)
    loop = closed_loop(model, controller)
    zeta = float(np.min(damping_ratio(loop.poles())))
    ok = quadratic_d_stability([loop], Specification(zeta * 0.99))
    bad = quadratic_d_stability([loop], Specification(min(zeta * 1.01, 0.99)))
    assert ok.feasible and "exact test" in ok.message and ok.condition.startswith("exact")
    assert not bad.feasible and "violated" in bad.message
    # the modal Lyapunov matrix comes along and is a certificate
    X = ok.lyapunov["X"]
    assert np.linalg.eigvalsh(sector_block(loop.A @ X, zeta * 0.99))[-1] < 0


def small_closed_loops(spread=0.02):
    models = synthetic_polytope(6, 3, spread, seed=5)
    controller = lqg_controller(models[0])
    loops = [closed_loop(m, controller) for m in models]
    zeta = min(float(np.min(damping_ratio(loop.poles()))) for loop in loops)
    return loops, zeta


def test_structured_verification_agrees_with_cvxopts_own_kkt_solver(registry):
    pytest.importorskip("cvxopt", reason="compares CVXOPT's two paths (gpl-solvers extra)")
    loops, zeta = small_closed_loops()
    structured = registry.create_backend("cvxopt")  # direct path, Kronecker Schur complement
    generic = registry.create_backend("cvxopt", {"kkt": "default"})  # CVXOPT's own KKT
    below, above = Specification(0.8 * zeta), Specification(min(1.05 * zeta, 0.99))
    # the best-margin optimum t* is unique: both formulations must find the same value
    matrices = {m.name: m.A for m in loops}
    a = quadratic_certificate(matrices, below, structured)
    b = quadratic_certificate(matrices, below, generic)
    best = [float(c.message.split("best margin reached ")[1].split()[0]) for c in (a, b)]
    assert a.feasible and b.feasible
    assert best[0] == pytest.approx(best[1], rel=1e-3, abs=1e-4)
    assert not quadratic_certificate(matrices, above, structured).feasible
    assert not quadratic_certificate(matrices, above, generic).feasible
    for structure in ("blocks", "full"):
        for backend in (structured, generic):
            assert modal_certificate(matrices, below, backend, structure=structure,
                                     full_block=4).feasible, (structure, backend.name)
            assert not modal_certificate(matrices, above, backend, structure=structure,
                                         full_block=4).feasible, (structure, backend.name)


@pytest.mark.parametrize("reference", ["clarabel"])
def test_ipm_verdicts_agree_with_an_independent_solver(registry, reference):
    """The default backend (ipm) against Clarabel (permissive, installed in CI) on the
    verification LMI and on the modal LMI (the path for closed loops above 60 states), below
    and above zeta (the smallest vertex damping): certified below by both, refused above by
    both (above zeta a vertex has an eigenvalue outside the sector, so no Lyapunov matrix
    exists). Each certificate found is re-checked here by the sector LMI built with numpy.
    SCS reaches the same verdicts but takes minutes here (407 s measured), so it is left to
    ``benchmarks/bench_verification.py``."""
    from support.independent import sector_lmi_margin

    loops, zeta = small_closed_loops()
    matrices = {m.name: np.asarray(m.A, float) for m in loops}
    below, above = Specification(0.8 * zeta), Specification(min(1.05 * zeta, 0.99))
    for backend in (registry.create_backend("ipm"), registry.create_backend(reference)):
        certified = quadratic_certificate(matrices, below, backend)
        assert certified.feasible, (backend.name, certified.message)
        X = certified.lyapunov["X"]
        assert np.linalg.eigvalsh(X).min() > 0
        assert max(sector_lmi_margin(M, X, below.min_damping_ratio)
                   for M in matrices.values()) < 0, backend.name
        assert not quadratic_certificate(matrices, above, backend).feasible, backend.name
        for structure in ("blocks", "full"):
            assert modal_certificate(matrices, below, backend, structure=structure,
                                     full_block=4).feasible, (structure, backend.name)
            assert not modal_certificate(matrices, above, backend, structure=structure,
                                         full_block=4).feasible, (structure, backend.name)


def test_modal_basis_block_diagonalises():
    M = synthetic_polytope(9, 1, seed=6)[0].A
    basis = real_modal_basis(M)
    modal = basis.T_inv @ M @ basis.T
    mask = np.zeros_like(modal, bool)
    for group in basis.groups:
        mask[np.ix_(group, group)] = True
    assert np.max(np.abs(modal[~mask])) < 1e-9 * np.max(np.abs(M))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(modal)),
                               np.sort_complex(np.linalg.eigvals(M)), rtol=1e-9)


def test_verification_of_a_polytope_that_fails_says_why():
    """Two stable vertices whose midpoint is unstable: the LMI proves that no common Lyapunov
    matrix exists (not a numerical failure) and the interior points show the violation."""
    a = LinearModel([[-1.0, 10.0], [0.0, -1.0]], np.ones((2, 1)), np.ones((1, 2)), name="a")
    b = LinearModel([[-1.0, 0.0], [10.0, -1.0]], np.ones((2, 1)), np.ones((1, 2)), name="b")
    fast = LinearModel([[-100.0]], [[0.0]], [[0.0]], input_names=a.output_names,
                       output_names=a.input_names)
    result = verify(fast, Hull(models=[a, b]), Specification(0.0), "auto",
                    interior_samples=200, seed=2)
    assert not result.certificate.feasible
    assert "numerical failure" not in result.certificate.message
    assert not result.all_points_in_region


def test_statespace_set_removes_the_reference_mode_on_request(registry, tmp_path):
    from tcscframe.modelio import write_model

    model = two_machines()
    path = write_model(model, tmp_path / "two.npz")
    plain = registry.create("uncertainty set", "statespace",
                            {"files": [str(path)], "remove_reference_mode": False})
    # by default the equal-angle mode, unobservable in the speed difference, is removed
    automatic = registry.create("uncertainty set", "statespace", {"files": [str(path)]})
    assert automatic.vertices()[0].n_states == 3
    removed = registry.create("uncertainty set", "statespace",
                              {"files": [str(path)], "remove_reference_mode": True,
                               "reference_state": "G2.delta"})
    assert plain.vertices()[0].n_states == 4
    vertex = removed.vertices()[0]
    assert vertex.n_states == 3 and vertex.state_names[0] == "G1.delta-G2.delta"
    assert np.min(np.abs(np.linalg.eigvals(vertex.A))) > 1e-3  # the zero mode is gone
