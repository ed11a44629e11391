"""The conic contract between the core and every solver backend: :class:`ConeProgram` in,
:class:`ConeSolution` out.

A cone program and its dual::

    minimise    c^T x                          maximise   -h^T z - b^T y
    subject to  G x + s = h,  s in K           subject to  G^T z + A^T y + c = 0,  z in K
                A x = b

``K`` is a nonnegative orthant of ``l`` entries, second-order cones of sizes ``q`` (each
``(t, u)`` with ``||u|| <= t``) and PSD cones of orders ``s``, in that order in every cone
vector (:class:`ConeDimensions`). A PSD block of order ``k`` is stored as its ``svec``, the
``k (k + 1) / 2`` entries of the lower triangle by columns with the off-diagonal ones times
``sqrt(2)``: the order of SCS and MOSEK, an isometry (``svec(U) . svec(V) = tr(U V)``), so
the PSD cone is self-dual in these coordinates and ``K`` is its own dual cone. The same
program is what Clarabel's and SCS's native interfaces take (Clarabel orders its triangle by
upper columns: its adapter permutes), and CVXOPT's ``conelp`` after the ``vec`` expansion of
:func:`svec_to_vec`.

:meth:`tcscframe.lmi.problem.LmiProblem.cone_program` produces programs with PSD blocks only;
it also attaches the factored form of its blocks (:class:`FactoredForm`: the terms ``L X R``
of every matrix unknown), from which a structured solver forms the Schur complement by
Kronecker products (:mod:`tcscframe_solvers.schur`). Residuals and certificates are
recomputed from the data by :meth:`ConeProgram.residuals` and
:meth:`ConeProgram.certificate_residuals`, the same formula for every backend.

References
----------
L. Vandenberghe, "The CVXOPT linear and quadratic cone program solvers", 2010.
B. O'Donoghue, E. Chu, N. Parikh, S. Boyd, "Conic optimization via operator splitting and
homogeneous self-dual embedding", J. Optim. Theory Appl. 169 (2016) (SCS's form).
P. Goulart, Y. Chen, "Clarabel: an interior-point solver for conic programs with quadratic
objectives", arXiv:2405.12762 (2024).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Callable, Literal

import numpy as np
import scipy.sparse as sp

from ..types import SolveReport, SolverStatus

SQRT2 = float(np.sqrt(2.0))


@dataclass(frozen=True)
class ConeDimensions:
    """``l`` orthant entries, second-order cone sizes ``q``, PSD orders ``s`` (each block
    ``s[i] (s[i] + 1) / 2`` entries of a cone vector, ``svec`` order)."""

    l: int = 0
    q: tuple[int, ...] = ()
    s: tuple[int, ...] = ()

    @property
    def size(self) -> int:
        """Length of a cone vector."""
        return self.l + sum(self.q) + sum(k * (k + 1) // 2 for k in self.s)

    @property
    def psd_offsets(self) -> tuple[int, ...]:
        """Start of every PSD block in a cone vector, and the total length last."""
        start = self.l + sum(self.q)
        offsets = [start]
        for k in self.s:
            offsets.append(offsets[-1] + k * (k + 1) // 2)
        return tuple(offsets)

    @property
    def soc_offsets(self) -> tuple[int, ...]:
        offsets = [self.l]
        for size in self.q:
            offsets.append(offsets[-1] + size)
        return tuple(offsets)


@lru_cache(maxsize=256)
def _svec_indices(k: int):
    """Row and column of every ``svec`` entry (lower triangle by columns) and its scale."""
    cols, rows = np.triu_indices(k)  # (i, j) with i <= j: transposed, the lower triangle
    scale = np.where(rows == cols, 1.0, SQRT2)
    return rows, cols, scale


def svec(matrix) -> np.ndarray:
    """The ``svec`` of the symmetric part of a square matrix (see the module docstring)."""
    matrix = np.asarray(matrix, float)
    rows, cols, scale = _svec_indices(matrix.shape[0])
    return 0.5 * (matrix[rows, cols] + matrix[cols, rows]) * scale


def smat(vector, k: int) -> np.ndarray:
    """The symmetric ``k x k`` matrix whose :func:`svec` is ``vector``."""
    rows, cols, scale = _svec_indices(k)
    matrix = np.zeros((k, k))
    matrix[rows, cols] = np.asarray(vector, float) / scale
    matrix[cols, rows] = matrix[rows, cols]
    return matrix


@lru_cache(maxsize=256)
def svec_to_vec(k: int) -> sp.csr_matrix:
    """The sparse ``Q`` (``k^2 x k(k+1)/2``) with ``vec(U) = Q svec(U)`` for symmetric ``U``
    (column-major ``vec``). Its columns are orthonormal (``Q^T Q = I``), and ``Q^T vec(M) =
    svec((M + M^T) / 2)`` for any square ``M``."""
    rows, cols, scale = _svec_indices(k)
    index = np.arange(rows.size)
    entries = np.concatenate([rows + cols * k, (cols + rows * k)[rows != cols]])
    columns = np.concatenate([index, index[rows != cols]])
    values = np.concatenate([1.0 / scale, (1.0 / scale)[rows != cols]])
    return _read_only(sp.csr_matrix((values, (entries, columns)), shape=(k * k, rows.size)))


def _read_only(matrix: sp.csr_matrix) -> sp.csr_matrix:
    """``matrix`` with its arrays marked read-only: a cached matrix is shared by every
    caller, so an in-place change (``M.data *= 2``, ``M[i, j] = v``) raises instead of
    silently altering every later solve; products and slices make new arrays and are
    unaffected (no copy, no cost)."""
    matrix.sum_duplicates()  # canonical before locking: scipy would otherwise sort in place
    for array in (matrix.data, matrix.indices, matrix.indptr):
        array.flags.writeable = False
    return matrix


@lru_cache(maxsize=64)
def cone_to_vec(dims: ConeDimensions) -> sp.csr_matrix:
    """Block-diagonal map of a cone vector to the layout with full ``vec`` PSD blocks
    (CVXOPT's ``conelp``): identity on the orthant and second-order cones, :func:`svec_to_vec`
    on every PSD block. Its transpose maps back (and symmetrises). Cached (shared: do not
    modify it; its arrays are read-only, :func:`_read_only`): a solve through cvxpy built it
    three times, 1-2 ms each on a small problem."""
    pieces = [sp.identity(dims.l + sum(dims.q), format="csr")] + [svec_to_vec(k)
                                                                    for k in dims.s]
    return _read_only(sp.block_diag(pieces, format="csr"))


def cone_min_eigenvalue(dims: ConeDimensions, vector) -> float:
    """The smallest "eigenvalue" of a cone vector: the orthant entries, ``t - ||u||`` of every
    second-order cone, the eigenvalues of every PSD block (``inf`` for the empty cone);
    ``>= 0`` exactly when the vector is in ``K``."""
    vector = np.asarray(vector, float)
    values = list(vector[:dims.l])
    soc = dims.soc_offsets
    for start, end in zip(soc[:-1], soc[1:]):
        values.append(vector[start] - np.linalg.norm(vector[start + 1:end]))
    psd = dims.psd_offsets
    for i, k in enumerate(dims.s):
        values.append(np.linalg.eigvalsh(smat(vector[psd[i]:psd[i + 1]], k))[0])
    return float(min(values)) if values else np.inf


# --------------------------------------------------------------------------------------------
# Factored form of LMI blocks
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MatrixUnknown:
    """A matrix unknown of an LMI problem: scalars ``offset .. offset + size - 1`` of ``x``.

    ``kind`` "symmetric" (``size = n (n + 1) / 2``: the upper triangle in the row-major order
    of ``numpy.triu_indices``) or "matrix" (``size = rows cols``, column-major); ``shape`` is
    ``(rows, cols)``."""

    name: str
    kind: str
    shape: tuple[int, int]
    offset: int
    size: int


@dataclass(frozen=True, eq=False)
class FactoredBlock:
    """One PSD block ``s_k = h_k - G_k x`` in full ``vec`` form with the factored terms of
    ``G_k x``.

    ``coefficients`` (sparse, ``k^2 x n``) and ``constant`` (``k^2``) are ``G_k`` and ``h_k``
    in column-major ``vec`` order, as the LMI's expressions were built (exact, no ``svec``
    rounding); ``terms`` are ``(L, unknown, R, transposed)``: ``G_k x`` is the sum of
    ``L X R`` (or ``L X^T R``) over the terms, ``X`` the unknown ``unknowns[unknown]`` of
    :class:`FactoredForm`, plus the columns of the unknowns listed in ``opaque`` (scalars),
    which are only in ``coefficients``; ``terms=None`` means not tracked (every column is
    then opaque)."""

    size: int
    coefficients: sp.csr_matrix
    constant: np.ndarray
    terms: tuple | None
    opaque: frozenset[int] = frozenset()


@dataclass(frozen=True, eq=False)
class FactoredForm:
    """The matrix unknowns of an LMI program and the factored form of each of its PSD
    blocks (in the program's order)."""

    unknowns: tuple[MatrixUnknown, ...]
    blocks: tuple[FactoredBlock, ...]


# --------------------------------------------------------------------------------------------
# The program and the solution
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ConeProgram:
    """``minimise c^T x s.t. G x + s = h, s in K, A x = b`` (see the module docstring).

    Attributes
    ----------
    c : (n,) array
    G : scipy.sparse.csr_matrix, (dims.size, n)
        Rows in cone-vector order, PSD blocks in ``svec`` order.
    h : (dims.size,) array
    dims : ConeDimensions
    A : scipy.sparse.csr_matrix, (p, n)
        Equality constraints (``p = 0``: none).
    b : (p,) array
    factored : FactoredForm or None
        The blocks' factored terms when the program comes from an LMI problem (PSD blocks
        only, no orthant, cones or equalities); for structured solvers, optional for others.
    accept : callable or None
        ``accept(x) -> bool``: any strictly feasible ``x`` that passes it will do (early
        termination, :meth:`tcscframe.lmi.problem.LmiProblem.accept_when`); backends that
        cannot evaluate it while iterating ignore it.
    name : str
        For messages.

    Units are those of the problem that produced the program (the LMIs' own scaling).
    """

    c: np.ndarray
    G: sp.csr_matrix
    h: np.ndarray
    dims: ConeDimensions
    A: sp.csr_matrix = None
    b: np.ndarray = None
    factored: FactoredForm | None = None
    accept: Callable[[np.ndarray], bool] | None = None
    name: str = "cone program"

    def __post_init__(self):
        c = np.asarray(self.c, float).ravel()
        G = sp.csr_matrix(self.G, dtype=float)
        h = np.asarray(self.h, float).ravel()
        A = sp.csr_matrix((0, c.size)) if self.A is None else sp.csr_matrix(self.A,
                                                                             dtype=float)
        b = np.zeros(0) if self.b is None else np.asarray(self.b, float).ravel()
        if G.shape != (self.dims.size, c.size) or h.size != self.dims.size:
            raise ValueError(f"cone program {self.name!r}: G is {G.shape}, h has {h.size} "
                             f"entries, for {c.size} unknowns and a cone of size "
                             f"{self.dims.size}")
        if A.shape != (b.size, c.size):
            raise ValueError(f"cone program {self.name!r}: A is {A.shape}, b has {b.size} "
                             f"entries, for {c.size} unknowns")
        for name, value in (("c", c), ("G", G), ("h", h), ("A", A), ("b", b)):
            object.__setattr__(self, name, value)

    @property
    def n(self) -> int:
        """Number of unknowns."""
        return self.c.size

    @property
    def has_objective(self) -> bool:
        return bool(np.any(self.c))

    def slack(self, x) -> np.ndarray:
        """``h - G x``."""
        return self.h - self.G @ np.asarray(x, float)

    def residuals(self, x, s, z, y) -> dict[str, float]:
        """The KKT residuals of a point, from the data: ``primal`` ``max(||G x + s - h|| /
        max(1, ||h||), ||A x - b|| / max(1, ||b||))``, ``dual`` ``||G^T z + A^T y + c|| /
        max(1, ||c||)``, ``gap`` ``|s^T z|``, the ``primal_cone`` and ``dual_cone`` smallest
        eigenvalues of ``s`` and ``z`` (:func:`cone_min_eigenvalue`) and the objectives.
        Missing parts (``None``) give ``nan``."""
        out = {"primal": np.nan, "dual": np.nan, "gap": np.nan, "primal_cone": np.nan,
               "dual_cone": np.nan, "primal_objective": np.nan, "dual_objective": np.nan}
        if x is not None:
            x = np.asarray(x, float)
            s = self.slack(x) if s is None else np.asarray(s, float)
            out["primal"] = max(
                np.linalg.norm(self.G @ x + s - self.h) / max(1.0, np.linalg.norm(self.h)),
                np.linalg.norm(self.A @ x - self.b) / max(1.0, np.linalg.norm(self.b))
                if self.b.size else 0.0)
            out["primal_cone"] = cone_min_eigenvalue(self.dims, s)
            out["primal_objective"] = float(self.c @ x)
        if z is not None:
            z = np.asarray(z, float)
            y = np.zeros(self.b.size) if y is None else np.asarray(y, float)
            out["dual"] = float(np.linalg.norm(self.G.T @ z + self.A.T @ y + self.c) /
                                max(1.0, np.linalg.norm(self.c)))
            out["dual_cone"] = cone_min_eigenvalue(self.dims, z)
            out["dual_objective"] = float(-self.h @ z - self.b @ y)
            if x is not None:
                out["gap"] = float(abs(s @ z))
        return out

    def certificate_residuals(self, certificate: "ConeCertificate") -> dict[str, float]:
        """What a certificate proves, from the data.

        Infeasible (Farkas, ``z in K``, ``G^T z + A^T y = 0``, ``h^T z + b^T y < 0``): after
        ``z`` is projected on ``K``, no ``x`` with ``||x|| < exclusion_radius = -(h^T z + b^T
        y) / ||G^T z + A^T y||`` satisfies the constraints (for such an ``x``, ``0 <= z^T
        (h - G x) = h^T z + b^T y - (G^T z + A^T y)^T x``; with equalities, ``A x = b``).
        Unbounded (ray ``d``: ``c^T d < 0``, ``-G d in K``, ``A d = 0``): ``ray_violation``,
        the largest violation of ``-G d in K`` and ``A d = 0`` relative to ``||G|| ||d||``
        (0 for an exact ray)."""
        if certificate.kind == "infeasible":
            z = np.asarray(certificate.z, float)
            y = np.zeros(self.b.size) if certificate.y is None else np.asarray(certificate.y)
            z = project(self.dims, z)
            decrease = -(float(self.h @ z) + float(self.b @ y))
            residual = float(np.linalg.norm(self.G.T @ z + self.A.T @ y))
            if decrease <= 0:
                return {"exclusion_radius": 0.0, "decrease": decrease}
            return {"exclusion_radius": np.inf if residual == 0 else decrease / residual,
                    "decrease": decrease}
        d = np.asarray(certificate.x, float)
        slope = float(self.c @ d)
        scale = max(sp.linalg.norm(self.G), sp.linalg.norm(self.A) if self.b.size else 0.0,
                    np.finfo(float).tiny) * max(np.linalg.norm(d), np.finfo(float).tiny)
        violation = max(0.0, -cone_min_eigenvalue(self.dims, -(self.G @ d)))
        if self.b.size:
            violation = max(violation, float(np.linalg.norm(self.A @ d)))
        return {"ray_violation": violation / scale if slope < 0 else np.inf, "slope": slope}


def project(dims: ConeDimensions, vector) -> np.ndarray:
    """The nearest point of ``K`` (Euclidean norm of cone vectors)."""
    out = np.array(vector, float)
    out[:dims.l] = np.maximum(out[:dims.l], 0.0)
    soc = dims.soc_offsets
    for start, end in zip(soc[:-1], soc[1:]):
        t, u = out[start], out[start + 1:end]
        norm = np.linalg.norm(u)
        if norm <= -t:
            out[start:end] = 0.0
        elif norm > t:
            out[start] = 0.5 * (t + norm)
            out[start + 1:end] = 0.5 * (t + norm) * u / norm
    psd = dims.psd_offsets
    for i, k in enumerate(dims.s):
        values, vectors = np.linalg.eigh(smat(out[psd[i]:psd[i + 1]], k))
        out[psd[i]:psd[i + 1]] = svec((vectors * np.maximum(values, 0.0)) @ vectors.T)
    return out


@dataclass(frozen=True, eq=False)
class ConeCertificate:
    """A proof that a program has no optimum: ``kind`` "infeasible" with the Farkas pair
    ``(z, y)`` scaled to ``h^T z + b^T y = -1``, or "unbounded" with the primal ray ``x``
    scaled to ``c^T x = -1`` (:meth:`ConeProgram.certificate_residuals` checks either)."""

    kind: Literal["infeasible", "unbounded"]
    z: np.ndarray | None = None
    y: np.ndarray | None = None
    x: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class ConeSolution:
    """What :meth:`tcscframe.interfaces.SolverBackend.solve` returns.

    ``status`` is the backend's verdict mapped onto :class:`tcscframe.types.SolverStatus`.
    ``x, s, z, y`` are the primal point, slack and duals: for ``optimal`` and ``accepted``,
    and for a solve stopped short (the best iterate, for the caller to check; ``None`` when
    the backend gave none). For ``infeasible`` / ``unbounded`` they are ``None`` and
    ``certificate`` holds the proof. ``primal_residual``, ``dual_residual`` and ``gap`` are
    recomputed from the program (:meth:`ConeProgram.residuals`, the same definition for every
    backend; ``nan`` when not available); ``objective`` is ``c^T x`` when solved. Times in
    seconds: ``setup_time_s`` the adapter's conversion, ``solve_time_s`` the solver's own.
    """

    status: SolverStatus
    x: np.ndarray | None = None
    s: np.ndarray | None = None
    z: np.ndarray | None = None
    y: np.ndarray | None = None
    primal_residual: float = np.nan
    dual_residual: float = np.nan
    gap: float = np.nan
    objective: float | None = None
    certificate: ConeCertificate | None = None
    iterations: int | None = None
    setup_time_s: float = 0.0
    solve_time_s: float = 0.0
    message: str = ""
    extra: dict = field(default_factory=dict)

    def report(self, backend: str, extra_setup_s: float = 0.0) -> SolveReport:
        """The :class:`tcscframe.types.SolveReport` of this solution."""
        return SolveReport(backend, self.status, self.setup_time_s + extra_setup_s,
                           self.solve_time_s, self.iterations, self.objective, self.message)

    def with_status(self, status: SolverStatus, message: str | None = None) -> "ConeSolution":
        return replace(self, status=status, message=self.message if message is None
                       else message)


def finished_solution(program: ConeProgram, status: SolverStatus, x=None, s=None, z=None,
                      y=None, certificate: ConeCertificate | None = None, **fields
                      ) -> ConeSolution:
    """A :class:`ConeSolution` with its residuals, gap and objective recomputed from
    ``program`` (what every adapter returns): a point is dropped when the status proves the
    program infeasible or unbounded (the certificate replaces it). Such a status with a
    certificate that proves nothing (:meth:`ConeProgram.certificate_residuals`: no decrease,
    or a ray that leaves the cone) becomes ``solver_error``, said so; without any certificate
    (a solver reached through cvxpy gives no ray) it stands, and the message says that it is
    the solver's word only."""
    if status.proves_emptiness:
        x = s = z = y = None
        proof = None if certificate is None else program.certificate_residuals(certificate)
        message = fields.get("message", "")
        if proof is None:
            fields["message"] = f"{message}; no certificate returned".lstrip("; ")
        elif proof.get("exclusion_radius", 1.0) == 0.0 or \
                not np.isfinite(proof.get("ray_violation", 0.0)):
            fields["message"] = (f"{message}; {status.value} claimed with a certificate "
                                 f"that does not hold").lstrip("; ")
            status, certificate = SolverStatus.SOLVER_ERROR, None
    residuals = program.residuals(x, s, z, y)
    if x is not None and s is None:
        s = program.slack(x)
    objective = residuals["primal_objective"] if status.solved and x is not None else None
    return ConeSolution(status, x, s, z, y, residuals["primal"], residuals["dual"],
                        residuals["gap"], objective, certificate, **fields)


__all__ = ["ConeCertificate", "ConeDimensions", "ConeProgram", "ConeSolution", "FactoredBlock",
           "FactoredForm", "MatrixUnknown", "cone_min_eigenvalue", "cone_to_vec",
           "finished_solution", "project", "smat", "svec", "svec_to_vec"]
