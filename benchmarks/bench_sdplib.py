"""Solvers on SDPLIB (or a seeded set of its classes), posed through cvxpy, against the optima.

Usage::

    python benchmarks/bench_sdplib.py [--dir DIR | --sized [NAME ...]] [--max-size M]
                                      [--repeat 3] [--solvers ipm clarabel ...]
                                      [--time-limit 120] [--clock cpu]

``--dir``: a directory of SDPLIB ``.dat-s`` files (not shipped; SDPLIB 1.2, Borchers,
Optimization Methods and Software 11, 1999): every file present whose name is in
:data:`PUBLISHED` is read by :func:`tcscframe.testing.sdpa.read_sdpa`, posed as SDPA's primal
in cvxpy and solved by each solver; its reference is SDPLIB's published optimal value. Without
``--dir``: the seeded set :func:`tcscframe.testing.sdp_library.generated_library` (control,
H-infinity, truss, theta, max-cut), written to SDPA files and read back; its references come
from a second method or, where none exists, from Clarabel on the dual formulation or, where
that is not optimal (the SDPLIB-like control problems), the lowest value of a solver's point
that is feasible by eigenvalues (marked ``~``: an upper bound on the optimum).
``--sized``: stand-ins at SDPLIB's own sizes (:func:`tcscframe.testing.sdp_library.
sdplib_sized_library`: control1-11 by SDPLIB's construction, mcp, gpp, theta, multi-load
truss, hinf-sized bounded-real LMIs; all, or those named), references from their second
method where one exists (hinf), else the lowest value of a solver's point feasible by
eigenvalues (``~``; no dual formulation solved: at these sizes it would cost more than the
solves). ``--max-size``: skip problems with more than ``M`` unknowns (SDPLIB's ``m``).

Solvers (those installed): ``ipm``, Clarabel and SCS at their tcscframe backend defaults
(``ipm``: gap target 1e-7 with a fallback at 1e-5; ``ipm-loose``: abstol = reltol 1e-5);
CVXOPT (GPL extra) at the backend's defaults (``cvxopt``: abstol = reltol 1e-5, feastol 1e-6)
and at CVXOPT's own (``cvxopt-lib``: 1e-7, 1e-6, 1e-7); SDPA (GPL extra, ``sdpa``). Each is
called through the solver plugin's cvxpy adapter (``solve_cvxpy``) on a fresh cvxpy problem; the
time is the wall time of that call (cvxpy's canonicalisation included, as a user of cvxpy
pays it), the median of ``--repeat`` solves after an untimed warm-up; ``--clock cpu`` measures
the process's CPU time instead (steadier on a loaded machine).

Per problem and solver: status, objective, relative error ``|v - v*| / |v*|`` and time. A
control-class answer *meets* the target when it is ``optimal`` within 1e-6 relative or, where
the published value has fewer digits, within half a unit of its last digit. Totals: answers
``optimal``, targets met, time; and the ratio of ``ipm``'s total time to each other solver's
on the problems both answer ``optimal``.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import tempfile
import time
import warnings
from decimal import Decimal

import numpy as np
from pathlib import Path

from tcscframe.testing.sdp_library import generated_library, sdplib_sized_library
from tcscframe.registry import get_registry
from tcscframe_solvers.cvxpy_adapter import solve_cvxpy
from tcscframe.testing.sdpa import (SdpaFormatError, read_sdpa, sdpa_dual_to_cvxpy,
                                    sdpa_to_cvxpy, write_sdpa)


def solve_with_backend(problem, backend: str, options=None):
    """Solve the cvxpy ``problem`` in place with the registered backend ``backend``."""
    return solve_cvxpy(problem, get_registry().create_backend(backend, options))

#: SDPLIB 1.2's optimal objective values in SDPA's convention (the value of ``min c^T x``), as
#: published in its README (Borchers 1999, table "Optimal Objective Value"; the file is named
#: equalG11 where the table misspells it). Strings: their digits say how precise they are.
PUBLISHED = {
    "arch0": "5.66517e-01", "arch2": "6.71515e-01", "arch4": "9.726274e-01",
    "arch8": "7.05698e+00",
    "control1": "1.778463e+01", "control2": "8.300000e+00", "control3": "1.363327e+01",
    "control4": "1.979423e+01", "control5": "1.68836e+01", "control6": "3.73044e+01",
    "control7": "2.06251e+01", "control8": "2.0286e+01", "control9": "1.46754e+01",
    "control10": "3.8533e+01", "control11": "3.1959e+01",
    "equalG11": "6.291553e+02", "equalG51": "4.005601e+03",
    "gpp100": "-4.49435e+01", "gpp124-1": "-7.3431e+00", "gpp124-2": "-4.68623e+01",
    "gpp124-3": "-1.53014e+02", "gpp124-4": "-4.1899e+02", "gpp250-1": "-1.5445e+01",
    "gpp250-2": "-8.1869e+01", "gpp250-3": "-3.035e+02", "gpp250-4": "-7.473e+02",
    "gpp500-1": "-2.53e+01", "gpp500-2": "-1.5606e+02", "gpp500-3": "-5.1302e+02",
    "gpp500-4": "-1.56702e+03",
    "hinf1": "2.0326e+00", "hinf2": "1.0967e+01", "hinf3": "5.69e+01", "hinf4": "2.74764e+02",
    "hinf5": "3.63e+02", "hinf6": "4.490e+02", "hinf7": "3.91e+02", "hinf8": "1.16e+02",
    "hinf9": "2.3625e+02", "hinf10": "1.09e+02", "hinf11": "6.59e+01", "hinf12": "2e-1",
    "hinf13": "4.6e+01", "hinf14": "1.30e+01", "hinf15": "2.5e+01",
    "maxG11": "6.291648e+02", "maxG32": "1.567640e+03", "maxG51": "4.003809e+03",
    "maxG55": "9.999210e+03", "maxG60": "1.522227e+04",
    "mcp100": "2.261574e+02", "mcp124-1": "1.419905e+02", "mcp124-2": "2.698802e+02",
    "mcp124-3": "4.677501e+02", "mcp124-4": "8.644119e+02", "mcp250-1": "3.172643e+02",
    "mcp250-2": "5.319301e+02", "mcp250-3": "9.811726e+02", "mcp250-4": "1.681960e+03",
    "mcp500-1": "5.981485e+02", "mcp500-2": "1.070057e+03", "mcp500-3": "1.847970e+03",
    "mcp500-4": "3.566738e+03",
    "qap5": "-4.360e+02", "qap6": "-3.8144e+02", "qap7": "-4.25e+02", "qap8": "-7.57e+02",
    "qap9": "-1.410e+03", "qap10": "-1.093e+01",
    "qpG11": "2.448659e+03", "qpG51": "1.181000e+03", "ss30": "2.02395e+01",
    "theta1": "2.300000e+01", "theta2": "3.287917e+01", "theta3": "4.216698e+01",
    "theta4": "5.032122e+01", "theta5": "5.723231e+01", "theta6": "6.347709e+01",
    "thetaG11": "4.000000e+02", "thetaG51": "3.49000e+02",
    "truss1": "-8.999996e+00", "truss2": "-1.233804e+02", "truss3": "-9.109996e+00",
    "truss4": "-9.009996e+00", "truss5": "-1.326357e+02", "truss6": "-9.01001e+02",
    "truss7": "-9.00001e+02", "truss8": "-1.331146e+02",
}
#: SDPLIB's infeasible problems (SDPA's primal infeasible: ``infp``; dual: ``infd``).
INFEASIBLE = {"infp1": "infeasible", "infp2": "infeasible", "infd1": "unbounded",
              "infd2": "unbounded"}

#: label -> (backend, options); ipm also with the gap tolerance of 1e-5 alone (its fallback,
#: which lets an answer be up to about that far from the optimum); CVXOPT at the backend's
#: defaults and its own.
SOLVERS = {
    "ipm": ("ipm", None), "ipm-loose": ("ipm", {"abstol": 1e-5, "reltol": 1e-5}),
    "clarabel": ("clarabel", None), "scs": ("scs", None),
    "cvxopt": ("cvxopt", None),
    "cvxopt-lib": ("cvxopt", {"abstol": 1e-7, "reltol": 1e-6, "feastol": 1e-7}),
    "sdpa": ("sdpa", None),
}
REQUIRES = {"cvxopt": "cvxopt", "cvxopt-lib": "cvxopt", "sdpa": "sdpap"}
TARGET = 1e-6


def half_unit(published: str) -> float:
    """Half a unit in the last digit of a published value, relative to it."""
    value = Decimal(published)
    return float(Decimal(5).scaleb(value.as_tuple().exponent - 1) / abs(value))


def library_problems(directory, max_size):
    """``[(name, kind, data, reference, tolerance)]`` of the SDPLIB files present."""
    out = []
    for path in sorted(Path(directory).glob("*.dat-s")):
        name = path.name[:-len(".dat-s")]
        if name not in PUBLISHED and name not in INFEASIBLE:
            print(f"skipped {path.name}: not an SDPLIB 1.2 problem", file=sys.stderr)
            continue
        try:
            data = read_sdpa(path)
        except SdpaFormatError as error:
            print(f"skipped {error}", file=sys.stderr)
            continue
        if max_size is not None and data.m > max_size:
            continue
        kind = name.rstrip("0123456789-")
        if name in INFEASIBLE:
            out.append((name, kind, data, INFEASIBLE[name], None))
        else:
            published = PUBLISHED[name]
            out.append((name, kind, data, float(published),
                        max(TARGET, half_unit(published))))
    return out


def generated_problems(max_size, scale, sized=None):
    """The seeded set (or the SDPLIB-sized one: ``sized`` a list of names, empty for all),
    through SDPA files; references without a second method from Clarabel on the dual
    formulation (not for the SDPLIB-sized set)."""
    out = []
    items = (generated_library(scale) if sized is None else
             sdplib_sized_library(sized or None, max_size))
    with tempfile.TemporaryDirectory() as directory:
        for item in items:
            if max_size is not None and item.problem.m > max_size:
                continue
            data = read_sdpa(write_sdpa(item.problem, Path(directory) / f"{item.name}.dat-s"))
            reference = item.reference
            if reference is None and sized is None:
                dual, _Y = sdpa_dual_to_cvxpy(data)
                report = solve_with_backend(dual, "clarabel")
                reference = float(dual.value) if report.status.value == "optimal" else None
            out.append((item.name, item.kind, data, reference, TARGET))
    return out


#: ``--clock``: wall time, or the process's CPU time (steadier on a loaded machine; every
#: backend here runs its BLAS on one thread, the tcscframe default).
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
clock = CLOCKS["wall"]


def solve(label, data, time_limit):
    """``(status, value, seconds, x)`` of one solve on a freshly posed problem."""
    backend, options = SOLVERS[label]
    options = dict(options or {})
    if time_limit and backend in ("ipm", "clarabel", "scs"):
        options["max_wall_time"] = time_limit
    problem, x = sdpa_to_cvxpy(data)
    start = clock()
    report = solve_with_backend(problem, backend, options)
    elapsed = clock() - start
    value = problem.value if report.status.solved and problem.value is not None else None
    return report.status.value, value, elapsed, None if value is None else x.value


def _relative(value, reference):
    return abs(value - reference) / abs(reference) if reference else abs(value)


def best_feasible_value(data, answers, points):
    """Where no second method gives the optimum: the lowest value of a solver's point that is
    feasible by eigenvalues (``>= -1e-9`` relative to the data), an upper bound on the
    optimum (the errors against it are one-sided: how much worse than the best point found)."""
    scale = max(1.0, float(np.abs(data.value).max(initial=0.0)))
    values = [answers[label][1] for label, x in points.items()
              if x is not None and data.min_eigenvalue(x) >= -1e-9 * scale]
    return float(min(values)) if values else None


def run_table(problems, labels, repeat, time_limit):
    """Solve every problem with every solver, printing a row per problem; returns
    ``{(problem, label): (kind, status, value, error, seconds, meets)}``."""
    results = {}
    print(f"{'problem':20s} {'m':>5s} {'reference':>13s}  " +
          "  ".join(f"{label + ': status, value, rel. err, s':>50s}" for label in labels))
    for name, kind, data, reference, tolerance in problems:
        answers, points = {}, {}
        runs = {label: [] for label in labels}
        for _ in range(repeat):  # alternating: every solver once per round
            for label in labels:
                runs[label].append(solve(label, data, time_limit))
        for label in labels:
            answers[label] = (*runs[label][-1][:2],
                              statistics.median(run[2] for run in runs[label]))
            points[label] = runs[label][-1][3]
        if reference is None:
            reference = best_feasible_value(data, answers, points)
            name = name + " ~"
        row = f"{name:20s} {data.m:5d} {reference!s:>13.13s}  "
        for label in labels:
            status, value, seconds = answers[label]
            error = (_relative(value, reference)
                     if value is not None and isinstance(reference, float) else None)
            meets = (status == reference if isinstance(reference, str) else
                     status == "optimal" and error is not None and error <= tolerance)
            results[name.removesuffix(" ~"), label] = (kind, status, value, error, seconds,
                                                       meets)
            shown = "-" if value is None else f"{value:.9g}"
            shown_error = "-" if error is None else f"{error:.1e}"
            row += (f"{status:>18s} {shown:>14s} {shown_error:>7s} {seconds:7.3f}"
                    f"{'' if meets else '*'}  ")
        print(row)
    return results


def print_summary(problems, labels, results):
    """Totals per solver and each ipm variant's time ratio to every other solver."""
    print("\n* target missed: not optimal within max(1e-6, half a unit of the published "
          "value's last digit) relative (infeasible problems: not the expected status); ~ "
          "reference: the best value of a solver's point feasible by eigenvalues\n")
    for label in labels:
        mine = [results[p[0], label] for p in problems]
        control = [r for r in mine if r[0] == "control"]
        print(f"{label:11s} optimal {sum(r[1] == 'optimal' for r in mine):3d}/{len(mine)}, "
              f"target met {sum(r[5] for r in mine):3d}/{len(mine)} (control "
              f"{sum(r[5] for r in control)}/{len(control)}), "
              f"total {sum(r[4] for r in mine):8.3f} s")
    for ours in (label for label in labels if label.startswith("ipm")):
        for label in (label for label in labels if not label.startswith("ipm")):
            both = [p[0] for p in problems if results[p[0], ours][1] == "optimal"
                    and results[p[0], label][1] == "optimal"]
            if both:
                mine = sum(results[n, ours][4] for n in both)
                theirs = sum(results[n, label][4] for n in both)
                print(f"{ours}/{label}: {mine / theirs:.2f} ({mine:.3f} s / {theirs:.3f} s on "
                      f"the {len(both)} problems both answer optimal)")


def print_families(problems, labels, results):
    """Per family: problems, their sizes, each solver's total time and answers optimal, and
    ``ipm``'s time over each other's on the problems both answer ``optimal``, with the largest
    relative difference of their values there."""
    print()
    for kind in dict.fromkeys(p[1] for p in problems):
        names = [p[0] for p in problems if p[1] == kind]
        sizes = [p[2].m for p in problems if p[1] == kind]
        blocks = max(max(abs(k) for k in p[2].block_sizes) for p in problems if p[1] == kind)
        row = (f"{kind:8s} {len(names):2d} problems, m {min(sizes)}-{max(sizes)}, blocks up "
               f"to {blocks}:")
        for label in labels:
            row += (f"  {label} {sum(results[n, label][4] for n in names):.3f} s "
                    f"({sum(results[n, label][1] == 'optimal' for n in names)} optimal)")
        print(row)
        for label in (label for label in labels if label != "ipm" and "ipm" in labels):
            both = [n for n in names if results[n, "ipm"][1] == "optimal"
                    and results[n, label][1] == "optimal"]
            if both:
                mine = sum(results[n, "ipm"][4] for n in both)
                theirs = sum(results[n, label][4] for n in both)
                apart = max(_relative(results[n, "ipm"][2], results[n, label][2])
                            for n in both)
                print(f"         ipm/{label}: {mine / theirs:.2f} on {len(both)} "
                      f"({mine:.3f} s / {theirs:.3f} s); values at most {apart:.1e} "
                      f"apart (relative)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dir", type=Path, help="directory of SDPLIB .dat-s files")
    parser.add_argument("--sized", nargs="*", default=None, metavar="NAME",
                        help="stand-ins at SDPLIB's sizes (all, or the names given)")
    parser.add_argument("--max-size", type=int, help="largest number of unknowns m")
    parser.add_argument("--repeat", type=int, default=3, help="timed solves (median)")
    parser.add_argument("--scale", type=int, default=1, help="size of the generated set")
    parser.add_argument("--time-limit", type=float, default=120.0,
                        help="seconds per solve for ipm, Clarabel, SCS (0: none)")
    parser.add_argument("--solvers", nargs="+", choices=list(SOLVERS), default=None)
    parser.add_argument("--clock", choices=list(CLOCKS), default="wall",
                        help="time measured: wall or the process's CPU time")
    args = parser.parse_args(argv)
    global clock
    clock = CLOCKS[args.clock]
    warnings.simplefilter("ignore")
    labels = [label for label in (args.solvers or SOLVERS)
              if importlib.util.find_spec(REQUIRES.get(label, "cvxpy")) is not None]
    problems = (library_problems(args.dir, args.max_size) if args.dir else
                generated_problems(args.max_size, args.scale, args.sized))
    if not problems:
        parser.error("no problem to solve")
    smallest = min(problems, key=lambda p: p[2].m)[2]
    for label in labels:  # untimed: imports and first-call costs
        solve(label, smallest, args.time_limit)

    results = run_table(problems, labels, args.repeat, args.time_limit)
    print_summary(problems, labels, results)
    print_families(problems, labels, results)


if __name__ == "__main__":
    main()
