"""Seeded conic programs with known answers and a numpy-only check of any solver's answer.

For differential tests and benchmarks of SDP solvers. A program is

    minimise c^T x  subject to  G x + s = h,  s in K        (dual: max -h^T z, G^T z + c = 0,
                                                              z in K)

with ``K`` a nonnegative orthant of ``orthant`` entries times PSD blocks of sizes ``blocks``;
cone vectors hold the orthant entries first, then each block as the full column-major ``vec``
of a symmetric matrix (inner product ``tr(U V)``), CVXOPT's ``conelp`` layout. Every instance is
built from its answer, so the answer is known exactly without any solver:

* ``optimal``: a primal-dual pair ``(x*, s*, z*)`` with ``s*, z*`` in ``K`` and ``s* o z* = 0``
  (strictly complementary: their ranks add up to each block's size), ``h = G x* + s*``, ``c =
  -G^T z*``; the optimal value is ``c^T x* = -h^T z*``. The number of unknowns lies between the
  dimension of ``z*``'s face and the codimension of ``s*``'s, where a random instance has a
  unique, nondegenerate optimum (Alizadeh, Haeberly & Overton, Math. Prog. 77, 1997);
* ``infeasible``: ``z0`` interior to ``K``, ``G^T z0 = 0`` and ``h^T z0 = -1`` (a strict Farkas
  certificate: for every ``x``, ``z0^T (h - G x) = -1 < 0``, so ``h - G x`` is never in ``K``);
* ``unbounded``: a strictly feasible point ``x0`` and a ray ``d`` with ``G d = -k0``, ``k0``
  interior to ``K`` and ``c^T d = -1``.

The ``*_lmi`` functions pose the control LMIs (Lyapunov, Riccati as an LMI, the bounded-real
lemma, regional pole placement) of random systems as :class:`tcscframe.lmi.problem.LmiProblem`
objects with their answers from a second method (Lyapunov and Riccati equations, the
Hamiltonian test of the H-infinity norm, eigenvalues). :func:`check_answer` recomputes the KKT
residuals, the eigenvalues of the cone variables and the certificates from the data alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

__all__ = ["ConicInstance", "GENERATORS", "optimal_instance", "infeasible_instance",
           "unbounded_instance", "to_cvxpy", "check_answer", "cone_min_eigenvalue",
           "symmetric_dimension", "lmi_cone_data", "ControlLmi", "lyapunov_lmi", "riccati_lmi",
           "bounded_real_lmi", "hinf_norm", "d_stability_lmi", "StandardSdp", "standard_sdp",
           "standard_sdp_to_cvxpy"]


@dataclass(frozen=True)
class ConicInstance:
    """One generated program; ``optimum`` is the optimal value (``None`` unless optimal).

    ``G`` is dense, every PSD block's rows the ``vec`` of a symmetric matrix."""

    name: str
    c: np.ndarray
    G: np.ndarray
    h: np.ndarray
    orthant: int
    blocks: tuple[int, ...]
    expected: str
    optimum: float | None = None

    @property
    def size(self) -> int:
        return self.orthant + sum(k * k for k in self.blocks)


# --------------------------------------------------------------------------------------------
# Cone algebra, written here from numpy so that the checks share no code with any solver
# --------------------------------------------------------------------------------------------
def _split(orthant: int, blocks, vector):
    """The orthant part and the (symmetrised) PSD blocks of a cone vector."""
    vector = np.asarray(vector, float)
    parts, start = [], orthant
    for k in blocks:
        U = vector[start:start + k * k].reshape(k, k, order="F")
        parts.append(0.5 * (U + U.T))
        start += k * k
    return vector[:orthant], parts


def _join(orthant_part, matrices) -> np.ndarray:
    return np.concatenate([np.asarray(orthant_part, float).ravel()] +
                          [np.asarray(M, float).ravel(order="F") for M in matrices])


def cone_min_eigenvalue(orthant: int, blocks, vector) -> float:
    """Smallest eigenvalue of a cone vector (``inf`` for the empty cone)."""
    orthant_part, matrices = _split(orthant, blocks, vector)
    values = list(orthant_part) + [np.linalg.eigvalsh(M)[0] for M in matrices]
    return float(min(values)) if values else np.inf


def _symmetric(rng, k):
    M = rng.standard_normal((k, k))
    return (M + M.T) / 2.0


def _orthogonal(rng, k):
    Q, R = np.linalg.qr(rng.standard_normal((k, k)))
    return Q * np.sign(np.diag(R))


def _interior_point(rng, orthant, blocks):
    """A random point well inside ``K`` (eigenvalues in [0.5, 2])."""
    matrices = [(Q * rng.uniform(0.5, 2.0, k)) @ Q.T
                for k, Q in ((k, _orthogonal(rng, k)) for k in blocks)]
    return _join(rng.uniform(0.5, 2.0, orthant), matrices)


def _random_G(rng, orthant, blocks, m):
    """``m`` columns: random orthant rows, each block's rows the vec of a random symmetric
    matrix."""
    columns = [_join(rng.standard_normal(orthant), [_symmetric(rng, k) for k in blocks])
               for _ in range(m)]
    return np.column_stack(columns)


def symmetric_dimension(orthant, blocks) -> int:
    return orthant + sum(k * (k + 1) // 2 for k in blocks)


# --------------------------------------------------------------------------------------------
# Generators
# --------------------------------------------------------------------------------------------
def optimal_instance(seed: int, orthant: int, blocks) -> ConicInstance:
    """A program with a unique, strictly complementary optimum of known value."""
    rng = np.random.default_rng(seed)
    blocks = tuple(blocks)
    support = rng.random(orthant) < 0.5  # where s* > 0 (and z* = 0)
    s_l = np.where(support, rng.uniform(0.5, 2.0, orthant), 0.0)
    z_l = np.where(support, 0.0, rng.uniform(0.5, 2.0, orthant))
    S, Z, face_s, face_z = [], [], int(support.sum()), int((~support).sum())
    for k in blocks:
        rank = int(rng.integers(0, k + 1))  # rank of s*; z* has rank k - rank
        Q = _orthogonal(rng, k)
        d_s = np.concatenate([rng.uniform(0.5, 2.0, rank), np.zeros(k - rank)])
        d_z = np.concatenate([np.zeros(rank), rng.uniform(0.5, 2.0, k - rank)])
        S.append((Q * d_s) @ Q.T)
        Z.append((Q * d_z) @ Q.T)
        face_s += rank * (rank + 1) // 2
        face_z += (k - rank) * (k - rank + 1) // 2
    total = symmetric_dimension(orthant, blocks)
    # high < low only when z* = 0 and s* is interior (c = 0, every x near x* optimal)
    low = max(face_z, 1)
    m = int(rng.integers(low, max(total - face_s, low) + 1))
    s, z = _join(s_l, S), _join(z_l, Z)
    G = _random_G(rng, orthant, blocks, m)
    x = rng.standard_normal(m)
    h, c = G @ x + s, -G.T @ z
    return ConicInstance(f"optimal-{seed}", c, G, h, orthant, blocks, "optimal",
                         float(c @ x))


def infeasible_instance(seed: int, orthant: int, blocks) -> ConicInstance:
    """A primal infeasible program with an interior Farkas certificate."""
    blocks = tuple(blocks)
    if symmetric_dimension(orthant, blocks) < 2:
        raise ValueError("an infeasible instance needs a cone of dimension 2 at least")
    rng = np.random.default_rng(seed)
    z0 = _interior_point(rng, orthant, blocks)
    m = int(rng.integers(1, symmetric_dimension(orthant, blocks)))
    G0 = _random_G(rng, orthant, blocks, m)
    G = G0 - np.outer(z0, z0 @ G0) / (z0 @ z0)  # G^T z0 = 0
    h0 = _join(rng.standard_normal(orthant), [_symmetric(rng, k) for k in blocks])
    h = h0 - z0 * (z0 @ h0 + 1.0) / (z0 @ z0)  # h^T z0 = -1
    return ConicInstance(f"infeasible-{seed}", rng.standard_normal(m), G, h, orthant,
                         blocks, "infeasible")


def unbounded_instance(seed: int, orthant: int, blocks) -> ConicInstance:
    """A strictly feasible program with an interior recession ray of negative cost."""
    rng = np.random.default_rng(seed)
    blocks = tuple(blocks)
    m = int(rng.integers(1, symmetric_dimension(orthant, blocks) + 1))
    d = rng.standard_normal(m)
    k0 = _interior_point(rng, orthant, blocks)
    G0 = _random_G(rng, orthant, blocks, m)
    G = G0 - np.outer(G0 @ d + k0, d) / (d @ d)  # G d = -k0
    h = G @ rng.standard_normal(m) + _interior_point(rng, orthant, blocks)
    c0 = rng.standard_normal(m)
    c = c0 - d * (c0 @ d + 1.0) / (d @ d)  # c^T d = -1
    return ConicInstance(f"unbounded-{seed}", c, G, h, orthant, blocks, "unbounded")


GENERATORS = {"optimal": optimal_instance, "infeasible": infeasible_instance,
              "unbounded": unbounded_instance}


def to_cvxpy(instance: ConicInstance):
    """``(problem, x)``: the same program as a ``cvxpy.Problem`` (for other solvers)."""
    import cvxpy as cp

    x = cp.Variable(instance.G.shape[1], name="x")
    slack = instance.h - instance.G @ x
    constraints = [slack[:instance.orthant] >= 0] if instance.orthant else []
    start = instance.orthant
    for k in instance.blocks:
        constraints.append(cp.reshape(slack[start:start + k * k], (k, k), order="F") >> 0)
        start += k * k
    return cp.Problem(cp.Minimize(instance.c @ x), constraints), x


# --------------------------------------------------------------------------------------------
# The independent check of an answer
# --------------------------------------------------------------------------------------------
def check_answer(c, G, h, orthant, blocks, status, x=None, z=None) -> dict:
    """What the data say of a solver's answer, recomputed with numpy alone.

    For ``optimal``: the relative primal residual as the most negative eigenvalue of ``h - G
    x`` over ``max(1, ||h||)``, the relative dual residual ``||G^T z + c|| / max(1, ||c||)``,
    the most negative eigenvalue of ``z`` over ``max(1, ||z||)``, the relative duality gap
    ``|c^T x + h^T z| / max(1, |c^T x|)`` and the relative complementarity ``(h - G x)^T z /
    max(1, |c^T x|)`` (``h - G x`` is the slack the point implies, not the solver's ``s``).
    For ``infeasible``: ``z`` scaled to ``h^T z = -1`` (``farkas_hz`` holds ``h^T z`` before),
    its most negative eigenvalue relative to its norm and ``||G^T z||``: by Farkas no ``x``
    with ``||x|| < 1 / ||G^T z||`` is feasible once ``z`` is in ``K``. For ``unbounded``: the
    ray ``x`` scaled to ``c^T x = -1`` and the largest eigenvalue of ``G x`` relative to
    ``||G|| ||x||`` (``<= 0``: a recession direction).
    """
    G = np.asarray(G.toarray() if hasattr(G, "toarray") else G, float)
    c, h = np.asarray(c, float), np.asarray(h, float)
    status = getattr(status, "value", status)
    if status in ("optimal", "optimal_inaccurate"):
        x, z = np.asarray(x, float), np.asarray(z, float)
        slack = h - G @ x
        cx = float(c @ x)
        scale = max(1.0, abs(cx))
        return {"primal_infeasibility": max(0.0, -cone_min_eigenvalue(orthant, blocks, slack))
                / max(1.0, np.linalg.norm(h)),
                "dual_residual": float(np.linalg.norm(G.T @ z + c)) / max(1.0,
                                                                           np.linalg.norm(c)),
                "dual_infeasibility": max(0.0, -cone_min_eigenvalue(orthant, blocks, z))
                / max(1.0, np.linalg.norm(z)),
                "gap": abs(cx + float(h @ z)) / scale,
                "complementarity": abs(float(slack @ z)) / scale,
                "value": cx}
    if status == "infeasible":
        z = np.asarray(z, float)
        hz = float(h @ z)
        if hz >= 0:
            return {"farkas_hz": hz, "farkas_residual": np.inf,
                    "farkas_infeasibility": np.inf}
        z = z / -hz
        return {"farkas_hz": hz, "farkas_residual": float(np.linalg.norm(G.T @ z)),
                "farkas_infeasibility": max(0.0, -cone_min_eigenvalue(orthant, blocks, z))
                / np.linalg.norm(z)}
    if status == "unbounded":
        x = np.asarray(x, float)
        cx = float(c @ x)
        if cx >= 0:
            return {"ray_cx": cx, "ray_violation": np.inf}
        x = x / -cx
        scale = np.linalg.norm(G, 2) * np.linalg.norm(x)
        return {"ray_cx": cx,
                "ray_violation": max(0.0, -cone_min_eigenvalue(orthant, blocks, -G @ x))
                / scale}
    raise ValueError(f"no check for status {status!r}")


def lmi_cone_data(problem):
    """``(c, G, h, orthant, blocks)`` of a :class:`tcscframe.lmi.problem.LmiProblem` from its
    :meth:`standard_form` (block ``k``: ``F_k x + s_k = -F0_k``, ``s_k`` PSD)."""
    c, blocks = problem.standard_form()
    G = np.vstack([F.toarray() for _name, _k, F, _F0 in blocks])
    h = -np.concatenate([F0 for _name, _k, _F, F0 in blocks])
    return c, G, h, 0, tuple(k for _name, k, _F, _F0 in blocks)


# --------------------------------------------------------------------------------------------
# Control LMIs of random systems
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ControlLmi:
    """An LMI problem and its answer from a second method (``reference``): the ``expected``
    status, the ``optimum`` (``None`` when infeasible) and the ``system`` matrices it was
    built from."""

    name: str
    problem: object
    expected: str
    optimum: float | None
    reference: str
    system: tuple = ()


def _stable_matrix(rng, n, abscissa):
    """A random ``n x n`` matrix whose spectral abscissa is ``abscissa``."""
    M = rng.standard_normal((n, n)) / np.sqrt(n)
    return M - (np.max(np.linalg.eigvals(M).real) - abscissa) * np.eye(n)


def lyapunov_lmi(seed: int, n: int, stable: bool) -> ControlLmi:
    """``min trace P  s.t.  A^T P + P A + Q <= 0`` (stable ``A``: optimum ``trace P_L`` of the
    Lyapunov equation ``A^T P_L + P_L A + Q = 0``, since every feasible ``P >= P_L``); unstable
    ``A`` with ``P >= I``, ``A^T P + P A <= 0``: infeasible (Lyapunov's theorem)."""
    from tcscframe.lmi.problem import LmiProblem

    rng = np.random.default_rng(seed)
    A = _stable_matrix(rng, n, -rng.uniform(0.2, 1.0) if stable else rng.uniform(0.2, 1.0))
    problem = LmiProblem(f"lyapunov-{seed}")
    P = problem.symmetric("P", n)
    if stable:
        L = rng.standard_normal((n, n))
        Q = L @ L.T + np.eye(n)
        problem.require_negative("lyapunov", A.T @ P + P @ A + Q)
        problem.minimise(P.trace())
        value = float(np.trace(scipy.linalg.solve_continuous_lyapunov(A.T, -Q)))
        return ControlLmi(problem.name, problem, "optimal", value, "Lyapunov equation", (A,))
    problem.require_positive("P>=I", P, 1.0)
    problem.require_negative("lyapunov", A.T @ P + P @ A)
    return ControlLmi(problem.name, problem, "infeasible", None, "eigenvalues of A", (A,))


def riccati_lmi(seed: int, n: int, inputs: int) -> ControlLmi:
    """``max trace P  s.t.  [[A^T P + P A + Q, P B], [B^T P, R]] >= 0``: the largest solution of
    the Riccati inequality is the stabilising solution of ``A^T P + P A - P B R^-1 B^T P + Q =
    0`` (Willems, IEEE TAC 16, 1971), from scipy's Schur method. Pairs whose solution has a
    trace above ``1000 n`` are drawn again: there the problem is within the solvers'
    tolerances of an unbounded one (trace 3.5e6 at 8 states, 1 input: ``ipm`` and SCS
    reported unbounded, Clarabel optimal_inaccurate)."""
    from tcscframe.lmi.problem import LmiProblem, bmat

    rng = np.random.default_rng(seed)
    Q, R = np.eye(n), np.eye(inputs)
    while True:  # a nearly uncontrollable pair has a huge maximal solution: drawn again
        A = rng.standard_normal((n, n)) / np.sqrt(n)
        B = rng.standard_normal((n, inputs))
        solution = scipy.linalg.solve_continuous_are(A, B, Q, R)
        if np.trace(solution) <= 1e3 * n:
            break
    problem = LmiProblem(f"riccati-{seed}")
    P = problem.symmetric("P", n)
    problem.require_positive("riccati", bmat([[A.T @ P + P @ A + Q, P @ B], [B.T @ P, R]]))
    problem.minimise(-1.0 * P.trace())
    value = -float(np.trace(solution))
    return ControlLmi(problem.name, problem, "optimal", value, "Riccati equation", (A, B))


def bounded_real_lmi(seed: int, n: int, inputs: int, outputs: int) -> ControlLmi:
    """``min g  s.t.  P >= 0, [[A^T P + P A, P B, C^T], [B^T P, -g I, 0], [C, 0, -g I]] <= 0``:
    the optimum is the H-infinity norm of ``C (sI - A)^-1 B`` (bounded-real lemma; Boyd et al.,
    "Linear Matrix Inequalities in System and Control Theory", SIAM 1994, sec. 2.7.3), checked
    by :func:`hinf_norm`."""
    from tcscframe.lmi.problem import LmiProblem, bmat, scalar_times

    rng = np.random.default_rng(seed)
    A = _stable_matrix(rng, n, -rng.uniform(0.2, 1.0))
    B = rng.standard_normal((n, inputs))
    C = rng.standard_normal((outputs, n))
    problem = LmiProblem(f"bounded-real-{seed}")
    P = problem.symmetric("P", n)
    g = problem.scalar("gamma")
    zero = np.zeros((inputs, outputs))
    problem.require_positive("P>=0", P)
    problem.require_negative("bounded-real", bmat([
        [A.T @ P + P @ A, P @ B, C.T],
        [B.T @ P, scalar_times(g, -np.eye(inputs)), zero],
        [C, zero.T, scalar_times(g, -np.eye(outputs))]]))
    problem.minimise(g)
    return ControlLmi(problem.name, problem, "optimal", hinf_norm(A, B, C),
                      "Hamiltonian test", (A, B, C))


def hinf_norm(A, B, C, relative: float = 1e-10) -> float:
    """The H-infinity norm of ``C (sI - A)^-1 B`` (``A`` stable) by bisection on the
    Hamiltonian test (Boyd, Balakrishnan & Kabamba, Math. Control Signals Systems 2, 1989):
    ``g`` exceeds the norm iff ``[[A, B B^T / g], [-C^T C / g, -A^T]]`` has no eigenvalue on
    the imaginary axis. The lower end starts at the largest singular value of the frequency
    response on a grid (a value of the norm's supremum, so a true lower bound)."""

    def above(g):
        H = np.block([[A, B @ B.T / g], [-C.T @ C / g, -A.T]])
        values = np.linalg.eigvals(H)
        return not np.any(np.abs(values.real) <= 1e-8 * max(1.0, np.abs(values).max()))

    scale = max(1.0, np.abs(np.linalg.eigvals(A)).max())
    identity = np.eye(len(A))
    low = max(np.linalg.svd(C @ np.linalg.solve(1j * w * identity - A, B),
                            compute_uv=False)[0]
              for w in np.concatenate([[0.0], scale * np.logspace(-3, 3, 300)]))
    high = 2.0 * low
    while not above(high):
        low, high = high, 2.0 * high
    while high - low > relative * high:
        middle = 0.5 * (low + high)
        low, high = (low, middle) if above(middle) else (middle, high)
    return 0.5 * (low + high)


def _matrix_with_poles(rng, poles):
    """A real matrix with the given eigenvalues (complex ones by conjugate pairs, listed
    once with positive imaginary part) in random, well-conditioned coordinates."""
    pieces = []
    for p in poles:
        pieces.append(np.array([[p.real, p.imag], [-p.imag, p.real]]) if p.imag else
                      np.array([[p.real]]))
    D = scipy.linalg.block_diag(*pieces)
    T = _orthogonal(rng, len(D)) @ np.diag(rng.uniform(0.5, 2.0, len(D)))
    return T @ D @ np.linalg.inv(T)


def d_stability_lmi(seed: int, pairs: int, min_damping_ratio: float,
                    inside: bool) -> ControlLmi:
    """``P >= I``, the conic-sector and strip blocks of ``A P`` ``<= 0`` (Chilali & Gahinet,
    IEEE TAC 41, 1996): feasible iff every eigenvalue of ``A`` has damping ratio at least
    ``min_damping_ratio`` and real part at most ``-0.05`` (by construction of ``A``: its
    poles lie inside the region with a margin, or one pair outside)."""
    from tcscframe.lmi.problem import LmiProblem
    from tcscframe.lmi.regions import sector_block, strip_block

    rng = np.random.default_rng(seed)
    theta_max = np.arccos(min_damping_ratio)
    poles = []
    for i in range(pairs):
        if inside or i:
            angle = rng.uniform(0.0, theta_max - 0.1)  # from the negative real axis
        else:  # outside the sector, possibly in the right half-plane
            angle = rng.uniform(theta_max + 0.1, theta_max + 0.6)
        radius = rng.uniform(0.5, 3.0)
        poles.append(radius * complex(-np.cos(angle), np.sin(angle)))
    poles.append(complex(-rng.uniform(0.5, 3.0), 0.0))
    A = _matrix_with_poles(rng, poles)
    n = len(A)
    problem = LmiProblem(f"d-stability-{seed}")
    P = problem.symmetric("P", n)
    problem.require_positive("P>=I", P, 1.0)
    problem.require_negative("sector", sector_block(A @ P, min_damping_ratio))
    problem.require_negative("strip", strip_block(A @ P, P, 0.05))
    # a feasibility problem: its optimal value is 0 when feasible
    return ControlLmi(problem.name, problem, "optimal" if inside else "infeasible",
                      0.0 if inside else None, "eigenvalues of A", (A,))


# --------------------------------------------------------------------------------------------
# Standard-form SDPs (equality constraints)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StandardSdp:
    """``min tr(C X)  s.t.  tr(A_i X) = b_i, X >= 0`` (``expected``: ``optimal`` with the
    known ``optimum``, or ``infeasible``)."""

    name: str
    C: np.ndarray
    A: tuple[np.ndarray, ...]
    b: np.ndarray
    expected: str
    optimum: float | None = None


def standard_sdp(seed: int, n: int, feasible: bool) -> StandardSdp:
    """Built from its answer: ``optimal``: ``X*`` of rank ``r``, ``S* = C - sum y_i A_i`` of
    rank ``n - r`` with ``X* S* = 0``, ``b = A(X*)``, the optimum ``b^T y*`` (``m`` equalities
    between the Pataki bounds ``r(r+1)/2 <= m <= n(n+1)/2 - (n-r)(n-r+1)/2``, where the optimum
    is generically unique); ``infeasible``: ``sum y_i A_i`` positive definite and ``b^T y =
    -1`` (no ``X >= 0`` has ``A(X) = b``, since then ``0 <= tr(X sum y_i A_i) = b^T y``)."""
    rng = np.random.default_rng(seed)
    Q = _orthogonal(rng, n)
    rank = int(rng.integers(1, n + 1))
    full = n * (n + 1) // 2
    low = max(rank * (rank + 1) // 2, 1)
    m = int(rng.integers(low, max(full - (n - rank) * (n - rank + 1) // 2, low) + 1))
    A = [_symmetric(rng, n) for _ in range(m)]
    y = rng.standard_normal(m)
    if not feasible:
        P = (Q * rng.uniform(0.5, 2.0, n)) @ Q.T
        A[0] = (P - sum(yi * Ai for yi, Ai in zip(y[1:], A[1:]))) / y[0]
        b = rng.standard_normal(m)
        b -= y * (b @ y + 1.0) / (y @ y)
        return StandardSdp(f"standard-sdp-infeasible-{seed}", _symmetric(rng, n), tuple(A),
                           b, "infeasible")
    X = (Q * np.concatenate([rng.uniform(0.5, 2.0, rank), np.zeros(n - rank)])) @ Q.T
    S = (Q * np.concatenate([np.zeros(rank), rng.uniform(0.5, 2.0, n - rank)])) @ Q.T
    C = S + sum(yi * Ai for yi, Ai in zip(y, A))
    b = np.array([np.trace(Ai @ X) for Ai in A])
    return StandardSdp(f"standard-sdp-{seed}", C, tuple(A), b, "optimal", float(b @ y))


def standard_sdp_to_cvxpy(sdp: StandardSdp):
    """``(problem, X, psd_constraint)`` of a :class:`StandardSdp`."""
    import cvxpy as cp

    X = cp.Variable(sdp.C.shape, symmetric=True)
    psd = X >> 0
    constraints = [cp.trace(Ai @ X) == bi for Ai, bi in zip(sdp.A, sdp.b)] + [psd]
    return cp.Problem(cp.Minimize(cp.trace(sdp.C @ X)), constraints), X, psd
