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

Every block operation runs on *runs*: maximal sequences of consecutive blocks of one size,
held as ``(count, k, k)`` stacks, so that one batched numpy call (``matmul``, ``cholesky``,
``svd``, ``eigvalsh`` over the stack) replaces a Python loop over the blocks; a problem with
many small blocks (SDPLIB's truss problems) then costs about what one with a single block
does. A run's stack is the C-order reshape of its slice of a cone vector, a view that holds
each block *transposed* (the vector is column-major); the maps used here (congruences ``M^T U
M``, entrywise scalings by a symmetric matrix, eigenvalues of the symmetrised block) commute
with transposition, so they are applied to the stack as it is and written back as it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import lapack

#: Largest block size whose SVD in the scaling update is LAPACK ``gesdd`` (batched through
#: numpy for long runs), which for bidiagonal sizes up to 25 runs the same QR iteration as
#: ``gesvd``; larger blocks keep ``gesvd``, the driver this method was validated with.
BATCHED_SVD = 25
#: Runs of at most this many blocks call LAPACK block by block: numpy's batched linear
#: algebra costs about 20 us more per call than LAPACK's own wrapper (measured on 5 x 5 to
#: 30 x 30 blocks: eigenvalues 28 against 15 us, Cholesky 23 against 10 us), which a stack of
#: two small blocks does not win back.
SMALL_RUN = 2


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
    def runs(self) -> tuple[tuple[int, int, int, int], ...]:
        """``(start, stop, count, k)`` of each maximal run of consecutive blocks of size
        ``k`` (the stacks of :meth:`stacks`)."""
        runs = []
        for start, stop, k in self._bounds:
            if runs and runs[-1][3] == k:
                runs[-1][1], runs[-1][2] = stop, runs[-1][2] + 1
            else:
                runs.append([start, stop, 1, k])
        return tuple(tuple(run) for run in runs)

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

    def stacks(self, vector):
        """Views of ``vector``'s runs as ``(count, k, k)`` stacks, each block transposed."""
        return [vector[start:stop].reshape(count, k, k) for start, stop, count, k in self.runs]

    def pack_stacks(self, orthant, stacks) -> np.ndarray:
        """The cone vector of an orthant part and run stacks (each block transposed, as
        :meth:`stacks` gives them); with one stack and no orthant, a view of it (every caller
        passes stacks it has just computed)."""
        if not self.l and len(stacks) == 1:
            return stacks[0].reshape(-1)
        return np.concatenate([orthant] + [stack.reshape(-1) for stack in stacks])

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
    """``(U + U^T) / 2`` of a matrix or of each matrix of a stack."""
    return 0.5 * (U + np.swapaxes(U, -1, -2))


def _diagonal(values):
    """The stack of diagonal matrices with the rows of ``values`` (``(count, k)``)."""
    count, k = values.shape
    stack = np.zeros((count, k, k))
    stack.reshape(count, k * k)[:, ::k + 1] = values
    return stack


def min_eigenvalue(dims: ConeDims, vector) -> float:
    """The smallest eigenvalue of ``vector`` in ``K`` (``inf`` for the empty cone)."""
    values = [np.min(vector[:dims.l])] if dims.l else []
    values += [_smallest_eigenvalue(symmetrised(U)) for U in dims.stacks(vector)]
    return float(min(values)) if values else np.inf


class NtScaling:
    """The Nesterov-Todd scaling at ``(s, z)`` and the scaled point ``lambda``.

    Per run of equal-size blocks (:attr:`ConeDims.runs`) the stacks ``_r``, ``_rti``
    (``(count, k, k)``), ``_lam`` (``(count, k)``); :attr:`r`, :attr:`rti`, :attr:`lam_s`
    and :attr:`V` list them block by block."""

    def __init__(self, dims: ConeDims, s, z):
        self.dims = dims
        self.w = np.sqrt(s[:dims.l] / z[:dims.l])
        self.lam_l = np.sqrt(s[:dims.l] * z[:dims.l])
        self._r, self._rti, self._lam = [], [], []
        for S, Z in zip(dims.stacks(s), dims.stacks(z)):
            r, rti, lam = _nt_factors(symmetrised(S), symmetrised(Z))
            self._r.append(r)
            self._rti.append(rti)
            self._lam.append(lam)
        self._refresh()

    def _refresh(self):
        # (W^T W)^-1 on each block is U -> V U V, W^T W is U -> R U R
        self._V = [rti @ np.swapaxes(rti, 1, 2) for rti in self._rti]
        self._R = [r @ np.swapaxes(r, 1, 2) for r in self._r]
        self._rT = [np.swapaxes(r, 1, 2) for r in self._r]
        self._rtiT = [np.swapaxes(rti, 1, 2) for rti in self._rti]
        self.V = [V for stack in self._V for V in stack]

    @property
    def r(self) -> list:
        return [r for stack in self._r for r in stack]

    @property
    def rti(self) -> list:
        return [rti for stack in self._rti for rti in stack]

    @property
    def lam_s(self) -> list:
        return [lam for stack in self._lam for lam in stack]

    @property
    def lam(self) -> np.ndarray:
        """``lambda`` as a cone vector."""
        return self.dims.pack_stacks(self.lam_l, [_diagonal(v) for v in self._lam])

    def gap(self) -> float:
        """``s^T z = lambda^T lambda``."""
        return float(self.lam_l @ self.lam_l + sum(np.vdot(v, v) for v in self._lam))

    # -- the four maps -------------------------------------------------------------------------
    def apply(self, u, kind: str):
        """``W u`` ("W"), ``W^-T u`` ("W-T"), ``W^-1 u`` ("W-1") or ``W^T u`` ("WT")."""
        d = self.dims
        stacks = d.stacks(u)
        if kind == "W":
            orthant = self.w * u[:d.l]
            maps = [rT @ U @ r for rT, U, r in zip(self._rT, stacks, self._r)]
        elif kind == "W-T":
            orthant = u[:d.l] / self.w
            maps = [tT @ U @ t for tT, U, t in zip(self._rtiT, stacks, self._rti)]
        elif kind == "W-1":
            orthant = u[:d.l] / self.w
            maps = [t @ U @ tT for tT, U, t in zip(self._rtiT, stacks, self._rti)]
        else:  # "WT"
            orthant = self.w * u[:d.l]
            maps = [r @ U @ rT for rT, U, r in zip(self._rT, stacks, self._r)]
        return d.pack_stacks(orthant, maps)

    def inverse_hessian(self, u):
        """``(W^T W)^-1 u``: the map in the Schur complement ``G^T (W^T W)^-1 G``."""
        d = self.dims
        return d.pack_stacks(u[:d.l] / self.w ** 2,
                             [V @ U @ V for V, U in zip(self._V, d.stacks(u))])

    def hessian(self, u):
        """``W^T W u`` (``W^T (W u)`` in one product per run)."""
        d = self.dims
        return d.pack_stacks(u[:d.l] * self.w ** 2,
                             [R @ U @ R for R, U in zip(self._R, d.stacks(u))])

    # -- products with lambda --------------------------------------------------------------------
    def lam_square(self):
        """``lambda o lambda``."""
        return self.dims.pack_stacks(self.lam_l ** 2, [_diagonal(v ** 2) for v in self._lam])

    def lam_solve(self, u):
        """``lambda \\ u``: the ``v`` with ``lambda o v = u`` (``o``: symmetrised product)."""
        d = self.dims
        return d.pack_stacks(u[:d.l] / self.lam_l,
                             [2.0 * U / (v[:, :, None] + v[:, None, :])
                              for v, U in zip(self._lam, d.stacks(u))])

    def max_step(self, *directions) -> float:
        """Largest ``alpha`` with ``lambda + alpha du`` in the cone for every direction ``du``
        given (``inf`` if unbounded): the directions' blocks of a run go through one
        batched ``eigvalsh``."""
        d = self.dims
        worst = 0.0
        if d.l:
            worst = max(worst, max(float(np.max(-du[:d.l] / self.lam_l)) for du in directions))
        stacks = [d.stacks(du) for du in directions]
        for i, v in enumerate(self._lam):
            scale = 1.0 / np.sqrt(v)
            outer = scale[:, :, None] * scale[:, None, :]
            if len(directions) == 1:
                scaled = outer * stacks[0][i]
            else:
                scaled = np.concatenate([outer * du[i] for du in stacks])
            worst = max(worst, -_smallest_eigenvalue(symmetrised(scaled)))
        return np.inf if worst <= 0 else 1.0 / worst

    def update(self, ds_scaled, dz_scaled, step: float):
        """Move to ``s + step ds``, ``z + step dz`` given the scaled directions ``W^-T ds`` and
        ``W dz``: the new scaling is the old one composed with the NT scaling of the scaled
        pair (Vandenberghe 2010, sec. 4.3)."""
        d = self.dims
        s_l = self.lam_l + step * ds_scaled[:d.l]
        z_l = self.lam_l + step * dz_scaled[:d.l]
        w = self.w * np.sqrt(s_l / z_l)
        factors = []
        for i, (dS, dZ) in enumerate(zip(d.stacks(ds_scaled), d.stacks(dz_scaled))):
            L = _diagonal(self._lam[i])
            factors.append(_nt_factors(symmetrised(L + step * dS), symmetrised(L + step * dZ)))
        # nothing changes before every factorisation succeeded (a failure leaves the old
        # scaling for the caller to replace)
        self.w, self.lam_l = w, np.sqrt(s_l * z_l)
        for i, (r, rti, lam) in enumerate(factors):
            self._r[i] = self._r[i] @ r
            self._rti[i] = self._rti[i] @ rti
            self._lam[i] = lam
        self._refresh()


def _smallest_eigenvalue(stack) -> float:
    """The smallest eigenvalue of the symmetric matrices of a stack."""
    if len(stack) > SMALL_RUN:
        return float(np.linalg.eigvalsh(stack)[:, 0].min())
    values = []
    for M in stack:
        w, _v, info = lapack.dsyevd(M, compute_v=0, lower=1)
        if info:
            raise np.linalg.LinAlgError(f"dsyevd failed (info {info})")
        values.append(w[0])
    return float(min(values))


def _cholesky(stack):
    """The lower Cholesky factors of a stack (``numpy.linalg.LinAlgError`` when one is not
    numerically positive definite)."""
    if len(stack) > SMALL_RUN:
        return np.linalg.cholesky(stack)
    factors = []
    for M in stack:
        L, info = lapack.dpotrf(M, lower=1, clean=1)
        if info:
            raise np.linalg.LinAlgError(f"dpotrf failed (info {info})")
        factors.append(L)
    return factors[0][None] if len(factors) == 1 else np.stack(factors)


def _svd(stack):
    """``(U, singular values, V^T)`` of each matrix of a stack: ``gesdd`` up to
    :data:`BATCHED_SVD` (batched for runs longer than :data:`SMALL_RUN`), ``gesvd`` above."""
    if len(stack) > SMALL_RUN and stack.shape[-1] <= BATCHED_SVD:
        return np.linalg.svd(stack)
    parts = []
    for M in stack:
        U, values, Vt, info = (lapack.dgesdd(M) if M.shape[-1] <= BATCHED_SVD else
                               lapack.dgesvd(M))
        if info:
            raise np.linalg.LinAlgError(f"SVD failed (info {info})")
        parts.append((U, values, Vt))
    if len(parts) == 1:
        return tuple(part[None] for part in parts[0])
    return tuple(np.stack(part) for part in zip(*parts))


def _nt_factors(S, Z):
    """``(r, rti, lambda)`` of each pair of a stack, with ``r^T Z r = rti^T S rti =
    diag(lambda)``, ``rti = r^-T``: from the Cholesky factors ``S = Ls Ls^T``, ``Z = Lz
    Lz^T`` and the SVD ``Lz^T Ls = U diag(lambda) V^T``: ``r = Ls V lambda^-1/2``, ``rti = Lz
    U lambda^-1/2`` (CVXOPT's ``compute_scaling``). Raises ``numpy.linalg.LinAlgError`` when
    a matrix is not numerically positive definite."""
    Ls = _cholesky(S)
    Lz = _cholesky(Z)
    U, lam, Vt = _svd(np.swapaxes(Lz, 1, 2) @ Ls)
    root = 1.0 / np.sqrt(lam)
    return (Ls @ np.swapaxes(Vt, 1, 2) * root[:, None, :], Lz @ U * root[:, None, :], lam)
