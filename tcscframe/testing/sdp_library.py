"""Seeded SDPs of SDPLIB's classes in SDPA form, with references from a second method.

For benchmarks of SDP solvers where the SDPLIB files (Borchers, Optimization Methods and
Software 11, 1999) are not at hand: problems of the same kinds, posed as
:class:`~tcscframe.testing.sdpa.SdpaProblem` (``min c^T x  s.t.  sum_i F_i x_i - F_0 >= 0``),
each with a reference optimum where one follows from another method:

* ``control`` (:func:`lyapunov_sdpa`): ``min tr P  s.t.  -(A^T P + P A) - Q >= 0, P >= 0`` of
  a random stable ``A``; optimum ``tr P_L`` of the Lyapunov equation (every feasible ``P``
  has ``P >= P_L``);
* ``control`` (:func:`stabilisation_sdpa`): SDPLIB's control problems (Fujisawa et al.,
  "Numerical evaluation of SDPA", 1997; the structure read from ``control1``) for a random
  ``(A, B, C)`` with entries up to 100 as there: ``max lambda  s.t.  [[-(A^T P + P A) - C^T D
  C, P B], [B^T P, D]] >= lambda I, P >= I`` (``D`` diagonal); no closed form (``None``);
* ``hinf`` (:func:`bounded_real_sdpa`): ``min g`` subject to the bounded-real LMI; optimum the
  H-infinity norm by the Hamiltonian test (:func:`~tcscframe.testing.cone_programs.hinf_norm`);
* ``truss`` (:func:`truss_sdpa`): single-load minimum-compliance truss design ``min tau  s.t.
  [[tau, f^T], [f, sum_i t_i b_i b_i^T]] >= 0, t >= 0, sum t <= V``; optimum ``(min ||q||_1
  s.t. sum_i q_i b_i = f)^2 / V`` (Ben-Tal & Nemirovski, "Lectures on Modern Convex
  Optimization", SIAM 2001, sec. 4.8), the LP solved by scipy's HiGHS;
* ``theta`` (:func:`theta_sdpa`): the Lovasz theta number of a random graph, posed as in
  SDPLIB (Borchers' CSDP paper, 1999): ``max tr(J Y)  s.t.  tr Y = 1, Y_ij = 0`` on edges,
  ``Y >= 0``, as the SDPA dual; no closed form (``None``: cross-checked between solvers),
  except for an odd cycle ``C_n``: ``n cos(pi/n) / (1 + cos(pi/n))`` (Lovasz, IEEE Trans.
  Inf. Theory 25, 1979);
* ``mcp`` (:func:`max_cut_sdpa`): the max-cut relaxation ``max tr(L Y) / 4  s.t.  diag Y = 1``
  of a random graph (as SDPLIB's mcp problems); no closed form;
* ``gpp`` (:func:`graph_partition_sdpa`): the graph-bisection relaxation ``max -tr(L Y) / 4
  s.t.  diag Y = 1, tr(J Y) = 0`` of a random graph (SDPLIB's gpp form: ``m = n + 1``, the
  dual not strictly feasible); no closed form;
* ``truss`` with several loads (:func:`multi_load_truss_sdpa`): one block per load, as
  SDPLIB's truss problems; no closed form.

:func:`sdplib_sized_library` poses these at the sizes of SDPLIB's own problems (its table:
``m`` and the blocks of ``control1..11``, ``mcp124..500``, ``gpp124..500``, ``theta1..4``,
``truss5``, ``truss8``, ``hinf``-sized bounded-real LMIs), stand-ins where the library's files
are not at hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .cone_programs import hinf_norm
from .sdpa import SdpaProblem

__all__ = ["LibraryProblem", "lyapunov_sdpa", "stabilisation_sdpa", "bounded_real_sdpa",
           "truss_sdpa", "multi_load_truss_sdpa", "theta_sdpa", "theta_cycle_sdpa",
           "max_cut_sdpa", "graph_partition_sdpa", "generated_library",
           "sdplib_sized_library", "SDPLIB_SIZES"]


@dataclass(frozen=True)
class LibraryProblem:
    """A generated problem: its ``name``, class ``kind``, the ``problem`` and the ``reference``
    optimum (``None``: no second method) with the method that gave it (``reference_method``)."""

    name: str
    kind: str
    problem: SdpaProblem
    reference: float | None
    reference_method: str


def _symmetric_basis(n):
    """The ``n(n+1)/2`` matrices ``E_ii`` and ``E_ij + E_ji``: coordinates of a symmetric
    ``P``."""
    basis = []
    for i in range(n):
        for j in range(i, n):
            E = np.zeros((n, n))
            E[i, j] = E[j, i] = 1.0
            basis.append(E)
    return basis


def _stable(rng, n):
    M = rng.standard_normal((n, n)) / np.sqrt(n)
    return M - (np.max(np.linalg.eigvals(M).real) + rng.uniform(0.2, 1.0)) * np.eye(n)


def lyapunov_sdpa(seed: int, n: int) -> LibraryProblem:
    """``min tr P  s.t.  -(A^T P + P A) - Q >= 0, P >= 0`` (blocks ``n``, ``n``)."""
    rng = np.random.default_rng(seed)
    A = _stable(rng, n)
    L = rng.standard_normal((n, n))
    Q = L @ L.T + np.eye(n)
    basis = _symmetric_basis(n)
    matrices = [[Q, np.zeros((n, n))]] + [[-(A.T @ E + E @ A), E] for E in basis]
    c = [np.trace(E) for E in basis]
    reference = float(np.trace(scipy.linalg.solve_continuous_lyapunov(A.T, -Q)))
    return LibraryProblem(f"lyapunov-{n}-{seed}", "control",
                          SdpaProblem.from_blocks(c, (n, n), matrices), reference,
                          "Lyapunov equation")


def stabilisation_sdpa(seed: int, n: int) -> LibraryProblem:
    """SDPLIB's control form, ``n`` states and ``n`` inputs: unknowns ``P`` (symmetric), the
    diagonal of ``D`` and ``lambda`` (``m = n(n+1)/2 + n + 1``, blocks ``2n`` and ``n``, as
    SDPLIB's ``control<n/5>``); ``min -lambda``."""
    rng = np.random.default_rng(seed)
    A, B, C = (rng.uniform(-100.0, 100.0, (n, n)) for _ in range(3))
    zero = np.zeros((n, n))
    matrices = [[np.zeros((2 * n, 2 * n)), np.eye(n)]]
    for E in _symmetric_basis(n):
        matrices.append([np.block([[-(A.T @ E + E @ A), E @ B], [B.T @ E, zero]]), E])
    for j in range(n):
        block = np.zeros((2 * n, 2 * n))
        block[:n, :n] = -np.outer(C[j], C[j])
        block[n + j, n + j] = 1.0
        matrices.append([block, zero])
    matrices.append([-np.eye(2 * n), zero])
    c = np.zeros(len(matrices) - 1)
    c[-1] = -1.0
    return LibraryProblem(f"stabilisation-{n}-{seed}", "control",
                          SdpaProblem.from_blocks(c, (2 * n, n), matrices), None, "")


def bounded_real_sdpa(seed: int, n: int, inputs: int, outputs: int) -> LibraryProblem:
    """``min g  s.t.  P >= 0, -[[A^T P + P A, P B, C^T], [B^T P, -g I, 0], [C, 0, -g I]] >= 0``
    (blocks ``n + inputs + outputs``, ``n``)."""
    rng = np.random.default_rng(seed)
    A = _stable(rng, n)
    B = rng.standard_normal((n, inputs))
    C = rng.standard_normal((outputs, n))
    size = n + inputs + outputs
    matrices = [[np.zeros((size, size)), np.zeros((n, n))]]
    F0 = np.zeros((size, size))  # the constant part C, C^T enters F_0 with a minus sign
    F0[n + inputs:, :n] = C
    F0[:n, n + inputs:] = C.T
    matrices[0][0] = F0
    for E in _symmetric_basis(n):
        block = np.zeros((size, size))
        block[:n, :n] = A.T @ E + E @ A
        block[:n, n:n + inputs] = E @ B
        block[n:n + inputs, :n] = B.T @ E
        matrices.append([-block, E])
    gamma = np.zeros((size, size))
    gamma[n:, n:] = np.eye(inputs + outputs)
    matrices.append([gamma, np.zeros((n, n))])
    c = np.zeros(len(matrices) - 1)
    c[-1] = 1.0
    return LibraryProblem(f"bounded-real-{n}-{seed}", "hinf",
                          SdpaProblem.from_blocks(c, (size, n), matrices),
                          hinf_norm(A, B, C), "Hamiltonian test")


def truss_sdpa(seed: int, dof: int, bars: int, volume: float = 1.0) -> LibraryProblem:
    """Unknowns ``(tau, t_1..t_bars)``; blocks ``dof + 1`` and the diagonal ``-(bars + 1)``
    (``t >= 0``, ``V - sum t >= 0``). Bar vectors ``b_i`` and the load ``f`` random in
    ``R^dof``."""
    rng = np.random.default_rng(seed)
    b = rng.standard_normal((bars, dof))
    f = rng.standard_normal(dof)
    size, diagonal = dof + 1, bars + 1
    F0 = np.zeros((size, size))
    F0[0, 1:] = F0[1:, 0] = -f
    d0 = np.zeros(diagonal)
    d0[-1] = -volume
    matrices = [[F0, d0]]
    tau = np.zeros((size, size))
    tau[0, 0] = 1.0
    matrices.append([tau, np.zeros(diagonal)])
    for i in range(bars):
        stiffness = np.zeros((size, size))
        stiffness[1:, 1:] = np.outer(b[i], b[i])
        d = np.zeros(diagonal)
        d[i], d[-1] = 1.0, -1.0
        matrices.append([stiffness, d])
    c = np.zeros(bars + 1)
    c[0] = 1.0
    import scipy.optimize  # here: an import of tcscframe.testing need not load it

    # min ||q||_1 s.t. b^T q = f as an LP in (q+, q-) >= 0
    lp = scipy.optimize.linprog(np.ones(2 * bars), A_eq=np.hstack([b.T, -b.T]), b_eq=f,
                                method="highs")
    if lp.status != 0:
        raise ArithmeticError(f"truss-{seed}: the reference LP failed: {lp.message}")
    return LibraryProblem(f"truss-{dof}x{bars}-{seed}", "truss",
                          SdpaProblem.from_blocks(c, (size, -diagonal), matrices),
                          float(lp.fun) ** 2 / volume, "LP of the force distribution")


def _theta_problem(n, edges):
    """SDPA form of theta: ``min x_1  s.t.  x_1 I + sum_e x_e (E_ij + E_ji) - J >= 0``."""
    matrices = [[np.ones((n, n))], [np.eye(n)]]
    for i, j in edges:
        E = np.zeros((n, n))
        E[i, j] = E[j, i] = 1.0
        matrices.append([E])
    c = np.zeros(len(edges) + 1)
    c[0] = 1.0
    return SdpaProblem.from_blocks(c, (n,), matrices)


def _random_edges(rng, n, density):
    return [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < density]


def theta_sdpa(seed: int, n: int, density: float = 0.3) -> LibraryProblem:
    """The Lovasz theta number of a random graph on ``n`` vertices (no reference)."""
    rng = np.random.default_rng(seed)
    return LibraryProblem(f"theta-{n}-{seed}", "theta",
                          _theta_problem(n, _random_edges(rng, n, density)), None, "")


def theta_cycle_sdpa(n: int) -> LibraryProblem:
    """The Lovasz theta number of the odd cycle ``C_n``: ``n cos(pi/n) / (1 + cos(pi/n))``."""
    if n % 2 == 0 or n < 3:
        raise ValueError(f"an odd cycle needs an odd n >= 3, got {n}")
    edges = [(min(i, (i + 1) % n), max(i, (i + 1) % n)) for i in range(n)]
    cos = np.cos(np.pi / n)
    return LibraryProblem(f"theta-cycle-{n}", "theta", _theta_problem(n, edges),
                          float(n * cos / (1.0 + cos)), "Lovasz's formula for C_n")


def _laplacian(rng, n, density):
    W = np.zeros((n, n))
    for i, j in _random_edges(rng, n, density):
        W[i, j] = W[j, i] = 1.0
    return np.diag(W.sum(axis=1)) - W


def _diagonal_unknowns(n, F0, extra=()):
    """SDPA data of ``sum_i x_i E_ii (+ the dense ``extra`` matrices' unknowns) - F_0``, one
    ``n x n`` block, from entry arrays (dense ``E_ii`` through
    :meth:`SdpaProblem.from_blocks` cost a minute at SDPLIB's sizes)."""
    rows, columns = np.nonzero(np.triu(F0))
    parts = [(np.zeros(rows.size, int), rows, columns, F0[rows, columns]),
             (np.arange(1, n + 1), np.arange(n), np.arange(n), np.ones(n))]
    for index, M in enumerate(extra, start=n + 1):
        r, q = np.nonzero(np.triu(M))
        parts.append((np.full(r.size, index), r, q, M[r, q]))
    matrix, row, column, value = (np.concatenate(p) for p in zip(*parts))
    order = np.lexsort((column, row, matrix))
    return matrix[order], row[order], column[order], value[order]


def max_cut_sdpa(seed: int, n: int, density: float = 0.3) -> LibraryProblem:
    """``min sum x  s.t.  Diag(x) - L / 4 >= 0`` (``L`` the Laplacian of a random graph with
    weights 1): SDPLIB's mcp form (no reference)."""
    rng = np.random.default_rng(seed)
    matrix, row, column, value = _diagonal_unknowns(n, _laplacian(rng, n, density) / 4.0)
    problem = SdpaProblem(np.ones(n), (n,), matrix, np.zeros(matrix.size, np.int64), row,
                          column, value)
    return LibraryProblem(f"mcp-{n}-{seed}", "mcp", problem, None, "")


def generated_library(scale: int = 1) -> list[LibraryProblem]:
    """The benchmark's built-in seeded set: a few problems of each class, sizes growing with
    ``scale`` (1: unknowns 8-140, blocks up to 30)."""
    out = []
    for seed, n in enumerate((5 * scale, 8 * scale, 10 * scale)):
        out.append(lyapunov_sdpa(seed, n))
    for seed, n in enumerate((5 * scale, 10 * scale)):
        out.append(stabilisation_sdpa(seed, n))
    for seed, n in enumerate((4 * scale, 6 * scale, 8 * scale)):
        out.append(bounded_real_sdpa(seed, n, 2, 2))
    for seed, (dof, bars) in enumerate(((6 * scale, 20 * scale), (10 * scale, 40 * scale))):
        out.append(truss_sdpa(seed, dof, bars))
    out.append(theta_cycle_sdpa(7 + 2 * (scale - 1)))
    for seed, n in enumerate((20 * scale, 30 * scale)):
        out.append(theta_sdpa(seed, n))
    out.append(max_cut_sdpa(0, 30 * scale))
    return out


def graph_partition_sdpa(seed: int, n: int, density: float = 0.1) -> LibraryProblem:
    """``min sum_i x_i  s.t.  Diag(x_1..x_n) + x_{n+1} J + L / 4 >= 0`` (SDPA form of SDPLIB's
    gpp problems: the dual is ``max -tr(L Y) / 4  s.t.  diag Y = 1, tr(J Y) = 0, Y >= 0``,
    ``L`` the Laplacian of a random graph with weights 1; no reference)."""
    rng = np.random.default_rng(seed)
    matrix, row, column, value = _diagonal_unknowns(n, -_laplacian(rng, n, density) / 4.0,
                                                    [np.ones((n, n))])
    problem = SdpaProblem(np.concatenate([np.ones(n), [0.0]]), (n,), matrix,
                          np.zeros(matrix.size, np.int64), row, column, value)
    return LibraryProblem(f"gpp-{n}-{seed}", "gpp", problem, None, "")


def multi_load_truss_sdpa(seed: int, dof: int, bars: int, loads: int,
                          volume: float = 1.0) -> LibraryProblem:
    """Multi-load minimum-compliance truss design ``min tau  s.t.  [[tau, f_l^T], [f_l, sum_i
    t_i b_i b_i^T]] >= 0`` for every load ``f_l``, ``t >= 0``, ``sum t <= V`` (Ben-Tal &
    Nemirovski 2001, sec. 4.8; SDPLIB's truss form): unknowns ``(tau, t)``, ``m = bars + 1``,
    ``loads`` blocks of ``dof + 1`` and the diagonal block ``-(bars + 1)``; no reference."""
    rng = np.random.default_rng(seed)
    b = rng.standard_normal((bars, dof))
    forces = rng.standard_normal((loads, dof))
    size, diagonal = dof + 1, bars + 1
    first = []
    for f in forces:
        F0 = np.zeros((size, size))
        F0[0, 1:] = F0[1:, 0] = -f
        first.append(F0)
    d0 = np.zeros(diagonal)
    d0[-1] = -volume
    tau = np.zeros((size, size))
    tau[0, 0] = 1.0
    matrices = [first + [d0], [tau] * loads + [np.zeros(diagonal)]]
    for i in range(bars):
        stiffness = np.zeros((size, size))
        stiffness[1:, 1:] = np.outer(b[i], b[i])
        d = np.zeros(diagonal)
        d[i], d[-1] = 1.0, -1.0
        matrices.append([stiffness] * loads + [d])
    c = np.zeros(bars + 1)
    c[0] = 1.0
    return LibraryProblem(f"truss-{dof}x{bars}x{loads}-{seed}", "truss",
                          SdpaProblem.from_blocks(c, (size,) * loads + (-diagonal,), matrices),
                          None, "")


#: SDPLIB 1.2's problems by the size they are posed at here (Borchers 1999, its table of
#: ``m`` and block sizes): name -> (family, generator arguments). ``control<k>``: ``5k``
#: states (``m = n(n+1)/2 + n + 1``, blocks ``2n`` and ``n``); ``mcp``/``gpp``: the graph's
#: order (SDPLIB's ``-1`` density, about 2 %, and ``-4``, about 15 %); ``theta<k>``: graphs
#: of ``50k`` vertices, density 0.1 as SDPLIB's (``m`` 104, 498, 1106, 1949 there); truss5
#: and truss8: ``m`` 208 and 496, 33 loads; hinf: bounded-real LMIs of 4-12 states.
SDPLIB_SIZES = {
    **{f"control{k}": ("control", (k, 5 * k)) for k in range(1, 12)},
    "mcp124-1": ("mcp", (1, 124, 0.02)), "mcp124-4": ("mcp", (4, 124, 0.15)),
    "mcp250-1": ("mcp", (1, 250, 0.02)), "mcp250-4": ("mcp", (4, 250, 0.15)),
    "mcp500-1": ("mcp", (1, 500, 0.02)), "mcp500-4": ("mcp", (4, 500, 0.15)),
    "gpp124-1": ("gpp", (1, 124, 0.02)), "gpp124-4": ("gpp", (4, 124, 0.15)),
    "gpp250-1": ("gpp", (1, 250, 0.02)), "gpp250-4": ("gpp", (4, 250, 0.15)),
    "gpp500-1": ("gpp", (1, 500, 0.02)), "gpp500-4": ("gpp", (4, 500, 0.15)),
    **{f"theta{k}": ("theta", (k, 50 * k, 0.1)) for k in range(1, 5)},
    "truss5": ("truss", (5, 10, 207, 33)), "truss8": ("truss", (8, 18, 495, 33)),
    **{f"hinf{n}": ("hinf", (n, n, 3, 3)) for n in (4, 8, 12)},
}

_FAMILIES = {"control": stabilisation_sdpa, "mcp": max_cut_sdpa, "gpp": graph_partition_sdpa,
             "theta": theta_sdpa, "truss": multi_load_truss_sdpa, "hinf": bounded_real_sdpa}


def sdplib_sized_library(names=None, max_size: int | None = None) -> list[LibraryProblem]:
    """The problems of :data:`SDPLIB_SIZES` (all, or those ``names``; ``max_size``: only
    those with at most that many unknowns ``m``), each named ``<SDPLIB name>-sized``."""
    out = []
    for name, (family, arguments) in SDPLIB_SIZES.items():
        if names is not None and name not in names:
            continue
        item = _FAMILIES[family](*arguments)
        if max_size is not None and item.problem.m > max_size:
            continue
        out.append(LibraryProblem(f"{name}-sized", family, item.problem, item.reference,
                                  item.reference_method))
    return out
