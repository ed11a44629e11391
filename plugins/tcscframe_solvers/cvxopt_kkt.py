"""CVXOPT's side of the structured Schur complement: a ``kktsolver`` for
``cvxopt.solvers.conelp`` built on :class:`.schur.StructuredSchur`.

CVXOPT's ``conelp`` accepts a user ``kktsolver`` (Andersen, Dahl & Vandenberghe, "CVXOPT user's
guide", sec. "Exploiting structure"). With only PSD blocks ``G x + s = h`` and no equalities
the KKT system reduces to ``H ux = bx + G^T (W^T W)^-1 bz``: ``H`` is the structured Schur
complement, Jacobi-equilibrated and factored with the shift budget of :mod:`.statuses`; this
module only translates CVXOPT's scaling dictionary and its ``'s'`` storage (full matrices of
which it reads the lower triangle).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .statuses import ShiftBudget


def structured_kktsolver(schur, F_stack, sizes):
    """A ``kktsolver`` for ``cvxopt.solvers.conelp`` with ``dims = {'l': 0, 'q': [], 's':
    sizes}`` and no equality constraints. ``schur`` a :class:`.schur.StructuredSchur`,
    ``F_stack`` the sparse ``G`` (full ``vec`` rows)."""
    import cvxopt

    offsets = np.concatenate([[0], np.cumsum([k * k for k in sizes])])
    budget = ShiftBudget()

    def factor(W):
        rti = [np.array(r) for r in W["rti"]]
        V_list = [r @ r.T for r in rti]
        H = schur.schur(V_list)
        # Jacobi equilibration before Cholesky: the normal equations square the conditioning
        # and without it CVXOPT stalled near the optimum where its QR-based solver did not
        diagonal = np.sqrt(np.maximum(np.diag(H), np.finfo(float).tiny))
        cholesky = budget.cholesky(H / diagonal[:, None] / diagonal[None, :])

        def solve(x, y, z):
            bx = np.array(x).ravel()
            bz = np.array(z).ravel()
            blocks = []
            rhs = bx.copy()
            for i, k in enumerate(sizes):
                U = bz[offsets[i]:offsets[i + 1]].reshape(k, k, order="F")
                U = np.tril(U) + np.tril(U, -1).T
                blocks.append(U)
                rhs += schur.blocks[i].FT @ (V_list[i] @ U @ V_list[i]).ravel(order="F")
            ux = scipy.linalg.cho_solve(cholesky, rhs / diagonal, check_finite=False) / diagonal
            Gx = F_stack @ ux
            out = np.empty_like(bz)
            for i, k in enumerate(sizes):
                residual = Gx[offsets[i]:offsets[i + 1]].reshape(k, k, order="F") - blocks[i]
                out[offsets[i]:offsets[i + 1]] = (rti[i].T @ residual @ rti[i]).ravel(order="F")
            x[:] = cvxopt.matrix(ux)
            z[:] = cvxopt.matrix(out)

        return solve

    return factor
