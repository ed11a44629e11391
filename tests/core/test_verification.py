"""tcscframe.analysis.verification: the LMI (18) on a fixed controller, plus eigenvalue checks.

Analytic cases: for one model, quadratic D-stability is exactly "eigenvalues in the region";
two stable vertices whose midpoint is unstable cannot share a Lyapunov matrix.
"""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.lmi.regions import sector_block
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.registry import get_registry
from tcscframe.types import LinearModel, Specification, damping_ratio
from tcscframe.analysis.verification import quadratic_d_stability, verify

REGISTRY = get_registry()


class Hull(VertexPolytope):
    name = "test-hull"


def fast_dummy_controller():
    """A controller that changes nothing but adds a pole at -100 (zeta = 1)."""
    return LinearModel([[-100.0]], [[0.0]], [[0.0]], input_names=("y",),
                       output_names=("u",), state_names=("xc0",))


def plant(A, name):
    A = np.asarray(A, float)
    n = A.shape[0]
    return LinearModel(A, np.ones((n, 1)), np.ones((1, n)), name=name, input_names=("u",),
                       output_names=("y",))


def oscillator(zeta, omega=2.0):
    sigma = zeta * omega
    wd = omega * np.sqrt(1 - zeta ** 2)
    return [[-sigma, wd], [-wd, -sigma]]


@pytest.mark.parametrize("zeta0, expected", [(0.2, True), (0.4, False)])
def test_single_model_is_exact(zeta0, expected):
    uncertainty = Hull(models=[plant(oscillator(0.3), "v")])
    result = verify(fast_dummy_controller(), uncertainty, Specification(zeta0), "auto",
                    interior_samples=5)
    assert result.certificate.feasible is expected, result.certificate.message
    np.testing.assert_allclose(result.min_damping_ratio, 0.3, atol=1e-12)
    assert result.meets_specification is expected
    # one model: the exact test (eigenvalues), said so, not an LMI that may fail numerically
    assert result.certificate.condition == "exact-eigenvalue-test (one model)"
    assert ("exact test" in result.certificate.message) is True


def test_certificate_is_a_lyapunov_matrix_for_every_vertex():
    uncertainty = Hull(models=[plant(oscillator(0.3, 2.0), "a"), plant(oscillator(0.32, 2.1), "b")])
    controller = fast_dummy_controller()
    result = verify(controller, uncertainty, Specification(0.2), "auto", interior_samples=20)
    assert result.certificate.feasible
    X = result.certificate.lyapunov["X"]
    assert np.linalg.eigvalsh(X)[0] > 0
    for model in uncertainty.vertices():
        A_cl = closed_loop(model, controller).A
        assert np.linalg.eigvalsh(sector_block(A_cl @ X, 0.2))[-1] < 0


def test_no_common_lyapunov_matrix_when_hull_is_unstable():
    # Each vertex has a double pole at -1; their midpoint [[-1, 5], [5, -1]] has an eigenvalue 4.
    a = plant([[-1.0, 10.0], [0.0, -1.0]], "a")
    b = plant([[-1.0, 0.0], [10.0, -1.0]], "b")
    uncertainty = Hull(models=[a, b])
    result = verify(fast_dummy_controller(), uncertainty, Specification(0.0), "auto",
                    interior_samples=200, seed=2)
    vertices = [p for p in result.points if p.kind == "vertex"]
    interior = [p for p in result.points if p.kind == "interior"]
    assert all(p.in_region for p in vertices)
    assert not all(p.in_region for p in interior)
    assert not result.certificate.feasible
    assert not result.meets_specification


def test_points_are_counted_and_named():
    uncertainty = Hull(models=[plant(oscillator(0.3), "a"), plant(oscillator(0.31), "b")])
    extra = plant(oscillator(0.5), "extra")
    result = verify(fast_dummy_controller(), uncertainty, Specification(0.1), None,
                    interior_samples=7, extra_models=[extra])
    kinds = [p.kind for p in result.points]
    assert kinds == ["vertex"] * 2 + ["interior"] * 7 + ["operating-point"]
    assert result.certificate is None
    assert result.points[-1].name == "extra"
    for point in result.points:
        assert point.min_damping_ratio == pytest.approx(
            np.min(damping_ratio(point.eigenvalues)))


def test_every_backend_agrees():
    uncertainty = Hull(models=[plant(oscillator(0.3), "a"), plant(oscillator(0.31, 2.2), "b")])
    loops = [closed_loop(m, fast_dummy_controller()) for m in uncertainty.vertices()]
    for entry in REGISTRY.entries["solver backend"].values():
        if not entry.available:
            continue
        backend = REGISTRY.create_backend(entry.name)
        assert quadratic_d_stability(loops, Specification(0.2), backend).feasible, entry.name
        assert not quadratic_d_stability(loops, Specification(0.5), backend).feasible, \
            entry.name


def test_strip_and_disk_regions():
    uncertainty = Hull(models=[plant(oscillator(0.3, 2.0), "a")])
    # poles: -0.6 +- 1.91j and -100 (controller): |s| <= 150 holds, <= 50 does not
    ok = verify(fast_dummy_controller(), uncertainty,
                Specification(0.2, min_decay_rate=0.5, max_pole_magnitude=150.0), "auto",
                interior_samples=0)
    assert ok.certificate.feasible, ok.certificate.message
    bad = verify(fast_dummy_controller(), uncertainty,
                 Specification(0.2, min_decay_rate=0.5, max_pole_magnitude=50.0), "auto",
                 interior_samples=0)
    assert not bad.certificate.feasible


# --------------------------------------------------------------------------------------------
# The verdict paths of quadratic_d_stability and exact_single_model, decided independently
# --------------------------------------------------------------------------------------------
def _loops(*zetas, omega=2.0):
    return [plant(oscillator(z, omega + 0.1 * k), f"v{k}") for k, z in enumerate(zetas)]


def test_the_exact_test_attaches_a_checked_lyapunov_matrix_only_inside():
    """One diagonalisable model inside the sector: the real-modal ``X`` is a Lyapunov matrix
    (checked here by the sector block built in tests/support, and positive definite); outside
    it no matrix is attached, and the message and check name the damping (0.3 by
    construction)."""
    from support.independent import sector_lmi_margin
    from tcscframe.analysis.verification import exact_single_model

    model = plant(oscillator(0.3), "m")
    inside = exact_single_model(model, Specification(0.2))
    assert inside.feasible is True
    X = inside.lyapunov["X"]
    assert np.linalg.eigvalsh(X)[0] > 0
    assert sector_lmi_margin(model.A, X, 0.2) < 0
    assert inside.margins and all(v < 0 for v in inside.margins.values())
    assert set(inside.margins) == {"m:sector", "lyapunov>0"}
    assert inside.message.startswith("certified by the exact test for one model")
    assert "minimum damping 0.3)" in inside.message
    assert "minimum damping 0.3)" in inside.checked_by and "no solver" in inside.checked_by
    assert inside.solve is None and inside.condition_numbers == {}
    outside = exact_single_model(model, Specification(0.4))
    assert outside.feasible is False and outside.lyapunov == {}
    assert "not in the region" in outside.message and "violated" in outside.message
    assert "minimum damping 0.3)" in outside.message
    # an unnamed model's margins are keyed "model"
    anonymous = LinearModel(model.A, model.B, model.C)
    assert "model:sector" in exact_single_model(anonymous, Specification(0.2)).margins


def test_the_exact_test_of_a_defective_model_is_decided_by_its_eigenvalues():
    """A Jordan block at -1 (damping 1): certified by its eigenvalues (whatever matrix the
    nearly parallel eigenvectors give); the same block at +1 is refused with no matrix."""
    from tcscframe.analysis.verification import exact_single_model

    stable = exact_single_model(plant([[-1.0, 1.0], [0.0, -1.0]], "j"), Specification(0.5))
    assert stable.feasible and "minimum damping 1)" in stable.message
    unstable = exact_single_model(plant([[1.0, 1.0], [0.0, 1.0]], "j"), Specification(0.0))
    assert not unstable.feasible and unstable.lyapunov == {}
    assert "minimum damping -1)" in unstable.message


@pytest.mark.parametrize("method", ["bogus", "Auto", ""])
def test_an_unknown_method_is_refused(method):
    with pytest.raises(ValueError, match="method must be one of"):
        quadratic_d_stability(_loops(0.3), Specification(0.1), None, method=method)


def test_the_eigenvalue_method_refuses_two_models_and_auto_uses_it_for_one():
    with pytest.raises(ValueError, match="exact for one model only"):
        quadratic_d_stability(_loops(0.3, 0.31), Specification(0.1), None,
                              method="eigenvalues")
    # no backend is created for one model (None would fail at the registry otherwise)
    for method in ("auto", "eigenvalues"):
        one = quadratic_d_stability(_loops(0.3), Specification(0.1), object(), method=method)
        assert one.condition == "exact-eigenvalue-test (one model)"


@pytest.mark.parametrize("method, condition", [
    ("balanced", "quadratic-d-stability"),
    ("modal-blocks", "quadratic-d-stability (modal, blocks, full block of 2)"),
    ("modal-dense", "quadratic-d-stability (modal, dense)")])
def test_each_method_runs_its_own_test_and_agrees_on_the_verdict(method, condition):
    """Two vertices of damping 0.3 and 0.32 (four states with the controller pole at -100):
    every method certifies 0.2 and refuses 0.35 (above a vertex's damping: no certificate of
    the hull can exist); the condition names the test that ran."""
    from support.independent import sector_lmi_margin

    controller = fast_dummy_controller()
    loops = [closed_loop(m, controller) for m in _loops(0.3, 0.32)]
    below = quadratic_d_stability(loops, Specification(0.2), "auto", method=method,
                                  full_block=2)
    assert below.feasible, below.message
    assert below.condition.startswith(condition), below.condition
    if method != "balanced":
        assert below.condition == condition
    X = below.lyapunov["X"]
    assert all(sector_lmi_margin(loop.A, X, 0.2) < 0 for loop in loops)
    above = quadratic_d_stability(loops, Specification(0.35), "auto", method=method,
                                  full_block=2)
    assert not above.feasible


def test_auto_falls_back_to_the_modal_test_and_reports_both_failures():
    """Small closed loops: the balanced test first, then the dense modal one; refused by
    both (a vertex below the specification), the message carries both attempts."""
    loops = _loops(0.3, 0.32)
    result = quadratic_d_stability(loops, Specification(0.35), "auto")
    assert not result.feasible
    assert result.condition == "quadratic-d-stability"
    assert "; then quadratic-d-stability (modal, dense): " in result.message


def test_a_feedthrough_controller_on_a_polytope_varying_in_b_and_c_is_flagged():
    """``Dc != 0`` with both B and C varying makes the closed loop bilinear in the polytope:
    the certificate says so. With only B varying (or Dc = 0) it does not."""
    A = oscillator(0.3)
    def vertex(b, c, name):
        return LinearModel(A, [[0.0], [b]], [[c, 0.0]], name=name, input_names=("u",),
                           output_names=("y",))

    static = LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[-0.1]],
                         input_names=("y",), output_names=("u",))
    note = "the closed loop is not affine in the polytope"
    both = verify(static, Hull(models=[vertex(1.0, 1.0, "a"), vertex(1.2, 0.9, "b")]),
                  Specification(0.1), "auto", interior_samples=0)
    assert note in both.certificate.message
    only_b = verify(static, Hull(models=[vertex(1.0, 1.0, "a"), vertex(1.2, 1.0, "b")]),
                    Specification(0.1), "auto", interior_samples=0)
    assert note not in only_b.certificate.message
    only_c = verify(static, Hull(models=[vertex(1.0, 1.0, "a"), vertex(1.0, 0.9, "b")]),
                    Specification(0.1), "auto", interior_samples=0)
    assert note not in only_c.certificate.message
    dynamic = verify(fast_dummy_controller(),
                     Hull(models=[vertex(1.0, 1.0, "a"), vertex(1.2, 0.9, "b")]),
                     Specification(0.1), "auto", interior_samples=0)
    assert note not in dynamic.certificate.message


def test_interior_samples_are_drawn_with_the_seed_and_negative_counts_refused():
    uncertainty = Hull(models=[plant(oscillator(0.3), "a"), plant(oscillator(0.5), "b")])
    with pytest.raises(ValueError, match="interior_samples must be >= 0"):
        verify(fast_dummy_controller(), uncertainty, Specification(0.1), None,
               interior_samples=-1)
    controller = fast_dummy_controller()
    first = verify(controller, uncertainty, Specification(0.1), None, interior_samples=3,
                   seed=5)
    again = verify(controller, uncertainty, Specification(0.1), None, interior_samples=3,
                   seed=5)
    other = verify(controller, uncertainty, Specification(0.1), None, interior_samples=3,
                   seed=6)
    expected = [closed_loop(m, controller) for m in uncertainty.sample(3, 5)]
    for point, loop in zip(first.points[2:], expected):
        np.testing.assert_allclose(np.sort_complex(point.eigenvalues),
                                   np.sort_complex(np.linalg.eigvals(loop.A)))
    assert [p.min_damping_ratio for p in first.points] == \
        [p.min_damping_ratio for p in again.points]
    assert [p.min_damping_ratio for p in first.points] != \
        [p.min_damping_ratio for p in other.points]
    # the point verdict is the region test: a 0.3 vertex fails a 0.35 sector
    strict = verify(controller, uncertainty, Specification(0.35), None, interior_samples=0)
    assert [p.in_region for p in strict.points] == [False, True]
    np.testing.assert_allclose([p.min_damping_ratio for p in strict.points], [0.3, 0.5],
                               atol=1e-12)


# --------------------------------------------------------------------------------------------
# The dispatch by closed-loop order (the thresholds moved down so that small loops take each
# path), the backend and the options passed on
# --------------------------------------------------------------------------------------------
def _three_state_loops():
    controller = fast_dummy_controller()
    return [closed_loop(m, controller) for m in _loops(0.3, 0.32)]


def test_above_the_dense_order_the_structured_test_comes_first(monkeypatch):
    from tcscframe.analysis import verification

    loops = _three_state_loops()                      # oscillator and controller pole
    monkeypatch.setattr(verification, "DENSE_FIRST_ORDER", 2)
    below = quadratic_d_stability(loops, Specification(0.2), "auto", full_block=2)
    assert below.feasible
    assert below.condition == "quadratic-d-stability (modal, blocks, full block of 2)"
    # "balanced" is the dense balanced test whatever the order
    assert quadratic_d_stability(loops, Specification(0.2), "auto",
                                 method="balanced").condition == "quadratic-d-stability"
    refused = quadratic_d_stability(loops, Specification(0.35), "auto", method="balanced")
    assert not refused.feasible and "; then" not in refused.message
    # refused by the blocks: the dense modal test follows up to the fallback order ...
    monkeypatch.setattr(verification, "DENSE_FALLBACK_ORDER", 3)
    above = quadratic_d_stability(loops, Specification(0.35), "auto", full_block=2)
    assert not above.feasible
    assert above.condition == "quadratic-d-stability (modal, blocks, full block of 2)"
    assert "; then quadratic-d-stability (modal, dense): not certified" in above.message
    # ... and not above it
    monkeypatch.setattr(verification, "DENSE_FALLBACK_ORDER", 2)
    alone = quadratic_d_stability(loops, Specification(0.35), "auto", full_block=2)
    assert not alone.feasible and "; then" not in alone.message
    # at exactly the dense order the dense test is still the first
    monkeypatch.setattr(verification, "DENSE_FIRST_ORDER", 3)
    assert quadratic_d_stability(loops, Specification(0.2), "auto").condition == \
        "quadratic-d-stability"


def test_auto_certified_by_the_dense_test_stops_there_and_a_balanced_refusal_is_final():
    loops = _three_state_loops()
    certified = quadratic_d_stability(loops, Specification(0.2), "auto")
    assert certified.feasible and certified.condition == "quadratic-d-stability"
    refused = quadratic_d_stability(loops, Specification(0.35), "auto", method="balanced")
    assert not refused.feasible and "; then" not in refused.message
    assert refused.condition == "quadratic-d-stability"


def test_the_backend_given_is_the_one_that_solves():
    loops = _three_state_loops()
    clarabel = REGISTRY.create_backend("clarabel")
    direct = quadratic_d_stability(loops, Specification(0.2), clarabel)
    assert direct.feasible and direct.solve.backend == "clarabel"
    result = verify(fast_dummy_controller(), Hull(models=_loops(0.3, 0.32)),
                    Specification(0.2), clarabel, interior_samples=0)
    assert result.certificate.solve.backend == "clarabel"
    # a name is resolved by the registry, None is the preferred backend
    assert quadratic_d_stability(loops, Specification(0.2), "clarabel").solve.backend == \
        "clarabel"
    preferred = REGISTRY.create_backend("auto").name
    assert quadratic_d_stability(loops, Specification(0.2), None).solve.backend == preferred
    # the method reaches the certificate through verify
    dense = verify(fast_dummy_controller(), Hull(models=_loops(0.3, 0.32)),
                   Specification(0.2), "auto", interior_samples=0, method="modal-dense")
    assert dense.certificate.condition == "quadratic-d-stability (modal, dense)"


def test_the_balancing_option_is_passed_to_the_dense_test():
    """Unbalanced, the scaled Lyapunov matrix is the original one (identity state scaling);
    balanced (the default) on loops with states four decades apart, it is not."""
    S = np.diag([1e-2, 1.0, 1e2])
    loops = [LinearModel(S @ loop.A @ np.linalg.inv(S), np.zeros((3, 1)), np.zeros((1, 3)),
                         name=loop.name) for loop in _three_state_loops()]
    plain = quadratic_d_stability(loops, Specification(0.2), "auto", balance=False,
                                  method="balanced")
    assert plain.condition_numbers["X"] == pytest.approx(plain.condition_numbers["X (scaled)"],
                                                         rel=1e-9)
    balanced = quadratic_d_stability(loops, Specification(0.2), "auto", method="balanced")
    assert balanced.feasible
    assert balanced.condition_numbers["X"] > 100 * balanced.condition_numbers["X (scaled)"]


def test_the_default_margin_certifies_close_to_the_vertex_damping():
    """The default margin (1e-6, scaled) leaves the test exact up to a hair below the vertex
    damping: 0.99 of it is certified by the default call."""
    loops = _three_state_loops()
    zeta = min(min(damping_ratio(np.linalg.eigvals(loop.A))) for loop in loops)
    assert quadratic_d_stability(loops, Specification(0.99 * zeta), "auto").feasible
    result = verify(fast_dummy_controller(), Hull(models=_loops(0.3, 0.32)),
                    Specification(0.99 * zeta), "auto", interior_samples=0)
    assert result.certificate.feasible


def test_verify_defaults_and_the_result_fields():
    uncertainty = Hull(models=_loops(0.3, 0.32))
    spec = Specification(0.1)
    result = verify(fast_dummy_controller(), uncertainty, spec, None)
    assert result.specification == spec
    kinds = [p.kind for p in result.points]
    assert kinds.count("interior") == 200 and kinds.count("vertex") == 2
    seeded = verify(fast_dummy_controller(), uncertainty, spec, None, seed=0)
    assert [p.min_damping_ratio for p in seeded.points] == \
        [p.min_damping_ratio for p in result.points]
    with pytest.raises(ValueError, match=r"^interior_samples must be >= 0$"):
        verify(fast_dummy_controller(), uncertainty, spec, None, interior_samples=-2)
    with pytest.raises(ValueError, match=r"^the eigenvalue test is exact for one model only$"):
        quadratic_d_stability(_loops(0.3, 0.31), spec, None, method="eigenvalues")
    one = verify(fast_dummy_controller(), Hull(models=_loops(0.3)), spec, "auto",
                 interior_samples=0)
    assert one.certificate.specification == spec


def test_static_loops_have_no_eigenvalues_and_meet_every_specification():
    """A static plant with a static controller closes a loop without states: nothing to
    judge, damping +inf, in the region; the exact test for one model says the same."""
    plant_ = LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[0.5]],
                         name="static", input_names=("u",), output_names=("y",))
    static = LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[-0.2]],
                         input_names=("y",), output_names=("u",))
    result = verify(static, Hull(models=[plant_]), Specification(0.3), "auto",
                    interior_samples=0)
    (point,) = result.points
    assert point.eigenvalues.size == 0 and point.rigid_body == ()
    assert point.min_damping_ratio == np.inf and point.in_region
    assert result.certificate.feasible
    assert "minimum damping inf" in result.certificate.message


def test_the_dc_note_is_the_stated_sentence():
    A = oscillator(0.3)
    def vertex(b, c, name):
        return LinearModel(A, [[0.0], [b]], [[c, 0.0]], name=name, input_names=("u",),
                           output_names=("y",))
    static = LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[-0.1]],
                         input_names=("y",), output_names=("u",))
    both = verify(static, Hull(models=[vertex(1.0, 1.0, "a"), vertex(1.2, 0.9, "b")]),
                  Specification(0.1), "auto", interior_samples=0)
    assert both.certificate.message.endswith(
        "; the controller has Dc != 0 and both B and C vary: the closed loop is not affine in "
        "the polytope, so the vertex certificate does not cover the hull exactly (see the "
        "interior samples)")
