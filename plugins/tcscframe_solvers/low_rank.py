"""The Schur complement of a PSD block from low-rank factors of its constraint matrices.

Every column ``F_j`` of a block (a symmetric ``k x k`` matrix) is factored once as ``F_j =
sum_a d_a u_a u_a^T`` (``u_a`` orthonormal, ``d_a`` its nonzero eigenvalues); with ``V =
rti rti^T`` the block's part of the Schur complement is then

    H_ij = tr(F_i V F_j V) = sum_{a in i, b in j} d_a d_b (u_a^T V u_b)^2
         = sum_{a in i, b in j} sign_a sign_b (ut_a^T ut_b)^2,   ut_a = sqrt|d_a| rti^T u_a,

one product ``rti^T U`` (``k^2 R`` for ``R`` factors in all) and one Gram matrix of the
scaled factors (``k R^2 / 2``) per iteration, instead of ``rti^T F_j rti`` for every column
(``2 k^3 m``) and their Gram matrix (``k^2 m^2 / 2``). This is the rank-one device of
Benson, Ye & Zhang (DSDP, SIAM J. Optim. 10, 2000) and of SDPT3 (Toh, Todd & Tütüncü,
Optim. Methods Softw. 11, 1999, sec. 4.2) for any rank. SDPLIB's problems are made of such
matrices: ``e_i e_i^T`` (max-cut), ``e e^T`` (graph partitioning), ``b b^T`` (truss design),
``A^T E + E A`` with ``E = e_i e_j^T + e_j e_i^T`` (control: rank 4 on a ``2n`` block).

The factors come from the sparsity pattern: a *cover* ``S`` of the pattern (every nonzero
``(p, q)`` has ``p`` or ``q`` in ``S``; greedy by degree) gives ``F = A E_S^T + E_S A^T - E_S
F_SS E_S^T`` with ``A = F[:, S]``, a rank ``<= 2|S|`` form whose QR factor and a ``2|S|``
eigenvalue problem give ``u, d``; without a small cover, the eigenvalues of ``F`` on its
support ``T`` (``|T|^3``). Written here because no library offers a low-rank Schur
complement for a general sparse SDP (CVXOPT forms ``rti^T F_j rti`` for every column).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

#: Eigenvalues of a column's matrix below this fraction of its largest are dropped (they
#: change ``H`` by about that fraction relative, far below the method's tolerances).
RANK_TOLERANCE = 1e-13
#: Entries of the Gram matrix's row chunk (``chunk x R``) formed at once: bounds the memory
#: of the per-iteration work (32 MB) on large problems (SDPLIB control11: R about 6400).
CHUNK_ENTRIES = 4_000_000
#: Blocks up to this order are factored by one batched eigenvalue call over all columns
#: (SDPLIB's truss8: 33 blocks of 19 with 496 columns each), larger ones column by column
#: from the pattern's cover.
BATCHED_ORDER = 32


def _cover(pattern):
    """A small vertex cover of a symmetric boolean ``pattern`` (indices), greedy by degree;
    ``None`` once it would reach half the matrix's order (no use for a factorisation)."""
    pattern = pattern.copy()
    degree = pattern.sum(axis=1)
    chosen = []
    limit = pattern.shape[0] / 2
    while degree.any():
        if len(chosen) >= limit:
            return None
        p = int(np.argmax(degree))
        chosen.append(p)
        degree -= pattern[p].astype(degree.dtype)
        degree -= pattern[:, p].astype(degree.dtype)
        degree[p] = 0
        pattern[p, :] = False
        pattern[:, p] = False
    return np.array(chosen, dtype=int)


def factor_matrix(F):
    """``(U, d)`` with ``F = U diag(d) U^T`` (``U`` orthonormal columns, ``d`` nonzero) of a
    symmetric dense ``F``, from its support and pattern cover (module docstring)."""
    k = F.shape[0]
    support = np.flatnonzero(np.any(F != 0, axis=1))
    if support.size == 0:
        return np.zeros((k, 0)), np.zeros(0)
    block = F[np.ix_(support, support)]
    pattern = block != 0
    # a dense pattern has no small cover (a dense rank-one b b^T): straight to eigenvalues
    cover = _cover(pattern) if pattern.mean() <= 0.5 else None
    if cover is None:
        values, vectors = np.linalg.eigh(block)
        U = np.zeros((k, support.size))
        U[support] = vectors
    else:
        S = support[cover]
        E = np.zeros((k, S.size))
        E[S, np.arange(S.size)] = 1.0
        Q, R = np.linalg.qr(np.hstack([F[:, S], E]))
        s = S.size
        W = np.block([[np.zeros((s, s)), np.eye(s)], [np.eye(s), -F[np.ix_(S, S)]]])
        values, vectors = np.linalg.eigh(R @ W @ R.T)
        U = Q @ vectors
    keep = np.abs(values) > RANK_TOLERANCE * np.abs(values).max(initial=0.0)
    return U[:, keep], values[keep]


def _matrices(F, k, columns):
    """The symmetric parts of the columns ``columns`` of ``F`` (CSC, column-major ``vec``
    rows: entry ``i + j k`` holds ``U[i, j]``) as a ``(len(columns), k, k)`` stack."""
    out = np.zeros((len(columns), k, k))
    for index, j in enumerate(columns):
        rows = F.indices[F.indptr[j]:F.indptr[j + 1]]
        out[index, rows % k, rows // k] = F.data[F.indptr[j]:F.indptr[j + 1]]
    return (out + np.swapaxes(out, 1, 2)) / 2


class LowRankBlock:
    """A PSD block's columns (``F``: sparse ``k^2 x m``, full column-major ``vec`` rows) in
    factored form: ``factors`` (``k x R``, scaled by ``sqrt|d|``), ``signs`` of ``d``, and
    ``starts`` (the first factor of each column; every column has at least one)."""

    def __init__(self, F, k: int):
        F = sp.csc_matrix(F)
        self.k, self.m = k, F.shape[1]
        if k <= BATCHED_ORDER:
            values, vectors = np.linalg.eigh(_matrices(F, k, range(self.m)))
            pairs = [(vectors[j], values[j]) for j in range(self.m)]
        else:  # one matrix at a time: the stack of all would be m k^2 entries
            pairs = [factor_matrix(_matrices(F, k, [j])[0]) for j in range(self.m)]
        parts, signs, starts, total = [], [], [], 0
        for U, d in pairs:
            keep = np.abs(d) > RANK_TOLERANCE * np.abs(d).max(initial=0.0)
            U, d = U[:, keep], d[keep]
            if d.size == 0:  # a zero column: one zero factor keeps the column's place
                U, d = np.zeros((k, 1)), np.ones(1)
            starts.append(total)
            total += d.size
            parts.append(U * np.sqrt(np.abs(d)))
            signs.append(np.sign(d))
        self.factors = np.hstack(parts) if parts else np.zeros((k, 0))
        self.signs = np.concatenate(signs) if signs else np.zeros(0)
        self.starts = np.array(starts, dtype=int)
        self.rank_one = total == self.m
        self.positive = bool(np.all(self.signs > 0))

    @property
    def rank(self) -> int:
        """``R``, the number of factors."""
        return self.factors.shape[1]

    def cost(self) -> float:
        """Multiply-adds per Schur complement (``k^2 R + k R^2 / 2 + 2 R^2``)."""
        R, k = self.rank, self.k
        return k * k * R + k * R * R / 2 + 2 * R * R

    @cached_property
    def _chunks(self):
        """``(j0, j1, a0, a1, rows, columns)``: the columns ``j0..j1-1`` whose factors
        ``a0..a1-1`` make one chunk of Gram rows, and the sparse sums of their factors
        (``rows``: ``(j1 - j0) x (a1 - a0)``, ``columns``: ``(m - j0) x (R - a0)``; ``None``
        when every column has one factor)."""
        R, m, starts = self.rank, self.m, self.starts
        # rows per chunk: the memory bound, and at least four chunks so that only about
        # 5/8 of the symmetric Gram matrix is formed
        step = max(1, min(CHUNK_ENTRIES // max(R, 1), -(-R // 4)))
        owner = np.repeat(np.arange(m), np.diff(np.append(starts, R)))
        sums = sp.csr_matrix((np.ones(R), (owner, np.arange(R))), shape=(m, R))
        chunks, j0 = [], 0
        while j0 < m:
            j1 = int(np.searchsorted(starts, starts[j0] + step, side="right")) - 1
            j1 = min(max(j1, j0 + 1), m)
            a0 = int(starts[j0])
            a1 = int(starts[j1]) if j1 < m else R
            parts = None if self.rank_one else (sums[j0:j1, a0:a1].tocsr(),
                                                sums[j0:, a0:].tocsr())
            chunks.append((j0, j1, a0, a1, parts))
            j0 = j1
        return chunks

    def __call__(self, rti):
        """This block's ``m x m`` part of ``H`` at the scaling ``V = rti rti^T``."""
        scaled = rti.T @ self.factors  # ut_a = rti^T u_a sqrt|d_a|
        H = np.empty((self.m, self.m))
        for j0, j1, a0, a1, parts in self._chunks:
            gram = scaled[:, a0:a1].T @ scaled[:, a0:]  # Gram rows a0..a1, right of a0
            gram *= gram
            if not self.positive:
                gram *= self.signs[a0:a1, None]
                gram *= self.signs[None, a0:]
            if parts is not None:  # the sums over each column's factors, both sides
                rows, columns = parts
                gram = columns @ (rows @ gram).T
                gram = gram.T
            H[j0:j1, j0:] = gram
            H[j0:, j0:j1] = gram.T
        return H


__all__ = ["LowRankBlock", "factor_matrix"]
