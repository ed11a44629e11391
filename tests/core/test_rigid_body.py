"""Rigid-body and reference modes recognised from the model's structure
(tcscframe.analysis.rigid_body), on an analytic multimachine swing model with PST's +-0.0117
pair and on the 68-bus PST case."""

import numpy as np
import pytest

from tcscframe.analysis import diagnose, remove_reference_mode, rigid_body_modes, verify
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.types import LinearModel, Specification

OMEGA_0 = 2 * np.pi * 60
PAIR = 0.0117   # PST's rigid-body pair of the exported 68-bus models, 1/s


class Hull(VertexPolytope):
    name = "hull"

    def __init__(self, models):
        super().__init__(models=list(models))

    def _load_vertices(self):
        return list(self._input_models)


def swing_model(n=4, epsilon=0.0, damping=0.0, governor=False, names=True):
    """``n`` machines in absolute angles (``delta_i' = omega_0 omega_i``), synchronising
    coefficients on a ring, damping of speed *differences* only (a common speed meets no
    torque: constant mechanical power) and a washout state on machine 1 whose output adds
    damping torque. ``epsilon`` perturbs every speed row by ``epsilon * sum(delta)`` (as a
    finite-difference linearisation does), which splits the zero Jordan block into
    ``+-sqrt(epsilon omega_0)``. ``damping`` > 0 with ``governor`` adds speed damping and a
    slow real governor mode (a genuine slow mode, no rigid body)."""
    rng = np.random.default_rng(4)
    H = 3.0 + rng.random(n)
    K = np.zeros((n, n))
    for i in range(n):
        j = (i + 1) % n
        K[i, j] = K[j, i] = 1.0 + rng.random()
    L = np.diag(K.sum(axis=1)) - K                       # Laplacian: L @ ones = 0
    m = 2 * n + 1 + (1 if governor else 0)
    A = np.zeros((m, m))
    d, w = np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)
    A[d, w] = OMEGA_0
    A[np.ix_(w, d)] = -L / (2 * H[:, None])
    A[np.ix_(w, w)] = -0.5 * (np.eye(n) - np.ones((n, n)) / n) / (2 * H[:, None])
    wash = 2 * n                                         # x_w' = (omega_1 - x_w) / T_w
    A[wash, w[0]], A[wash, wash] = 1 / 3.0, -1 / 3.0
    A[w[0], w[0]] -= 2.0 / (2 * H[0])
    A[w[0], wash] += 2.0 / (2 * H[0])
    A[np.ix_(w, d)] += epsilon
    if damping:
        A[w, w] -= damping / (2 * H)
    if governor:                                         # slow real mode, seen by machine 1
        g = m - 1
        A[g, g], A[w[0], g] = -0.01, 0.05
    names_ = [f"G{k + 1}.{s}" for k in range(n) for s in ("delta", "omega")] + ["G1.wash"]
    names_ += ["G1.gov"] if governor else []
    B = np.zeros((m, 1))
    B[w[0], 0] = 1.0
    C = np.zeros((1, m))
    C[0, w[0]] = 1.0
    return LinearModel(A, B, C, state_names=names_ if names else None, name="swing")


def pst_pair_model(sign=1.0, names=True):
    """The swing model perturbed so that the rigid-body pair sits at +-0.0117 (real) or
    +-0.0117j (sign -1)."""
    base = swing_model(epsilon=1e-8)
    lam = np.sort(np.abs(np.linalg.eigvals(base.A)))[0]
    return swing_model(epsilon=sign * 1e-8 * (PAIR / lam) ** 2, names=names)


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("names", [True, False])
def test_the_pst_pair_is_recognised_by_structure(sign, names):
    model = pst_pair_model(sign, names)
    lam = np.linalg.eigvals(model.A)
    pair = lam[np.argsort(np.abs(lam))[:2]]
    np.testing.assert_allclose(np.abs(pair), PAIR, rtol=1e-2)
    found = rigid_body_modes(model)
    assert len(found.eigenvalues) == 2
    np.testing.assert_allclose(np.sort_complex(np.array(found.eigenvalues)),
                               np.sort_complex(pair), atol=1e-9)
    if names:
        assert found.kinds == ("equal-angle", "speed-drift")
        assert found.evidence == "state names"
        # the speed-drift direction: every speed 1, and the washout's steady response
        v = found.directions[:, 1]
        assert np.allclose(v[1:8:2], 1.0) and v[8] == pytest.approx(1.0)
    else:
        assert found.evidence == "null space"


def test_a_genuine_slow_mode_and_speed_damping_are_no_rigid_body():
    """With speed damping the speed drift is a damped real mode and the slow governor mode
    (-0.01 1/s, as small as PST's pair) is physical: only the exact equal-angle mode is found,
    by names and without."""
    model = swing_model(damping=0.8, governor=True)
    lam = np.linalg.eigvals(model.A)
    assert np.any(np.abs(lam + 0.01) < 2e-3)            # the slow mode is there
    for m in (model, LinearModel(model.A, model.B, model.C)):
        found = rigid_body_modes(m)
        assert len(found.eigenvalues) == 1 and abs(found.eigenvalues[0]) < 1e-9


@pytest.mark.parametrize("exact", [True, False])
def test_removal_takes_out_both_directions_and_keeps_every_other_mode(exact):
    """Exact (to round-off) on the unperturbed model, whose directions are invariant; on the
    perturbed one the other modes move by the perturbation's order (a few 1e-5 here)."""
    model = swing_model() if exact else pst_pair_model()
    removed = remove_reference_mode([model])
    reduced = removed.models[0]
    assert reduced.n_states == model.n_states - 2
    assert removed.kinds == ("equal-angle", "speed-drift")
    assert removed.residuals["swing"]["A"] < (1e-14 if exact else 1e-8)
    full = np.linalg.eigvals(model.A)
    others = np.sort_complex(full[np.argsort(np.abs(full))[2:]])
    kept = np.sort_complex(np.linalg.eigvals(reduced.A))
    np.testing.assert_allclose(kept, others, rtol=1e-9 if exact else 1e-3)
    assert np.min(np.abs(kept)) > 0.05


def test_diagnosis_and_verification_leave_the_pair_out():
    model = pst_pair_model()
    report = diagnose([model], Specification(0.01))
    rigid = [m for m in report.modes if m.rigid_body]
    assert rigid and all(abs(abs(m.eigenvalue) - PAIR) < 1e-4 for m in rigid)
    # both real modes of the pair, the stable one too: a damping ratio of 1 would put it
    # inside every sector, but a rigid-body mode is outside them all
    assert sorted(np.sign(m.eigenvalue.real) for m in rigid) == [-1.0, 1.0]
    assert not any(m.rigid_body for m in report.hardest_modes("specification", 10))
    # a zero controller: the open loop's oscillatory modes are damped, the pair is excluded
    zero = LinearModel(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)),
                       input_names=model.output_names, output_names=model.input_names)
    result = verify(zero, Hull([model]), Specification(0.001), None, interior_samples=0)
    point = result.points[0]
    assert point.in_region and len(point.rigid_body) == 2
    lam = np.linalg.eigvals(model.A)
    oscillatory = lam[np.argsort(np.abs(lam))[2:]]
    assert point.min_damping_ratio == pytest.approx(
        float(np.min(-oscillatory.real / np.abs(oscillatory))))


@pytest.mark.parametrize("reference", ["none", "swing"])
def test_the_68_bus_model_has_its_structural_modes(reference):
    """PST's 68-bus case (data16m, its PSS on G9): absolute angles give the equal-angle and
    speed-drift pair, a reference machine the speed drift only; a finite-difference-sized
    perturbation of every entry (3e-7 relative) keeps them recognised."""
    from tcscframe import api

    plant = api.plant("pst-case", file="data16m", reference_machine=reference,
                      inputs=["G9.Vref"], outputs=["G9.omega"])
    _eq, model = api.linearise(plant, "base")
    kinds = ("equal-angle", "speed-drift") if reference == "none" else ("speed-drift",)
    rng = np.random.default_rng(0)
    noisy = model.A * (1 + 3e-7 * rng.standard_normal(model.A.shape))
    for A in (model.A, noisy):
        found = rigid_body_modes(LinearModel(A, model.B, model.C,
                                             state_names=model.state_names))
        assert found.kinds == kinds
        lam = np.linalg.eigvals(A)
        smallest = lam[np.argsort(np.abs(lam))[:len(kinds)]]
        np.testing.assert_allclose(np.sort_complex(np.array(found.eigenvalues)),
                                   np.sort_complex(smallest), atol=1e-9)
    if reference == "swing":
        # a real speed damping (0.5 1/s on every machine) makes the drift a damped mode
        damping = np.diag([0.5 if n.endswith(".omega") else 0.0 for n in model.state_names])
        damped = LinearModel(model.A - damping, model.B, model.C,
                             state_names=model.state_names)
        assert not rigid_body_modes(damped)


def test_stacked_points_equal_one_closed_loop_at_a_time():
    """verify's interior samples and operating points (their closed loops stacked, the
    rigid-body states named once) against :func:`_point` of each closed loop built alone: the
    same eigenvalues, damping, verdict and rigid-body mode, on models that have one."""
    from tcscframe.analysis.verification import _point
    from tcscframe.lti.loops import closed_loop

    models = [pst_pair_model(), swing_model(epsilon=2e-8, damping=0.01),
              swing_model(epsilon=1e-9)]
    for k, model in enumerate(models):
        object.__setattr__(model, "name", f"vertex-{k}")
    controller = LinearModel([[-2.0]], [[0.5]], [[-0.3]], input_names=models[0].output_names,
                             output_names=models[0].input_names, state_names=("q",))
    spec = Specification(0.001)
    hull = Hull(models)
    result = verify(controller, hull, spec, None, interior_samples=6, seed=3,
                    extra_models=models)
    alone = [_point(closed_loop(m, controller), kind, spec) for kind, group in
             (("vertex", models), ("interior", hull.sample(6, 3)), ("operating-point", models))
             for m in group]
    assert len(result.points) == len(alone) == 12
    assert all(len(p.rigid_body) == 1 for p in result.points)  # the equal-angle mode
    for stacked, single in zip(result.points, alone):
        assert (stacked.name, stacked.kind, stacked.in_region) == \
            (single.name, single.kind, single.in_region)
        np.testing.assert_allclose(stacked.eigenvalues, single.eigenvalues, rtol=1e-12,
                                   atol=1e-12)
        assert stacked.min_damping_ratio == pytest.approx(single.min_damping_ratio, rel=1e-10)
        np.testing.assert_allclose(stacked.rigid_body, single.rigid_body, rtol=1e-9,
                                   atol=1e-12)
