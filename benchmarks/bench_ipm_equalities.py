"""Equality constraints in ``ipm``: kept in the KKT system against eliminated on a null space.

Usage: ``python benchmarks/bench_ipm_equalities.py [--sizes 4 8 12 16 20] [--seeds 5]
[--repeat 3]``.

``ipm`` keeps ``A x = b`` in its KKT system (:class:`tcscframe_solvers.ipm._Kkt`: ``H + A^T A``
and the ``p x p`` Schur complement of the equalities, CVXOPT's ``kkt_chol2``). The alternative
it replaced eliminated them: ``x = x0 + N u`` with ``N`` an orthonormal basis of the null space
of ``A`` (dense SVD), the method run on ``(N^T c, G N, h - G x0)`` with a dense Schur
complement, the multipliers recovered by least squares. That elimination is re-stated here
(:func:`null_space_solve`, the same steps) so that both run in one process on the same
problems, posed through cvxpy once and timed from the cone program on:

- "standard": ``min tr(C X) s.t. tr(A_i X) = b_i, X >= 0`` of order ``n``
  (:func:`tcscframe.testing.cone_programs.standard_sdp`: dense random ``A_i``, between
  ``r(r+1)/2`` and about ``n(n+1)/2`` equalities, optimum known by construction);
- "max-cut": the Goemans-Williamson relaxation ``max tr(L X) / 4 s.t. diag(X) = 1, X >= 0``
  of a random graph on ``n`` nodes (``n`` sparse equalities), its optimum from Clarabel through
  cvxpy's own interface (tolerances 1e-9).

Printed per order: median solve time (best of ``--repeat``), median iterations, median
relative error of the optimal value, the worst primal and dual residuals recomputed from the
program (:meth:`ConeProgram.residuals`) and how many answers are ``optimal``; then the time
ratio null space / KKT. The LMI problems of the project have no equalities (their programs
are PSD blocks only), so this path serves problems posed in cvxpy.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import warnings

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from tcscframe.lmi.cone import ConeProgram, cone_to_vec
from tcscframe.testing import cone_programs as programs
from tcscframe_solvers.cones import ConeDims
from tcscframe_solvers.cvxpy_adapter import contract_solver_class
from tcscframe_solvers.ipm import IpmOptions, conic_ipm
from tcscframe_solvers.ipm_front import DenseSchur, solve_cone_program
from tcscframe_solvers.limits import blas_limit


class _Capture:
    """A stand-in backend that keeps the cone program cvxpy produced (no solve)."""

    name = "capture"

    def __init__(self):
        self.program = None

    def solve(self, program, *, verbose=False):
        from tcscframe.lmi.cone import ConeSolution
        from tcscframe.types import SolverStatus

        self.program = program
        return ConeSolution(SolverStatus.SOLVER_ERROR, message="captured")


def maxcut(seed: int, n: int):
    """``(problem, optimum)``: the max-cut relaxation of a random graph (edge probability
    0.5) as a cvxpy problem, and its optimum from Clarabel through cvxpy."""
    import cvxpy as cp

    rng = np.random.default_rng(seed)
    upper = np.triu(rng.random((n, n)) < 0.5, 1).astype(float)
    adjacency = upper + upper.T
    laplacian = np.diag(adjacency.sum(axis=1)) - adjacency

    def build():
        X = cp.Variable((n, n), symmetric=True)
        return cp.Problem(cp.Minimize(-cp.trace(laplacian @ X) / 4), [cp.diag(X) == 1,
                                                                        X >> 0])

    reference = build()
    reference.solve(solver="CLARABEL", tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9,
                    max_threads=1)
    return build(), float(reference.value)


def _captured(problem) -> ConeProgram:
    capture = _Capture()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            problem.solve(solver=contract_solver_class()(capture))
        except Exception:  # noqa: BLE001 - cvxpy calls the captured "failure" an error
            pass
    return capture.program


def kkt_solve(program):
    """``(status, x, z, y, iterations)`` with the equalities in the KKT system."""
    solution = solve_cone_program(program, IpmOptions(progress_interval=None))
    return solution.status.value, solution.x, solution.z, solution.y, solution.iterations


def null_space_solve(program):
    """The same with the equalities eliminated on a dense null-space basis."""
    to_vec = cone_to_vec(program.dims)
    G, h = sp.csr_matrix(to_vec @ program.G), to_vec @ program.h
    dims = ConeDims(program.dims.l, program.dims.s)
    A, b = program.A.toarray(), program.b
    x0 = np.linalg.lstsq(A, b, rcond=None)[0]
    N = scipy.linalg.null_space(A)
    G_reduced = sp.csr_matrix(G @ N)
    result = conic_ipm(N.T @ program.c, G_reduced, h - G @ x0, dims,
                       DenseSchur(G_reduced, dims), IpmOptions(progress_interval=None))
    if result.x is None or not result.status.solved:
        return result.status.value, None, None, None, result.iterations
    x = x0 + N @ result.x
    y = np.linalg.lstsq(A.T, -(program.c + G.T @ result.z), rcond=None)[0]
    return result.status.value, x, to_vec.T @ result.z, y, result.iterations


METHODS = {"KKT": kkt_solve, "null space": null_space_solve}


def _family(kind: str, n: int, seed: int):
    """``(program, optimum)`` of one problem of a family."""
    if kind == "standard":
        sdp = programs.standard_sdp(1000 * n + seed, n, True)
        return _captured(programs.standard_sdp_to_cvxpy(sdp)[0]), sdp.optimum
    problem, optimum = maxcut(1000 * n + seed, n)
    return _captured(problem), optimum


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 8, 12, 16, 20])
    parser.add_argument("--seeds", type=int, default=5, help="problems per order")
    parser.add_argument("--repeat", type=int, default=3, help="solves per problem (best)")
    parser.add_argument("--families", nargs="+", default=["standard", "max-cut"])
    args = parser.parse_args(argv)
    print(f"load average at start {os.getloadavg()[0]:.1f}; one BLAS thread (as the ipm "
          "backend solves)")
    print(f"{'family':>8s} {'n':>3s} {'vars':>5s} {'eq.':>5s} | " + " | ".join(
        f"{m:>10s}: {'ms':>7s} {'it':>3s} {'err':>7s} {'pres':>7s} {'dres':>7s} {'opt':>3s}"
        for m in METHODS) + " | null/KKT")
    with blas_limit(1):
        for kind in args.families:
            for n in args.sizes:
                _row(kind, n, args)
    print(f"load average at end {os.getloadavg()[0]:.1f}")


def _row(kind, n, args):
    rows = {m: {"time": [], "it": [], "err": [], "pres": [], "dres": [], "opt": 0}
            for m in METHODS}
    ratios, sizes = [], []
    for seed in range(args.seeds):
        program, optimum = _family(kind, n, seed)
        sizes.append((program.n, program.b.size))
        best = {}
        for name, method in METHODS.items():
            times = []
            for _ in range(args.repeat):
                start = time.perf_counter()
                status, x, z, y, iterations = method(program)
                times.append(time.perf_counter() - start)
            best[name] = min(times)
            row = rows[name]
            row["time"].append(best[name])
            row["it"].append(iterations)
            if status == "optimal" and x is not None:
                row["opt"] += 1
                found = program.residuals(x, None, z, y)
                row["err"].append(abs(found["primal_objective"] - optimum) /
                                  max(1.0, abs(optimum)))
                row["pres"].append(found["primal"])
                row["dres"].append(found["dual"])
        ratios.append(best["null space"] / best["KKT"])
    unknowns = int(statistics.median(s[0] for s in sizes))
    equalities = int(statistics.median(s[1] for s in sizes))
    parts = []
    for name in METHODS:
        row = rows[name]
        parts.append(f"{name:>10s}: {1e3 * statistics.median(row['time']):7.1f} "
                     f"{statistics.median(row['it']):3.0f} "
                     f"{statistics.median(row['err']) if row['err'] else np.nan:7.0e} "
                     f"{max(row['pres']) if row['pres'] else np.nan:7.0e} "
                     f"{max(row['dres']) if row['dres'] else np.nan:7.0e} "
                     f"{row['opt']:>3d}")
    print(f"{kind:>8s} {n:3d} {unknowns:5d} {equalities:5d} | " + " | ".join(parts) +
          f" | {statistics.median(ratios):8.2f}", flush=True)


if __name__ == "__main__":
    main()
