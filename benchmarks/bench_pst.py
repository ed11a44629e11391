"""Load flow, equilibrium, linearisation and eigenvalue times of PST-case plants (68-bus,
39-bus, Kundur in PST form) next to the Kundur plugin.

Usage: ``python benchmarks/bench_pst.py [--repeat 21] [--threads 1] [--clock cpu]``. Prints medians (ms)
per stage (``jacobians``: the plant's analytic Jacobians alone, part of ``analytic``, which
also eliminates the algebraic variables), the state count, and the ratio of the 68-bus model
to the Kundur plugin; the load (``uptime``) is printed first, since the 2 cores are shared.
``--threads`` caps the BLAS threads (threadpoolctl): on a loaded machine one thread keeps the
dense linear algebra from competing with itself, and ``--clock cpu`` times the process's CPU
(``time.process_time``) instead of the wall clock, which leaves out the time the process
waits for a core.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from tcscframe.registry import get_registry
from tcscframe.types import OperatingPoint

# The 68-bus small-signal variant: DC1 exciters with K_A = 30 on machines 1-9, no PSS.
DC1 = [[1, m, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.070, 5.2356, 0.910, 0.030, 1.0]
       for m in range(1, 10)]
PLANTS = {
    "68-bus (data16m)": ("pst-case", {"file": "data16m", "overrides": {"exc_con": DC1,
                                                                        "pss_con": []},
                                       "inputs": ["G9.Vref"], "outputs": ["G9.omega"]}),
    "39-bus (datane)": ("pst-case", {"file": "datane"}),
    "Kundur, PST form": ("pst-case", {"file": "kundur_plugin", "reference_machine": 3,
                                       "inputs": ["G1.Vref"]}),
    "Kundur plugin": ("kundur-two-area", {"variant": "full", "mechanical_input": "torque",
                                          "tcsc_compensation": 0.0, "washout": False}),
}


CLOCK = {"wall": time.perf_counter, "cpu": time.process_time}
clock = CLOCK["wall"]


def median_ms(function, repeat):
    times = []
    for _ in range(repeat):
        start = clock()
        function()
        times.append(clock() - start)
    return 1e3 * statistics.median(times)


def load_flow_call(plant):
    """The load-flow step alone (the plant's own solver, as equilibrium() calls it)."""
    if plant.name == "pst-case":
        from tcscframe_pst.network import solve_load_flow

        case = plant.case
        _, ybus = plant.network(np.ones(len(case.line["r"]), bool))
        b = case.bus
        return lambda: solve_load_flow(case, ybus, b["p_gen"], b["q_gen"].copy(), b["p_load"],
                                       b["q_load"])
    return lambda: plant._power_flow(*__import__("tcscframe_kundur.plant", fromlist=["x"])
                                     ._base_loads())


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=21)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--clock", choices=sorted(CLOCK), default="wall")
    args = parser.parse_args(argv)
    global clock
    clock = CLOCK[args.clock]
    if args.threads:
        from threadpoolctl import threadpool_limits

        threadpool_limits(args.threads)
    print("load:", os.getloadavg())
    registry = get_registry()
    analytic = registry.create("lineariser", "analytic")
    central = registry.create("lineariser", "central-difference")
    point = OperatingPoint("base")
    rows = {}
    header = (f"{'plant':<20}{'states':>7}{'load flow':>11}{'equilibrium':>13}"
              f"{'jacobians':>11}{'analytic':>10}{'eig':>8}{'total':>8}{'central-diff':>14}")
    print(header + f"   (ms, medians, {args.clock} clock)")
    for label, (name, params) in PLANTS.items():
        plant = registry.create("plant", name, params)
        eq = plant.equilibrium(point)
        model = analytic.linearise(plant, eq)
        t_lf = median_ms(load_flow_call(plant), args.repeat)
        t_eq = median_ms(lambda: plant.equilibrium(point), args.repeat)
        t_jac = median_ms(lambda: plant.jacobians(eq), args.repeat)
        t_lin = median_ms(lambda: analytic.linearise(plant, eq), args.repeat)
        t_eig = median_ms(lambda: np.linalg.eig(model.A), args.repeat)
        t_cd = median_ms(lambda: central.linearise(plant, eq), max(3, args.repeat // 5))
        total = t_eq + t_lin + t_eig
        rows[label] = total
        print(f"{label:<20}{model.n_states:>7}{t_lf:>11.2f}{t_eq:>13.2f}{t_jac:>11.2f}"
              f"{t_lin:>10.2f}{t_eig:>8.2f}{total:>8.2f}{t_cd:>14.1f}")
    ratio = rows["68-bus (data16m)"] / rows["Kundur plugin"]
    print(f"equilibrium + linearisation + eigenvalues, 68-bus / Kundur plugin: {ratio:.1f}x")
    print("load:", os.getloadavg())


if __name__ == "__main__":
    main()
