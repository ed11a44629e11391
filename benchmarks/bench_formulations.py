"""Option (b) of issue #13 measured: permissive solvers given the best formulation we found,
against tcscframe's own ``ipm`` and CVXOPT with the structured KKT solver, on the LMIs of the
paper's design (stage 1 and stage 2 of the Kundur polytope).

One command::

    python benchmarks/bench_formulations.py [--timeout 120]
                                            [--solvers ipm cvxopt qics clarabel-dual]

The stage problems are recorded while ``dstab-lmi`` designs with ``ipm``; each solve then runs
in its own forked process with a timeout. Formulations:

- ``ipm``: the direct path (structured Schur complement, ``plugins/tcscframe_solvers/ipm.py``);
- ``cvxopt``: ``conelp`` with the same Schur complement as a custom KKT solver (GPL-3.0);
- ``qics`` (MIT; ``pip install qics``): the LMI as ``h - G x in K`` with QICS's PSD cones,
  its own Schur complement from the sparse ``G`` (QICS, Tan & Fawzi 2024);
- ``clarabel-dual`` (Apache-2.0): the *dual* SDP handed to Clarabel directly, ``max -h^T z s.t.
  G^T z + c = 0, z in K`` with ``z`` as PSD-triangle variables: Clarabel then factors an LDL of
  ``m`` equality rows and the PSD scalings instead of cvxpy's lifted primal (the dualised
  formulation the issue suggests; on the primal through cvxpy it did not finish stage 2 of the
  23-state case in 150 s, docs/lmi-synthesis.md sec. 8).

Printed: per stage and solver the wall time, status, iterations (where the solver says) and the
ratio to ``ipm``; the load average before and after.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "plugins"))


def record_stage_problems():
    """The LMI problems of the paper design's two stages, in the order they were solved."""
    from paper_polytope import paper_models

    from tcscframe.lti.polytope import VertexPolytope
    from tcscframe.registry import get_registry
    from tcscframe.types import Specification

    class Polytope(VertexPolytope):
        name = "paper"

    registry = get_registry()
    inner = registry.create_backend("ipm")
    problems = []

    class Recorder:
        name = "recorder"

        def solve_lmi(self, problem, *, verbose=False):
            problems.append(problem)
            return inner.solve_lmi(problem, verbose=verbose)

    synthesiser = registry.create("synthesiser", "dstab-lmi", {"diagnose": False})
    synthesiser.synthesise(Polytope(models=paper_models()), Specification(0.05), Recorder())
    return problems


def solve_with(solver: str, problem) -> dict:
    """One solve; returns status, iterations, seconds."""
    from tcscframe.registry import get_registry
    from tcscframe_solvers.ipm_front import lmi_cone_form
    from tcscframe_solvers.limits import blas_limit

    start = time.perf_counter()
    if solver in ("ipm", "cvxopt"):
        from tcscframe.lmi.problem import solve_lmi

        solution = solve_lmi(problem, get_registry().create_backend(solver))
        return {"status": solution.report.status.value, "iterations": solution.report.iterations,
                "seconds": time.perf_counter() - start}
    c, G, h, dims = lmi_cone_form(problem)
    with blas_limit(1):  # numpy and scipy BLAS, loaded already, are what qics uses
        if solver == "qics":
            import qics

            model = qics.Model(c.reshape(-1, 1), G=sp.csr_matrix(G), h=h.reshape(-1, 1),
                               cones=[qics.cones.PosSemidefinite(k) for k in dims.s])
            info = qics.Solver(model, verbose=0, tol_gap=1e-5, tol_feas=1e-6).solve()
            return {"status": info["sol_status"], "iterations": info.get("num_iter"),
                    "seconds": time.perf_counter() - start}
        if solver == "clarabel-dual":
            return _clarabel_dual(c, G, h, dims, start)
    raise ValueError(f"unknown solver {solver}")


def _svec_map(k):
    """Sparse map from the full column-major ``vec`` of a symmetric ``k x k`` matrix to
    Clarabel's upper-triangle ``svec`` (columnwise, off-diagonal entries times sqrt 2), such that
    ``svec(A)^T svec(B) = tr(A B)``."""
    rows, cols, values = [], [], []
    index = 0
    for j in range(k):
        for i in range(j + 1):
            if i == j:
                rows.append(index), cols.append(i + j * k), values.append(1.0)
            else:  # (vec[i,j] + vec[j,i]) / sqrt 2 = sqrt 2 * A_ij
                rows += [index, index]
                cols += [i + j * k, j + i * k]
                values += [np.sqrt(0.5), np.sqrt(0.5)]
            index += 1
    return sp.csr_matrix((values, (rows, cols)), shape=(index, k * k))


def _clarabel_dual(c, G, h, dims, start):
    import clarabel

    maps = [_svec_map(k) for k in dims.s]
    offsets = dims.offsets
    S = sp.vstack([M @ G[offsets[i]:offsets[i + 1]] for i, M in enumerate(maps)], format="csc")
    q = np.concatenate([M @ h[offsets[i]:offsets[i + 1]] for i, M in enumerate(maps)])
    n = S.shape[0]
    A = sp.vstack([S.T, -sp.identity(n)], format="csc")
    b = np.concatenate([-c, np.zeros(n)])
    cones = [clarabel.ZeroConeT(len(c))] + [clarabel.PSDTriangleConeT(k) for k in dims.s]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_rel = settings.tol_gap_abs = 1e-5
    settings.tol_feas = 1e-6
    solution = clarabel.DefaultSolver(sp.csc_matrix((n, n)), q, A, b, cones, settings).solve()
    return {"status": str(solution.status), "iterations": solution.iterations,
            "seconds": time.perf_counter() - start}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--solvers", nargs="*",
                        default=["ipm", "cvxopt", "qics", "clarabel-dual"])
    args = parser.parse_args(argv)
    from tcscframe_solvers.limits import WallTimeExceeded, call_with_wall_time

    print(f"load average {os.getloadavg()[0]:.1f} (2 cores); timeout {args.timeout:.0f} s")
    problems = record_stage_problems()
    print(f"{'stage':>8} {'unknowns':>8} {'solver':>14} {'seconds':>8} {'iter':>5} "
          f"{'status':>22} {'/ ipm':>7}")
    for number, problem in enumerate(problems, start=1):
        reference = None
        for solver in args.solvers:
            try:
                row = call_with_wall_time(solve_with, args.timeout, solver, problem)
            except WallTimeExceeded:
                row = {"status": f"> {args.timeout:.0f} s", "iterations": None,
                       "seconds": float("nan")}
            except (RuntimeError, ImportError) as exc:
                row = {"status": f"error: {str(exc)[:14]}", "iterations": None,
                       "seconds": float("nan")}
            if solver == "ipm":
                reference = row["seconds"]
            ratio = row["seconds"] / reference if reference else float("nan")
            print(f"{'stage-' + str(number):>8} {problem.n_unknowns:8d} {solver:>14} "
                  f"{row['seconds']:8.2f} {str(row['iterations']):>5} {row['status'][:22]:>22} "
                  f"{ratio:7.2f}", flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
