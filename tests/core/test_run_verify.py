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
