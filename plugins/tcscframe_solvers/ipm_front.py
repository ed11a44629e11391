"""Front ends of the interior-point method of :mod:`.ipm`: LMI problems and cvxpy problems.

:func:`solve_lmi_ipm` is the entry point for LMI code (synthesis, verification): it takes a
:class:`tcscframe.lmi.problem.LmiProblem` and returns the point, the status and the residuals,
with the Schur complement and the products ``G x``, ``G^T z`` formed from the problem's
factored terms (:class:`.structured.StructuredSchur`, :class:`.products.FactoredProducts`).
:class:`IpmCvxpySolver` serves ``cvxpy.Problem`` objects (zero, orthant and PSD cones): the
equality constraints are eliminated on a null-space basis, the Schur complement is formed
densely (:class:`DenseSchur`), which suits the small problems that take this path.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from tcscframe.types import SolverStatus

from .cones import ConeDims
from .ipm import IpmOptions, IpmResult, conic_ipm
from .products import FactoredProducts
from .statuses import TO_CVXPY_STATUS
from .structured import StructuredSchur


def lmi_cone_form(problem):
    """``(c, G, h, dims)`` of an LMI problem: block ``k`` is ``F_k x + s_k = -F0_k``."""
    c, blocks = problem.standard_form()
    G = sp.vstack([F for _name, _k, F, _F0 in blocks], format="csr")
    h = -np.concatenate([F0 for _name, _k, _F, F0 in blocks])
    return c, G, h, ConeDims(0, tuple(k for _name, k, _F, _F0 in blocks))


def solve_lmi_ipm(problem, options: IpmOptions = IpmOptions()) -> IpmResult:
    """Solve ``min c^T x s.t. F0_k + F_k x <= 0`` for every block of ``problem``.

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
    c, G, h, dims = lmi_cone_form(problem)
    structure = StructuredSchur(problem)
    accept = problem.accepts if problem.acceptance is not None else None
    return conic_ipm(c, FactoredProducts(structure), h, dims,
                     lambda scaling: structure.schur(scaling.V), options, accept)


class DenseSchur:
    """``H = G_l^T diag(w^-2) G_l + sum_k F_k^T (V_k kron V_k) F_k`` from the dense columns of
    each block: ``O(m k^3)`` per block, for problems without factored structure."""

    def __init__(self, G, dims: ConeDims):
        G = sp.csc_matrix(G)
        self.m = G.shape[1]
        self.orthant = G[:dims.l].toarray()
        self.blocks = []
        offsets = dims.offsets
        for i, k in enumerate(dims.s):
            rows = G[offsets[i]:offsets[i + 1]]
            columns = np.flatnonzero(np.diff(rows.indptr))
            self.blocks.append((k, columns, rows[:, columns].toarray()))

    def __call__(self, scaling):
        H = self.orthant.T @ (self.orthant / scaling.w[:, None] ** 2)
        for (k, columns, F), V in zip(self.blocks, scaling.V):
            matrices = F.reshape(k, k, -1, order="F")
            Y = np.einsum("ab,bcj,cd->adj", V, matrices, V, optimize=True)
            H[np.ix_(columns, columns)] += F.T @ Y.reshape(k * k, -1, order="F")
        return H


def symmetrise_psd_rows(G, h, dims: ConeDims):
    """Replace every PSD block's rows by their symmetric part (a cvxpy PSD constraint on an
    expression that is symmetric only in value has rows ``vec(X)``, not ``vec(X + X^T)/2``)."""
    perm = np.arange(dims.l)
    pieces = [perm]
    for offset, k in zip(dims.offsets[:-1], dims.s):
        pieces.append(offset + np.arange(k * k).reshape(k, k).ravel(order="F"))
    perm = np.concatenate(pieces).astype(int)
    G = sp.csr_matrix(G)
    return 0.5 * (G + G[perm]), 0.5 * (h + h[perm])


def solve_cone_program(c, G, h, dims: ConeDims, A=None, b=None,
                       options: IpmOptions = IpmOptions()):
    """``(result, y)`` for ``min c^T x s.t. G x + s = h, s in K, A x = b``: the equalities
    are eliminated (``x = x0 + N u`` with ``N`` an orthonormal basis of the null space of
    ``A``) and ``y`` recovered by least squares from ``A^T y = -(c + G^T z)``."""
    if A is None or A.shape[0] == 0:
        return conic_ipm(c, G, h, dims, DenseSchur(G, dims), options), np.zeros(0)
    A = np.asarray(sp.csr_matrix(A).toarray())
    x0 = np.linalg.lstsq(A, b, rcond=None)[0]
    if np.linalg.norm(A @ x0 - b) > 1e-9 * max(1.0, np.linalg.norm(b)):
        return IpmResult(SolverStatus.INFEASIBLE, None, None, None, 0,
                         message="tcscframe-ipm: the equality constraints are inconsistent "
                         f"(least-squares residual {np.linalg.norm(A @ x0 - b):.2e})"), None
    N = scipy.linalg.null_space(A)
    G_reduced = sp.csr_matrix(G @ N)
    h_reduced = h - G @ x0
    result = conic_ipm(N.T @ c, G_reduced, h_reduced, dims, DenseSchur(G_reduced, dims),
                       options)
    if result.x is None or result.status is SolverStatus.UNBOUNDED:
        ray = None if result.x is None else N @ result.x
        return IpmResult(result.status, ray, result.s, result.z, result.iterations,
                         result.residuals, result.message), None
    x = x0 + N @ result.x
    y = np.linalg.lstsq(A.T, -(c + G.T @ result.z), rcond=None)[0]
    return IpmResult(result.status, x, result.s, result.z, result.iterations,
                     result.residuals, result.message), y


def cvxpy_solver_class():
    """The cvxpy interface class (built on first use: cvxpy is imported lazily)."""
    import cvxpy.settings as s
    from cvxpy.constraints import PSD, NonNeg, Zero
    from cvxpy.reductions.solvers.conic_solvers.conic_solver import ConicSolver

    class IpmCvxpySolver(ConicSolver):
        """``problem.solve(solver=IpmCvxpySolver(options))`` for zero, orthant, PSD cones."""

        MIP_CAPABLE = False
        SUPPORTED_CONSTRAINTS = ConicSolver.SUPPORTED_CONSTRAINTS + [PSD]

        def __init__(self, options: IpmOptions = IpmOptions()):
            super().__init__()
            self.options = options
            self.last_result: IpmResult | None = None

        def name(self):
            return "TCSCFRAME_IPM"

        def import_solver(self):
            return None

        def cite(self, data):
            return "tcscframe's interior-point method (plugins/tcscframe_solvers/ipm.py)"

        def apply(self, problem):
            data, inverse = {}, {self.VAR_ID: problem.x.id}
            if not problem.formatted:
                problem = self.format_constraints(problem, None)
            data[s.PARAM_PROB] = problem
            data[self.DIMS] = inverse[self.DIMS] = problem.cone_dims
            constraints = problem.constr_map
            inverse[self.EQ_CONSTR] = constraints[Zero]
            inverse[self.NEQ_CONSTR] = constraints[NonNeg] + constraints[PSD]
            c, offset, A, b = problem.apply_parameters()
            inverse[s.OFFSET] = offset
            equalities = problem.cone_dims.zero
            data[s.C] = np.asarray(c, float)
            data[s.A], data[s.B] = -A[:equalities], b[:equalities]
            data[s.G], data[s.H] = -A[equalities:], b[equalities:]
            return data, inverse

        def solve_via_data(self, data, warm_start, verbose, solver_opts, solver_cache=None):
            cone = data[self.DIMS]
            dims = ConeDims(int(cone.nonneg), tuple(int(k) for k in cone.psd))
            G, h = symmetrise_psd_rows(data[s.G], np.asarray(data[s.H], float), dims)
            options = self.options if not verbose else \
                IpmOptions(**{**self.options.__dict__, "verbose": True})
            result, y = solve_cone_program(data[s.C], G, h, dims, data[s.A],
                                           np.asarray(data[s.B], float), options)
            self.last_result = result
            solution = {"status": TO_CVXPY_STATUS[result.status]}
            present = solution["status"] in s.SOLUTION_PRESENT and result.x is not None
            if solution["status"] in s.SOLUTION_PRESENT and not present:
                # cvxpy unpacks a point for user_limit: without one it must see a failure
                # (IpmBackend.solve then reports this result's own status)
                solution["status"] = s.SOLVER_ERROR
            if present:
                solution.update({"value": float(data[s.C] @ result.x), "primal": result.x,
                                 "eq_dual": y, "ineq_dual": result.z})
            return solution

    return IpmCvxpySolver
