"""A primal-dual interior-point method for block-diagonal LMIs (BSD-3, this project's own).

Solves the cone program and its dual (CVXOPT's ``conelp`` conventions)::

    minimise    c^T x                 maximise   -h^T z - b^T y
    subject to  G x + s = h, s in K   subject to G^T z + A^T y + c = 0, z in K
                A x = b

with ``K`` an orthant times PSD blocks (:class:`.cones.ConeDims`). An LMI ``F0 + sum x_i F_i
<= 0`` is the block ``G = F``, ``h = -F0``. The method is the homogeneous self-dual embedding
of Andersen, Dahl & Vandenberghe as in ``conelp`` (Vandenberghe, "The CVXOPT linear and
quadratic cone program solvers", 2010, sec. 7): unknowns ``(x, s, z, tau, kappa)``, so that an
infeasible (or unbounded) problem ends with a certificate (``z`` with ``G^T z = 0``, ``h^T z
< 0``; or ``x`` with ``G x <= 0``, ``c^T x < 0``), checked here before it is reported. Each
iteration takes the Nesterov-Todd scaling (Todd, Toh & Tütüncü 1998), a Mehrotra
predictor-corrector pair of directions (centring ``sigma = (1 - alpha_affine)^3``, step 0.99 of
the way to the boundary as in CVXOPT and SDPT3: Toh, Todd & Tütüncü, Optim. Methods Softw. 11
(1999)), and solves its Newton systems through the Schur complement ``H = G^T (W^T W)^-1 G``:
one dense Cholesky per iteration, three solves; equalities stay in the KKT system
(:class:`_Kkt`, CVXOPT's ``kkt_chol2`` reduction). ``H`` comes from the caller (``schur``), which
is where problem structure goes: :class:`.structured.StructuredSchur` forms it from the
Kronecker-factored LMI terms. A caller that needs a feasible point rather than an optimum
passes ``accept`` (early termination): the solve stops at the first iterate that is strictly
feasible and passes it. Statuses, the rule for a solve stopped short and the Cholesky shifts
are those of :mod:`.statuses`, shared by every path.

Why our own: CVXOPT (GPL-3.0) was the only backend fast on these problems, and only with this
project's structured Schur complement; this method is the same algorithm around the same
Schur complement under the project's licence (measurements in ``docs/lmi-synthesis.md``).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from tcscframe.types import SolverStatus

from .cones import ConeDims, NtScaling, min_eigenvalue, symmetrised
from .statuses import regularised_cholesky, stopped_status

_POTRS = scipy.linalg.lapack.dpotrs

#: Short steps (below ``STALL_STEP``) without a better iterate (:func:`_score`) after which a
#: solve stops: near a degenerate optimum the normal equations lose the digits the dual
#: residual needs and the iterates crawl at a constant gap (seen on the verification LMIs of
#: the paper case). Long steps that do not improve the score are progress: on feasibility
#: problems the gap grows in the first iterations while the residuals shrink (seen on the
#: 10-state stand-in, steps 0.1-0.6 for ten iterations, then optimal in 18).
STALL_ITERATIONS = 5
STALL_STEP = 0.2

@dataclass(frozen=True)
class IpmOptions:
    """Tolerances and limits (the stopping rules of CVXOPT's ``conelp``).

    ``feastol`` bounds the relative primal and dual residuals ``max(||G x + s - h|| / max(1,
    ||h||), ||A x - b|| / max(1, ||b||))`` and ``||G^T z + A^T y + c|| / max(1, ||c||)`` of an
    optimal point, which also needs the gap ``s^T z <= abstol`` or its ratio to the objective
    ``<= reltol``. ``infeasibility_tolerance`` is the tolerance of the certificate tests
    (:func:`_verdict`): a Farkas vector or ray is accepted when its residual is at most that
    fraction of its decrease, in both scales. What each status guarantees: ``docs/ipm-solver.md``. ``max_wall_time`` in seconds (``None``: none).
    Progress goes to stderr every iteration with ``verbose``, else every ``progress_interval``
    seconds once a solve has run that long (``None``: never). Each KKT solve is refined at
    most ``refinement`` times, and only while its residual exceeds ``refinement_tolerance``
    relative to the right-hand side (0: always). ``early_termination`` lets a caller's
    acceptance test (``accept`` of :func:`conic_ipm`) stop the solve.

    ``abstol`` and ``reltol`` are the target (1e-7: the objective then within about 1e-7
    relative of the optimum on well-posed problems). A solve that stops short of it (stall
    rule, Schur complement not positive definite, a limit) is still ``optimal`` when its best
    iterate has both residuals within ``feastol`` and the gap within ``fallback_abstol`` or
    the relative gap within ``fallback_reltol`` (CVXOPT's ``conelp`` test at the cvxopt
    backend's 1e-5): near a degenerate optimum the normal equations lose the last digits the
    target needs, and such a point is as good as the looser rule ever promised.
    """

    abstol: float = 1e-7
    reltol: float = 1e-7
    fallback_abstol: float = 1e-5
    fallback_reltol: float = 1e-5
    feastol: float = 1e-6
    infeasibility_tolerance: float = 1e-6
    max_iterations: int = 100
    max_wall_time: float | None = None
    refinement: int = 2
    refinement_tolerance: float = 1e-9
    step: float = 0.99
    verbose: bool = False
    progress_interval: float | None = 10.0
    early_termination: bool = True


@dataclass(frozen=True)
class IpmResult:
    """Outcome of :func:`conic_ipm`.

    ``x, s, z`` are the primal point, slack and dual point for ``optimal`` and ``accepted``;
    for a solve stopped short (``optimal_inaccurate``, ``iteration_limit``, ``solver_error``)
    they are its best iterate, for the caller to check (``None`` only when it stopped before
    the first); for ``infeasible``, ``z`` is the normalised Farkas certificate
    (``h^T z + b^T y = -1``, ``y`` its equality part) and ``x, s`` are ``None``; for
    ``unbounded``, ``x`` is the normalised ray (``c^T x = -1``). ``y`` holds the equality
    multipliers (empty without equalities). ``residuals`` holds the last ``pres, dres, gap, relgap, pcost, dcost``
    and, for certificates, what :func:`check_infeasibility` or :func:`check_unboundedness`
    found.
    """

    status: SolverStatus
    x: np.ndarray | None
    s: np.ndarray | None
    z: np.ndarray | None
    iterations: int
    residuals: dict = field(default_factory=dict)
    message: str = ""
    y: np.ndarray | None = None


class _Factor:
    """Jacobi-equilibrated Cholesky factor of the Schur complement (``H`` is overwritten)."""

    def __init__(self, H):
        diagonal = np.sqrt(np.maximum(np.diag(H), np.finfo(float).tiny))
        H /= diagonal[:, None]
        H /= diagonal[None, :]
        self.diagonal = diagonal
        self.cholesky = (regularised_cholesky(H)[0], True)

    def solve(self, rhs):
        """``H^-1 rhs`` for a vector or the columns of a matrix."""
        diagonal = self.diagonal if rhs.ndim == 1 else self.diagonal[:, None]
        # LAPACK potrs directly: cho_solve's argument checks cost as much as the solve on
        # small problems (three solves and their refinement per iteration)
        solution, info = _POTRS(self.cholesky[0], rhs / diagonal, lower=1)
        if info:
            raise ArithmeticError(f"potrs failed (info {info})")
        return solution / diagonal

    def half_solve(self, rhs):
        """``L^-1 D^-1 rhs`` for ``H = D L L^T D`` (``D`` the equilibration)."""
        diagonal = self.diagonal if rhs.ndim == 1 else self.diagonal[:, None]
        return scipy.linalg.solve_triangular(self.cholesky[0], rhs / diagonal, lower=True,
                                             check_finite=False)

    def half_solve_transposed(self, rhs):
        """``D^-1 L^-T rhs``: with :meth:`half_solve`, ``H^-1 = D^-1 L^-T L^-1 D^-1``."""
        return scipy.linalg.solve_triangular(self.cholesky[0], rhs, lower=True, trans="T",
                                             check_finite=False) / self.diagonal


class _Kkt:
    """Solves the KKT system ``A^T uy + G^T uz = bx``, ``A ux = by``, ``G ux - W^T W uz = bz``
    by the Schur complement, with iterative refinement on the full system (the normal
    equations square its conditioning) while its residual is above ``tolerance`` relative to
    the right-hand side.

    Without equalities: ``H ux = bx + G^T (W^T W)^-1 bz`` with ``H = G^T (W^T W)^-1 G``. With
    equalities ``A`` (``p`` rows) as in CVXOPT's ``kkt_chol2``: ``H + A^T A`` (positive
    definite when ``[G; A]`` has full column rank, even where ``H`` alone is singular) is
    factored, then the ``p x p`` Schur complement ``A (H + A^T A)^-1 A^T`` of the equalities;
    the equalities stay equalities, no basis of the null space of ``A`` is formed."""

    def __init__(self, G, scaling: NtScaling, H, refinement: int, tolerance: float,
                 equalities: "Equalities | None" = None):
        self.G, self.scaling = G, scaling
        self.A = None if equalities is None else equalities.A
        if self.A is not None:
            H += equalities.normal
        self.factor = _Factor(H)
        if self.A is not None:
            # S = A (H + A^T A)^-1 A^T = W^T W with W = L^-1 D^-1 A^T: one triangular solve
            # with p right-hand sides instead of two (the cost that dominates with many
            # equalities)
            self.W = self.factor.half_solve(equalities.AT)
            S = self.W.T @ self.W
            diagonal = np.sqrt(np.maximum(np.diag(S), np.finfo(float).tiny))
            self.equality_diagonal = diagonal
            self.equality_factor = (regularised_cholesky(S / diagonal[:, None] /
                                                         diagonal[None, :])[0], True)
        self.refinement, self.tolerance = refinement, tolerance

    def _once(self, bx, by, bz):
        rhs = bx + self.G.rmatvec(self.scaling.inverse_hessian(bz))
        if self.A is None:
            ux, uy = self.factor.solve(rhs), np.zeros(0)
        else:
            u0 = self.factor.solve(rhs + self.A.T @ by)
            d = self.equality_diagonal
            uy = scipy.linalg.cho_solve(self.equality_factor, (self.A @ u0 - by) / d,
                                        check_finite=False) / d
            ux = u0 - self.factor.half_solve_transposed(self.W @ uy)
        return ux, uy, self.scaling.inverse_hessian(self.G.matvec(ux) - bz)

    def __call__(self, bx, bz, by=None):
        """``(ux, uz, uy)``; ``by`` (the equalities' right-hand side) defaults to zeros."""
        by = np.zeros(0 if self.A is None else self.A.shape[0]) if by is None else by
        ux, uy, uz = self._once(bx, by, bz)
        size = np.sqrt(bx @ bx + bz @ bz + by @ by)
        for _ in range(self.refinement):
            hessian_uz = self.scaling.hessian(uz)
            rx, rz = bx - self.G.rmatvec(uz), bz - self.G.matvec(ux) + hessian_uz
            if self.A is not None:
                rx = rx - self.A.T @ uy
                ry = by - self.A @ ux
            else:
                ry = by
            if np.sqrt(rx @ rx + rz @ rz + ry @ ry) <= self.tolerance * size:
                break
            dx, dy, dz = self._once(rx, ry, rz)
            ux, uy, uz = ux + dx, uy + dy, uz + dz
        return ux, uz, uy


#: Entries of ``A`` up to which it is used dense (:class:`Equalities`).
DENSE_EQUALITIES = 4_000_000


class Equalities:
    """``A`` (``p x n``, ``p > 0``) with the dense ``A^T`` and ``A^T A`` that every KKT
    factorisation needs (formed once per solve). ``A`` itself is kept dense when it has at
    most :data:`DENSE_EQUALITIES` entries: scipy.sparse's per-call overhead (about 0.1 ms)
    dominated the products of small problems (max-cut of 20 nodes: 30 % of the solve)."""

    def __init__(self, A):
        A = sp.csr_matrix(A)
        self.AT = A.T.toarray()
        self.A = self.AT.T.copy() if A.shape[0] * A.shape[1] <= DENSE_EQUALITIES else A
        self.normal = self.AT @ self.AT.T


@dataclass(frozen=True)
class _Data:
    """The program's data inside the method: ``c``, ``G`` (a linear map), ``h``, the cone,
    and the equalities ``A`` (sparse CSR, ``p x n``; ``p = 0``: none) and ``b``."""

    c: np.ndarray
    G: object
    h: np.ndarray
    dims: ConeDims
    A: sp.csr_matrix
    b: np.ndarray

    @cached_property
    def equalities(self) -> Equalities | None:
        return Equalities(self.A) if self.A.shape[0] else None

    def A_matvec(self, x):
        """``A x`` (empty without equalities)."""
        return self.equalities.A @ x if self.b.size else np.zeros(0)

    def A_rmatvec(self, y):
        """``A^T y`` (zeros without equalities)."""
        return self.equalities.AT @ y if self.b.size else np.zeros(self.c.size)


def _product(dims: ConeDims, u, v):
    """The symmetrised product ``u o v`` of two cone vectors."""
    # on the transposed stacks of ConeDims.stacks: V^T U^T = (U V)^T, whose symmetrised
    # form is that of U V
    return dims.pack_stacks(u[:dims.l] * v[:dims.l],
                            [symmetrised(Vt @ Ut) for Ut, Vt in zip(dims.stacks(u),
                                                                     dims.stacks(v))])


def _interior(dims: ConeDims, vector):
    """CVXOPT's starting shift: ``vector + (1 + t) e`` unless it is well inside already."""
    t = -min_eigenvalue(dims, vector)
    if t >= -1e-8 * max(np.linalg.norm(vector), 1.0):
        return vector + (1.0 + t) * dims.identity()
    return vector.copy()


class _Progress:
    def __init__(self, options: IpmOptions, start: float):
        self.options, self.start, self.last = options, start, start

    def __call__(self, iteration, metrics):
        now = time.perf_counter()
        interval = self.options.progress_interval
        if not self.options.verbose and (interval is None or now - self.last < interval):
            return
        self.last = now
        print(f"tcscframe-ipm: it {iteration:3d}  pcost {metrics['pcost']: .6e}  dcost "
              f"{metrics['dcost']: .6e}  gap {metrics['gap']:.1e}  pres {metrics['pres']:.1e}"
              f"  dres {metrics['dres']:.1e}  {now - self.start:.1f} s",
              file=sys.stderr, flush=True)


#: Entries of ``G`` up to which :class:`SparseMap` keeps it dense (a dense product that small
#: costs about scipy.sparse's per-call overhead).
DENSE_MAP = 100_000


class SparseMap:
    """``x -> G x`` and ``z -> G^T z`` of a sparse ``G`` (CSR copies of both), or of dense
    copies when ``G`` has at most :data:`DENSE_MAP` entries: about 20 products per iteration,
    where scipy.sparse's per-call overhead was a tenth of a small solve (SDPLIB control1)."""

    def __init__(self, G):
        self.G = sp.csr_matrix(G)
        self.shape = self.G.shape
        if self.shape[0] * self.shape[1] <= DENSE_MAP:
            self.G = self.G.toarray()
            self.GT = np.ascontiguousarray(self.G.T)
        else:
            self.GT = self.G.T.tocsr()

    def matvec(self, x):
        return self.G @ x

    def rmatvec(self, z):
        return self.GT @ z


def linear_map(G):
    """``G`` itself when it has ``matvec`` and ``rmatvec``, else a :class:`SparseMap`."""
    return G if hasattr(G, "rmatvec") and hasattr(G, "matvec") else SparseMap(G)


def conic_ipm(c, G, h, dims: ConeDims, schur, options: IpmOptions = IpmOptions(),
              accept=None, A=None, b=None) -> IpmResult:
    """Solve ``min c^T x s.t. G x + s = h, s in K, A x = b`` (see the module docstring).

    Parameters
    ----------
    c : (n,) array
    G : sparse (dims.size, n), or a linear map with ``matvec`` and ``rmatvec``
        Every PSD block's rows the ``vec`` of a symmetric matrix
        (:class:`.products.FactoredProducts` for LMI problems).
    h : (dims.size,) array
    dims : ConeDims
    schur : callable
        ``schur(scaling) -> H``, the dense ``G^T (W^T W)^-1 G`` at an :class:`NtScaling`
        (``scaling.V[k]`` is the block map ``U -> V U V``, ``scaling.w`` the orthant's).
    options : IpmOptions
    accept : callable, optional
        ``accept(x) -> bool``, the caller's test of a primal point (an eigenvalue check of a
        certificate). With ``options.early_termination`` the solve stops at the first iterate
        ``x`` that is strictly feasible (``h - G x`` inside ``K``, ``A x = b`` within
        ``feastol``) and passes it: ``optimal`` when ``c = 0`` (every feasible point is
        optimal), else ``accepted``.
    A : sparse (p, n), optional
        Equality constraints, kept in the KKT system (:class:`_Kkt`); ``[G; A]`` should have
        full column rank and ``A`` full row rank.
    b : (p,) array, optional
    """
    start = time.perf_counter()
    accept = accept if options.early_termination else None
    feasibility = not np.any(c)
    c, h = np.asarray(c, float), np.asarray(h, float)
    A = sp.csr_matrix((0, c.size)) if A is None else sp.csr_matrix(A, dtype=float)
    b = np.zeros(A.shape[0]) if b is None else np.asarray(b, float)
    data = _Data(c, linear_map(G), h, dims, A, b)
    G = data.G
    e = dims.identity()
    progress = _Progress(options, start)

    unit = NtScaling(dims, e, e)
    try:
        kkt = _Kkt(G, unit, schur(unit), options.refinement, options.refinement_tolerance,
                   data.equalities)
    except ArithmeticError as exc:
        return IpmResult(SolverStatus.SOLVER_ERROR, None, None, None, 0,
                         message=f"[G; A] has no full column rank or A no full row rank "
                         f"({exc})")
    # ||[G; A]||_F from the diagonal of H + A^T A at the unit scaling: the scale of the
    # certificate tests in _verdict
    scales = (np.linalg.norm(c), np.hypot(np.linalg.norm(h), np.linalg.norm(b)),
              float(np.linalg.norm(kkt.factor.diagonal)))
    x, minus_s, y = kkt(np.zeros_like(c), h, b)
    s = _interior(dims, -minus_s)
    _x, z, y = kkt(-c, np.zeros_like(h), np.zeros_like(b))
    z = _interior(dims, z)
    tau = kappa = 1.0
    scaling = NtScaling(dims, s, z)
    best, fallback, stalled, alpha = None, None, 0, 1.0
    for iteration in range(options.max_iterations + 1):
        residuals, metrics = _residuals(data, x, y, s, z, tau, kappa, scaling)
        progress(iteration, metrics)
        verdict = _verdict(data, x, y, s, z, tau, metrics, options, scales, iteration)
        if verdict is not None and verdict.status is not SolverStatus.OPTIMAL and \
                fallback is not None:
            # iterating on towards the target after a point that passed the looser test, the
            # embedding drifted to tau -> 0 on a problem within the tolerances of both
            # verdicts (a D-stability design stage: its Farkas vector excluded only
            # ||x|| < 1.6e7); the looser rule would have stopped at that point, optimal
            return _stopped(SolverStatus.SOLVER_ERROR, f"a {verdict.status.value} "
                            f"certificate test passed after it", best, iteration, fallback)
        if verdict is not None:
            return verdict
        if accept is not None:
            accepted = _accepted(data, x, y, z, tau, accept, feasibility, iteration,
                                 metrics, options)
            if accepted is not None:
                return accepted
        score = _score(metrics, options)
        if best is None or score < best[0]:
            best, stalled = (score, iteration, x, s, z, tau, metrics, y), 0
        elif alpha < STALL_STEP:
            stalled += 1
        if (fallback is None or score < fallback[0]) and _meets(
                metrics, options.feastol, options.fallback_abstol, options.fallback_reltol):
            fallback = (score, iteration, x, s, z, tau, metrics, y)
        elapsed = time.perf_counter() - start
        if fallback is not None and iteration - best[1] >= STALL_ITERATIONS:
            # past the fallback test, iterations that improve nothing (long steps at a
            # constant gap) are not waited for up to the iteration limit
            stalled = iteration - best[1]
        if stalled >= STALL_ITERATIONS:
            return _stopped(SolverStatus.SOLVER_ERROR, f"no progress in {stalled} "
                            f"iterations, best iterate {best[1]} returned", best, iteration,
                            fallback)
        if iteration == options.max_iterations or (options.max_wall_time is not None and
                                                   elapsed > options.max_wall_time):
            why = (f"iteration limit {options.max_iterations}"
                   if iteration == options.max_iterations
                   else f"wall-time limit {options.max_wall_time} s ({elapsed:.1f} s)")
            return _stopped(SolverStatus.ITERATION_LIMIT, why, best, iteration, fallback)
        try:
            kkt = _Kkt(G, scaling, schur(scaling), options.refinement,
                       options.refinement_tolerance, data.equalities)
            step = _step(kkt, scaling, data, residuals, tau, kappa, options.step)
        except ArithmeticError as exc:
            return _stopped(SolverStatus.SOLVER_ERROR, str(exc), best, iteration, fallback)
        alpha, dx, dy, ds, dz, ds_scaled, dz_scaled, dtau, dkappa = step
        x, y, s, z = x + alpha * dx, y + alpha * dy, s + alpha * ds, z + alpha * dz
        tau, kappa = tau + alpha * dtau, kappa + alpha * dkappa
        try:
            scaling.update(ds_scaled, dz_scaled, alpha)
        except np.linalg.LinAlgError:
            scaling = NtScaling(dims, s, z)
    raise AssertionError("unreachable")  # pragma: no cover


def _residuals(data: _Data, x, y, s, z, tau, kappa, scaling):
    """The embedding's residuals ``(rx, ry, rz, rt)`` and CVXOPT's convergence measures of
    the current point: ``rx = A^T y + G^T z + tau c``, ``ry = A x - tau b``, ``rz = s + G x
    - tau h``, ``rt = kappa + c^T x + b^T y + h^T z``."""
    c, h, b = data.c, data.h, data.b
    rx = data.G.rmatvec(z) + data.A_rmatvec(y) + tau * c
    ry = data.A_matvec(x) - tau * b
    rz = s + data.G.matvec(x) - tau * h
    cx, hz = float(c @ x), float(h @ z) + float(b @ y)
    gap = scaling.gap() / tau ** 2
    pcost, dcost = cx / tau, -hz / tau
    relgap = gap / -pcost if pcost < 0 else gap / dcost if dcost > 0 else np.inf
    pres = np.linalg.norm(rz) / tau / max(1.0, np.linalg.norm(h))
    if b.size:
        pres = max(pres, np.linalg.norm(ry) / tau / max(1.0, np.linalg.norm(b)))
    metrics = {"pres": pres, "dres": np.linalg.norm(rx) / tau / max(1.0, np.linalg.norm(c)),
               "gap": gap, "relgap": relgap, "pcost": pcost, "dcost": dcost, "cx": cx,
               "hz": hz}
    return (rx, ry, rz, kappa + cx + hz), metrics


def _verdict(data: _Data, x, y, s, z, tau, metrics, options, scales, iteration):
    """An :class:`IpmResult` when the point is optimal or a certificate, else ``None``.

    A certificate passes CVXOPT's test (``||G^T z + A^T y|| / max(1, ||c||) / -(h^T z + b^T
    y) <= tol``; ``||(G x + s, A x)|| / max(1, ||(h, b)||) / -c^T x`` for a ray) and the same
    test in the data's own scale: ``||G^T z + A^T y|| ||(h, b)|| <= tol ||[G; A]||_F (-(h^T z
    + b^T y))`` (no ``x`` with ``||x|| < (||(h, b)|| / ||[G; A]||_F) / tol`` is feasible),
    ``||(G x + s, A x)|| ||c|| <= tol ||[G; A]||_F (-c^T x)``, invariant to scaling ``c``,
    ``h``, the unknowns or the constraints; ``tol`` is ``options.infeasibility_tolerance``.
    CVXOPT's alone is not: with ``c`` or ``h`` times 1e6 the first iterates of feasible,
    bounded problems passed it (``G^T z ~ -c``, ``-h^T z`` large) and were reported
    infeasible or unbounded, as CVXOPT reports them (found by
    ``tests/plugins/test_ipm_differential.py``)."""
    cx, hz = metrics["cx"], metrics["hz"]
    norm_c, norm_hb, norm_G = scales
    G = data.G
    tol = options.infeasibility_tolerance
    if _meets(metrics, options.feastol, options.abstol, options.reltol):
        return IpmResult(SolverStatus.OPTIMAL, x / tau, s / tau, z / tau, iteration, metrics,
                         _summary("optimal", metrics), y / tau)
    if hz < 0:
        residual = np.linalg.norm(G.rmatvec(z) + data.A_rmatvec(y))
        if _certifies(residual, -hz, max(1.0, norm_c), norm_hb, norm_G, tol):
            metrics = dict(metrics, **check_infeasibility(G, data.h, data.dims, z / -hz,
                                                          data.A, data.b, y / -hz))
            return IpmResult(SolverStatus.INFEASIBLE, None, None, z / -hz, iteration,
                             metrics, _summary("primal infeasible", metrics), y / -hz)
    if cx < 0:
        residual = np.hypot(np.linalg.norm(G.matvec(x) + s),
                            np.linalg.norm(data.A_matvec(x)))
        if _certifies(residual, -cx, max(1.0, norm_hb), norm_c, norm_G, tol):
            metrics = dict(metrics, **check_unboundedness(G, data.c, data.dims, x / -cx))
            return IpmResult(SolverStatus.UNBOUNDED, x / -cx, s / -cx, None, iteration,
                             metrics, _summary("dual infeasible", metrics))
    return None


def _meets(metrics, feastol, abstol, reltol) -> bool:
    """Both relative residuals within ``feastol`` and the gap within ``abstol`` or the
    relative gap within ``reltol``: the optimality test (at the target or the fallback)."""
    return (metrics["pres"] <= feastol and metrics["dres"] <= feastol and
            (metrics["gap"] <= abstol or metrics["relgap"] <= reltol))


def _certifies(residual, decrease, cvxopt_scale, data_scale, norm_G, tolerance) -> bool:
    """Both certificate tests of :func:`_verdict` for a residual (``||G^T z + A^T y||`` or
    ``||(G x + s, A x)||``) and a decrease (``-(h^T z + b^T y)`` or ``-c^T x``, positive)."""
    return (residual / cvxopt_scale <= tolerance * decrease and
            residual * data_scale <= tolerance * norm_G * decrease)


def _accepted(data: _Data, x, y, z, tau, accept, feasibility, iteration, metrics, options):
    """An :class:`IpmResult` when ``x / tau`` is strictly feasible and passes ``accept``."""
    point = x / tau
    slack = data.h - data.G.matvec(point)
    if data.b.size and np.linalg.norm(data.A_matvec(point) - data.b) > options.feastol * \
            max(1.0, np.linalg.norm(data.b)):
        return None
    if min_eigenvalue(data.dims, slack) <= 0 or not accept(point):
        return None
    status = SolverStatus.OPTIMAL if feasibility else SolverStatus.ACCEPTED
    why = "every feasible point is optimal" if feasibility else "not an optimum"
    return IpmResult(status, point, slack, z / tau, iteration, metrics, _summary(
        f"stopped early at a strictly feasible point that passes the caller's acceptance test "
        f"({why})", metrics), y / tau)


def _score(metrics, options) -> float:
    """How far from the stopping rule (<= 1: stop): the iterate to fall back on is the best."""
    return max(metrics["pres"] / options.feastol, metrics["dres"] / options.feastol,
               min(metrics["gap"] / options.abstol, metrics["relgap"] / options.reltol))


def _step(kkt, scaling: NtScaling, data: _Data, residuals, tau, kappa, fraction):
    """The Mehrotra predictor-corrector direction and its step length:
    ``(alpha, dx, dy, ds, dz, W^-T ds, W dz, dtau, dkappa)``."""
    c, h, b, dims, G = data.c, data.h, data.b, data.dims, data.G
    rx, ry, rz, rt = residuals
    x1, z1, y1 = kkt(-c, h, b)
    # = -||W z1||^2 - kappa/tau < 0
    denominator = float(c @ x1 + h @ z1 + b @ y1) - kappa / tau
    mu = (scaling.gap() + tau * kappa) / (dims.degree + 1)
    lam_square = scaling.lam_square()
    e = dims.identity()
    sigma, affine = 0.0, None
    for phase in ("predictor", "corrector"):
        if affine is None:
            rs, rk = -lam_square, -tau * kappa
        else:
            ds_a, dz_a, dtau_a, dkappa_a = affine
            rs = -lam_square + sigma * mu * e - _product(dims, ds_a, dz_a)
            rk = -tau * kappa + sigma * mu - dtau_a * dkappa_a
        combined = scaling.lam_solve(rs)  # W^-T ds + W dz
        x2, z2, y2 = kkt(-rx, -rz - scaling.apply(combined, "WT"), -ry)
        dtau = (-rt - rk / tau - float(c @ x2) - float(h @ z2) - float(b @ y2)) / denominator
        dx, dz, dy = x2 + dtau * x1, z2 + dtau * z1, y2 + dtau * y1
        dkappa = (rk - kappa * dtau) / tau
        # ds from the linearised primal equation, not from the complementarity one
        # (combined - W dz): that form carries the rounding of W^T W (cond(r)^2 near the
        # optimum) into G dx + ds and made the primal residual jump from 1e-10 to 1e-1 at
        # gaps near 1e-6 on the verification LMIs; this way the residual shrinks by exactly
        # (1 - step) and only the centring absorbs the rounding
        ds = h * dtau - rz - G.matvec(dx)
        dz_scaled = scaling.apply(dz, "W")
        ds_scaled = scaling.apply(ds, "W-T")
        alpha = min(scaling.max_step(ds_scaled, dz_scaled),
                    tau / -dtau if dtau < 0 else np.inf,
                    kappa / -dkappa if dkappa < 0 else np.inf)
        if phase == "predictor":
            sigma = (1.0 - min(1.0, alpha)) ** 3
            affine = (ds_scaled, dz_scaled, dtau, dkappa)
    step = min(1.0, fraction * alpha)
    return step, dx, dy, ds, dz, ds_scaled, dz_scaled, dtau, dkappa


def _summary(native: str, residuals: dict) -> str:
    text = (f"tcscframe-ipm {native}; primal residual {residuals['pres']:.2e}, dual residual "
            f"{residuals['dres']:.2e}, gap {residuals['gap']:.2e}")
    if "exclusion_radius" in residuals:
        text += (f"; Farkas certificate checked: no x with ||x|| < "
                 f"{residuals['exclusion_radius']:.3g} satisfies the constraints")
    if "ray_violation" in residuals:
        text += (f"; ray checked: c^T d = -1, G d <= {residuals['ray_violation']:.1e} "
                 f"(cone order)")
    return text


def _stopped(status, why, best, iteration, fallback=None):
    """A solve stopped short: ``optimal`` at the best iterate that passed the fallback test
    (``fallback``: ``fallback_abstol``, ``fallback_reltol`` of :class:`IpmOptions`), else the
    best iterate as ``optimal_inaccurate`` when nearly optimal
    (:func:`.statuses.stopped_status`), else with ``status``; no point only when there was no
    iterate yet."""
    if fallback is not None:
        _score_value, _at, x, s, z, tau, metrics, y = fallback
        message = _summary(f"optimal at the fallback gap tolerance, iterate {_at} (stopped "
                           f"short of the target: {why})", metrics)
        return IpmResult(SolverStatus.OPTIMAL, x / tau, s / tau, z / tau, iteration, metrics,
                         message, y / tau)
    if best is None:
        return IpmResult(status, None, None, None, iteration,
                         message=f"tcscframe-ipm stopped ({why})")
    _score_value, _at, x, s, z, tau, metrics, y = best
    message = _summary(f"stopped ({why})", metrics)
    return IpmResult(stopped_status(metrics["pres"], metrics["dres"], status), x / tau,
                     s / tau, z / tau, iteration, metrics, message, y / tau)


def check_infeasibility(G, h, dims: ConeDims, z, A=None, b=None, y=None) -> dict:
    """Check a Farkas certificate ``(z, y)`` (``z in K``, ``G^T z + A^T y ~ 0``, ``h^T z +
    b^T y < 0``).

    ``z`` is first projected onto ``K`` (eigenvalues clipped at 0). For any ``x`` with ``h - G
    x in K`` and ``A x = b``, ``0 <= z^T (h - G x) = h^T z + b^T y - (G^T z + A^T y)^T x``, so
    no such ``x`` has ``||x|| < -(h^T z + b^T y) / ||G^T z + A^T y||``: the returned
    ``exclusion_radius`` (``inf`` when the residual is 0 exactly; 0 when the projected ``z``
    is no certificate at all).
    """
    projected = project(dims, z)
    dual = linear_map(G).rmatvec(projected)
    hz = float(h @ projected)
    if y is not None and len(y):
        dual = dual + A.T @ y
        hz += float(b @ y)
    residual = float(np.linalg.norm(dual))
    if hz >= 0:
        return {"exclusion_radius": 0.0, "certificate_hz": hz}
    radius = np.inf if residual == 0 else -hz / residual
    return {"exclusion_radius": radius, "certificate_hz": hz,
            "certificate_min_eigenvalue": min_eigenvalue(dims, z)}


def check_unboundedness(G, c, dims: ConeDims, x) -> dict:
    """Check a ray ``x`` (``c^T x < 0``, ``-G x in K``): ``ray_violation`` is the largest
    eigenvalue of ``G x`` (``<= 0`` for an exact ray, along which the objective decreases
    without bound from any feasible point)."""
    return {"ray_violation": -min_eigenvalue(dims, -linear_map(G).matvec(x)),
            "ray_cx": float(c @ x)}


def project(dims: ConeDims, vector):
    """The nearest point of ``K`` (Frobenius norm)."""
    blocks = []
    for U in dims.blocks(vector):
        values, vectors = np.linalg.eigh(symmetrised(U))
        blocks.append((vectors * np.maximum(values, 0.0)) @ vectors.T)
    return dims.pack(np.maximum(vector[:dims.l], 0.0), blocks)
