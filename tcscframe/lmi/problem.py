"""Affine LMI expressions and LMI problems, shared by synthesis and verification.

:class:`Affine` and :class:`LmiProblem`: matrix-valued affine expressions of a vector of scalar
unknowns, stored as one sparse coefficient matrix per expression, and a problem made of
negative-semidefinite blocks and a linear objective. Every backend solves an
:class:`LmiProblem` as its cone program (:meth:`LmiProblem.cone_program`,
:class:`tcscframe.lmi.cone.ConeProgram`: one sparse column per scalar unknown, and the
factored terms a structured Schur complement exploits). The LMI
regions live in :mod:`tcscframe.lmi.regions`, the balancing of a family of models in
:mod:`tcscframe.lti.scaling`.

Why hand-written affine maps rather than cvxpy expressions: at 23 states the stage-2 blocks are
92 x 92 with about 1 100 unknowns per vertex, and cvxpy's canonicalisation of matrix products
with structured variables takes seconds, whereas the sparse Kronecker products below take
milliseconds; and the solvers need exactly these sparse matrices.

References
----------
S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, "Linear Matrix Inequalities in System and
Control Theory", SIAM 1994.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np
import scipy.sparse as sp

from ..types import SolveReport
from .cone import (ConeDimensions, ConeProgram, FactoredBlock, FactoredForm, MatrixUnknown,
                   cone_to_vec)


# --------------------------------------------------------------------------------------------
# Affine matrix expressions
# --------------------------------------------------------------------------------------------
class Affine:
    """A matrix ``E(x) = E0 + sum_j x_j E_j`` of shape ``(rows, cols)``.

    Stored as ``coef`` (sparse, ``rows*cols`` x number of unknowns known when it was built) and
    ``const`` (``rows*cols``), both in column-major ``vec`` order. Supports ``+ - *`` (by a
    scalar), ``@`` by constant matrices on either side, ``.T``, :func:`bmat` and :meth:`trace`.

    Alongside, ``terms`` keeps the same map in factored form, a list of ``(L, unknown, R,
    transposed)`` meaning ``L X R`` (or ``L X^T R``) for a matrix unknown ``X`` (the
    ``LmiProblem.unknowns`` index), and ``opaque`` the indices of unknowns (scalars) whose
    contribution is only in ``coef``. A structured solver uses the factors to form the Schur
    complement with Kronecker products (``O(T^2 n^4)`` for ``T`` terms) instead of sparse
    matrix algebra over all entries (``O(m^2 k^2)``); ``terms=None`` means not tracked.
    """

    # numpy must defer to us so that ``ndarray @ Affine`` reaches __rmatmul__
    __array_ufunc__ = None
    __array_priority__ = 100

    def __init__(self, coef, const, shape, terms=None, opaque=frozenset()):
        self.coef = sp.csr_matrix(coef)
        self.const = np.asarray(const, dtype=float).ravel()
        self.shape = tuple(shape)
        self.terms = terms
        self.opaque = frozenset(opaque)

    @classmethod
    def constant(cls, value, n_unknowns=0):
        value = np.atleast_2d(np.asarray(value, dtype=float))
        return cls(sp.csr_matrix((value.size, n_unknowns)), value.ravel(order="F"), value.shape,
                   [])

    @property
    def n_unknowns(self):
        return self.coef.shape[1]

    def padded(self, width):
        """``coef`` with zero columns appended up to ``width`` unknowns (unknowns declared
        after this expression was built)."""
        if self.coef.shape[1] == width:
            return self.coef
        coef = self.coef.copy()
        coef.resize((coef.shape[0], width))
        return coef

    def value(self, x):
        """The numeric matrix at the unknowns ``x``."""
        x = np.asarray(x, dtype=float)
        flat = self.const + self.padded(x.size) @ x
        return flat.reshape(self.shape, order="F")

    # -- arithmetic -------------------------------------------------------------------------
    def __add__(self, other):
        other = _as_affine(other)
        if other.shape != self.shape:
            raise ValueError(f"shape mismatch {self.shape} + {other.shape}")
        width = max(self.n_unknowns, other.n_unknowns)
        terms = None if self.terms is None or other.terms is None else self.terms + other.terms
        return Affine(self.padded(width) + other.padded(width), self.const + other.const,
                      self.shape, terms, self.opaque | other.opaque)

    __radd__ = __add__

    def __neg__(self):
        return self * -1.0

    def __sub__(self, other):
        return self + (-_as_affine(other))

    def __rsub__(self, other):
        return _as_affine(other) + (-self)

    def __mul__(self, scalar):
        scalar = float(scalar)
        terms = None if self.terms is None else [(L * scalar, u, R, t)
                                                   for L, u, R, t in self.terms]
        return Affine(self.coef * scalar, self.const * scalar, self.shape, terms, self.opaque)

    __rmul__ = __mul__

    def __matmul__(self, matrix):
        # vec(E K) = (K^T kron I_r) vec(E)
        matrix = np.atleast_2d(np.asarray(matrix, dtype=float))
        rows, cols = self.shape
        if matrix.shape[0] != cols:
            raise ValueError(f"shape mismatch {self.shape} @ {matrix.shape}")
        op = sp.kron(sp.csr_matrix(matrix.T), sp.identity(rows), format="csr")
        terms = None if self.terms is None else [(L, u, R @ matrix, t)
                                                   for L, u, R, t in self.terms]
        return Affine(op @ self.coef, op @ self.const, (rows, matrix.shape[1]), terms,
                      self.opaque)

    def __rmatmul__(self, matrix):
        # vec(K E) = (I_c kron K) vec(E)
        matrix = np.atleast_2d(np.asarray(matrix, dtype=float))
        rows, cols = self.shape
        if matrix.shape[1] != rows:
            raise ValueError(f"shape mismatch {matrix.shape} @ {self.shape}")
        op = sp.kron(sp.identity(cols), sp.csr_matrix(matrix), format="csr")
        terms = None if self.terms is None else [(matrix @ L, u, R, t)
                                                   for L, u, R, t in self.terms]
        return Affine(op @ self.coef, op @ self.const, (matrix.shape[0], cols), terms,
                      self.opaque)

    @property
    def T(self):
        rows, cols = self.shape
        # entry (i, j) of E sits at i + j*rows; in E^T it sits at j + i*cols
        perm = np.arange(rows * cols).reshape((rows, cols), order="F").ravel(order="C")
        # (L X R)^T = R^T X^T L^T; the flag is flipped by the caller's knowledge of symmetry
        terms = None if self.terms is None else [(R.T, u, L.T, not t)
                                                   for L, u, R, t in self.terms]
        return Affine(self.coef[perm], self.const[perm], (cols, rows), terms, self.opaque)

    def trace(self):
        rows, cols = self.shape
        diagonal = np.arange(min(rows, cols)) * (rows + 1)
        coef = sp.csr_matrix(self.coef[diagonal].sum(axis=0))
        return Affine(coef, [self.const[diagonal].sum()], (1, 1))  # terms not tracked


def _as_affine(value):
    return value if isinstance(value, Affine) else Affine.constant(value)


def is_affine(value) -> bool:
    return isinstance(value, Affine)


def bmat(blocks):
    """Block matrix of :class:`Affine` and/or numeric blocks (``None`` for zeros).

    Returns an ndarray when every block is numeric, otherwise an :class:`Affine`.
    """
    if not any(isinstance(b, Affine) for row in blocks for b in row):
        return np.block([[np.zeros((0, 0)) if b is None else np.atleast_2d(b) for b in row]
                         for row in blocks])
    heights = [next(np.shape(b)[0] for b in row if b is not None) for row in blocks]
    widths = [next(np.shape(row[j])[1] for row in blocks if row[j] is not None)
              for j in range(len(blocks[0]))]
    total_rows, total_cols = sum(heights), sum(widths)
    width = max(b.n_unknowns for row in blocks for b in row if isinstance(b, Affine))
    coefs, consts, targets = [], [], []
    terms, opaque = [], set()
    row0 = 0
    for i, row in enumerate(blocks):
        col0 = 0
        for j, block in enumerate(row):
            if block is not None:
                block = _as_affine(block)
                if block.shape != (heights[i], widths[j]):
                    raise ValueError(f"block ({i}, {j}) has shape {block.shape}, expected "
                                     f"{(heights[i], widths[j])}")
                r, c = block.shape
                local_rows, local_cols = np.meshgrid(np.arange(r), np.arange(c), indexing="ij")
                target = (row0 + local_rows) + (col0 + local_cols) * total_rows
                targets.append(target.ravel(order="F"))
                coefs.append(block.padded(width))
                consts.append(block.const)
                opaque |= block.opaque
                if terms is not None and block.terms is not None:
                    for L, u, R, t in block.terms:
                        L_big = np.zeros((total_rows, L.shape[1]))
                        L_big[row0:row0 + r] = L
                        R_big = np.zeros((R.shape[0], total_cols))
                        R_big[:, col0:col0 + c] = R
                        terms.append((L_big, u, R_big, t))
                else:
                    terms = None
            col0 += widths[j]
        row0 += heights[i]
    target = np.concatenate(targets)
    stacked = sp.vstack(coefs, format="coo")
    coef = sp.csr_matrix((stacked.data, (target[stacked.row], stacked.col)),
                         shape=(total_rows * total_cols, width))
    const = np.zeros(total_rows * total_cols)
    const[target] = np.concatenate(consts)
    return Affine(coef, const, (total_rows, total_cols), terms, opaque)


# --------------------------------------------------------------------------------------------
# LMI problems
# --------------------------------------------------------------------------------------------
@dataclass
class LmiBlock:
    """The constraint ``expression <= -margin * I`` (negative semidefinite), ``expression``
    symmetric by construction."""

    name: str
    expression: Affine
    margin: float = 0.0
    #: "region" blocks get the slack of :meth:`LmiProblem.with_slack`; "normalisation" and
    #: "bound" blocks keep theirs.
    kind: str = "region"

    @property
    def size(self) -> int:
        return self.expression.shape[0]


class LmiProblem:
    """Minimise a linear objective subject to negative-semidefinite affine blocks.

    Examples
    --------
    >>> problem = LmiProblem("lyapunov")
    >>> X = problem.symmetric("X", 2)
    >>> A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    >>> problem.require_negative("lyapunov", A @ X + X @ A.T, margin=1e-3)
    >>> problem.require_positive("X>=I", X, margin=1.0)
    >>> problem.minimise(X.trace())
    """

    def __init__(self, name: str):
        self.name = name
        self.unknowns: list[MatrixUnknown] = []
        self.blocks: list[LmiBlock] = []
        self.objective: Affine | None = None
        self.n_unknowns = 0
        self.acceptance: Callable[[Mapping[str, np.ndarray]], bool] | None = None

    # -- early termination --------------------------------------------------------------------
    def accept_when(self, test: Callable[[Mapping[str, np.ndarray]], bool]):
        """Declare that any point whose unknowns pass ``test(values)`` will do.

        For a feasibility problem (or the best-margin form of one) the caller needs a point
        that passes its own eigenvalue check, not an optimum: a backend that can evaluate the
        test while it iterates (``ipm``) stops at the first iterate that is strictly feasible
        for the blocks and passes it, and reports ``optimal`` without an objective, else
        ``accepted`` (:class:`tcscframe.types.SolverStatus`). Backends that cannot ignore it.
        ``test`` receives a fresh dictionary (it may add entries) and should be cheap next to
        an iteration (eigenvalues of the blocks, not another solve)."""
        self.acceptance = test

    def accepts(self, x) -> bool:
        """``acceptance(values(x))``; False without a test or when the test raises a
        numerical error (a singular matrix in a recovery: the point is not good enough)."""
        if self.acceptance is None:
            return False
        try:
            return bool(self.acceptance(self.values(x)))
        except (np.linalg.LinAlgError, ValueError, ArithmeticError, FloatingPointError):
            return False

    # -- unknowns -----------------------------------------------------------------------------
    def _declare(self, size: int) -> None:
        """Refuse a problem whose unknowns would exceed ``limits.lmi_unknowns``
        (:mod:`tcscframe.limits`) before the unknown, or any block, is built."""
        from ..limits import check_lmi_unknowns

        check_lmi_unknowns(self.name, self.n_unknowns + size)

    def _add(self, name, kind, shape, size, coef):
        if any(u.name == name for u in self.unknowns):
            raise ValueError(f"unknown {name!r} declared twice")
        unknown = MatrixUnknown(name, kind, shape, self.n_unknowns, size)
        self.unknowns.append(unknown)
        coef = sp.csr_matrix(coef)
        coef = sp.hstack([sp.csr_matrix((coef.shape[0], self.n_unknowns)), coef], format="csr")
        self.n_unknowns += size
        index = len(self.unknowns) - 1
        if size == 1:  # scalars are handled column by column, see Affine
            return Affine(coef, np.zeros(coef.shape[0]), shape, [], {index})
        return Affine(coef, np.zeros(coef.shape[0]), shape,
                      [(np.eye(shape[0]), index, np.eye(shape[1]), False)])

    def symmetric(self, name: str, n: int) -> Affine:
        """A symmetric n x n unknown, ``n(n+1)/2`` scalars (its upper triangle)."""
        self._declare(n * (n + 1) // 2)
        rows, cols = np.triu_indices(n)
        index = np.arange(rows.size)
        coef = sp.coo_matrix((np.ones(2 * rows.size),
                              (np.concatenate([rows + cols * n, cols + rows * n]),
                               np.concatenate([index, index]))), shape=(n * n, rows.size))
        coef = sp.csr_matrix(coef)
        coef.data[:] = 1.0  # the diagonal was counted twice
        return self._add(name, "symmetric", (n, n), rows.size, coef)

    def matrix(self, name: str, rows: int, cols: int) -> Affine:
        """A general rows x cols unknown."""
        self._declare(rows * cols)
        return self._add(name, "matrix", (rows, cols), rows * cols, sp.identity(rows * cols))

    def scalar(self, name: str) -> Affine:
        return self.matrix(name, 1, 1)

    # -- constraints and objective -------------------------------------------------------------
    def require_negative(self, name: str, expression: Affine, margin: float = 0.0,
                         kind: str = "region"):
        """``expression <= -margin I``. ``expression`` must be symmetric by construction."""
        if expression.shape[0] != expression.shape[1]:
            raise ValueError(f"LMI block {name!r} is not square: {expression.shape}")
        if any(b.name == name for b in self.blocks):
            raise ValueError(f"LMI block {name!r} declared twice")
        self.blocks.append(LmiBlock(name, expression, margin, kind))

    def require_positive(self, name: str, expression: Affine, margin: float = 0.0,
                         kind: str = "normalisation"):
        """``expression >= margin I``."""
        self.require_negative(name, -expression, margin, kind)

    def with_slack(self, bound: float = 1e4) -> tuple["LmiProblem", Affine]:
        """The "best margin" problem: minimise ``t`` subject to every region block
        ``<= t I`` (no margin), the other blocks unchanged, every symmetric unknown
        ``<= bound I``, every general unknown of spectral norm ``<= bound`` and
        ``t >= -bound``. Its optimum says how far from feasible the original problem is
        (``t* > 0``: infeasible by that much, in the problem's own scaling)."""
        relaxed = LmiProblem(f"{self.name} (best margin)")
        relaxed.unknowns = list(self.unknowns)
        relaxed.n_unknowns = self.n_unknowns
        slack = relaxed.scalar("best-margin")
        for block in self.blocks:
            if block.kind == "region":
                relaxed.blocks.append(LmiBlock(block.name, block.expression +
                                               _times_identity(slack, -1.0, block.size)))
            else:
                relaxed.blocks.append(block)
        for u in self.unknowns:
            piece = _unknown_expression(u, relaxed.n_unknowns, self.unknowns.index(u))
            if u.kind == "symmetric":
                relaxed.require_negative(f"bound:{u.name}", piece - bound * np.eye(u.shape[0]),
                                         kind="bound")
            else:
                rows, cols = u.shape
                relaxed.require_positive(f"bound:{u.name}", bmat(
                    [[bound * np.eye(rows), piece], [piece.T, bound * np.eye(cols)]]),
                    kind="bound")
        relaxed.require_positive("bound:best-margin", slack + bound, kind="bound")
        relaxed.minimise(slack)
        relaxed.acceptance = self.acceptance  # a point of the original unknowns, as before
        return relaxed, slack

    def minimise(self, expression: Affine):
        if expression.shape != (1, 1):
            raise ValueError("the objective must be a scalar")
        self.objective = expression

    # -- sizes -------------------------------------------------------------------------------
    def size_summary(self) -> dict:
        return {"unknowns": self.n_unknowns, "blocks": len(self.blocks),
                "block_sizes": sorted({b.size for b in self.blocks}, reverse=True),
                "psd_entries": int(sum(b.size * (b.size + 1) // 2 for b in self.blocks))}

    # -- forms for solvers ---------------------------------------------------------------------
    def standard_form(self):
        """``(c, blocks)`` for ``min c^T x  s.t.  F0_k + F_k x <= 0`` for every block ``k``.

        ``blocks`` is a list of ``(name, size, F, F0)`` with ``F`` sparse CSR of shape
        ``(size**2, n_unknowns)`` and ``F0`` of length ``size**2`` (column-major vec of a
        symmetric matrix; the margin is included in ``F0``).
        """
        m = self.n_unknowns
        c = np.zeros(m) if self.objective is None else \
            np.asarray(self.objective.padded(m).toarray()).ravel()
        out = []
        for block in self.blocks:
            k = block.size
            const = block.expression.const + block.margin * np.eye(k).ravel()
            out.append((block.name, k, block.expression.padded(m), const))
        return c, out

    def cone_program(self) -> ConeProgram:
        """The problem as the conic contract of every backend (:class:`ConeProgram`): one PSD
        cone per block, ``G`` the blocks' coefficients and ``h = -F0`` (the margin included)
        in ``svec`` order, no orthant and no equalities, with the blocks' factored terms
        (:class:`FactoredForm`) and the acceptance test (:meth:`accept_when`) attached."""
        c, blocks = self.standard_form()
        dims = ConeDimensions(s=tuple(k for _name, k, _F, _F0 in blocks))
        to_svec = cone_to_vec(dims).T.tocsr()
        factored = []
        for block, (_name, k, F, F0) in zip(self.blocks, blocks):
            terms = block.expression.terms
            factored.append(FactoredBlock(k, F, -F0, None if terms is None else tuple(terms),
                                          block.expression.opaque))
        if blocks:
            G = to_svec @ sp.vstack([F for _name, _k, F, _F0 in blocks], format="csr")
            h = to_svec @ -np.concatenate([F0 for _name, _k, _F, F0 in blocks])
        else:
            G, h = sp.csr_matrix((0, self.n_unknowns)), np.zeros(0)
        return ConeProgram(c, G, h, dims,
                           factored=FactoredForm(tuple(self.unknowns), tuple(factored)),
                           accept=self.accepts if self.acceptance is not None else None,
                           name=self.name)

    def to_cvxpy(self):
        """``(problem, x)``: the same problem as a ``cvxpy.Problem`` in one vector unknown
        (for comparisons with other modelling; the backends take :meth:`cone_program`)."""
        import cvxpy as cp

        c, blocks = self.standard_form()
        x = cp.Variable(self.n_unknowns, name="x")
        constraints = []
        for _name, k, F, F0 in blocks:
            expression = cp.reshape(F @ x + F0, (k, k), order="F")
            constraints.append(-expression >> 0)
        return cp.Problem(cp.Minimize(c @ x), constraints), x

    # -- reading a solution --------------------------------------------------------------------
    def values(self, x) -> dict[str, np.ndarray]:
        """The unknown matrices at the vector ``x``."""
        x = np.asarray(x, dtype=float)
        out = {}
        for u in self.unknowns:
            piece = x[u.offset:u.offset + u.size]
            if u.kind == "symmetric":
                n = u.shape[0]
                mat = np.zeros((n, n))
                mat[np.triu_indices(n)] = piece
                out[u.name] = mat + np.triu(mat, 1).T
            else:
                out[u.name] = piece.reshape(u.shape, order="F")
        return out

    def max_eigenvalues(self, x) -> dict[str, float]:
        """Largest eigenvalue of each block (without its margin) at ``x``: the solver's own
        point checked in the coordinates it was solved in, unscaled. (The scale-free margins
        of a certificate in the original coordinates are
        :func:`tcscframe.lmi.regions.block_margins`, which applies the same
        :func:`max_eigenvalue` to the Jacobi-scaled blocks.)"""
        return {b.name: max_eigenvalue(b.expression.value(x)) for b in self.blocks}


def scalar_times(scalar: Affine, matrix) -> Affine:
    """``scalar * matrix`` for a 1 x 1 affine ``scalar`` and a constant ``matrix``."""
    if scalar.shape != (1, 1):
        raise ValueError("scalar_times needs a 1 x 1 affine expression")
    matrix = np.atleast_2d(np.asarray(matrix, float))
    column = sp.csr_matrix(matrix.ravel(order="F")[:, None])
    return Affine(column @ scalar.coef, column.toarray().ravel() * scalar.const[0],
                  matrix.shape, [] if scalar.terms is not None and not scalar.terms else None,
                  scalar.opaque)


def _times_identity(scalar: Affine, factor: float, size: int) -> Affine:
    return scalar_times(scalar, factor * np.eye(size))


def _unknown_expression(unknown: MatrixUnknown, width: int, index: int) -> Affine:
    """The affine expression of one declared unknown (``index`` in its problem's list) in a
    problem of ``width`` scalars."""
    scratch = LmiProblem("scratch")
    scratch.n_unknowns = unknown.offset
    make = scratch.symmetric if unknown.kind == "symmetric" else scratch.matrix
    piece = make(unknown.name, *((unknown.shape[0],) if unknown.kind == "symmetric"
                                 else unknown.shape))
    coef = piece.coef.copy()
    coef.resize((coef.shape[0], width))
    if unknown.size == 1:
        return Affine(coef, piece.const, piece.shape, [], {index})
    return Affine(coef, piece.const, piece.shape,
                  [(L, index, R, t) for L, _u, R, t in piece.terms])


def symmetrise(matrix):
    """The symmetric part ``(M + M^T) / 2`` (removes the round-off asymmetry of a block that
    is symmetric by construction)."""
    return 0.5 * (matrix + matrix.T)


def max_eigenvalue(block) -> float:
    """The largest eigenvalue of the symmetric part of a numeric block: ``< 0`` means
    negative definite."""
    return float(np.linalg.eigvalsh(symmetrise(np.asarray(block, float)))[-1])


@dataclass(frozen=True)
class LmiSolution:
    """What :func:`solve_lmi` returns: the point (``None`` when the solver gave none), the
    unknowns by name, the backend's report and the largest eigenvalue of every block at the
    point (:meth:`LmiProblem.max_eigenvalues`)."""

    x: np.ndarray | None
    values: Mapping[str, np.ndarray]
    report: SolveReport
    max_eigenvalues: Mapping[str, float] = field(default_factory=dict)


def solve_lmi(problem: LmiProblem, backend, *, verbose: bool = False) -> LmiSolution:
    """Solve ``problem`` with ``backend`` (:meth:`SolverBackend.solve_lmi
    <tcscframe.interfaces.SolverBackend.solve_lmi>`: its :meth:`LmiProblem.cone_program`
    through :meth:`SolverBackend.solve <tcscframe.interfaces.SolverBackend.solve>`).

    The solution carries the returned point whatever the status (an iteration limit, an
    inaccurate stop) unless the status proves the problem empty: whether the point is a
    certificate is for the eigenvalue check to say, not the solver
    (:func:`tcscframe.lmi.regions.certificate_check`)."""
    from ..limits import check_lmi_blocks

    check_lmi_blocks(problem.name, problem.n_unknowns, (b.size for b in problem.blocks))
    x, report = backend.solve_lmi(problem, verbose=verbose)
    if x is None or report.status.proves_emptiness or not np.all(np.isfinite(x)):
        return LmiSolution(None, {}, report)
    return LmiSolution(np.asarray(x, float), problem.values(x), report,
                       problem.max_eigenvalues(x))


__all__ = ["Affine", "LmiBlock", "LmiProblem", "LmiSolution", "MatrixUnknown", "bmat",
           "is_affine", "max_eigenvalue", "scalar_times", "solve_lmi", "symmetrise"]
