"""The Schur complement of an LMI program from Kronecker products of its factored terms
``L X R`` instead of sparse algebra over every entry; usable by any interior-point solver
(``ipm`` calls it every iteration; the CVXOPT adapter wraps it in a ``kktsolver``,
:mod:`.cvxopt_kkt`).

With only PSD blocks ``G x + s = h`` and the Nesterov-Todd scaling ``W_k(U) = r_k^T U r_k``
(``rti_k = r_k^-T``) the Schur complement is ``H = sum_k F_k^T (V_k kron V_k) F_k`` with
``V_k = rti_k rti_k^T``, ``F_k`` the block's rows of ``G`` in full ``vec`` form.

For an unknown matrix ``X`` entering a block as ``sum_t L_t X R_t`` (our LMIs: ``P A``, ``W B
Cc``, ``G``, ``H C``... placed in the sector's 2 x 2 pattern), the entries of ``H`` are

    tr(L_t E_ab R_t V L_s E_cd R_s V) = (R_t V L_s)[b, c] * (R_s V L_t)[d, a],

so ``H`` for two unknowns is a sum over term pairs of outer products of the small matrices
``R_t V L_s``: one GEMM with ``T^2`` inner dimension and ``n^4`` outputs, ``O(T^2 n^4)`` flops,
against ``O(m^2 k^2) = O(n^6)`` for the generic formula. This is the structure the LMI Control
Toolbox exploits (Gahinet & Nemirovski 1997). Scalars (and anything without factored terms)
are handled column by column: ``H[:, j] = F^T vec(V F_j V)``. The input is the program's
:class:`tcscframe.lmi.cone.FactoredForm` (what :meth:`LmiProblem.cone_program
<tcscframe.lmi.problem.LmiProblem.cone_program>` attaches), nothing else of the problem.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


def _normalised(L, R):
    """Move the scale of ``L`` into ``R`` so that equal selector patterns compare equal."""
    flat = L.ravel()
    nonzero = np.flatnonzero(flat)
    if nonzero.size == 0:
        return None
    scale = flat[nonzero[np.argmax(np.abs(flat[nonzero]))]]
    return L / scale, R * scale


def merge_terms(terms, symmetric):
    """Group ``(L, u, R, transposed)`` terms: same ``(u, flag, L)`` -> sum of ``R``; then same
    ``(u, flag, R)`` -> sum of ``L``. ``symmetric[u]`` makes the flag irrelevant."""
    groups = {}
    for L, u, R, transposed in terms:
        flag = False if symmetric[u] else bool(transposed)
        normal = _normalised(L, R)
        if normal is None:
            continue
        L, R = normal
        key = (u, flag, L.tobytes())
        if key in groups:
            groups[key][2] = groups[key][2] + R
        else:
            groups[key] = [L, u, R, flag]
    second = {}
    for L, u, R, flag in groups.values():
        normal = _normalised(R.T, L.T)  # normalise on R now
        if normal is None:
            continue
        Rt, Lt = normal
        R, L = Rt.T, Lt.T
        key = (u, flag, R.tobytes())
        if key in second:
            second[key][0] = second[key][0] + L
        else:
            second[key] = [L, u, R, flag]
    return [tuple(v) for v in second.values()]


def _duplication(n):
    """``(first, second, diagonal)`` such that ``D^T M = M[first] + M[second]`` with the rows
    ``diagonal`` halved, for ``D`` with ``vec(X) = D svec(X)`` (our symmetric
    parametrisation: upper triangle, row-major order of ``numpy.triu_indices``): the two
    ``vec`` positions of each ``svec`` entry. Row gathers of a C-ordered ``M`` copy contiguous
    rows; the sparse product with ``D^T`` (and its transposed copy for the columns) took a
    third of the pair's time at 46 states."""
    rows, cols = np.triu_indices(n)
    return rows + cols * n, cols + rows * n, np.flatnonzero(rows == cols)


def _reduced(M, duplication, axis):
    """``D^T M`` (``axis=0``) or ``M D`` (``axis=1``), see :func:`_duplication`; ``M``
    C-ordered (gathers along contiguous rows)."""
    first, second, diagonal = duplication
    out = np.take(M, first, axis=axis)
    out += np.take(M, second, axis=axis)
    if axis == 0:
        out[diagonal] *= 0.5
    else:
        out[:, diagonal] *= 0.5
    return out


@dataclass(frozen=True)
class SchurBlock:
    """One PSD block's data for :class:`StructuredSchur`: order ``k``, its rows ``F`` of
    ``G`` in full ``vec`` form (and ``FT``), the factored terms grouped by unknown
    (``layout``: ``(unknown, transposed) -> (T, L columns, R rows, width, height)`` into the
    stacked ``L`` and ``R``), the unknowns it involves (``units``), the columns without
    factored terms (``opaque``) and those with (``structured``)."""

    k: int
    F: sp.csr_matrix
    FT: sp.csr_matrix
    layout: dict
    L: np.ndarray
    R: np.ndarray
    units: tuple[int, ...]
    opaque: np.ndarray
    structured: np.ndarray
    n_terms: int


class StructuredSchur:
    """Precomputed block structure of an LMI program (its
    :class:`tcscframe.lmi.cone.FactoredForm`) for the Schur complement ``H(V_1..V_K)``."""

    def __init__(self, factored):
        unknowns = factored.unknowns
        self.unknowns = unknowns
        self.m = int(factored.blocks[0].coefficients.shape[1]) if factored.blocks else \
            sum(u.size for u in unknowns)
        self.symmetric = [u.kind == "symmetric" for u in unknowns]
        self.duplication = {i: _duplication(u.shape[0]) for i, u in enumerate(unknowns)
                            if u.kind == "symmetric" and u.size > 1}
        self._buffers = {}
        self.blocks = []
        for block in factored.blocks:
            k, F = block.size, sp.csr_matrix(block.coefficients)
            if block.terms is None:
                terms, opaque_units = [], None
            else:
                terms = merge_terms(block.terms, self.symmetric)
                opaque_units = block.opaque
            if opaque_units is None:
                opaque = np.unique(F.indices)
            else:
                opaque = np.concatenate([np.arange(unknowns[u].offset, unknowns[u].offset +
                                                   unknowns[u].size) for u in opaque_units]
                                        ) if opaque_units else np.zeros(0, int)
            groups = defaultdict(list)  # (unknown, flag) -> [(L, R)]
            for L, u, R, flag in terms:
                groups[(u, flag)].append((L, R))
            layout, L_parts, R_parts, l0, r0 = {}, [], [], 0, 0
            for key in sorted(groups):
                Ls = [L for L, _R in groups[key]]
                Rs = [R for _L, R in groups[key]]
                width, height = Ls[0].shape[1], Rs[0].shape[0]
                layout[key] = (len(Ls), slice(l0, l0 + width * len(Ls)),
                               slice(r0, r0 + height * len(Rs)), width, height)
                l0 += width * len(Ls)
                r0 += height * len(Rs)
                L_parts += Ls
                R_parts += Rs
            structured = np.setdiff1d(np.unique(F.indices), opaque)
            self.blocks.append(SchurBlock(
                k, F, F.T.tocsr(), layout,
                np.hstack(L_parts) if L_parts else np.zeros((k, 0)),
                np.vstack(R_parts) if R_parts else np.zeros((0, k)),
                tuple(sorted({u for u, _f in layout})), opaque, structured, len(terms)))

    @property
    def term_counts(self):
        return [b.n_terms for b in self.blocks]

    def schur(self, V_list):
        """``H = sum_k F_k^T (V_k kron V_k) F_k`` (dense, symmetric).

        The Kronecker factors of every block are gathered first and each pair of unknowns is
        then formed by one GEMM over all blocks: per block, the GEMMs were small and the
        ``n^4`` transposed additions dominated (7x slower on the paper's stage 2).
        """
        H = np.zeros((self.m, self.m))
        unknowns = self.unknowns
        factors = {}  # (u, flag_t, v, flag_s) -> (A rows, B rows, (beta, gamma, delta, alpha))
        for block, V in zip(self.blocks, V_list):
            if block.units:
                Q = block.R @ V @ block.L  # every R_t V L_s at once
                self._gather(factors, Q, block.layout)
            self._opaque_columns(H, block, V)
        pairs = defaultdict(list)
        for (u, flag_t, v, flag_s), (A, B, sizes) in factors.items():
            pairs[(u, v)].append((flag_t, flag_s, np.vstack(A), np.vstack(B), sizes))
        for (u, v), products in pairs.items():
            piece = self._pair(products, unknowns[u].shape, unknowns[v].shape)
            if u in self.duplication:
                piece = _reduced(piece, self.duplication[u], axis=0)
            if v in self.duplication:
                piece = _reduced(piece, self.duplication[v], axis=1)
            ou, ov = unknowns[u].offset, unknowns[v].offset
            H[ou:ou + piece.shape[0], ov:ov + piece.shape[1]] += piece
            if u != v:
                H[ov:ov + piece.shape[1], ou:ou + piece.shape[0]] += piece.T
        return H

    @staticmethod
    def _gather(factors, Q, layout):
        """Append this block's ``A[t, s, beta, gamma] = (R_t V L_s)`` and ``B[t, s, delta,
        alpha] = (R_s V L_t)`` for every pair ``u <= v`` of its unknowns (and flags)."""
        for (u, flag_t), (Tu, lu, rsl_u, na, nb) in layout.items():
            for (v, flag_s), (Tv, lv, rsl_v, ng, nd) in layout.items():
                if v < u:
                    continue
                A = Q[rsl_u, lv].reshape(Tu, nb, Tv, ng).transpose(0, 2, 1, 3)
                B = Q[rsl_v, lu].reshape(Tv, nd, Tu, na).transpose(2, 0, 1, 3)
                rows, columns, _sizes = factors.setdefault((u, flag_t, v, flag_s),
                                                           ([], [], (nb, ng, nd, na)))
                rows.append(A.reshape(Tu * Tv, nb * ng))
                columns.append(B.reshape(Tu * Tv, nd * na))

    def _buffer(self, name, shape):
        """A scratch array kept between iterations (the ``n^4`` arrays of :meth:`_pair`: fresh
        ones cost page faults on every Schur complement)."""
        key = (name, shape)
        if key not in self._buffers:
            self._buffers[key] = np.empty(shape)
        return self._buffers[key]

    def _pair(self, products, shape_u, shape_v):
        """``H_uv[(a,b), (c,d)]`` for column-major parameter indices of ``X_u`` and ``X_v``,
        returned C-ordered over ``(b, a), (d, c)`` (a scratch buffer: use before the next
        call)."""
        ru, cu = shape_u
        rv, cv = shape_v
        total = self._buffer("total", (cu, ru, cv, rv))
        for index, (flag_t, flag_s, A, B, sizes) in enumerate(products):
            K = self._buffer("K", (A.shape[1], B.shape[1]))
            np.matmul(A.T, B, out=K)
            K = K.reshape(sizes)  # [beta, gamma, delta, alpha]
            # to [b, a, d, c]: (alpha, beta) = (a, b) or (b, a) when transposed
            first = (0, 3) if not flag_t else (3, 0)
            second = (2, 1) if not flag_s else (1, 2)
            if index == 0:
                np.copyto(total, K.transpose(first + second))
            else:
                total += K.transpose(first + second)
        return total.reshape(ru * cu, rv * cv)

    @staticmethod
    def _opaque_columns(H, block, V):
        k, F, FT = block.k, block.F, block.FT
        structured = block.structured
        for j in block.opaque:
            column = F[:, j].toarray().reshape(k, k, order="F")
            Y = V @ column @ V
            values = FT @ Y.ravel(order="F")
            H[:, j] += values
            H[j, structured] += values[structured]
