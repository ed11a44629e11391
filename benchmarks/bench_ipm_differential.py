"""``ipm`` against Clarabel, SCS (and CVXOPT when installed) on the differential suite's problems.

Usage: ``python benchmarks/bench_ipm_differential.py [--problems 12] [--repeat 3]``.

The problems are those of ``tests/plugins/test_ipm_differential.py``, a little larger
(``tcscframe.testing.cone_programs``: answers known by construction or from a second method):
random LP (orthant only), random SDP (orthant and PSD blocks up to 8 x 8), infeasible and
unbounded cone programs, the three kinds with ``c`` or ``h`` times 1e6, standard-form SDPs with equalities, and the Lyapunov, Riccati,
bounded-real and pole-placement LMIs of random systems (2-8 states). Every solver runs at the
defaults of its tcscframe backend (``ipm`` 1e-6 / 1e-5, Clarabel 1e-8, SCS 1e-8, CVXOPT 1e-6 /
1e-5). ``ipm`` solves the cone programs with its core method (dense Schur complement), the
LMIs on its structured path (``solve_lmi``), the standard-form SDPs through cvxpy
(:func:`tcscframe_solvers.cvxpy_adapter.solve_cvxpy`, equalities in its KKT system); the
others take the cvxpy problems through the same contract (cvxpy canonicalises, each backend's
adapter solves: Clarabel's and SCS's native interfaces, CVXOPT's ``conelp``) and the LMIs
through their ``solve_lmi`` (the LMI's cone program; CVXOPT with the structured
``kktsolver``), timed by their own solve time and by the whole call.

Per family: how many answers have the status the construction implies, the median relative
error of the optimal value (``|v - v*| / max(1, |v*|)``), the median solve time (the best of
``--repeat``) and the median over problems of the time ratio to ``ipm``.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import time
import warnings

import numpy as np
import scipy.sparse as sp

from tcscframe.registry import get_registry
from tcscframe.testing import cone_programs as programs
from tcscframe_solvers.cones import ConeDims
from tcscframe_solvers.cvxpy_adapter import solve_cvxpy
from tcscframe_solvers.ipm import conic_ipm
from tcscframe_solvers.ipm_front import DenseSchur, solve_lmi_ipm

REGISTRY = get_registry()
DECIDED = {"optimal": "optimal", "optimal_inaccurate": "optimal", "infeasible": "infeasible",
           "infeasible_inaccurate": "infeasible", "unbounded": "unbounded",
           "unbounded_inaccurate": "unbounded"}


def _cone(rng, orthant_only=False):
    if orthant_only:
        return int(rng.integers(5, 40)), ()
    blocks = tuple(int(k) for k in rng.integers(2, 9, rng.integers(1, 4)))
    return int(rng.integers(0, 15)), blocks


def families(count: int):
    """``{family: [(name, expected, optimum, ipm_solve, cvxpy_builder), ...]}``."""
    out = {}

    def cone_family(label, kind, orthant_only=False):
        items = []
        for seed in range(count):
            rng = np.random.default_rng(seed + 100 * len(out))
            instance = programs.GENERATORS[kind](seed, *_cone(rng, orthant_only))
            items.append((instance.name, instance.expected, instance.optimum,
                          lambda i=instance: _ipm_cone(i),
                          lambda i=instance: programs.to_cvxpy(i)[0]))
        out[label] = items

    cone_family("random LP", "optimal", orthant_only=True)
    cone_family("random SDP", "optimal")
    cone_family("infeasible", "infeasible")
    cone_family("unbounded", "unbounded")
    items = []
    for seed in range(count):  # the same feasible set, c or h times 1e6
        rng = np.random.default_rng(seed + 1000)
        base = programs.GENERATORS[("optimal", "infeasible", "unbounded")[seed % 3]](
            seed, *_cone(rng))
        factor = 1e6
        c, h = (base.c * factor, base.h) if seed % 2 else (base.c, base.h * factor)
        optimum = None if base.optimum is None else base.optimum * factor
        instance = programs.ConicInstance(base.name + "-scaled", c, base.G, h, base.orthant,
                                          base.blocks, base.expected, optimum)
        items.append((instance.name, instance.expected, instance.optimum,
                      lambda i=instance: _ipm_cone(i),
                      lambda i=instance: programs.to_cvxpy(i)[0]))
    out["c or h x 1e6"] = items
    items = []
    for seed in range(count):
        sdp = programs.standard_sdp(seed, 3 + seed % 6, seed % 3 != 0)
        items.append((sdp.name, sdp.expected, sdp.optimum,
                      lambda s=sdp: _ipm_cvxpy(lambda: programs.standard_sdp_to_cvxpy(s)[0]),
                      lambda s=sdp: programs.standard_sdp_to_cvxpy(s)[0]))
    out["standard SDP (eq.)"] = items
    makers = {
        "Lyapunov": lambda seed: programs.lyapunov_lmi(seed, 2 + seed % 7, seed % 4 != 3),
        "Riccati": lambda seed: programs.riccati_lmi(seed, 2 + seed % 6, 1 + seed % 2),
        "bounded real": lambda seed: programs.bounded_real_lmi(seed, 2 + seed % 6,
                                                               1 + seed % 2, 1 + seed % 3 // 2),
        "D-stability": lambda seed: programs.d_stability_lmi(seed, 1 + seed % 4, 0.3,
                                                             seed % 3 != 2)}
    for label, make in makers.items():
        items = []
        for seed in range(count):
            case = make(seed)
            items.append((case.name, case.expected, case.optimum,
                          lambda p=case.problem: _ipm_lmi(p), case.problem))
        out[label] = items
    return out


# Each returns (status, value, solve seconds, wall seconds): the solver's own time and the
# whole call as the project makes it (cvxpy's canonicalisation included where it is used).
def _ipm_cone(instance):
    dims = ConeDims(instance.orthant, instance.blocks)
    start = time.perf_counter()
    G = sp.csr_matrix(instance.G)
    result = conic_ipm(instance.c, G, instance.h, dims, DenseSchur(G, dims))
    elapsed = time.perf_counter() - start
    value = float(instance.c @ result.x) if result.status.solved else None
    return result.status.value, value, elapsed, elapsed


def _ipm_lmi(problem):
    start = time.perf_counter()
    result = solve_lmi_ipm(problem)
    elapsed = time.perf_counter() - start
    value = result.residuals.get("pcost") if result.status.solved else None
    return result.status.value, value, elapsed, elapsed


def _ipm_cvxpy(build):
    start = time.perf_counter()
    problem = build()
    report = solve_cvxpy(problem, REGISTRY.create_backend("ipm"))
    return (report.status.value, report.objective, report.solve_time_s,
            time.perf_counter() - start)


def _other(name, build):
    """``build`` makes a cvxpy problem (solved through the contract), or is an
    ``LmiProblem`` (solved by the backend's ``solve_lmi``)."""
    start = time.perf_counter()
    backend = REGISTRY.create_backend(name)
    if callable(build):
        report = solve_cvxpy(build(), backend)
    else:
        report = backend.solve_lmi(build)[1]
    return (report.status.value, report.objective, report.solve_time_s,
            time.perf_counter() - start)

def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=12, help="problems per family")
    parser.add_argument("--repeat", type=int, default=3, help="solves per problem (best)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    solvers = ["ipm", "clarabel", "scs"]
    if importlib.util.find_spec("cvxopt") is not None:
        solvers.append("cvxopt")
    rows = []
    totals = {name: {"right": 0, "count": 0, "solve": 0.0, "wall": 0.0} for name in solvers}
    all_ratios = {name: {"solve": [], "wall": []} for name in solvers[1:]}
    problems = families(args.problems)
    for items in problems.values():  # warm-up: imports and first-call costs, not timed
        _name, _expected, _optimum, ipm_solve, build = items[0]
        ipm_solve()
        for solver in solvers[1:]:
            _other(solver, build)
    for family, items in problems.items():
        stats = {name: {"right": 0, "errors": [], "solve": [], "wall": []} for name in solvers}
        ratios = {name: {"solve": [], "wall": []} for name in solvers[1:]}
        for _name, expected, optimum, ipm_solve, build in items:
            best = {}
            for solver in solvers:
                runs = [ipm_solve() if solver == "ipm" else _other(solver, build)
                        for _ in range(args.repeat)]
                status, value = runs[-1][:2]
                best[solver] = {"solve": min(r[2] for r in runs), "wall": min(r[3] for r in runs)}
                right = DECIDED.get(status) == expected
                entry, total = stats[solver], totals[solver]
                entry["right"] += right
                total["right"] += right
                total["count"] += 1
                for kind in ("solve", "wall"):
                    entry[kind].append(best[solver][kind])
                    total[kind] += best[solver][kind]
                if optimum is not None and value is not None:
                    entry["errors"].append(abs(value - optimum) / max(1.0, abs(optimum)))
            for solver in solvers[1:]:
                for kind in ("solve", "wall"):
                    ratio = best["ipm"][kind] / best[solver][kind]
                    ratios[solver][kind].append(ratio)
                    all_ratios[solver][kind].append(ratio)
        rows.append((family, len(items), stats, ratios))

    print("Per solver: right statuses, median relative error of the optimal value, median "
          "solve and wall time (ms, best of --repeat);\nipm/X: median over problems of ipm's "
          "time over X's (solve, wall).\n")
    header = f"{'family':19s} {'n':>2s}"
    for solver in solvers:
        header += f" | {solver:>8s} {'err':>7s} {'solve':>6s} {'wall':>6s}"
    header += " | " + " ".join(f"{'ipm/' + s:>11s}" for s in solvers[1:])
    print(header)
    print("-" * len(header))
    for family, count, stats, ratios in rows:
        line = f"{family:19s} {count:2d}"
        for solver in solvers:
            entry = stats[solver]
            error = f"{statistics.median(entry['errors']):.0e}" if entry["errors"] else "-"
            line += (f" | {entry['right']:>5d}/{count:<2d} {error:>7s} "
                     f"{1e3 * statistics.median(entry['solve']):6.1f} "
                     f"{1e3 * statistics.median(entry['wall']):6.1f}")
        line += " | " + " ".join(
            f"{statistics.median(ratios[s]['solve']):5.1f},{statistics.median(ratios[s]['wall']):5.2f}"
            for s in solvers[1:])
        print(line)
    print("-" * len(header))
    for solver in solvers:
        total = totals[solver]
        line = (f"{solver:9s} right status {total['right']}/{total['count']}, total solve "
                f"{total['solve']:.2f} s, wall {total['wall']:.2f} s")
        if solver != "ipm":
            line += (f"; ipm/{solver} median ratio solve "
                     f"{statistics.median(all_ratios[solver]['solve']):.1f}, wall "
                     f"{statistics.median(all_ratios[solver]['wall']):.2f}")
        print(line)

if __name__ == "__main__":
    main()
