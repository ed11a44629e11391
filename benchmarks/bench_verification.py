"""CPU time of the verification LMIs of the paper case (quadratic D-stability, ipm backend).

One command::

    python benchmarks/bench_verification.py [--repeat 3] [--backend ipm] [--save loops.pkl]
                                            [--load loops.pkl]

Runs the paper case (``cases/kundur-tcsc-2007.yaml``) once for its controllers (full order
and the two reductions), forms their closed loops on the 5 design vertices (46 and 27 states),
then solves the verification LMI of each
(:func:`tcscframe.analysis.verification.quadratic_d_stability` with ``method="balanced"``: the
dense LMI in balanced coordinates, :func:`tcscframe.analysis.certificates.quadratic_certificate`)
``--repeat`` times and prints per LMI the median CPU time (``time.process_time``, all threads) and wall time, the solver's
iterations and status, the best margin ``t*`` and the verdict. ``--save`` keeps the closed
loops (pickle) so that a later ``--load`` skips the pipeline run. The load average is printed
at the start and at the end: the machine is shared.
"""

from __future__ import annotations

import argparse
import os
import pickle
import statistics
import sys
import time
from pathlib import Path

CASE = Path(__file__).resolve().parents[1] / "cases" / "kundur-tcsc-2007.yaml"


def collect_loops(case: Path):
    """``[(closed_loops, specification)]``: every controller of a run of ``case`` on the
    vertices of its uncertainty set, as :func:`tcscframe.analysis.verification.verify` forms
    them (built here, not recorded from the run: the run may verify in forked workers or reuse
    the design's certificate instead of solving the LMI)."""
    from tcscframe.lti.loops import closed_loop
    from tcscframe.pipeline import Pipeline
    from tcscframe.schema import load_experiment

    pipeline = Pipeline(load_experiment(case))
    state = pipeline.run()
    vertices = tuple(state.uncertainty.uncertainty.vertices())
    return [([closed_loop(v, controller) for v in vertices], state.specification)
            for controller in state.controllers().values()]


def time_one(closed_loops, specification, backend, repeat: int) -> dict:
    from tcscframe.analysis.verification import quadratic_d_stability

    cpu, wall, certificate = [], [], None
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        certificate = quadratic_d_stability(closed_loops, specification, backend,
                                            method="balanced")
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    report = certificate.solve
    best = certificate.message.rpartition("best margin reached ")[2].split(" ")[0]
    return {"states": closed_loops[0].n_states, "vertices": len(closed_loops),
            "cpu_s": statistics.median(cpu), "wall_s": statistics.median(wall),
            "cpu_range": (min(cpu), max(cpu)), "iterations": report.iterations,
            "status": report.status.value, "best_margin": best,
            "certified": certificate.feasible}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default=str(CASE))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--backend", default="ipm")
    parser.add_argument("--save", help="pickle the collected closed loops here")
    parser.add_argument("--load", help="read closed loops pickled by --save")
    args = parser.parse_args(argv)
    from tcscframe.types import LinearModel

    print(f"load average at the start {os.getloadavg()[0]:.2f} (2 cores); "
          f"backend {args.backend}; repeats {args.repeat}", flush=True)
    if args.load:
        with open(args.load, "rb") as handle:
            calls = [([LinearModel(*matrices, name=name) for name, *matrices in loops],
                      specification) for loops, specification in pickle.load(handle)]
    else:
        calls = collect_loops(Path(args.case))
        if args.save:  # plain arrays: a LinearModel's signal mappings do not pickle
            with open(args.save, "wb") as handle:
                pickle.dump([([(m.name, m.A, m.B, m.C, m.D) for m in loops], specification)
                             for loops, specification in calls], handle)
    print(f"{'LMI':>4} {'states':>6} {'vertices':>8} {'CPU s':>7} {'(min-max)':>13} "
          f"{'wall s':>7} {'iter':>5} {'status':>18} {'t*':>10} {'certified':>9}")
    total = 0.0
    for k, (loops, specification) in enumerate(calls, 1):
        row = time_one(loops, specification, args.backend, args.repeat)
        total += row["cpu_s"]
        low, high = row["cpu_range"]
        print(f"{k:>4} {row['states']:>6} {row['vertices']:>8} {row['cpu_s']:7.2f} "
              f"{f'{low:.2f}-{high:.2f}':>13} {row['wall_s']:7.2f} {str(row['iterations']):>5} "
              f"{row['status']:>18} {row['best_margin']:>10} {str(row['certified']):>9}",
              flush=True)
    print(f"total CPU (medians) {total:.2f} s; load average at the end "
          f"{os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
