"""``ipm`` on the paper's LMIs as the project calls it: time, iterations, status, verdict.

Usage::

    python benchmarks/bench_cone_contract.py [--repeat 3] [--verification-repeat 1]
                                             [--save loops.pkl | --load loops.pkl]

The LMIs of the paper case (``cases/kundur-tcsc-2007.yaml``), each solved by the ``ipm``
backend through ``solve_lmi`` (since the conic contract: the LMI's
:class:`tcscframe.lmi.cone.ConeProgram` through :meth:`SolverBackend.solve`), with early
termination (the default) and without it (``full``: run to the tolerances):

- the design's stage 1 and stage 2 (``dstab-lmi`` on the five 23-state vertices);
- the verification LMIs (quadratic D-stability, balanced dense form) of the run's
  controllers on the five vertices: 46 and 27 closed-loop states (``--save``/``--load`` keep
  the closed loops, as plain matrices, so that two versions of the code solve the same
  LMIs).

Printed per LMI and setting: median CPU (``time.process_time``) and wall seconds over
``--repeat`` (``--verification-repeat`` for the verification LMIs, minutes each when run to
the tolerances), iterations, statuses, the verdict, and for the full solves the best margin
reached (``t*``, the objective of the best-margin problem; at an early stop the objective at
the accepted point; ``-`` for a feasibility problem).
The script imports nothing from its folder but ``paper_polytope`` and ``bench_verification``
and changes no import path beyond its own folder, so that it can run against another
checkout of the code (``PYTHONPATH=<checkout>:<checkout>/plugins``) for a before/after.
"""

from __future__ import annotations

import argparse
import os
import pickle
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

SETTINGS = (("early", True), ("full", False))


class Timed:
    """A backend wrapper that records CPU, wall, iterations, status and objective of every
    LMI solve."""

    name = "timed"

    def __init__(self, inner):
        self.inner, self.calls = inner, []

    def solve_lmi(self, problem, *, verbose=False):
        c0, w0 = time.process_time(), time.perf_counter()
        x, report = self.inner.solve_lmi(problem, verbose=verbose)
        self.calls.append({"cpu": time.process_time() - c0, "wall": time.perf_counter() - w0,
                           "iterations": report.iterations or 0,
                           "status": report.status.value, "objective": report.objective})
        return x, report


def _backend(early: bool):
    from tcscframe.registry import get_registry

    return Timed(get_registry().create("solver backend", "ipm",
                                       {"early_termination": early}))


def _total(calls, verdict):
    return {"cpu": sum(c["cpu"] for c in calls), "wall": sum(c["wall"] for c in calls),
            "iterations": sum(c["iterations"] for c in calls),
            "status": "+".join(c["status"] for c in calls), "verdict": verdict,
            "objective": calls[-1]["objective"] if calls else None}


def design_rows(repeat: int, rows: dict):
    from paper_polytope import paper_models

    from tcscframe.lti.polytope import VertexPolytope
    from tcscframe.registry import get_registry
    from tcscframe.types import Specification

    class Polytope(VertexPolytope):
        name = "paper"

    models = paper_models()
    for _ in range(repeat):
        for label, early in SETTINGS:
            backend = _backend(early)
            synthesiser = get_registry().create("synthesiser", "dstab-lmi", {"diagnose": False})
            result = synthesiser.synthesise(Polytope(models=models), Specification(0.05),
                                            backend)
            for call, stage in zip(backend.calls, result.stages):
                rows.setdefault((f"design {stage.name}", label), []).append(
                    _total([call], stage.certificate.feasible))


def load_loops(args):
    from tcscframe.types import LinearModel

    if args.load:
        with open(args.load, "rb") as handle:
            stored = pickle.load(handle)
    else:
        from bench_verification import CASE, collect_loops

        stored = [([(m.name, m.A, m.B, m.C, m.D) for m in loops], specification)
                  for loops, specification in collect_loops(CASE)]
        if args.save:
            with open(args.save, "wb") as handle:
                pickle.dump(stored, handle)
    return [([LinearModel(*matrices, name=name) for name, *matrices in loops], specification)
            for loops, specification in stored]


def verification_rows(loops_list, repeat: int, rows: dict):
    from tcscframe.analysis.verification import quadratic_d_stability

    ordered = sorted(loops_list, key=lambda c: -c[0][0].n_states)
    for index, (loops, specification) in enumerate(ordered, 1):
        name = f"verification {index}, {loops[0].n_states} states"
        for _ in range(repeat):
            for label, early in SETTINGS:
                backend = _backend(early)
                certificate = quadratic_d_stability(loops, specification, backend,
                                                    method="balanced")
                rows.setdefault((name, label), []).append(_total(backend.calls,
                                                                 certificate.feasible))
        _print(name, rows)


def _print(name, rows):
    for label, _early in SETTINGS:
        runs = rows[(name, label)]
        objective = runs[-1]["objective"]
        print(f"{name:28s} {label:5s} CPU {statistics.median(r['cpu'] for r in runs):7.2f} s  "
              f"wall {statistics.median(r['wall'] for r in runs):7.2f} s  iterations "
              f"{statistics.median(r['iterations'] for r in runs):5.0f}  status "
              f"{runs[-1]['status']:20s} verdict {runs[-1]['verdict']!s:5s}  t* "
              f"{'-' if objective is None else f'{objective:.6g}'}", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--verification-repeat", type=int, default=1)
    parser.add_argument("--save")
    parser.add_argument("--load")
    args = parser.parse_args(argv)
    import tcscframe

    print(f"code: {Path(tcscframe.__file__).resolve().parents[1]}; load average "
          f"{os.getloadavg()[0]:.1f}", flush=True)
    rows = {}
    design_rows(args.repeat, rows)
    for name in sorted({name for name, _label in rows}):
        _print(name, rows)
    verification_rows(load_loops(args), args.verification_repeat, rows)
    print(f"load average at end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
