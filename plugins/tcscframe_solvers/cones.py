"""Cone algebra for the interior-point method of :mod:`.ipm`: a nonnegative orthant and PSD
blocks, with the Nesterov-Todd scaling.

Vectors of the cone ``K = R^l_+ x S^k1_+ x ... `` are stored as in CVXOPT's ``conelp``: the
``l`` orthant entries first, then each symmetric block as its full column-major ``vec``
(``k^2`` entries, inner product ``tr(U V)``). The scaling ``W`` satisfies ``W z = W^-T s =
lambda`` (diagonal): on the orthant ``W = diag(w)``, ``w = sqrt(s / z)``; on a PSD block
``W(U) = r^T U r`` and ``W^-T(U) = rti^T U rti`` with ``rti = r^-T``. It is updated from the
scaled step as in Vandenberghe, "The CVXOPT linear and quadratic cone program solvers" (2010),
sec. 4, which keeps the factorised quantities well conditioned near the optimum where ``s`` and
``z`` themselves are not. Reference for the direction: Todd, Toh & Tütüncü, "On the
Nesterov-Todd direction in semidefinite programming", SIAM J. Optim. 8 (1998).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg


@dataclass(frozen=True)
class ConeDims:
    """``l`` orthant entries and PSD block sizes ``s`` (in that order in every vector)."""

    l: int
    s: tuple[int, ...]

    # cached: the method asks for them several times per iteration and block (recomputing
    # them by cumsum was a sixth of a small solve's time, SDPLIB control1)
    @cached_property
    def offsets(self) -> np.ndarray:
        """Start of each PSD block in a cone vector (and the total length last)."""
        return self.l + np.concatenate([[0], np.cumsum([k * k for k in self.s])]).astype(int)

    @cached_property
    def _bounds(self) -> tuple[tuple[int, int, int], ...]:
        """``(start, stop, k)`` of each PSD block, as Python integers (fast slicing)."""
        offsets = [int(o) for o in self.offsets]
        return tuple((offsets[i], offsets[i + 1], k) for i, k in enumerate(self.s))

    @cached_property
    def degree(self) -> int:
        """Barrier degree ``l + sum k`` (the number of eigenvalues of ``lambda``)."""
        return self.l + sum(self.s)

    @cached_property
    def size(self) -> int:
        return int(self.offsets[-1])

    def blocks(self, vector):
        """Views of ``vector``'s PSD blocks as ``k x k`` matrices (column-major)."""
        return [vector[start:stop].reshape(k, k, order="F") for start, stop, k in self._bounds]

    def identity(self) -> np.ndarray:
        """The cone's unit ``e`` (ones, identity blocks); a fresh copy."""
        return self._identity.copy()

    @cached_property
    def _identity(self) -> np.ndarray:
        return np.concatenate([np.ones(self.l)] + [np.eye(k).ravel() for k in self.s])

    def pack(self, orthant, blocks) -> np.ndarray:
        return np.concatenate([np.asarray(orthant, float).ravel()] +
                              [np.asarray(b).ravel(order="F") for b in blocks])


def symmetrised(U):
    return 0.5 * (U + U.T)


def min_eigenvalue(dims: ConeDims, vector) -> float:
    """The smallest eigenvalue of ``vector`` in ``K`` (``inf`` for the empty cone)."""
    values = [np.min(vector[:dims.l])] if dims.l else []
    values += [np.linalg.eigvalsh(symmetrised(U))[0] for U in dims.blocks(vector)]
    return float(min(values)) if values else np.inf


class NtScaling:
    """The Nesterov-Todd scaling at ``(s, z)`` and the scaled point ``lambda``."""

    def __init__(self, dims: ConeDims, s, z):
        self.dims = dims
        self.w = np.sqrt(s[:dims.l] / z[:dims.l])
        self.lam_l = np.sqrt(s[:dims.l] * z[:dims.l])
        self.r, self.rti, self.lam_s = [], [], []
        for S, Z in zip(dims.blocks(s), dims.blocks(z)):
            r, rti, lam = _nt_factors(symmetrised(S), symmetrised(Z))
            self.r.append(r)
            self.rti.append(rti)
            self.lam_s.append(lam)
        self._refresh()

    def _refresh(self):
        self.V = [rti @ rti.T for rti in self.rti]  # (W^T W)^-1 on each block: U -> V U V

    @property
    def lam(self) -> np.ndarray:
        """``lambda`` as a cone vector."""
        return self.dims.pack(self.lam_l, [np.diag(v) for v in self.lam_s])

    def gap(self) -> float:
        """``s^T z = lambda^T lambda``."""
        return float(self.lam_l @ self.lam_l + sum(v @ v for v in self.lam_s))

    # -- the four maps -------------------------------------------------------------------------
    def apply(self, u, kind: str):
        """``W u`` ("W"), ``W^-T u`` ("W-T"), ``W^-1 u`` ("W-1") or ``W^T u`` ("WT")."""
        d = self.dims
        if kind == "W":
            orthant, maps = self.w * u[:d.l], [r.T @ U @ r for r, U in zip(self.r, d.blocks(u))]
        elif kind == "W-T":
            orthant = u[:d.l] / self.w
            maps = [t.T @ U @ t for t, U in zip(self.rti, d.blocks(u))]
        elif kind == "W-1":
            orthant = u[:d.l] / self.w
            maps = [t @ U @ t.T for t, U in zip(self.rti, d.blocks(u))]
        else:  # "WT"
            orthant, maps = self.w * u[:d.l], [r @ U @ r.T for r, U in zip(self.r, d.blocks(u))]
        return d.pack(orthant, maps)

    def inverse_hessian(self, u):
        """``(W^T W)^-1 u``: the map in the Schur complement ``G^T (W^T W)^-1 G``."""
        d = self.dims
        return d.pack(u[:d.l] / self.w ** 2, [V @ U @ V for V, U in zip(self.V, d.blocks(u))])

    # -- products with lambda --------------------------------------------------------------------
    def lam_square(self):
        """``lambda o lambda``."""
        return self.dims.pack(self.lam_l ** 2, [np.diag(v ** 2) for v in self.lam_s])

    def lam_solve(self, u):
        """``lambda \\ u``: the ``v`` with ``lambda o v = u`` (``o``: symmetrised product)."""
        d = self.dims
        return d.pack(u[:d.l] / self.lam_l,
                      [2.0 * U / (v[:, None] + v[None, :]) for v, U in zip(self.lam_s,
                                                                           d.blocks(u))])

    def max_step(self, du) -> float:
        """Largest ``alpha`` with ``lambda + alpha du`` in the cone (``inf`` if unbounded)."""
        d = self.dims
        worst = 0.0
        if d.l:
            worst = max(worst, float(np.max(-du[:d.l] / self.lam_l)))
        for v, U in zip(self.lam_s, d.blocks(du)):
            scale = 1.0 / np.sqrt(v)
            worst = max(worst, -np.linalg.eigvalsh(symmetrised(scale[:, None] * U *
                                                                scale[None, :]))[0])
        return np.inf if worst <= 0 else 1.0 / worst

    def update(self, ds_scaled, dz_scaled, step: float):
        """Move to ``s + step ds``, ``z + step dz`` given the scaled directions ``W^-T ds`` and
        ``W dz``: the new scaling is the old one composed with the NT scaling of the scaled
        pair (Vandenberghe 2010, sec. 4.3)."""
        d = self.dims
        s_l = self.lam_l + step * ds_scaled[:d.l]
        z_l = self.lam_l + step * dz_scaled[:d.l]
        self.w = self.w * np.sqrt(s_l / z_l)
        self.lam_l = np.sqrt(s_l * z_l)
        for i, (dS, dZ) in enumerate(zip(d.blocks(ds_scaled), d.blocks(dz_scaled))):
            L = np.diag(self.lam_s[i])
            r, rti, lam = _nt_factors(symmetrised(L + step * dS), symmetrised(L + step * dZ))
            self.r[i] = self.r[i] @ r
            self.rti[i] = self.rti[i] @ rti
            self.lam_s[i] = lam
        self._refresh()


def _nt_factors(S, Z):
    """``(r, rti, lambda)`` with ``r^T Z r = rti^T S rti = diag(lambda)``, ``rti = r^-T``:
    from the Cholesky factors ``S = Ls Ls^T``, ``Z = Lz Lz^T`` and the SVD ``Lz^T Ls = U diag(
    lambda) V^T``: ``r = Ls V lambda^-1/2``, ``rti = Lz U lambda^-1/2`` (CVXOPT's
    ``compute_scaling``)."""
    Ls = scipy.linalg.cholesky(S, lower=True, check_finite=False)
    Lz = scipy.linalg.cholesky(Z, lower=True, check_finite=False)
    U, lam, Vt = scipy.linalg.svd(Lz.T @ Ls, check_finite=False, lapack_driver="gesvd")
    root = 1.0 / np.sqrt(lam)
    return Ls @ Vt.T * root[None, :], Lz @ U * root[None, :], lam
