"""Benchmark of the dstab-lmi synthesis: construction and solve time per stage per backend.

One command::

    python benchmarks/bench_synthesis.py [--quick] [--sizes 10 23] [--backends sdpa cvxopt]
                                         [--timeout 300] [--repeat 3]
                                         [--seeds 0 1 2 3 4]

Cases: the Kundur design polytope (23 states, 5 operating points of the paper) when the plant
``kundur-two-area`` is registered, and seeded synthetic polytopes (5 vertices about 2 % apart,
poorly damped modes; ``tcscframe.testing.synthetic``) of 10, 23, 40 and 80 states. Each (case,
backend) runs in its own subprocess, so that its peak memory (``ru_maxrss``) is its own and a
solver that runs away is stopped at ``--timeout`` seconds; once a backend times out at one size,
larger sizes are skipped for it. Printed: per stage the LMI problem construction time, the
backend's own setup time (cvxpy canonicalisation or data conversion), the solve time, the
status, the certified margin (largest Jacobi-scaled eigenvalue of any LMI block after unscaling:
negative means certified), the number of unknowns; per case the wall time, its ratio to the
paper's 4 800 s (MATLAB feasp, Pentium IV), the peak memory and whether the vertices meet zeta
>= 0.05.
``cvxopt-generic`` names CVXOPT with its own KKT solver (``kkt: default``) as a backend.
``--quick`` runs the 10-state case with every installed backend but SCS and the
23-state case with ``auto`` only. ``--repeat N`` runs every (case, backend) N times and prints
the run of median CPU time (``time.process_time`` of the worker, all threads), with the spread
of CPU and wall times: the machines are shared, single runs are noisy.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

PAPER_SECONDS = 4800.0
SPECIFICATION = 0.05
#: Benchmark names for a backend with options: CVXOPT with its own (generic) KKT solver.
VARIANTS = {"cvxopt-generic": ("cvxopt", {"kkt": "default"})}


def kundur_models():
    """The Kundur design polytope of the paper case (``None`` without the Kundur plant)."""
    from paper_polytope import paper_models

    return paper_models()


def run_case(case: str, backend_name: str) -> dict:
    """Design on one case with one backend (runs inside the subprocess)."""
    from tcscframe.lti.polytope import VertexPolytope
    from tcscframe.registry import get_registry
    from tcscframe.testing.synthetic import synthetic_polytope
    from tcscframe.types import Specification

    class Polytope(VertexPolytope):
        name = "benchmark"

    if case == "kundur":
        models = kundur_models()
    else:
        size, _, seed = case.partition("s")  # "23" (seed 0) or "23s1"
        models = synthetic_polytope(int(size), 5, 0.02, seed=int(seed or 0))
    registry = get_registry()
    name, options = VARIANTS.get(backend_name, (backend_name, None))
    backend = registry.create("solver backend", name, options) if options else \
        registry.create_backend(name)
    synthesiser = registry.create("synthesiser", "dstab-lmi", {"diagnose": False})
    start, cpu_start = time.perf_counter(), time.process_time()
    result = synthesiser.synthesise(Polytope(models=models), Specification(SPECIFICATION),
                                    backend)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    stages = []
    for stage in result.stages:
        margins = stage.certificate.margins if stage.certificate else {}
        stages.append({
            "stage": stage.name, "construction_s": stage.diagnostics["construction_time_s"],
            "setup_s": stage.solve.setup_time_s, "solve_s": stage.solve.solve_time_s,
            "status": stage.solve.status.value, "iterations": stage.solve.iterations,
            "unknowns": stage.diagnostics["unknowns"],
            "largest_block": max(stage.diagnostics["block_sizes"]),
            "margin": max(margins.values()) if margins else float("nan"),
            "certified": bool(stage.certificate and stage.certificate.feasible)})
    damping = result.diagnostics.get("vertex_min_damping_ratio", {})
    return {"case": case, "backend": backend_name if options else backend.name,
            "n": models[0].n_states,
            "status": result.status, "wall_s": wall, "cpu_s": cpu, "stages": stages,
            "vertex_min_damping": min(damping.values()) if damping else float("nan"),
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def spawn(case: str, backend: str, timeout: float) -> dict:
    command = [sys.executable, __file__, "--worker", case, backend]
    start = time.perf_counter()
    try:
        completed = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"case": case, "backend": backend, "status": f"timeout > {timeout:.0f} s",
                "wall_s": time.perf_counter() - start, "stages": []}
    lines = [line for line in completed.stdout.splitlines() if line.startswith("{")]
    if completed.returncode != 0 or not lines:
        tail = (completed.stderr or completed.stdout).strip().splitlines()[-1:] or ["?"]
        return {"case": case, "backend": backend, "status": f"crashed: {tail[0][:60]}",
                "wall_s": time.perf_counter() - start, "stages": []}
    return json.loads(lines[-1])


def median_run(case: str, backend: str, timeout: float, repeat: int) -> dict:
    """The run of median CPU time among ``repeat`` (stops at the first failed run)."""
    runs = []
    for _ in range(repeat):
        runs.append(spawn(case, backend, timeout))
        if not runs[-1]["stages"]:
            return runs[-1]
    runs.sort(key=lambda row: row["cpu_s"])
    row = dict(runs[len(runs) // 2])
    if repeat > 1:
        cpus = [r["cpu_s"] for r in runs]
        walls = sorted(r["wall_s"] for r in runs)
        row["spread"] = f"median of {repeat}: CPU {cpus[len(cpus) // 2]:.2f} s " \
                        f"(min {cpus[0]:.2f}, max {cpus[-1]:.2f}), wall " \
                        f"{walls[len(walls) // 2]:.2f} s (min {walls[0]:.2f}, max {walls[-1]:.2f})"
    return row


def print_table(rows):
    header = (f"{'case':>7} {'backend':>14} {'stage':>8} {'unknowns':>8} {'block':>5} "
              f"{'build s':>8} {'setup s':>8} {'solve s':>8} {'iter':>5} {'status':>19} "
              f"{'margin':>9} | {'wall s':>8} {'CPU s':>8} {'/4800 s':>8} {'peak MB':>8} "
              f"{'min zeta':>8}")
    print(header)
    print("-" * len(header))
    for row in rows:
        tail = (f"| {row['wall_s']:8.2f} {row.get('cpu_s', float('nan')):8.2f} "
                f"{row['wall_s'] / PAPER_SECONDS:8.2e} "
                f"{row.get('peak_rss_mb', float('nan')):8.0f} "
                f"{row.get('vertex_min_damping', float('nan')):8.4f}")
        if not row["stages"]:
            print(f"{row['case']:>7} {row['backend']:>14} {'-':>8} {'':>8} {'':>5} {'':>8} "
                  f"{'':>8} {'':>8} {'':>5} {row['status'][:19]:>19} {'':>9} {tail}")
        for k, stage in enumerate(row["stages"]):
            print(f"{row['case']:>7} {row['backend']:>14} {stage['stage']:>8} "
                  f"{stage['unknowns']:8d} {stage['largest_block']:5d} "
                  f"{stage['construction_s']:8.3f} {stage['setup_s']:8.3f} "
                  f"{stage['solve_s']:8.2f} {str(stage['iterations']):>5} "
                  f"{stage['status'][:19]:>19} {stage['margin']:9.2e} "
                  + (tail if k == len(row["stages"]) - 1 else "|"))
        if row["stages"]:
            print(f"{'':>7} {'':>14} design status: {row['status']}"
                  + (f"; {row['spread']}" if "spread" in row else ""))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--sizes", nargs="*", type=int, default=None)
    parser.add_argument("--backends", nargs="*", default=None)
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--seeds", nargs="*", type=int, default=[0],
                        help="seeds of the synthetic polytopes (case names 23, 23s1, ...)")
    parser.add_argument("--no-kundur", action="store_true", help="synthetic cases only")
    parser.add_argument("--worker", nargs=2, metavar=("CASE", "BACKEND"))
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(run_case(*args.worker)))
        return 0

    from tcscframe.registry import get_registry

    registry = get_registry()
    installed = [e.name for e in registry.entries["solver backend"].values() if e.available]
    auto = registry.create_backend("auto").name
    if args.quick:
        # SCS is left out of the quick run: it needs ~10^5 iterations (minutes) even at 10 states
        plan = [("10", b) for b in sorted(installed) if b != "scs"] + [("23", "auto")]
    else:
        sizes = args.sizes or [10, 23, 40, 80]
        backends = args.backends or [auto] + sorted(b for b in installed if b != auto)
        plan = ([("kundur", b) for b in backends] if "kundur-two-area" in
                registry.names("plant") and not args.no_kundur else [])
        plan += [(f"{n}s{seed}" if seed else str(n), b) for b in backends for n in sizes
                 for seed in args.seeds]
    print(f"backends installed: {', '.join(sorted(installed))}; auto = {auto}; "
          f"specification zeta >= {SPECIFICATION}; 5 vertices; timeout {args.timeout:.0f} s; "
          f"load average {os.getloadavg()[0]:.1f} (2 cores)")
    rows, given_up = [], set()
    for case, backend in plan:
        if backend in given_up and case != "kundur":
            rows.append({"case": case, "backend": backend, "status": "skipped (smaller n "
                         "timed out)", "wall_s": float("nan"), "stages": []})
            continue
        row = median_run(case, backend, args.timeout, max(1, args.repeat))
        if row["status"].startswith("timeout") and case != "kundur":
            given_up.add(backend)
        rows.append(row)
        print(f"  done {case} / {backend}: {row['status']} in {row['wall_s']:.1f} s",
              flush=True)
    print()
    print_table(rows)
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
