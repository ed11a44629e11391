"""Load-flow times of the network library (tcscframe.grid) on the 39-bus and 68-bus PST cases
and MATPOWER's case39, case118 and case300, next to PYPOWER's Newton-Raphson on the same
MATPOWER cases; then the matpower-case plant (classical machines) per stage: load flow and
equilibrium, analytic linearisation, eigenvalues, with its state count and peak memory.

Usage: ``python benchmarks/bench_grid.py [--repeat 21]``. Prints, per case, the bus count,
the Newton iterations, the median time (ms) of the library's sparse and dense solves and of
PYPOWER's ``runpf``, and the ratio PYPOWER / library (sparse); the load (``uptime``) first,
since the machine's cores are shared. Every solve starts from the case's stored voltages.
BLAS runs on one thread (threadpoolctl), as in a run: on a shared machine a threaded dense
solve of a 130-unknown Jacobian is slower than the serial one.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from tcscframe import grid


def median_ms(function, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def pst_problem(name):
    """(ybus, solve arguments) of a PST case as the pst-case plant solves it."""
    from tcscframe_pst.case import load_case
    from tcscframe_pst.network import admittance_matrix, bus_types
    from tcscframe_pst.params import Overrides

    case = load_case(name, Overrides(ignore_tables=["tg_con", "lmod_con", "rlmod_con"]))
    b = case.bus
    ybus = admittance_matrix(case, np.ones(len(case.line["r"]), bool))
    voltage = b["voltage"] * np.exp(1j * np.deg2rad(b["angle"]))
    voltage = np.where(np.abs(voltage) > 0, voltage, 1.0)
    return ybus, (bus_types(case), b["p_gen"] + 1j * b["q_gen"],
                  b["p_load"] + 1j * b["q_load"], voltage)


def matpower_problem(name, folder):
    from pypower import api

    ppc = getattr(api, name)()
    path = grid.write_matpower(Path(folder) / f"{name}.m", name, ppc["baseMVA"], ppc["bus"],
                               ppc["gen"], ppc["branch"])
    network = grid.matpower_network(grid.read_matpower(path))
    return (network.admittance_matrix(),
            (network.bus_type, network.generation, network.load,
             (network.magnitude, network.angle))), ppc


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=21)
    args = parser.parse_args(argv)
    with threadpool_limits(1):
        run(args)


def run(args):
    print(f"load: {os.getloadavg()[0]:.2f} (1-min average), repeat {args.repeat}")
    print(f"{'case':22s} {'buses':>5s} {'iter':>4s} {'sparse ms':>10s} {'dense ms':>9s} "
          f"{'PYPOWER ms':>11s} {'PYPOWER/sparse':>15s}")
    with tempfile.TemporaryDirectory() as folder:
        cases = [("39-bus PST (datane)", pst_problem("datane"), None),
                 ("68-bus PST (data16m)", pst_problem("data16m"), None)]
        for name in ("case39", "case118", "case300"):
            problem, ppc = matpower_problem(name, folder)
            cases.append((f"MATPOWER {name}", problem, ppc))
        for label, (ybus, arguments), ppc in cases:
            sparse, dense = sp.csr_matrix(ybus), np.asarray(sp.csr_matrix(ybus).todense())
            flow = grid.solve_load_flow(sparse, *arguments)
            t_sparse = median_ms(lambda: grid.solve_load_flow(sparse, *arguments), args.repeat)
            t_dense = median_ms(lambda: grid.solve_load_flow(dense, *arguments), args.repeat)
            t_pypower = float("nan")
            if ppc is not None:
                from pypower.api import ppoption, runpf

                options = ppoption(VERBOSE=0, OUT_ALL=0, PF_TOL=1e-10)
                t_pypower = median_ms(lambda: runpf(ppc, options), args.repeat)
            print(f"{label:22s} {sparse.shape[0]:5d} {flow.iterations:4d} {t_sparse:10.2f} "
                  f"{t_dense:9.2f} {t_pypower:11.2f} {t_pypower / t_sparse:15.2f}")
        plant_stages(args, folder)


def plant_stages(args, folder):
    """The matpower-case plant on case14, case39 and case118 (written as .m): median ms per
    stage and the peak memory (tracemalloc) of one pass through the three."""
    import tracemalloc

    from pypower import api

    from tcscframe.registry import get_registry
    from tcscframe.types import OperatingPoint

    registry = get_registry()
    lineariser = registry.create("lineariser", "analytic")
    print(f"\n{'matpower-case plant':22s} {'states':>6s} {'equilibrium ms':>15s} "
          f"{'linearise ms':>13s} {'eigenvalues ms':>15s} {'total ms':>9s} {'peak MB':>8s}")
    for name in ("case14", "case39", "case118"):
        ppc = getattr(api, name)()
        path = grid.write_matpower(Path(folder) / f"plant_{name}.m", name, ppc["baseMVA"],
                                   ppc["bus"], ppc["gen"], ppc["branch"])
        plant = registry.create("plant", "matpower-case", {"file": str(path)})
        point = OperatingPoint("base")
        eq = plant.equilibrium(point)
        model = lineariser.linearise(plant, eq)
        t_eq = median_ms(lambda: plant.equilibrium(point), args.repeat)
        t_lin = median_ms(lambda: lineariser.linearise(plant, eq), args.repeat)
        t_eig = median_ms(lambda: np.linalg.eigvals(model.A), args.repeat)
        tracemalloc.start()
        np.linalg.eigvals(lineariser.linearise(plant, plant.equilibrium(point)).A)
        peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
        tracemalloc.stop()
        print(f"{name:22s} {model.A.shape[0]:6d} {t_eq:15.2f} {t_lin:13.2f} {t_eig:15.2f} "
              f"{t_eq + t_lin + t_eig:9.2f} {peak:8.2f}")


if __name__ == "__main__":
    main()
