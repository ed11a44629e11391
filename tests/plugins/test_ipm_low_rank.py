"""The low-rank Schur complement of ``ipm`` (``tcscframe_solvers.low_rank``): every column's
factors reproduce its matrix, their number is the matrix's rank for SDPLIB's patterns
(max-cut ``e_i e_i^T``, theta ``e_i e_j^T + e_j e_i^T``, graph partitioning ``e e^T``, a
truss's ``b b^T``, control's ``A^T E + E A`` block, ``-I``), and the block's ``H`` equals
``tr(F_i V F_j V)`` computed directly, in one chunk and in many."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from tcscframe_solvers import low_rank
from tcscframe_solvers.low_rank import LowRankBlock, factor_matrix


def unit(k, i, j):
    E = np.zeros((k, k))
    E[i, j] = E[j, i] = 1.0
    return E


def control_column(A, B, i, j):
    """SDPLIB control's matrix of the unknown ``P_ij``: ``[[-(A^T E + E A), E B], [B^T E,
    0]]`` with ``E = e_i e_j^T + e_j e_i^T`` (rank 4 for ``i != j``, 2 for ``i = j``)."""
    n = A.shape[0]
    E = unit(n, i, j)
    return np.block([[-(A.T @ E + E @ A), E @ B], [B.T @ E, np.zeros((n, n))]])


def patterns():
    rng = np.random.default_rng(0)
    n = 7
    A, B = rng.uniform(-100, 100, (2, n, n))
    b = np.zeros(12)
    b[[2, 3, 7, 8]] = rng.standard_normal(4)
    return {
        "max-cut e_i e_i^T": (unit(12, 3, 3), 1),
        "theta e_i e_j^T + e_j e_i^T": (unit(12, 2, 9), 2),
        "gpp e e^T": (np.ones((12, 12)), 1),
        "truss b b^T": (np.outer(b, b), 1),
        "control P_ij": (control_column(A, B, 1, 4), 4),
        "control P_ii": (control_column(A, B, 2, 2), 2),
        "-I": (-np.eye(12), 12),
    }


@pytest.mark.parametrize("name", list(patterns()))
def test_factors_reproduce_the_matrix_with_its_rank(name):
    F, rank = patterns()[name]
    U, d = factor_matrix(F)
    assert d.size == rank == np.linalg.matrix_rank(F)
    np.testing.assert_allclose(U.T @ U, np.eye(rank), atol=1e-12)
    np.testing.assert_allclose((U * d) @ U.T, F, atol=1e-12 * np.abs(F).max())


def direct_schur(columns, rti):
    V = rti @ rti.T
    return np.array([[np.trace(Fi @ V @ Fj @ V) for Fj in columns] for Fi in columns])


@pytest.mark.parametrize("k", [12, 40])  # one batched eigenvalue call; column by column
@pytest.mark.parametrize("chunk", [None, 30])  # one chunk of Gram rows; many
def test_block_schur_complement_is_tr_fi_v_fj_v(monkeypatch, k, chunk):
    if chunk is not None:
        monkeypatch.setattr(low_rank, "CHUNK_ENTRIES", chunk)
    rng = np.random.default_rng(k)
    n = k // 2
    A, B = rng.uniform(-100, 100, (2, n, n))
    columns = [control_column(A, B, i, j) for i in range(n) for j in range(i, n)][:25]
    columns += [np.zeros((k, k)), -np.eye(k), unit(k, 0, k - 1), np.ones((k, k))]
    b = rng.standard_normal(k)
    columns.append(np.outer(b, b))
    F = sp.csc_matrix(np.column_stack([C.ravel(order="F") for C in columns]))
    block = LowRankBlock(F, k)
    rti = np.linalg.cholesky(np.cov(rng.standard_normal((k, 3 * k))))
    expected = direct_schur(columns, rti)
    np.testing.assert_allclose(block(rti), expected, rtol=0,
                               atol=1e-11 * np.abs(expected).max())
    assert not block.positive and not block.rank_one


def test_rank_one_columns_skip_the_sums():
    """Max-cut's ``e_i e_i^T``: ``H = V o V`` (Hadamard square), no sums over factors."""
    k = 9
    F = sp.csc_matrix(np.column_stack([unit(k, i, i).ravel() for i in range(k)]))
    block = LowRankBlock(F, k)
    assert block.rank_one and block.positive
    rti = np.tril(np.random.default_rng(1).standard_normal((k, k))) + 3 * np.eye(k)
    V = rti @ rti.T
    np.testing.assert_allclose(block(rti), V * V, rtol=1e-13)


def test_the_shared_cone_to_vec_cannot_be_changed_in_place():
    """``cone_to_vec`` is cached and shared by every solve: an in-place change raises."""
    from tcscframe.lmi.cone import ConeDimensions, cone_to_vec

    shared = cone_to_vec(ConeDimensions(2, (), (3,)))
    with pytest.raises(ValueError, match="read-only"):
        shared.data *= 2.0
    assert shared is cone_to_vec(ConeDimensions(2, (), (3,)))
    np.testing.assert_allclose(shared.T @ (shared @ np.arange(8.0)), np.arange(8.0), rtol=1e-15)
