"""``G x`` and ``G^T z`` of an LMI problem's cone form from its factored terms.

Every block of a :class:`tcscframe.lmi.problem.LmiProblem` is ``sum_t L_t X_u R_t`` (or
``L_t X_u^T R_t``) over its matrix unknowns plus sparse columns for the rest (scalars, terms
not tracked): the layout of :class:`.schur.StructuredSchur`. So ``G x`` is, per block and
unknown, two small dense GEMMs ``L [X R_1 ... X R_T]``, and ``G^T z`` the adjoint ``sum_t L_t^T
Z R_t^T`` (mapped to the unknown's coordinates: ``svec`` through the duplication matrix for
symmetric ones). The sparse ``G`` has ``O(n)`` entries per column for an ``n x n`` unknown,
``O(n^3)`` in all, and ``scipy.sparse``'s product is memory bound on it; the GEMMs are
``O(T n^2 k)`` flops at BLAS speed. Rows of ``L_t`` and columns of ``R_t`` that are zero in
every term (the sector pattern's empty quarters, selectors) are left out of the GEMMs.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def _span(indices):
    """``indices`` as a slice when they are one contiguous range (a view, no copy)."""
    if indices.size and indices[-1] - indices[0] + 1 == indices.size:
        return slice(int(indices[0]), int(indices[-1]) + 1)
    return indices


class FactoredProducts:
    """The linear map ``x -> G x`` and its adjoint, ``G`` the stacked blocks of an LMI
    program in full ``vec`` form (:func:`.ipm_front.lmi_cone_form`), from a
    :class:`.schur.StructuredSchur`."""

    def __init__(self, structure):
        self.unknowns = structure.unknowns
        self.symmetric = structure.symmetric
        self.m = structure.m
        self.blocks, offset = [], 0
        for block in structure.blocks:
            k = block.k
            groups = [self._group(block, key, k) for key in block.layout]
            self.blocks.append((offset, k, [g for g in groups if g is not None]))
            offset += k * k
        self.shape = (offset, self.m)
        # the columns without factored terms (each block's own), all blocks in one product
        masked = []
        for block in structure.blocks:
            mask = np.zeros(self.m)
            mask[np.asarray(block.opaque, int)] = 1.0
            masked.append(block.F @ sp.diags(mask))
        F_opaque = sp.vstack(masked, format="csc")
        self.opaque = np.flatnonzero(np.diff(F_opaque.indptr))
        self.F_opaque = F_opaque[:, self.opaque].tocsr()
        self.FT_opaque = self.F_opaque.T.tocsr()
        self._triu = {u: np.triu_indices(self.unknowns[u].shape[0])
                      for u, symmetric in enumerate(self.symmetric) if symmetric}

    @staticmethod
    def _group(block, key, k):
        """``(u, flag, T, width, rows, columns, nc, L, R3, R3T)`` of one unknown in one block:
        ``L = [L_1 .. L_T]`` restricted to its nonzero rows, ``R3 = [R_1 .. R_T]`` side by side
        restricted to the ``nc`` columns nonzero in some ``R_t``; ``rows, columns`` index the
        block's submatrix they reach."""
        u, flag = key
        T, l_slice, r_slice, width, height = block.layout[key]
        L = block.L[:, l_slice]
        R = block.R[r_slice].reshape(T, height, k)
        rows = np.flatnonzero(np.any(L != 0, axis=1))
        columns = np.flatnonzero(np.any(R != 0, axis=(0, 1)))
        if rows.size == 0 or columns.size == 0:
            return None
        L, R = L[rows], R[:, :, columns]
        R3 = np.ascontiguousarray(R.transpose(1, 0, 2).reshape(height, -1))
        # a submatrix of the block: slices when contiguous, else an open mesh (numpy.ix_)
        rows, columns = _span(rows), _span(columns)
        if not isinstance(rows, slice) or not isinstance(columns, slice):
            rows, columns = np.ix_(np.arange(k)[rows], np.arange(k)[columns])
        return (u, flag, T, width, rows, columns, R.shape[2], np.ascontiguousarray(L), R3,
                np.ascontiguousarray(R3.T))

    def _matrices(self, x):
        matrices = []
        for u, unknown in enumerate(self.unknowns):
            piece = x[unknown.offset:unknown.offset + unknown.size]
            if self.symmetric[u] and unknown.size > 1:
                n = unknown.shape[0]
                X = np.zeros((n, n))
                X[self._triu[u]] = piece
                matrices.append(X + np.triu(X, 1).T)
            else:
                matrices.append(piece.reshape(unknown.shape, order="F"))
        return matrices

    def matvec(self, x):
        """``G x``."""
        x = np.asarray(x, float)
        matrices = self._matrices(x)
        out = np.empty(self.shape[0])
        for offset, k, groups in self.blocks:
            Y = np.zeros((k, k))
            for u, flag, T, width, rows, columns, nc, L, R3, _R3T in groups:
                M = matrices[u].T if flag else matrices[u]
                P = (M @ R3).reshape(width, T, nc).transpose(1, 0, 2)
                Y[rows, columns] += L @ P.reshape(T * width, nc)
            # column-major vec(Y) is the C-order ravel of Y^T
            out[offset:offset + k * k] = Y.T.ravel()
        if self.opaque.size:
            out += self.F_opaque @ x[self.opaque]
        return out

    def rmatvec(self, z):
        """``G^T z``."""
        z = np.asarray(z, float)
        out = np.zeros(self.m)
        gradients = {}
        for offset, k, groups in self.blocks:
            Z = z[offset:offset + k * k].reshape(k, k, order="F")
            for u, flag, T, width, rows, columns, nc, L, _R3, R3T in groups:
                LZ = (L.T @ Z[rows, columns]).reshape(T, width, nc)
                gradient = LZ.transpose(1, 0, 2).reshape(width, T * nc) @ R3T
                gradient = gradient.T if flag else gradient
                if u in gradients:
                    gradients[u] += gradient
                else:
                    gradients[u] = gradient
        for u, gradient in gradients.items():
            unknown = self.unknowns[u]
            if self.symmetric[u] and unknown.size > 1:
                # D^T vec(gradient): both triangles for off-diagonal entries, once for diagonal
                both = gradient + gradient.T
                both[np.diag_indices_from(both)] *= 0.5
                values = both[self._triu[u]]
            else:
                values = gradient.ravel(order="F")
            out[unknown.offset:unknown.offset + unknown.size] += values
        if self.opaque.size:
            out[self.opaque] += self.FT_opaque @ z
        return out
