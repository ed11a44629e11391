"""Scaling of robustness maps per executor: per-point cost and parallel efficiency.

A map of N operating points of the Kundur two-area system (the full four-machine model, 29
states; loads L7 and L9 over +-15 %) costs, per point, one equilibrium (power flow and machine
initialisation), one analytic linearisation and the eigenvalues of the open loop. The points are
cut into chunks (4 per worker) and run on each executor; the executor's start-up (spawning
workers, a Dask LocalCluster) is timed separately.

    python benchmarks/bench_maps.py                       # 10^2, 10^3, 10^4 points
    python benchmarks/bench_maps.py --points 100 1000 --executors inprocess process

Parallel efficiency = T(inprocess) / (workers x T(executor)): 1 is perfect; on a machine that
other jobs share, the load average (printed) bounds what is attainable.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

from tcscframe.pipeline import Pipeline
from tcscframe.schema import validate_experiment
from tcscframe.run.executors import make_executor
from tcscframe.run.maps import run_map
from tcscframe.types import Specification


def experiment(side: int) -> dict:
    axis = {"from": 0.85, "to": 1.15, "num": side, "unset": 1.0}
    return {
        "name": f"bench-map-{side}x{side}",
        "plant": {"name": "kundur-two-area", "parameters": {"variant": "full"}},
        "lineariser": {"name": "analytic"},
        "operating_points": [{"name": "base"}],
        "uncertainty": {"name": "polytope"},
        "maps": [{"name": "loads", "grid": {
            "L7": {"set": ["loads.L7.p", "loads.L7.q"], **axis},
            "L9": {"set": ["loads.L9.p", "loads.L9.q"], **axis}}}],
    }


def measure(executor, side: int) -> dict:
    """The map record of a ``side x side`` map on ``executor``."""
    pipeline = Pipeline(validate_experiment(experiment(side), {}, Path("bench_maps.yaml")))
    pipeline.design_models()  # the base point, as the pipeline's linearise stage does
    # the experiment has no specification: the usual 5 % for the map's share meeting it
    record = run_map(pipeline.context, pipeline.experiment.maps[0], {}, Specification(0.05),
                     executor)
    return record.as_dict()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, nargs="+", default=[100, 1000, 10000])
    parser.add_argument("--executors", nargs="+", default=["inprocess", "process", "dask"])
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}; "
          f"{os.cpu_count()} CPUs; {args.workers} workers for process and dask")
    times: dict[tuple[str, int], float] = {}
    rows = []
    for name in args.executors:
        t0 = time.perf_counter()
        executor = make_executor(name, args.workers)
        startup = time.perf_counter() - t0
        try:
            measure(executor, 4)  # warm the workers (imports, plugin discovery)
            for n in args.points:
                side = round(math.sqrt(n))
                record = measure(executor, side)
                times[(name, side * side)] = record["wall_time_s"]
                rows.append((name, executor.workers, startup, side * side, record["wall_time_s"]))
        finally:
            executor.close()
    print(f"\n{'executor':<10} {'workers':>7} {'start-up (s)':>12} {'points':>7} "
          f"{'wall (s)':>9} {'per point (ms)':>14} {'efficiency':>10}")
    for name, workers, startup, n, wall in rows:
        serial = times.get(("inprocess", n))
        efficiency = f"{serial / (workers * wall):.2f}" if serial else "-"
        print(f"{name:<10} {workers:>7} {startup:>12.2f} {n:>7} {wall:>9.2f} "
              f"{1000 * wall / n:>14.2f} {efficiency:>10}")
    print(f"\nload average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
