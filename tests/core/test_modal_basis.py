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
