"""The modal verification LMI (tcscframe.analysis.modal_lmi) on families with a known answer.

The family ``M_k = S blkdiag(sigma_k,j I + omega_k,j J, -r_k) S^-1`` shares one similarity
``S``: in its coordinates every vertex is block diagonal and normal, so ``X = S S^T`` is a
common Lyapunov matrix for every region that contains all the vertices' eigenvalues, and no
Lyapunov matrix exists for a region that leaves one of them out (a certificate of the hull
certifies each vertex; Chilali & Gahinet 1996, Theorem 2.2). The region's bounds — damping,
decay rate, pole magnitude — are therefore decided by the vertices' eigenvalues computed here
with numpy. A certificate found is re-checked by the sector block built in tests/support.
"""

import numpy as np
import pytest

from support.independent import min_damping, sector_lmi_margin
from tcscframe.analysis.modal_lmi import critical_groups, modal_certificate, real_modal_basis
from tcscframe.registry import get_registry
from tcscframe.types import Specification

#: (sigma, omega) of the two complex pairs and the real pole of each vertex
VERTICES = [((-0.3, 2.0), (-0.8, 5.0), -1.5),
            ((-0.35, 2.2), (-0.9, 5.5), -2.0),
            ((-0.28, 1.9), (-0.85, 4.8), -1.2)]


@pytest.fixture(scope="module")
def backend():
    return get_registry().create_backend("auto")


def _family():
    rng = np.random.default_rng(7)
    S = np.diag([1.0, 3.0, 0.5, 2.0, 1.0]) @ (rng.standard_normal((5, 5)) + 3 * np.eye(5))
    family = {}
    for k, (first, second, real) in enumerate(VERTICES):
        modal = np.zeros((5, 5))
        for offset, (sigma, omega) in ((0, first), (2, second)):
            modal[offset:offset + 2, offset:offset + 2] = [[sigma, omega], [-omega, sigma]]
        modal[4, 4] = real
        family[f"v{k}"] = S @ modal @ np.linalg.inv(S)
    return family


def _eigenvalues(family):
    return np.concatenate([np.linalg.eigvals(M) for M in family.values()])


def test_the_real_modal_basis_block_diagonalises_with_orthogonal_unit_columns():
    M = _family()["v0"]
    basis = real_modal_basis(M)
    assert sorted(len(g) for g in basis.groups) == [1, 2, 2]
    assert sorted(i for g in basis.groups for i in g) == list(range(5))
    np.testing.assert_allclose(basis.T_inv, np.linalg.inv(basis.T), atol=1e-12)
    modal = basis.T_inv @ M @ basis.T
    eigenvalues = np.linalg.eigvals(M)
    for group, lam in zip(basis.groups, basis.eigenvalues):
        assert lam.imag >= 0
        assert np.min(np.abs(eigenvalues - lam)) < 1e-10
        block = modal[np.ix_(group, group)]
        if len(group) == 1:
            assert block[0, 0] == pytest.approx(lam.real, abs=1e-10)
            assert np.linalg.norm(basis.T[:, group[0]]) == pytest.approx(1.0)
        else:
            # [[s, w], [-w, s]] with w = Im lambda > 0
            np.testing.assert_allclose(block, [[lam.real, lam.imag], [-lam.imag, lam.real]],
                                       atol=1e-10)
            a, b = basis.T[:, group[0]], basis.T[:, group[1]]
            assert a @ b == pytest.approx(0.0, abs=1e-12)
            assert a @ a + b @ b == pytest.approx(1.0)
    mask = np.zeros_like(modal, bool)
    for group in basis.groups:
        mask[np.ix_(group, group)] = True
    assert np.max(np.abs(modal[~mask])) < 1e-10
    assert basis.condition == pytest.approx(np.linalg.cond(basis.T))
    # a conjugate listed first is turned round: the group's eigenvalue has Im >= 0
    flipped = real_modal_basis(np.array([[-1.0, -3.0], [3.0, -1.0]]))
    assert flipped.eigenvalues[0] == pytest.approx(-1.0 + 3.0j)


def test_critical_groups_take_the_least_damped_modes_until_the_block_is_full():
    family = _family()
    mean = sum(family.values()) / len(family)
    basis = real_modal_basis(mean)
    spec = Specification(0.05)
    # the groups by their mean eigenvalue: the 2 rad/s pair (worst vertex damping 0.146), the
    # 5 rad/s pair (0.158) and the real pole (damping 1)
    frequency = np.abs(basis.eigenvalues.imag)
    pair_least = int(np.argmin(np.where(frequency > 0, frequency, np.inf)))
    pair_next = int(np.argmax(frequency))
    real = int(np.argmin(frequency))
    assert frequency[pair_least] == pytest.approx(2.03, abs=0.01)
    assert len({pair_least, pair_next, real}) == 3
    # the least damped pair first, then the other, the real pole last; a group that does not
    # fit ends the choice
    assert critical_groups(basis, family, spec, 2) == [pair_least]
    assert critical_groups(basis, family, spec, 3) == [pair_least]
    assert critical_groups(basis, family, spec, 4) == sorted([pair_least, pair_next])
    assert critical_groups(basis, family, spec, 5) == sorted([pair_least, pair_next, real])
    assert critical_groups(basis, family, spec, 1) == []



def test_critical_groups_follow_the_specification_region():
    """A fast, lightly damped pair (-1.2 +- 20j, damping 0.06, decay 1.2 1/s) and a slow, well
    damped one (-0.3 +- 1j, damping 0.29, decay 0.3 1/s). With a damping ratio of 0.03 alone
    the fast pair is nearer the boundary (margin 0.03 against 0.26); with a decay rate of
    0.29 1/s as well the slow pair is (its strip margin 0.01), and with a disk of radius 20.1
    rad/s the fast pair again (its disk margin 0.003, the slow pair's 0.95)."""
    modal = np.zeros((5, 5))
    modal[:2, :2] = [[-1.2, 20.0], [-20.0, -1.2]]
    modal[2:4, 2:4] = [[-0.3, 1.0], [-1.0, -0.3]]
    modal[4, 4] = -5.0
    rng = np.random.default_rng(3)
    S = rng.standard_normal((5, 5)) + 4 * np.eye(5)
    family = {"v": S @ modal @ np.linalg.inv(S)}
    basis = real_modal_basis(family["v"])
    frequency = np.abs(basis.eigenvalues.imag)
    fast, slow = int(np.argmax(frequency)), int(np.argmin(np.where(frequency > 0, frequency,
                                                                   np.inf)))
    assert frequency[fast] == pytest.approx(20.0) and frequency[slow] == pytest.approx(1.0)
    assert critical_groups(basis, family, Specification(0.03), 2) == [fast]
    assert critical_groups(basis, family, Specification(0.03, min_decay_rate=0.29), 2) == [slow]
    assert critical_groups(basis, family, Specification(0.03, min_decay_rate=0.29,
                                                        max_pole_magnitude=20.1), 2) == [fast]

@pytest.mark.parametrize("structure, full_block, label, unknowns", [
    ("blocks", 2, "blocks, full block of 2", 3 + 3 + 1),
    ("blocks", 4, "blocks, full block of 4", 10 + 1),
    ("full", 2, "dense", 15),
    ("blocks", 5, "dense", 15)])
def test_the_modal_lmi_certifies_below_and_refuses_above_the_vertex_damping(
        backend, structure, full_block, label, unknowns):
    family = _family()
    zeta = min(min_damping(M) for M in family.values())
    below = modal_certificate(family, Specification(0.9 * zeta), backend,
                              structure=structure, full_block=full_block)
    assert below.feasible, below.message
    assert below.condition == f"quadratic-d-stability (modal, {label})"
    assert below.message.startswith("certified")
    # certified in the original coordinates (the eigenvalue check below): no modal fallback
    assert "modal coordinates" not in below.message
    assert not below.checked_by.startswith("in the closed-loop modal coordinates")
    assert below.solve is not None and below.solve.backend == backend.name
    assert f"; {unknowns} unknowns, " in below.message
    X = below.lyapunov["X"]
    assert np.linalg.eigvalsh(X)[0] > 0
    assert max(sector_lmi_margin(M, X, 0.9 * zeta) for M in family.values()) < 0
    T = below.lyapunov["T"]
    np.testing.assert_allclose(T @ below.lyapunov["X (modal)"] @ T.T, X, rtol=1e-10,
                               atol=1e-12 * np.abs(X).max())
    assert below.condition_numbers["T"] == pytest.approx(np.linalg.cond(T))
    assert below.condition_numbers["X"] == pytest.approx(np.linalg.cond(X), rel=1e-6)
    assert set(below.margins) == {f"v{k}:sector" for k in range(3)} | {"lyapunov>0"}
    assert all(v < 0 for v in below.margins.values())
    above = modal_certificate(family, Specification(min(1.05 * zeta, 0.99)), backend,
                              structure=structure, full_block=full_block)
    assert not above.feasible
    assert "numerical failure" not in above.message, above.message
    assert above.message.startswith("not certified: no Lyapunov matrix of this structure")
    assert ("(a sufficient test: the dense one may still succeed)" in above.message) is \
        (label != "dense")
    assert "no such matrix" in above.message


@pytest.mark.parametrize("bound", ["decay", "magnitude"])
def test_the_strip_and_the_disk_are_scaled_with_the_time_scale(backend, bound):
    """Decay rate and pole magnitude are rates: the modal LMI divides them by its time scale
    (about 3 1/s here). The verdict flips where the vertices' eigenvalues say."""
    family = _family()
    eigenvalues = _eigenvalues(family)
    if bound == "decay":
        edge = float(np.min(-eigenvalues.real))            # 0.28 1/s

        def spec(factor):
            return Specification(0.05, min_decay_rate=factor * edge)
    else:
        edge = float(np.max(np.abs(eigenvalues)))          # about 5.6 rad/s

        def spec(factor):
            return Specification(0.05, max_pole_magnitude=edge / factor)
    inside = modal_certificate(family, spec(0.9), backend, structure="full")
    assert inside.feasible, inside.message
    key = "strip" if bound == "decay" else "disk"
    assert {f"v{k}:{key}" for k in range(3)} <= set(inside.margins)
    outside = modal_certificate(family, spec(1.1), backend, structure="full")
    assert not outside.feasible


def test_an_unknown_structure_is_refused(backend):
    with pytest.raises(ValueError, match=r"^structure must be one of \('blocks', 'full'\)$"):
        modal_certificate(_family(), Specification(0.05), backend, structure="dense")


def test_the_defaults_are_the_blocks_structure_with_a_full_block_of_thirty(backend):
    """Five states: within the default full block of 30 the blocks structure is the dense
    LMI, certified below the vertex damping."""
    family = _family()
    zeta = min(min_damping(M) for M in family.values())
    result = modal_certificate(family, Specification(0.9 * zeta), backend)
    assert result.feasible and result.condition == "quadratic-d-stability (modal, dense)"
