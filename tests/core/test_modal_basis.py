"""Real modal coordinates of defective and repeated-eigenvalue matrices (a PSS with two
identical lead-lag stages in series is a Jordan block)."""

import numpy as np
import pytest

from tcscframe.analysis.modal_lmi import real_modal_basis

OSCILLATOR = np.array([[-0.1, 3.0], [-3.0, -0.1]])


def _off_block(basis, M):
    modal = basis.T_inv @ M @ basis.T
    mask = np.zeros(modal.shape, bool)
    for group in basis.groups:
        mask[np.ix_(group, group)] = True
    return float(np.abs(modal[~mask]).max(initial=0.0))


def test_a_jordan_block_is_one_real_group():
    basis = real_modal_basis(np.array([[-1.0, 1.0], [0.0, -1.0]]))
    assert basis.groups == ((0, 1),)
    assert basis.eigenvalues[0] == -1.0
    assert basis.condition < 10


def test_complex_and_real_jordan_blocks_in_a_random_basis():
    jordan = np.block([
        [OSCILLATOR, np.eye(2), np.zeros((2, 2))],
        [np.zeros((2, 2)), OSCILLATOR, np.zeros((2, 2))],
        [np.zeros((2, 4)), np.array([[-2.0, 1.0], [0.0, -2.0]])]])
    R = np.random.default_rng(0).standard_normal((6, 6))
    M = R @ jordan @ np.linalg.inv(R)
    basis = real_modal_basis(M)
    assert sorted(len(g) for g in basis.groups) == [2, 4]
    assert _off_block(basis, M) < 1e-10 * np.abs(M).max()
    assert basis.condition < 1e4          # the eigenvector matrix's was about 1e8
    eigenvalues = sorted(basis.eigenvalues, key=lambda z: z.real)
    np.testing.assert_allclose(eigenvalues, [-2.0, -0.1 + 3.0j], atol=1e-6)


def test_repeated_but_diagonalisable_modes_keep_their_own_blocks():
    M = np.block([[OSCILLATOR, np.zeros((2, 2))], [np.zeros((2, 2)), OSCILLATOR]])
    basis = real_modal_basis(M)
    assert basis.groups == ((0, 1), (2, 3))
    assert _off_block(basis, M) == 0.0


def test_a_generic_matrix_gets_its_eigenvector_basis():
    M = np.random.default_rng(3).standard_normal((9, 9)) - 3 * np.eye(9)
    basis = real_modal_basis(M)
    widths = [len(g) for g in basis.groups]
    assert sum(widths) == 9 and max(widths) <= 2
    assert _off_block(basis, M) < 1e-12 * np.abs(M).max()
    np.testing.assert_allclose(np.sort_complex(np.array([
        z for z in np.linalg.eigvals(M) if z.imag >= 0])), np.sort_complex(basis.eigenvalues),
        atol=1e-12)


@pytest.mark.parametrize("size", [3, 4])
def test_larger_jordan_blocks(size):
    J = -0.5 * np.eye(size) + np.diag(np.ones(size - 1), 1)
    R = np.random.default_rng(size).standard_normal((size, size))
    M = R @ J @ np.linalg.inv(R)
    basis = real_modal_basis(M)
    assert basis.groups == (tuple(range(size)),)
    assert basis.eigenvalues[0].imag == 0.0


@pytest.mark.parametrize("factor", [1e-4, 1.0, 1e4])
def test_the_grouping_does_not_depend_on_the_time_scale(factor):
    """The cluster tolerance is relative to the largest eigenvalue: ``c M`` has the groups of
    ``M`` (a Jordan block of size 3 split by rounding about ``eps^(1/3) |M|`` apart, and a
    distinct real mode at twice its eigenvalue, 0.5 |M| away) and eigenvalues ``c`` times."""
    J = np.diag([-0.5, -0.5, -0.5, -1.0]) + np.diag([1.0, 1.0, 0.0], 1)
    R = np.random.default_rng(3).standard_normal((4, 4))
    M = factor * (R @ J @ np.linalg.inv(R))
    basis = real_modal_basis(M)
    assert sorted(len(g) for g in basis.groups) == [1, 3]
    assert basis.condition < 1e3
    np.testing.assert_allclose(sorted(basis.eigenvalues.real), [-factor, -0.5 * factor],
                               rtol=1e-4)
    assert _off_block(basis, M) < 1e-9 * np.abs(M).max()


@pytest.mark.parametrize("gap, width", [(1e-4, 2), (1e-2, 1)])
def test_nearly_equal_real_modes_with_parallel_eigenvectors_are_one_group(gap, width):
    """``[[-1, 1], [0, -1 - gap]]``: eigenvectors ``(1, 0)`` and ``(1, -gap)``, at cosine
    ``1 / sqrt(1 + gap^2)``. At ``gap = 1e-4`` the eigenvalues lie within the cluster
    tolerance (1e-3 of the largest) and the vectors within 1e-6 of parallel: one group, of
    condition 1 (an orthonormal Schur basis) where the eigenvectors' is about 2e4. At
    ``gap = 1e-2`` neither holds: two real groups, the eigenvector basis."""
    M = np.array([[-1.0, 1.0], [0.0, -1.0 - gap]])
    basis = real_modal_basis(M)
    assert [len(g) for g in basis.groups] == [width] * (2 // width)
    if width == 2:
        assert basis.condition == pytest.approx(1.0)
        assert basis.eigenvalues[0] == pytest.approx(-1.0)   # the least damped: equal, real
    else:
        assert basis.condition > 10
    assert _off_block(basis, M) < 1e-12


def test_a_pair_whose_eigenvector_is_parallel_to_its_conjugate_is_one_real_group():
    """``[[-1, 10], [-b, -1]]`` with ``10 b = 6.4e-7``: eigenvalues ``-1 +- 8e-4 j`` (1.6e-3
    apart, beyond the tolerance 1e-3, but each within it of the real axis) and eigenvector
    ``(sqrt 10, j sqrt b)``, at ``|v^T v| / |v|^2 = (10 - b) / (10 + b) = 1 - 1.3e-8`` of its
    conjugate: a Jordan block split by rounding, so one real group (eigenvalue -1, imaginary
    part within the tolerance reported as 0) with an orthonormal basis."""
    b = 6.4e-8
    M = np.array([[-1.0, 10.0], [-b, -1.0]])
    assert np.linalg.eigvals(M).imag.max() == pytest.approx(8e-4)
    basis = real_modal_basis(M)
    assert basis.groups == ((0, 1),)
    assert basis.eigenvalues[0] == -1.0 + 0.0j
    assert basis.condition == pytest.approx(1.0)


def test_a_cluster_is_represented_by_its_least_damped_eigenvalue():
    """Two oscillators in series, ``[[O2, I], [0, O1]]`` with ``O_k`` of eigenvalues
    ``sigma_k +- 3 j``, ``sigma_1 = -0.1`` and ``sigma_2 = -0.1001``: 1e-4 apart with
    eigenvectors parallel to within 1e-8, one group of four whose eigenvalue is the less damped
    ``-0.1 + 3 j`` (damping ratios by hand: 0.1 / sqrt(9.01) < 0.1001 / sqrt(9.01...))."""
    def oscillator(sigma):
        return np.array([[sigma, 3.0], [-3.0, sigma]])

    M = np.block([[oscillator(-0.1001), np.eye(2)], [np.zeros((2, 2)), oscillator(-0.1)]])
    basis = real_modal_basis(M)
    assert basis.groups == ((0, 1, 2, 3),)
    assert basis.eigenvalues[0] == pytest.approx(-0.1 + 3.0j, abs=1e-12)


def test_the_defect_test_normalises_the_eigenvectors_itself():
    """``_defective`` takes eigenvectors of any length: equal eigenvalues with columns
    ``(1, 0)`` and ``(3, 0)`` are parallel (defective); columns ``(1, 0)`` and ``(10, 10)``
    are at 45 degrees (not), however long."""
    from tcscframe.analysis.modal_lmi import _defective

    equal = np.array([-1.0 + 0j, -1.0 + 0j])
    assert _defective(equal, np.array([[1.0, 3.0], [0.0, 0.0]]), 1e-3)
    assert not _defective(equal, np.array([[1.0, 10.0], [0.0, 10.0]]), 1e-3)


@pytest.mark.parametrize("omega", [0.5, 3.0])
def test_a_pair_is_reported_by_its_eigenvalue_of_positive_imaginary_part(omega):
    """``[[-1, w], [-w, -1]]`` has ``-1 +- w j``; the group's eigenvalue is ``-1 + w j``
    (``Im >= 0``, the class's contract) for a slow (``w < 1``) and a fast pair alike."""
    basis = real_modal_basis(np.array([[-1.0, omega], [-omega, -1.0]]))
    assert basis.groups == ((0, 1),)
    assert basis.eigenvalues[0] == pytest.approx(-1.0 + omega * 1j, abs=1e-12)


def test_a_pair_within_rounding_of_the_real_axis_is_reported_real():
    """``-1000 +- 1e-10 j`` (imaginary part 1e-13 of the scale, below the 1e-12 that counts
    as rounding): a double real eigenvalue, one group whose eigenvalue is real."""
    M = np.array([[-1e3, 1e-10], [-1e-10, -1e3]])
    assert np.linalg.eigvals(M).imag.max() == pytest.approx(1e-10)
    basis = real_modal_basis(M)
    assert basis.groups == ((0, 1),)
    assert basis.eigenvalues[0] == -1e3 + 0.0j
    assert _off_block(basis, M) == 0.0


def test_no_basis_at_all_is_a_linear_algebra_error_that_says_why(monkeypatch):
    """A Jordan block has no eigenvector basis (condition of about 1e16); with the clustered
    blocks refused as well (``_clustered_basis`` returning None, as it does when a sorted
    Schur form cannot separate a cluster), the error names the cause."""
    from tcscframe.analysis import modal_lmi

    monkeypatch.setattr(modal_lmi, "_clustered_basis", lambda *arguments: None)
    with pytest.raises(np.linalg.LinAlgError) as raised:
        real_modal_basis(np.array([[-1.0, 1.0], [0.0, -1.0]]))
    assert str(raised.value) == ("no real modal basis: repeated eigenvalues whose invariant "
                                 "subspaces cannot be separated in working precision")


def test_the_defect_and_cluster_tests_include_their_tolerance():
    """Distances exactly at the tolerance count as within it (``<=``; 0.5 and the distances
    below are exact in binary): equal-direction eigenvectors of eigenvalues 0.5 apart, a
    complex eigenvalue 0.5 from the real axis whose eigenvector is real (parallel to its
    conjugate), and two eigenvalues joined only through a conjugate 0.5 away."""
    from tcscframe.analysis.modal_lmi import _clusters, _defective

    parallel = np.array([[1.0, 1.0], [0.0, 0.0]], complex)
    assert _defective(np.array([-1.0, -0.5], complex), parallel, 0.5)
    assert not _defective(np.array([-1.0, -0.25], complex), parallel, 0.5)
    assert _defective(np.array([-1.0 + 0.5j]), np.array([[1.0 + 0j], [0j]]), 0.5)
    assert not _defective(np.array([-1.0 + 0.75j]), np.array([[1.0 + 0j], [0j]]), 0.5)
    joined = _clusters(np.array([-1.0 + 1.0j, -1.5 - 1.0j]), 0.5)
    assert [len(c) for c in joined] == [2]
    apart = _clusters(np.array([-1.0 + 1.0j, -1.75 - 1.0j]), 0.5)
    assert [len(c) for c in apart] == [1, 1]
