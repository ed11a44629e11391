"""The reused design certificate of the verify stage (tcscframe.run.verify) on a closed loop
whose Lyapunov matrix is known.

A plant that neither reaches nor sees the controller (``B = 0``, ``C = 0``) closes a block-diagonal loop
``blkdiag(A_plant, A_controller)``; with both blocks normal 2 x 2 oscillators, ``P = I`` is a
Lyapunov matrix of the dual form ``P A_cl`` for every sector below the smaller of their damping
ratios and for none above it (Chilali & Gahinet 1996: for a normal matrix the identity
certifies exactly its eigenvalues' region).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from support.independent import min_damping as independent_min_damping
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.run.verify import design_lyapunov_certificate, min_damping
from tcscframe.types import (CLOSED_LOOP_LYAPUNOV, Certificate, LinearModel, Specification,
                             damping_ratio)


class Hull(VertexPolytope):
    name = "hull"


def _block(zeta, omega):
    sigma, wd = -zeta * omega, omega * np.sqrt(1 - zeta ** 2)
    return np.array([[sigma, wd], [-wd, sigma]])


def _plant(zeta, name):
    return LinearModel(_block(zeta, 2.0), np.zeros((2, 1)), np.zeros((1, 2)), name=name,
                       input_names=("u",), output_names=("y",))


CONTROLLER = LinearModel(_block(0.5, 10.0), np.ones((2, 1)), np.ones((1, 2)),
                         input_names=("y",), output_names=("u",), name="K")


def _uncertainty(*zetas):
    return SimpleNamespace(uncertainty=Hull(models=[_plant(z, f"v{k}")
                                                    for k, z in enumerate(zetas)]))


def _design(P, feasible=True):
    return Certificate(feasible, "quadratic-d-stability", Specification(0.1), {}, {},
                       {} if P is None else {CLOSED_LOOP_LYAPUNOV: P}, None, "design")


def test_the_design_matrix_certifies_the_closed_loops_it_holds_for():
    uncertainty = _uncertainty(0.3, 0.35)
    spec = Specification(0.25)
    reused = design_lyapunov_certificate(CONTROLLER, uncertainty, spec, _design(np.eye(4)))
    assert reused is not None and reused.feasible is True
    assert reused.condition == "quadratic-d-stability"
    assert reused.specification == spec
    assert set(reused.margins) == {"v0:sector", "v1:sector", "lyapunov>0"}
    assert all(v < 0 for v in reused.margins.values())
    assert reused.condition_numbers == {"P": 1.0}
    np.testing.assert_array_equal(reused.lyapunov["P"], np.eye(4))
    assert reused.solve is None
    worst = max(reused.margins.values())
    assert reused.message == (
        "certified by the design's closed-loop Lyapunov matrix, re-checked by eigenvalues on "
        f"every vertex's closed loop (worst block margin {worst:.3g}); no LMI solved")
    assert reused.checked_by.startswith("the design's P_cl on this controller's closed "
                                        "loops: eigenvalues of 3 Jacobi-scaled blocks")


def test_no_reuse_when_the_matrix_fails_is_missing_or_does_not_fit():
    uncertainty = _uncertainty(0.3, 0.35)
    # above the plant's damping 0.3: no Lyapunov matrix can hold, the LMI must decide
    assert design_lyapunov_certificate(CONTROLLER, uncertainty, Specification(0.32),
                                       _design(np.eye(4))) is None
    # the matrix must be positive definite and of the closed loop's size
    assert design_lyapunov_certificate(CONTROLLER, uncertainty, Specification(0.25),
                                       _design(np.diag([1.0, 1.0, 1.0, -1.0]))) is None
    assert design_lyapunov_certificate(CONTROLLER, uncertainty, Specification(0.25),
                                       _design(np.eye(3))) is None
    assert design_lyapunov_certificate(CONTROLLER, uncertainty, Specification(0.25),
                                       _design(None)) is None
    # an infeasible design's matrix is no certificate, whatever it is
    assert design_lyapunov_certificate(CONTROLLER, uncertainty, Specification(0.25),
                                       _design(np.eye(4), feasible=False)) is None
    # a strip the closed loop meets, then one it does not (plant decay 0.6 1/s)
    assert design_lyapunov_certificate(CONTROLLER, uncertainty,
                                       Specification(0.1, min_decay_rate=0.5),
                                       _design(np.eye(4))) is not None
    assert design_lyapunov_certificate(CONTROLLER, uncertainty,
                                       Specification(0.1, min_decay_rate=0.65),
                                       _design(np.eye(4))) is None


def test_the_dual_form_is_the_one_checked():
    """``P A_cl`` (the design's dual form), not ``A_cl P``: with a non-normal closed loop
    ``A = S Lambda S^-1`` the matrix ``P = (S S^T)^-1`` certifies in the dual form only."""
    S = np.array([[1.0, 25.0], [0.0, 1.0]])
    A = S @ _block(0.3, 2.0) @ np.linalg.inv(S)
    plant = LinearModel(A, np.zeros((2, 1)), np.zeros((1, 2)), name="v",
                        input_names=("u",), output_names=("y",))
    uncertainty = SimpleNamespace(uncertainty=Hull(models=[plant]))
    T = np.zeros((4, 4))
    T[:2, :2], T[2:, 2:] = S, np.eye(2)
    dual = np.linalg.inv(T @ T.T)
    assert design_lyapunov_certificate(CONTROLLER, uncertainty, Specification(0.25),
                                       _design(dual)) is not None
    assert design_lyapunov_certificate(CONTROLLER, uncertainty, Specification(0.25),
                                       _design(T @ T.T)) is None


def test_min_damping_is_over_every_pole_and_nan_without_states():
    model = LinearModel(np.diag([-1.0, -2.0]), np.zeros((2, 1)), np.zeros((1, 2)))
    assert min_damping(model) == 1.0
    assert min_damping(_plant(0.3, "p")) == pytest.approx(0.3)
    loop = LinearModel(np.block([[_block(0.3, 2.0), np.zeros((2, 2))],
                                 [np.zeros((2, 2)), _block(0.1, 5.0)]]),
                       np.zeros((4, 1)), np.zeros((1, 4)))
    assert min_damping(loop) == pytest.approx(0.1)
    unstable = LinearModel([[0.5]], [[0.0]], [[0.0]])
    assert min_damping(unstable) == -1.0
    assert np.isnan(min_damping(LinearModel(np.zeros((0, 0)), np.zeros((0, 1)),
                                            np.zeros((1, 0)))))


def _two_machines(names=True):
    """Two equal machines (H = 3 s, synchronising coefficient K = 1 pu/rad, omega_0 = 120 pi
    rad/s) with damping D = 2 pu of their speed difference only: the equal-angle and the
    speed-drift directions make a double zero (the rigid-body modes); the relative motion
    ``s^2 + (D / 2H) s + omega_0 K / H = 0`` has ``zeta = (D / 2H) / (2 sqrt(omega_0 K / H))``."""
    omega_0, H, K, D = 120 * np.pi, 3.0, 1.0, 2.0
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = omega_0
    A[1, 0], A[1, 2], A[3, 0], A[3, 2] = -K / (2 * H), K / (2 * H), K / (2 * H), -K / (2 * H)
    A[1, 1] = A[3, 3] = -D / 2 / (2 * H)
    A[1, 3] = A[3, 1] = D / 2 / (2 * H)
    zeta = (D / (2 * H)) / (2 * np.sqrt(omega_0 * K / H))
    state_names = ("G1.delta", "G1.omega", "G2.delta", "G2.omega") if names else None
    return LinearModel(A, np.zeros((4, 1)), np.zeros((1, 4)), state_names=state_names), zeta


@pytest.mark.parametrize("names", [True, False])
def test_min_damping_leaves_out_the_rigid_body_modes_with_one_eigen_decomposition(
        names, monkeypatch):
    from tcscframe.analysis.rigid_body import rigid_body_mask

    model, zeta = _two_machines(names)
    poles = model.poles()
    # what min_damping computed when the structural test found the eigenvalues again
    before = float(min(damping_ratio(poles[~rigid_body_mask(model, poles)])))
    calls = []
    eigvals = np.linalg.eigvals

    def counted(a):
        calls.append(np.shape(a))
        return eigvals(a)

    monkeypatch.setattr(np.linalg, "eigvals", counted)
    value = min_damping(model)
    # one eigen-decomposition of A (the named test also takes the eigenvalues of A's 2 x 2
    # compression on the rigid-body directions)
    assert [shape for shape in calls if shape == (4, 4)] == [(4, 4)]
    assert value == before
    assert value == pytest.approx(zeta, rel=1e-9)


def test_given_eigenvalues_give_the_same_rigid_body_modes_and_must_be_the_model_s():
    from tcscframe.analysis.rigid_body import rigid_body_modes

    for names in (True, False):
        model, _ = _two_machines(names)
        poles = model.poles()
        given, found = rigid_body_modes(model, eigenvalues=poles), rigid_body_modes(model)
        assert given.eigenvalues == found.eigenvalues and given.kinds == found.kinds
        assert len(found.eigenvalues) == 2
        with pytest.raises(ValueError, match="3 eigenvalues given for a 4-state matrix"):
            rigid_body_modes(model, eigenvalues=poles[:3])


# --------------------------------------------------------------------------------------------
# The stage functions, on a context that holds only what they read
# --------------------------------------------------------------------------------------------
def _context(**validation):
    from tcscframe.registry import get_registry
    from tcscframe.schema import ValidationSpec

    messages = []
    experiment = SimpleNamespace(validation=ValidationSpec(**validation), plant=None,
                                 operating_points=[])
    return SimpleNamespace(experiment=experiment, registry=get_registry(),
                           progress=messages.append, messages=messages)


def _loops_min_damping(uncertainty, controller):
    from support.independent import loop_min_damping

    return loop_min_damping(uncertainty.uncertainty.vertices(), controller)


@pytest.fixture(scope="module")
def auto_backend():
    from tcscframe.registry import get_registry

    return get_registry().create_backend("auto")


def test_the_verification_backend_is_the_sections_the_designs_or_the_preferred_one(
        auto_backend):
    from tcscframe.run.verify import verification_backend

    design_backend = object()
    assert verification_backend(_context(lmi=False), design_backend) is None
    chosen = verification_backend(_context(solver={"name": "scs", "options": {"eps_abs": 1e-7}}),
                                  design_backend)
    assert chosen.name == "scs" and chosen.parameters.eps_abs == 1e-7
    assert verification_backend(_context(), design_backend) is design_backend
    assert verification_backend(_context(), None).name == auto_backend.name


def test_verify_controller_uses_the_sections_samples_and_seed(auto_backend):
    """Plants at 0.3 and 0.35 damping, controller at 0.5 and decoupled: the closed loops'
    least damping is 0.3 at every vertex and interior point."""
    from tcscframe.run.verify import verify_controller

    uncertainty = _uncertainty(0.3, 0.35)
    assert _loops_min_damping(uncertainty, CONTROLLER) == pytest.approx(0.3)
    context = _context(interior_samples=3, seed=4)
    checked = verify_controller(context, CONTROLLER, uncertainty, Specification(0.25),
                                auto_backend)
    assert checked.certificate.feasible and checked.meets_specification
    assert [p.kind for p in checked.points] == ["vertex"] * 2 + ["interior"] * 3
    # the interior points are the section's seed's (the polytope's own sample of 3 with seed 4)
    sampled = uncertainty.uncertainty.sample(3, 4)
    assert [p.name for p in checked.points[2:]] == [m.name for m in sampled]
    # ... the same models: a sample's pair (between 0.3 and 0.35) is its loop's least damped
    for point, model in zip(checked.points[2:], sampled):
        assert point.min_damping_ratio == pytest.approx(independent_min_damping(model.A))
    # the design's backend solves the LMI when the section names none
    clarabel = context.registry.create_backend("clarabel")
    assert verify_controller(context, CONTROLLER, uncertainty, Specification(0.25),
                             clarabel).certificate.solve.backend == "clarabel"
    only_vertices = verify_controller(context, CONTROLLER, uncertainty, Specification(0.25),
                                      auto_backend, samples=0)
    assert len(only_vertices.points) == 2
    eigenvalues_only = verify_controller(context, CONTROLLER, uncertainty,
                                         Specification(0.25), auto_backend, lmi=False)
    assert eigenvalues_only.certificate is None
    assert context.messages == []


def test_a_failed_quadratic_test_is_replaced_by_the_vertex_dependent_one_on_request(
        auto_backend):
    from tcscframe.run.verify import verify_controller

    uncertainty = _uncertainty(0.3, 0.35)
    asked = _context(interior_samples=0, lmi_condition="vertex-dependent-if-needed")
    # above 0.3 both refuse, but the record is the vertex-dependent test's
    refused = verify_controller(asked, CONTROLLER, uncertainty, Specification(0.32),
                                auto_backend)
    assert not refused.certificate.feasible
    assert "vertex-dependent" in refused.certificate.condition
    assert asked.messages == ["quadratic test failed; trying the vertex-dependent test"]
    # a quadratic certificate is kept as it is
    certified = verify_controller(asked, CONTROLLER, uncertainty, Specification(0.25),
                                  auto_backend)
    assert certified.certificate.condition == "quadratic-d-stability"
    assert len(asked.messages) == 1
    # without the request, the quadratic refusal stands
    plain = _context(interior_samples=0)
    quadratic = verify_controller(plain, CONTROLLER, uncertainty, Specification(0.32),
                                  auto_backend)
    assert quadratic.certificate.condition == "quadratic-d-stability"
    assert plain.messages == []


def test_the_tasks_offer_the_design_certificate_to_the_full_controller_only(auto_backend):
    from tcscframe.run.state import FULL, ControllerKind, ControllerRole
    from tcscframe.run.verify import verification_outcome, verification_tasks

    uncertainty = _uncertainty(0.3, 0.35)
    reduced = ControllerRole(ControllerKind.REDUCED, "r")
    compared = ControllerRole(ControllerKind.REDUCED, "c", compared=True)
    controllers = {FULL: CONTROLLER, reduced: CONTROLLER, compared: CONTROLLER}
    spec = Specification(0.25)
    context = _context(interior_samples=0)
    models, tasks = verification_tasks(context, controllers, uncertainty, spec, auto_backend,
                                       _design(np.eye(4)))
    assert models == () and list(tasks) == [FULL, reduced, compared]
    results = {role: task() for role, task in tasks.items()}
    assert results[FULL].checked.certificate.message.startswith(
        "certified by the design's closed-loop Lyapunov matrix")
    for role in (reduced, compared):
        assert results[role].role == role
        assert results[role].checked.certificate.message.startswith("certified")
        assert "design's" not in results[role].checked.certificate.message
    assert context.messages == ["verifying the full controller (order 2)",
                                "verifying the reduced controller (order 2)",
                                "verifying the reduced:c controller (order 2)"]
    # the section's list of labels selects the controllers verified
    chosen = _context(interior_samples=0, controllers=["full", "reduced:c"])
    _models, tasks = verification_tasks(chosen, controllers, uncertainty, spec, auto_backend)
    assert list(tasks) == [FULL, compared]
    outcome = verification_outcome(spec, (), results)
    assert outcome.specification == spec and outcome.controllers == results
    assert outcome.validation_models == () and dict(outcome.open_loop_modes) == {}


def test_verify_one_reuses_the_design_verdict_only_when_asked(auto_backend):
    from tcscframe.run.state import FULL
    from tcscframe.run.verify import verify_one

    uncertainty = _uncertainty(0.3, 0.35)
    # P = -I fails the check: no reuse by eigenvalues
    wrong = _design(-np.eye(4))
    spec = Specification(0.25)
    solved = verify_one(_context(interior_samples=0), FULL, CONTROLLER, (), uncertainty,
                        spec, auto_backend, wrong, design_verdict=False)
    assert solved.checked.certificate.feasible  # the LMI decided: certified
    assert "design's" not in solved.checked.certificate.message
    kept = verify_one(_context(interior_samples=0), FULL, CONTROLLER, (), uncertainty, spec,
                      auto_backend, wrong, design_verdict=True)
    assert kept.checked.certificate.message == (
        "design (the design's certification of this controller; not solved again)")
    # an infeasible design verdict, with the vertex-dependent test asked for, is re-tested
    refused = Certificate(False, "quadratic-d-stability", spec, {}, {}, {}, None, "design")
    context = _context(interior_samples=0, lmi_condition="vertex-dependent-if-needed")
    retested = verify_one(context, FULL, CONTROLLER, (), uncertainty, spec, auto_backend,
                          refused, design_verdict=True)
    assert "vertex-dependent" in retested.checked.certificate.condition
    assert retested.checked.certificate.feasible  # 0.25 < 0.3: the vertex-dependent LMI holds
    # with the LMI switched off no certificate is reused or solved
    off = verify_one(_context(interior_samples=0, lmi=False), FULL, CONTROLLER, (),
                     uncertainty, spec, auto_backend, _design(np.eye(4)), design_verdict=True)
    assert off.checked.certificate is None


def test_verify_one_checks_every_validation_model_by_its_closed_loop_poles(auto_backend):
    from tcscframe.run.state import FULL
    from tcscframe.run.verify import verify_one

    uncertainty = _uncertainty(0.3, 0.35)
    models = (_plant(0.3, "op-a"), _plant(0.2, "op-b"))
    result = verify_one(_context(interior_samples=0), FULL, CONTROLLER, models, uncertainty,
                        Specification(0.25), auto_backend)
    assert set(result.validation) == {"op-a", "op-b"}
    assert result.validation["op-a"].min_damping_ratio == pytest.approx(0.3)
    assert result.validation["op-b"].min_damping_ratio == pytest.approx(0.2)
    assert result.validation["op-a"].in_region and not result.validation["op-b"].in_region
    assert result.validation_min_damping_ratio == pytest.approx(0.2)
    assert result.modes is None and result.controller is CONTROLLER


def test_the_engineers_specification_is_judged_at_every_vertex_and_validation_model(
        auto_backend):
    """Target: the 0.32 Hz modes (the plants' pairs at 30 and 35 %, untouched by the
    decoupled controller) at 25 %, met at both vertices and the validation model; at 32 %
    the vertex at 30 % fails it."""
    from tcscframe.run.state import FULL
    from tcscframe.run.verify import verify_one

    uncertainty = _uncertainty(0.3, 0.35)
    models = (_plant(0.4, "op"),)

    def judged(target):
        context = _context(interior_samples=0, modes={
            "targets": [{"band_hz": [0.1, 1.0], "min_damping_ratio": target}]})
        return verify_one(context, FULL, CONTROLLER, models, uncertainty,
                          Specification(0.2), auto_backend).modes

    met = judged(0.25)
    assert met.passed
    assert {v.point for v in met.verdicts} == {"v0", "v1", "op"}
    missed = judged(0.32)
    assert not missed.passed
    assert {v.point for v in missed.verdicts if not v.passed} == {"v0"}


class Counting:
    """A backend that counts its solves, and a registry whose backends are such."""

    def __init__(self, backend, solves):
        self.backend, self.solves = backend, solves

    def __getattr__(self, name):
        return getattr(self.backend, name)

    def solve_lmi(self, problem, *, verbose=False):
        self.solves.append(problem.name)
        return self.backend.solve_lmi(problem, verbose=verbose)


def _counting_context(solves, **validation):
    from tcscframe.registry import get_registry

    context = _context(**validation)
    registry = get_registry()
    context.registry = SimpleNamespace(
        create_backend=lambda *args: Counting(registry.create_backend(*args), solves))
    return context


#: a controller whose own pair (0.2 at 10 rad/s) is below the plants' 0.3: with it the
#: closed loops miss a sector of 0.25 that the open loops meet
LOW = LinearModel(_block(0.2, 10.0), np.ones((2, 1)), np.ones((1, 2)), input_names=("y",),
                  output_names=("u",), name="K-low")


def test_a_reused_certificate_solves_no_lmi(auto_backend):
    from tcscframe.run.state import FULL
    from tcscframe.run.verify import verify_one

    uncertainty, spec = _uncertainty(0.3, 0.35), Specification(0.25)
    for validation in ({}, {"lmi_condition": "vertex-dependent-if-needed"}):
        solves = []
        design_backend = Counting(auto_backend, solves)
        # by eigenvalues (P = I holds), and by the design's verdict (P = -I does not)
        for P, verdict in ((np.eye(4), False), (-np.eye(4), True)):
            context = _counting_context(solves, interior_samples=0, **validation)
            result = verify_one(context, FULL, CONTROLLER, (), uncertainty, spec,
                                design_backend, _design(P), design_verdict=verdict)
            assert result.checked.certificate.feasible
            assert solves == [], (validation, verdict)
            assert context.messages == ["verifying the full controller (order 2)"]
    # a refused design verdict re-tested by the vertex-dependent LMI, with the design's
    # backend, and no quadratic LMI before it
    solves, elsewhere = [], []
    context = _counting_context(elsewhere, interior_samples=0,
                                lmi_condition="vertex-dependent-if-needed")
    refused = Certificate(False, "quadratic-d-stability", spec, {}, {}, {}, None, "design")
    result = verify_one(context, FULL, LOW, (), uncertainty, spec,
                        Counting(auto_backend, solves), refused, design_verdict=True)
    assert not result.checked.certificate.feasible  # the loop's 0.2 < 0.25
    assert "vertex-dependent" in result.checked.certificate.condition
    assert solves and all("vertex" in name for name in solves), solves
    assert elsewhere == []
    assert context.messages == ["verifying the full controller (order 2)"]


def test_without_the_design_verdict_the_lmi_decides(auto_backend):
    """By default a design certificate that fails the re-check is not the verdict: the LMI
    is solved, by the design's backend; with vertex-dependent-if-needed the quadratic test
    still comes first."""
    from tcscframe.run.state import FULL
    from tcscframe.run.verify import verification_tasks, verify_one

    uncertainty, spec = _uncertainty(0.3, 0.35), Specification(0.25)
    clarabel = _context().registry.create_backend("clarabel")
    solved = verify_one(_context(interior_samples=0), FULL, CONTROLLER, (), uncertainty, spec,
                        clarabel, _design(-np.eye(4)))
    assert solved.checked.certificate.message.startswith("certified")
    assert solved.checked.certificate.solve.backend == "clarabel"
    _models, tasks = verification_tasks(_context(interior_samples=0), {FULL: CONTROLLER},
                                        uncertainty, spec, clarabel, _design(-np.eye(4)))
    by_task = tasks[FULL]().checked.certificate
    assert by_task.message.startswith("certified") and "not solved again" not in \
        by_task.message
    assert by_task.solve.backend == "clarabel"
    _models, tasks = verification_tasks(_context(interior_samples=0), {FULL: CONTROLLER},
                                        uncertainty, spec, clarabel, _design(-np.eye(4)),
                                        design_verdict=True)
    assert tasks[FULL]().checked.certificate.message.endswith("not solved again)")
    quadratic_first = verify_one(
        _context(interior_samples=0, lmi_condition="vertex-dependent-if-needed"), FULL,
        CONTROLLER, (), uncertainty, spec, clarabel)
    assert quadratic_first.checked.certificate.condition == "quadratic-d-stability"


def test_the_vertex_dependent_test_is_of_the_closed_loop():
    """LOW's closed loops miss 0.25 (its own pair at 0.2) where the open loops meet it."""
    from tcscframe.run.verify import verify_controller

    uncertainty = _uncertainty(0.3, 0.35)
    assert _loops_min_damping(uncertainty, LOW) == pytest.approx(0.2)
    context = _context(interior_samples=0, lmi_condition="vertex-dependent-if-needed")
    checked = verify_controller(context, LOW, uncertainty, Specification(0.25),
                                context.registry.create_backend("clarabel"))
    assert "vertex-dependent" in checked.certificate.condition
    assert not checked.certificate.feasible


def test_the_mode_tables_are_the_loops_and_the_open_loops():
    """The loop's pairs: the plant's 0.32 Hz at 30 % and the controller's 1.38 Hz at 50 %."""
    from tcscframe.run.state import FULL
    from tcscframe.run.verify import verification_outcome, verify_one

    plant = _plant(0.3, "op")
    result = verify_one(_context(interior_samples=0, lmi=False), FULL, CONTROLLER, (plant,),
                        _uncertainty(0.3, 0.35), Specification(0.25), None)
    modes = result.validation["op"].modes
    expected = [(2.0 * np.sqrt(1 - 0.09) / (2 * np.pi), 0.3),
                (10.0 * np.sqrt(1 - 0.25) / (2 * np.pi), 0.5)]
    assert [(m["frequency_hz"], m["damping_ratio"]) for m in modes] == \
        [pytest.approx(e) for e in expected]
    outcome = verification_outcome(Specification(0.25), (plant,), {})
    (record,) = outcome.open_loop_modes["op"]
    assert (record["frequency_hz"], record["damping_ratio"]) == pytest.approx(expected[0])


def test_the_validation_models_are_the_validation_plant_at_every_point():
    """The design points, then the section's own, each linearised from the plant built with
    the section's parameters (a plant and a lineariser that only record what they get)."""
    from tcscframe.run.verify import validation_models

    context = _context(plant_parameters={"gain": 2.0},
                       operating_points=[{"name": "val", "parameters": {"load": 3}}])
    built = []

    def plant(overrides=None):
        built.append(overrides)
        return SimpleNamespace(equilibrium=lambda point: (point.name, dict(point.parameters)))

    def linearise(_plant, equilibrium):
        name, parameters = equilibrium
        return _plant_named(name, parameters)

    def _plant_named(name, parameters):
        return LinearModel(-np.eye(1) * (1 + len(parameters)), np.zeros((1, 1)),
                           np.zeros((1, 1)), name=name)

    from tcscframe.schema import OperatingPointSpec

    context.plant = plant
    context.experiment.plant = SimpleNamespace(name="recorded")
    context.experiment.operating_points = [OperatingPointSpec(name="design")]
    context.experiment.lineariser = SimpleNamespace(name="recording", parameters={"k": 1})
    created = []
    context.registry = SimpleNamespace(create=lambda kind, name, parameters: (
        created.append((kind, name, parameters))
        or SimpleNamespace(linearise=linearise)))
    models = validation_models(context)
    assert built == [{"gain": 2.0}]
    assert created == [("lineariser", "recording", {"k": 1})]
    assert [m.name for m in models] == ["design", "val"]
    assert [float(m.A[0, 0]) for m in models] == [-1.0, -2.0]
    assert context.messages == ["linearised 2 operating points (validation model, 1 states)"]
