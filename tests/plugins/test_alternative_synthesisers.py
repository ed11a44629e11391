"""Tests of the alternative synthesisers (``tcscframe_alternatives``) beyond the conformance
suite: each number comes from an analytic case, a second method or a property that must hold."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.lti.loops import closed_loop
from tcscframe.modelio import write_model
from tcscframe.lti.norms import frequency_response
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.types import LinearModel, Specification, damping_ratio

from conftest import InaccurateBackend

alternatives = pytest.importorskip("tcscframe_alternatives")
from tcscframe_alternatives.common import (NOT_CERTIFIED, AlternativeSynthesiser,  # noqa: E402
                                           Candidate, CommonParameters, make_controller)
from tcscframe_alternatives.eigengrad import Layout, LoopPlant  # noqa: E402
from tcscframe_alternatives.nonsmooth import (MinDampingProblem, Options, Region,  # noqa: E402
                                              maximise_min_damping)


class Hull(VertexPolytope):
    name = "test-hull"


def oscillator(omega, zeta, b=1.0, c_velocity=0.0, name="plant"):
    """``x'' + 2 zeta omega x' + omega^2 x = b u``, ``y = x + c_velocity x'``."""
    A = np.array([[0.0, 1.0], [-omega ** 2, -2 * zeta * omega]])
    return LinearModel(A, [[0.0], [b]], [[1.0, c_velocity]], name=name, input_names=("u",),
                       output_names=("y",))


def min_zeta(models, controller):
    return min(float(np.min(damping_ratio(closed_loop(m, controller).poles())))
               for m in models)


# --------------------------------------------------------------------------------------------
# residue-lead-lag
# --------------------------------------------------------------------------------------------
def test_lead_lag_compensates_the_analytic_residue(registry):
    """For y = x + c x' of a second-order plant, the mode lambda = -zeta w + j w_d has the
    residue R = b (1 + c lambda) / (lambda - conj(lambda)) = b (1 + c lambda) / (2 j w_d). The
    designed controller must turn R K(j w_d) to 180 degrees (the first-order shift then points
    straight to the left) and reach the target damping."""
    omega, zeta, b, c = 2.0, 0.03, 1.5, 0.3
    plant = oscillator(omega, zeta, b, c, "p")
    lam = complex(-zeta * omega, omega * np.sqrt(1 - zeta ** 2))
    residue = b * (1 + c * lam) / (2j * lam.imag)
    synthesiser = registry.create("synthesiser", "residue-lead-lag",
                                  {"stages": 2, "angle_from": "reference-vertex"})
    candidate = synthesiser.design(Hull(models=[plant]), (plant,), Specification(0.1))
    mode = candidate.diagnostics["residues"]["p"]
    assert mode["residue"] == pytest.approx(residue, rel=1e-9)
    response = frequency_response(candidate.controller, [lam.imag / (2 * np.pi)]).ravel()[0]
    shift = residue * response
    assert abs(np.angle(shift)) == pytest.approx(np.pi, abs=1e-6)
    # the 1-D search met the target (zeta_0 + 0.02) on the true eigenvalues
    assert min_zeta([plant], candidate.controller) >= 0.12 - 1e-3
    assert "smallest gain meeting" in candidate.diagnostics["gain_choice"]


def test_lead_lag_compromise_angle_lies_between_the_vertices(registry):
    plants = [oscillator(2.0, 0.03, 1.0, c, f"c{c}") for c in (0.0, 0.6)]
    synthesiser = registry.create("synthesiser", "residue-lead-lag", {"angle_from":
                                                                      "compromise"})
    candidate = synthesiser.design(Hull(models=plants), tuple(plants), Specification(0.1))
    d = candidate.diagnostics
    angles = [d["residues"][p.name]["compensation_deg"] for p in plants]
    # with a negative gain the stages supply the angle minus 180 degrees
    compensation = d["compensation_deg"] + (180.0 if d["gain"] < 0 else 0.0)
    middle = np.degrees(np.angle(np.exp(1j * np.radians(np.mean(angles)))))
    assert np.degrees(np.angle(np.exp(1j * np.radians(compensation - middle)))) == \
        pytest.approx(0.0, abs=1e-6)
    assert d["angle_spread_deg"] == pytest.approx(abs(angles[0] - angles[1]), abs=1e-6)


# --------------------------------------------------------------------------------------------
# fixed-order optimiser
# --------------------------------------------------------------------------------------------
def velocity_plant(zeta, b, name):
    """``x'' + 2 zeta x' + x = b u``, ``y = x'``: static feedback ``u = k y`` gives
    ``s^2 + (2 zeta - b k) s + 1``, damping ``zeta - b k / 2``."""
    A = np.array([[0.0, 1.0], [-1.0, -2 * zeta]])
    return LinearModel(A, [[0.0], [b]], [[0.0, 1.0]], name=name, input_names=("u",),
                       output_names=("y",))


def test_optimiser_reaches_the_hand_computed_max_min_damping():
    """Two plants, one static gain k: zeta_A = 0.3 - k/2, zeta_B = 0.02 + k/4. The max-min
    is at the kink where they tie: k* = 0.28 * 4/3, zeta* = 0.3 - k*/2 = 0.113333..."""
    plants = [velocity_plant(0.3, 1.0, "A"), velocity_plant(0.02, -0.5, "B")]
    layout = Layout(0, 1, 1, feedthrough=True)
    region = Region(1e-3, 100.0, None, 1.0)
    problem = MinDampingProblem([LoopPlant.of(m, ("y",), ("u",)) for m in plants], layout,
                                region, penalty=10.0)
    x, final, trace = maximise_min_damping(problem, np.array([-0.5]),
                                           Options(max_iterations=200, wall_time_s=30))
    k_star = 0.28 * 4 / 3
    assert x[0] == pytest.approx(k_star, abs=1e-5)
    assert final.objective == pytest.approx(0.3 - k_star / 2, abs=1e-5)
    assert all(b >= a for a, b in zip(trace.merits, trace.merits[1:]))


def test_fixed_order_never_returns_worse_than_its_best_start(registry, tmp_path):
    plants = [oscillator(w, 0.02, b, 0.0, f"w{w}-b{b}") for w in (2.0, 2.3) for b in (1.0, 1.4)]
    hull = Hull(models=plants, base_dir=tmp_path)
    lead_lag = registry.create("synthesiser", "residue-lead-lag", {})
    start = lead_lag.design(hull, tuple(plants), Specification(0.05)).controller
    write_model(start, tmp_path / "start.npz")
    start_zeta = min_zeta(plants, start)
    synthesiser = registry.create("synthesiser", "fixed-order", {
        "order": 4, "random_starts": 1, "start_from_lead_lag": False, "max_iterations": 25,
        "start_controllers": ["start.npz"], "require_certificate": False})
    result = synthesiser.synthesise(hull, Specification(0.05), registry.create_backend())
    runs = result.diagnostics["runs"]
    best_start = max(r["start_merit"] for r in runs)
    assert runs[0]["start_min_damping"] == pytest.approx(start_zeta, abs=1e-9)
    assert result.controller is not None
    assert result.diagnostics["objective_min_damping"] >= best_start - 1e-12
    assert min_zeta(plants, result.controller) >= start_zeta - 1e-12
    assert all(r["merit"] >= r["start_merit"] for r in runs)


def test_fixed_order_is_deterministic_for_a_seed(registry):
    plants = [oscillator(2.0, 0.02, b, 0.0, f"b{b}") for b in (1.0, 1.3)]
    parameters = {"order": 2, "random_starts": 2, "max_iterations": 15, "seed": 7,
                  "require_certificate": False}
    designs = [registry.create("synthesiser", "fixed-order", parameters).design(
        Hull(models=plants), tuple(plants), Specification(0.05)) for _ in range(2)]
    first, second = (d.controller for d in designs)
    np.testing.assert_array_equal(first.A, second.A)
    np.testing.assert_array_equal(first.C, second.C)


# --------------------------------------------------------------------------------------------
# certification: an uncertified controller is never reported as certified
# --------------------------------------------------------------------------------------------
class GivenController(AlternativeSynthesiser):
    """Returns a fixed controller: isolates the acceptance and certification logic."""

    name = "given-controller"
    Parameters = CommonParameters
    controller = None

    def design(self, uncertainty, models, specification):
        return Candidate(self.controller, "given")


def _unstable_hull():
    """Both vertices have the double real pole -1, their midpoint the poles -1 +- 5 (one
    unstable): no Lyapunov matrix, common or vertex-dependent, can certify the hull."""
    B, C = [[1.0], [0.0]], [[1.0, 0.0]]
    first = LinearModel([[-1.0, 10.0], [0.0, -1.0]], B, C, name="v1", input_names=("u",),
                        output_names=("y",))
    second = first.replace(A=[[-1.0, 0.0], [10.0, -1.0]], name="v2")
    return Hull(models=[first, second])


@pytest.mark.parametrize("require", [True, False])
def test_uncertified_controller_is_never_reported_certified(registry, require):
    hull = _unstable_hull()
    plant = hull.vertices()[0]
    synthesiser = GivenController({"require_certificate": require})
    synthesiser.controller = make_controller([[-1.0]], [[0.0]], [[0.0]], [[0.0]], plant,
                                             ("y",), ("u",), "given")
    result = synthesiser.synthesise(hull, Specification(0.1), registry.create_backend())
    assert result.diagnostics["vertices_in_region"]  # the vertices alone look fine
    assert result.certificate is not None and not result.certificate.feasible
    assert result.diagnostics["certified"] is False
    assert result.diagnostics["certification"] == NOT_CERTIFIED
    assert set(result.diagnostics["certificates_tried"]) == {"quadratic-d-stability",
                                                             "vertex-dependent"}
    assert NOT_CERTIFIED in result.message
    if require:
        assert result.controller is None and not result.feasible
    else:
        assert result.controller is not None and "certified on the polytope" not in \
            result.message


def test_an_inaccurate_certificate_is_judged_by_its_eigenvalues(registry):
    """The same certificate matrices, reported optimal_inaccurate, certify exactly when they
    do reported optimal: the verdict is the eigenvalue check's."""
    plants = [oscillator(2.0, 0.02, b, 0.0, f"b{b}") for b in (1.0, 1.05)]
    synthesiser = registry.create("synthesiser", "residue-lead-lag",
                                  {"require_certificate": False})
    accurate = synthesiser.synthesise(Hull(models=plants), Specification(0.05),
                                      registry.create_backend("auto"))
    result = synthesiser.synthesise(Hull(models=plants), Specification(0.05),
                                    InaccurateBackend(registry.create_backend("auto")))
    assert result.controller is not None
    assert result.certificate.feasible == accurate.certificate.feasible
    assert result.certificate.checked_by.startswith("eigenvalues of ")
    if result.certificate.feasible:
        assert "ended optimal_inaccurate; checked by eigenvalues" in result.certificate.message


# --------------------------------------------------------------------------------------------
# baselines
# --------------------------------------------------------------------------------------------
def test_lqg_closed_loop_is_the_union_of_regulator_and_observer_poles(registry):
    """Separation principle: eig(A_cl) = eig(A - B K) u eig(A - L C)."""
    plant = oscillator(2.0, 0.02, 1.0, 0.0, "p")
    lqg = registry.create("synthesiser", "lqg", {"control_weight": 0.1})
    controller = lqg.design(Hull(models=[plant]), (plant,), Specification(0.05)).controller
    K = -controller.C
    L = controller.B
    expected = np.concatenate([np.linalg.eigvals(plant.A - plant.B @ K),
                               np.linalg.eigvals(plant.A - L @ plant.C)])
    actual = closed_loop(plant, controller).poles()
    np.testing.assert_allclose(np.sort_complex(actual), np.sort_complex(expected), atol=1e-8)


def test_hinf_closes_a_stable_nominal_loop_with_gamma_its_norm(registry):
    entry = registry.entry("synthesiser", "hinf-mixed-sensitivity")
    if not entry.available:
        pytest.skip(f"needs {entry.missing_requirements} ({entry.cls.licence_note})")
    import control

    from tcscframe.lti.norms import hinf_norm

    plant = oscillator(2.0, 0.02, 1.0, 0.0, "p")
    hinf = registry.create("synthesiser", "hinf-mixed-sensitivity", {})
    candidate = hinf.design(Hull(models=[plant]), (plant,), Specification(0.05))
    K = candidate.controller
    assert np.all(closed_loop(plant, K).poles().real < 0)
    # gamma is the norm of the generalised plant closed with K, measured independently
    P, _ = hinf.generalised_plant(plant, 0, 0)
    k = control.ss(K.A, K.B, K.C, K.D)
    loop = P.lft(k)
    model = LinearModel(np.asarray(loop.A), np.asarray(loop.B), np.asarray(loop.C),
                        np.asarray(loop.D))
    assert hinf_norm(model) == pytest.approx(candidate.diagnostics["gamma"], rel=1e-3)
