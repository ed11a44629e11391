"""Per-block cost of the exciter, stabiliser and governor blocks of tcscframe.grid.components:
``initialise``, ``f`` and ``jacobians`` (the dual-number chain) for one block of each model
(the parameter sets of ``tests/core/test_grid_controls.py``), and what the controls of a
68-machine system cost in them: each machine with an ESST3A, a PSS2A and an IEEEG1 (21 states
a machine, 1428 in all), or with an IEEEX1, an IEEEST and a TGOV1 (14 a machine, 952).

Usage: ``python benchmarks/bench_controls.py [--repeat 51]``. Prints the load (``uptime``)
first, then per model its state count and the median time (microseconds) of each call; then
the time of one Jacobian evaluation of every block of the two 68-machine sets. The numbers
are for the shared machine: compare them within one run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "core"))
from test_grid_controls import ALL, MACHINE, steady  # noqa: E402  (the tests' parameter sets)


def median_us(function, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return 1e6 * statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=51)
    args = parser.parse_args(argv)
    print(f"load average (1, 5, 15 min): {os.getloadavg()}")
    print(f"{'model':10s} {'states':>6s} {'initialise':>11s} {'f':>8s} {'jacobians':>10s}  (us)")
    cost = {}
    for key in sorted(ALL):
        block = ALL[key]
        x0, u0, _ = steady(block)
        t_init = median_us(lambda: block.initialise(MACHINE), args.repeat)
        t_f = median_us(lambda: block.f(x0, u0), args.repeat)
        t_j = median_us(lambda: block.jacobians(x0, u0), args.repeat)
        cost[key] = (len(block.states), t_init, t_f, t_j)
        print(f"{key:10s} {len(block.states):6d} {t_init:11.1f} {t_f:8.1f} {t_j:10.1f}")
    for combination in (("ESST3A", "PSS2A", "IEEEG1"), ("IEEEX1", "IEEEST", "TGOV1")):
        states = 68 * sum(cost[k][0] for k in combination)
        blocks = [(ALL[k], *steady(ALL[k])[:2]) for k in combination] * 68
        start = time.perf_counter()
        for block, x0, u0 in blocks:
            block.jacobians(x0, u0)
        elapsed = 1e3 * (time.perf_counter() - start)
        print(f"68 x {' + '.join(combination)}: {states} control states, Jacobians of all "
              f"{len(blocks)} blocks in {elapsed:.1f} ms; initialise all: "
              f"{68 * sum(cost[k][1] for k in combination) / 1e3:.1f} ms (from the medians)")


if __name__ == "__main__":
    main()
