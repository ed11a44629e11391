"""Power flow, equilibrium and linearisation times of the Kundur plant.

Usage: ``python benchmarks/bench_kundur.py [--repeat 21] [--clock wall|cpu]``. Prints medians per operating point
for both variants and both linearisers, and of one call of ``f`` and of ``g`` at the
equilibrium (best of ``repeat`` batches of 500 calls: what a simulation calls thousands of
times).
"""

from __future__ import annotations

import argparse
import statistics
import time

from tcscframe.registry import get_registry
from tcscframe.types import OperatingPoint

POINT = OperatingPoint("case-2", {"loads": {"L7": {"p": 1.1, "q": 1.1},
                                            "L9": {"p": 1.1, "q": 1.1}}})


CLOCK = {"wall": time.perf_counter, "cpu": time.process_time}
clock = CLOCK["wall"]


def median_time(function, repeat):
    times = []
    for _ in range(repeat):
        start = clock()
        function()
        times.append(clock() - start)
    return statistics.median(times)


def call_time(function, repeat, calls=500):
    """Best time per call over ``repeat`` batches of ``calls`` calls (s)."""
    best = float("inf")
    for _ in range(repeat):
        start = clock()
        for _ in range(calls):
            function()
        best = min(best, (clock() - start) / calls)
    return best


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=21)
    parser.add_argument("--clock", choices=sorted(CLOCK), default="wall",
                        help="wall time, or the process's CPU time (less noisy on a shared "
                             "machine)")
    args = parser.parse_args(argv)
    global clock
    clock = CLOCK[args.clock]
    registry = get_registry()
    print(f"{'variant':<8}{'states':>7}{'equilibrium (ms)':>18}{'analytic (ms)':>15}"
          f"{'central-difference (ms)':>25}{'ratio':>7}{'f (us)':>9}{'g (us)':>9}")
    for variant in ("design", "full"):
        plant = registry.create("plant", "kundur-two-area", {"variant": variant})
        eq = plant.equilibrium(POINT)
        t_eq = median_time(lambda: plant.equilibrium(POINT), args.repeat)
        analytic = registry.create("lineariser", "analytic")
        numeric = registry.create("lineariser", "central-difference")
        t_a = median_time(lambda: analytic.linearise(plant, eq), args.repeat)
        t_n = median_time(lambda: numeric.linearise(plant, eq), args.repeat)
        states = analytic.linearise(plant, eq).n_states
        bound = plant.at(eq)
        t_f = call_time(lambda: bound.f(eq.x, eq.z, eq.u), args.repeat)
        t_g = call_time(lambda: bound.g(eq.x, eq.z, eq.u), args.repeat)
        print(f"{variant:<8}{states:>7}{1e3 * t_eq:>18.2f}{1e3 * t_a:>15.2f}{1e3 * t_n:>25.2f}"
              f"{t_n / t_a:>7.1f}{1e6 * t_f:>9.1f}{1e6 * t_g:>9.1f}")


if __name__ == "__main__":
    main()
