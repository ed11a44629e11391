"""Power flow, equilibrium and linearisation times of the Kundur plant.

Usage: ``python benchmarks/bench_kundur.py [--repeat 21]``. Prints medians per operating point
for both variants and both linearisers.
"""

from __future__ import annotations

import argparse
import statistics
import time

from tcscframe.registry import get_registry
from tcscframe.types import OperatingPoint

POINT = OperatingPoint("case-2", {"loads": {"L7": {"p": 1.1, "q": 1.1},
                                            "L9": {"p": 1.1, "q": 1.1}}})


def median_time(function, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=21)
    args = parser.parse_args(argv)
    registry = get_registry()
    print(f"{'variant':<8}{'states':>7}{'equilibrium (ms)':>18}{'analytic (ms)':>15}"
          f"{'central-difference (ms)':>25}{'ratio':>7}")
    for variant in ("design", "full"):
        plant = registry.create("plant", "kundur-two-area", {"variant": variant})
        eq = plant.equilibrium(POINT)
        t_eq = median_time(lambda: plant.equilibrium(POINT), args.repeat)
        analytic = registry.create("lineariser", "analytic")
        numeric = registry.create("lineariser", "central-difference")
        t_a = median_time(lambda: analytic.linearise(plant, eq), args.repeat)
        t_n = median_time(lambda: numeric.linearise(plant, eq), args.repeat)
        states = analytic.linearise(plant, eq).n_states
        print(f"{variant:<8}{states:>7}{1e3 * t_eq:>18.2f}{1e3 * t_a:>15.2f}{1e3 * t_n:>25.2f}"
              f"{t_n / t_a:>7.1f}")


if __name__ == "__main__":
    main()
