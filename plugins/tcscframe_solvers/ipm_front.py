"""``ipm``'s side of the conic contract: a :class:`tcscframe.lmi.cone.ConeProgram` solved by
the interior-point method of :mod:`.ipm`, answered as a :class:`tcscframe.lmi.cone.ConeSolution`.

The method works in CVXOPT's layout (PSD blocks as full column-major ``vec``), the program
comes in ``svec`` order: :func:`tcscframe.lmi.cone.cone_to_vec` maps one to the other (an
isometry, so residuals and certificates keep their values). A program with a factored form
(an LMI problem's, :meth:`LmiProblem.cone_program
<tcscframe.lmi.problem.LmiProblem.cone_program>`) is solved on the structured path: the
Schur complement and the products ``G x``, ``G^T z`` from the factored terms
(:class:`.schur.StructuredSchur`, :class:`.products.FactoredProducts`), ``G`` and ``h`` taken
exactly from the blocks' ``vec`` form. Any other program (orthant and PSD cones, equalities)
gets the dense Schur complement of :class:`DenseSchur`, which suits the small problems that
take that path; its equalities stay in the KKT system (:class:`.ipm._Kkt`).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from tcscframe.lmi.cone import (ConeCertificate, ConeProgram, ConeSolution, cone_to_vec,
                                finished_solution)
from tcscframe.types import SolverStatus

from .cones import ConeDims
from .ipm import IpmOptions, IpmResult, conic_ipm
from .low_rank import LowRankBlock
from .products import FactoredProducts
from .schur import StructuredSchur


def lmi_cone_form(problem):
    """``(c, G, h, dims)`` of an LMI problem in the method's layout: block ``k`` is ``F_k x +
    s_k = -F0_k`` (full ``vec`` rows, sparse ``G``)."""
    program = problem.cone_program()
    blocks = program.factored.blocks
    G = sp.vstack([b.coefficients for b in blocks], format="csr")
    h = np.concatenate([b.constant for b in blocks])
    return program.c, G, h, ConeDims(0, tuple(b.size for b in blocks))


def _structured(program: ConeProgram, options: IpmOptions) -> IpmResult:
    structure = StructuredSchur(program.factored)
    h = np.concatenate([b.constant for b in program.factored.blocks])
    dims = ConeDims(0, tuple(b.size for b in program.factored.blocks))
    return conic_ipm(program.c, FactoredProducts(structure), h, dims,
                     lambda scaling: structure.schur(scaling.V), options, program.accept)


def solve_lmi_ipm(problem, options: IpmOptions = IpmOptions()) -> IpmResult:
    """Solve ``min c^T x s.t. F0_k + F_k x <= 0`` for every block of ``problem`` on the
    structured path, in the method's own layout (full ``vec`` blocks).

    Parameters
    ----------
    problem : tcscframe.lmi.problem.LmiProblem
    options : IpmOptions

    Returns
    -------
    IpmResult
        ``x`` in the problem's unknowns (``problem.values(x)`` names them), the status in
        :class:`tcscframe.types.SolverStatus`, the residuals, and for ``infeasible`` a checked
        Farkas certificate (``z``: one dual matrix per block, see :func:`.ipm.conic_ipm`).

    Examples
    --------
    >>> from tcscframe.lmi.problem import LmiProblem
    >>> problem = LmiProblem("x >= 2")
    >>> x = problem.scalar("x")
    >>> problem.require_positive("x>=2", x - 2.0)
    >>> problem.minimise(x)
    >>> result = solve_lmi_ipm(problem)
    >>> result.status.value, round(float(result.x[0]), 6)
    ('optimal', 2.0)
    """
    return _structured(problem.cone_program(), options)


_SYRK = scipy.linalg.blas.dsyrk

#: Largest number of touched ``vec`` rows for which :class:`DenseSchur` forms ``(V kron
#: V)`` restricted to them (a dense square of that size per iteration).
TOUCHED_ROWS = 2500
#: Largest ``r k^2`` (entries of ``(rti kron rti)`` on ``r`` touched rows) formed per
#: iteration by :class:`DenseSchur`'s factored rows form.
FACTORED_ROWS = 10_000_000
#: Cost (multiply-adds per iteration) of a block's cheapest other form above which
#: :class:`DenseSchur` factors its columns for the low-rank form (a setup of up to ``m k^3``:
#: not worth it on small blocks, where the others cost microseconds).
LOW_RANK_FROM = 2_000_000


def _gram(Y):
    """``Y Y^T`` by one symmetric rank update (BLAS ``syrk``, half the flops of a product)."""
    upper = _SYRK(1.0, Y.T, trans=1)
    return np.triu(upper) + np.triu(upper, 1).T


class DenseSchur:
    """``H = G_l^T diag(w^-2) G_l + sum_k F_k^T (V_k kron V_k) F_k`` for problems without
    factored structure, per block by the cheapest of three forms (``m`` columns of the block
    that are not zero, ``r`` rows of ``vec`` that any of them touches, ``nnz`` entries,
    ``V = rti rti^T``):

    * columns: ``Y_j = rti^T F_j rti`` for each column, then ``H = Y Y^T`` (``tr(F_i V F_j V)
      = <Y_i, Y_j>``), ``O(m k^3 + m^2 k^2 / 2)``;
    * rows: ``F_R^T (V kron V)_RR F_R`` with ``(V kron V)[(i, j), (a, b)] = V[i, a] V[j,
      b]`` formed on the touched rows only, ``O(r^2 m + r m^2)``;
    * factored rows: ``Y = F_R^T (rti kron rti)_R`` (``r`` rows of ``k^2``), then ``Y Y^T``,
      ``O(r k^2 + nnz k^2 + m^2 k^2 / 2)``;
    * low rank: every column factored once as ``sum_a d_a u_a u_a^T`` (``R`` factors in
      all, :class:`.low_rank.LowRankBlock`), ``O(k^2 R + k R^2 / 2)``: tried only when the
      others cost more than :data:`LOW_RANK_FROM`.

    A variable of a cvxpy problem enters its PSD rows with one or two entries per column
    (max-cut: ``r = k``, the diagonal, where the rows form wins; Lovasz theta: one entry pair
    per edge, where the factored rows form does), where both row forms are far cheaper than
    the columns one and than the full ``k^4`` Kronecker product; a column with a dense
    pattern of low rank (graph partitioning's ``e e^T``, the control problems' ``A^T E + E
    A``, a truss's ``b b^T``) makes the low-rank form the cheapest. ``form`` imposes one of
    the four on every block (tests)."""

    def __init__(self, G, dims: ConeDims, form: str | None = None):
        G = sp.csc_matrix(G)
        self.m = G.shape[1]
        self.orthant = G[:dims.l].toarray()
        self.blocks = []
        offsets = dims.offsets
        for i, k in enumerate(dims.s):
            block = G[offsets[i]:offsets[i + 1]]
            columns = np.flatnonzero(np.diff(block.indptr))
            F = block[:, columns].tocsr()
            touched = np.flatnonzero(np.diff(F.indptr))
            m, r = columns.size, touched.size
            costs = {"columns": 2 * k ** 3 * m + k * k * m * m / 2}
            if r <= TOUCHED_ROWS:
                costs["rows"] = r * r * m + r * m * m
            if r * k * k <= FACTORED_ROWS:
                costs["factored rows"] = r * k * k + F.nnz * k * k + k * k * m * m / 2
            low_rank = None
            if form == "low rank" or (form is None and min(costs.values()) > LOW_RANK_FROM):
                low_rank = LowRankBlock(F, k)
                costs["low rank"] = low_rank.cost()
            chosen = form or min(costs, key=costs.get)
            # column-major vec: entry i + j k holds U[i, j]
            left, right = touched % k, touched // k
            if chosen == "low rank":
                data = low_rank
            elif chosen == "rows":
                data = F[touched].toarray()
            elif chosen == "factored rows":
                FRT = F[touched].T.tocsr()
                # dense when small: scipy.sparse's per-call overhead exceeds the product
                data = FRT.toarray() if m * r <= 10_000 else FRT
            else:
                # the columns' matrices stacked as (columns, k, k), each transposed (C order
                # of a column-major vec): congruences keep that, and any consistent order of
                # Y's entries will do for Y Y^T
                data = np.ascontiguousarray(F.T.toarray()).reshape(-1, k, k)
            self.blocks.append((chosen, k, columns, data, left, right))

    def __call__(self, scaling):
        H = self.orthant.T @ (self.orthant / scaling.w[:, None] ** 2)
        for (form, k, columns, data, left, right), V, rti in zip(self.blocks, scaling.V,
                                                                 scaling.rti):
            if form == "low rank":
                product = data(rti)
            elif form == "rows":
                kron = V[left][:, left] * V[right][:, right]  # (V kron V) on the rows
                product = data.T @ (kron @ data)
            elif form == "factored rows":
                kron = (rti[left][:, :, None] * rti[right][:, None, :]).reshape(-1, k * k)
                product = _gram(data @ kron)
            else:
                product = _gram((rti.T @ data @ rti).reshape(columns.size, k * k))
            if columns.size == self.m:
                H += product
            else:
                H[np.ix_(columns, columns)] += product
        return H


def solve_cone_program(program: ConeProgram, options: IpmOptions = IpmOptions()
                       ) -> ConeSolution:
    """The ``ipm`` backend's :meth:`solve <tcscframe.interfaces.SolverBackend.solve>`: the
    structured path for a program with a factored form and nothing but its PSD blocks, the
    dense one otherwise; second-order cones are refused (``solver_error``, said so)."""
    start = time.perf_counter()
    if program.dims.q:
        return ConeSolution(SolverStatus.SOLVER_ERROR, message="tcscframe-ipm: second-order "
                            "cones are not supported (orthant and PSD cones only)")
    to_vec = cone_to_vec(program.dims)
    if program.factored is not None and program.dims.l == 0 and not program.b.size:
        setup = 0.0
        solve_start = time.perf_counter()
        result = _structured(program, options)
    else:
        G, h = to_vec @ program.G, to_vec @ program.h
        dims = ConeDims(program.dims.l, program.dims.s)
        schur = DenseSchur(G, dims)
        solve_start = time.perf_counter()
        setup = solve_start - start
        result = conic_ipm(program.c, G, h, dims, schur, options, program.accept,
                           program.A, program.b)
    back = to_vec.T.tocsr()
    solve_time = time.perf_counter() - solve_start
    s = None if result.s is None else back @ result.s
    z = None if result.z is None else back @ result.z
    certificate = None
    if result.status is SolverStatus.INFEASIBLE:
        certificate = ConeCertificate("infeasible", z=z, y=result.y)
    elif result.status is SolverStatus.UNBOUNDED:
        certificate = ConeCertificate("unbounded", x=result.x)
    return finished_solution(program, result.status, result.x, s, z, result.y, certificate,
                             iterations=result.iterations, setup_time_s=setup,
                             solve_time_s=solve_time, message=result.message,
                             extra=dict(result.residuals))
