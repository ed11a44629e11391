"""Early termination of the feasibility LMIs measured: ``ipm`` with and without it, one run.

One command::

    python benchmarks/bench_early_termination.py [--repeat 3] [--verification-repeat 1]
                                                [--load loops.pkl]
                                                [--save loops.pkl] [--vertex-dependent]
                                                [--full-model-controller FILE]

Every LMI kind of the paper case (``cases/kundur-tcsc-2007.yaml``) is solved with
``ipm`` at ``early_termination: true`` (the default: stop at the first strictly feasible
iterate that passes the problem's eigenvalue check, :meth:`LmiProblem.accept_when`) and at
``false`` (run to the solver's tolerances), alternately, ``--repeat`` times each (the
verification LMIs ``--verification-repeat`` times: the 46-state one runs for minutes without
early termination on a loaded machine):

- the design's stage 1 and stage 2 (``dstab-lmi`` on the five 23-state vertices, both
  feasibility problems; stage 2 is posed on each setting's own stage-1 gain);
- the verification LMIs of the run's three controllers on the five vertices (quadratic
  D-stability, dense balanced form: 46 and 27 closed-loop states, best-margin problems);
- for the order-4 controller, the dense modal test, and with ``--vertex-dependent`` the
  vertex-dependent test (extended LMI: about 4 000 unknowns, 20 s per iteration on a loaded
  machine, so minutes per solve);
- with ``--full-model-controller FILE`` (``controller-full.npz`` of a run of
  ``cases/kundur-tcsc-2007-fixed-order-full-model.yaml``), that case's certification LMI:
  quadratic D-stability of the order-4 controller on the 17 full-model vertices.

Printed per LMI and setting: median CPU (``time.process_time``), median wall, iterations,
status, verdict; then the CPU and iteration ratios (early / full). The closed loops come from a
pipeline run (``--save``/``--load`` as in ``bench_verification.py``). The load average is
printed at the start and the end: the machine is shared.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "plugins"))

SETTINGS = (("early", True), ("full", False))


class Timed:
    """A backend wrapper that records CPU, wall, iterations and status of every LMI solve."""

    name = "timed"

    def __init__(self, inner):
        self.inner, self.calls = inner, []

    def solve_lmi(self, problem, *, verbose=False):
        c0, w0 = time.process_time(), time.perf_counter()
        x, report = self.inner.solve_lmi(problem, verbose=verbose)
        self.calls.append({"problem": problem.name, "cpu": time.process_time() - c0,
                           "wall": time.perf_counter() - w0, "iterations": report.iterations,
                           "status": report.status.value})
        return x, report


def ipm(early: bool):
    from tcscframe.registry import get_registry

    return get_registry().create("solver backend", "ipm", {"early_termination": early})


def design_rows(repeat: int) -> dict:
    """``{(stage, setting): [calls]}`` of ``repeat`` designs per setting."""
    from paper_polytope import paper_models

    from tcscframe.lti.polytope import VertexPolytope
    from tcscframe.registry import get_registry
    from tcscframe.types import Specification

    class Polytope(VertexPolytope):
        name = "paper"

    models = paper_models()
    rows = {}
    for _ in range(repeat):
        for label, early in SETTINGS:
            backend = Timed(ipm(early))
            synthesiser = get_registry().create("synthesiser", "dstab-lmi", {"diagnose": False})
            result = synthesiser.synthesise(Polytope(models=models), Specification(0.05),
                                            backend)
            for call, stage in zip(backend.calls, result.stages):
                rows.setdefault((f"design {stage.name}", label), []).append(
                    dict(call, verdict=stage.certificate.feasible))
    return rows


def verification_rows(calls, repeat: int, vertex_dependent: bool, modal: bool = True,
                      printer=None) -> dict:
    from tcscframe.analysis.certificates import vertex_dependent_certificate
    from tcscframe.analysis.certificates import named_matrices
    from tcscframe.analysis.modal_lmi import modal_certificate
    from tcscframe.analysis.verification import quadratic_d_stability

    kinds = []
    for loops, specification in sorted(calls, key=lambda c: c[0][0].n_states):
        order = loops[0].n_states
        kinds.append((f"quadratic, {order} states",
                      lambda b, l=loops, s=specification: quadratic_d_stability(
                          l, s, b, method="balanced")))
    loops, specification = min(calls, key=lambda c: c[0][0].n_states)
    order = loops[0].n_states
    if modal:
        kinds.append((f"modal dense, {order} states",
                      lambda b: modal_certificate(named_matrices(loops), specification, b,
                                                  structure="full")))
    if vertex_dependent:
        kinds.append((f"vertex-dependent, {order} states",
                      lambda b: vertex_dependent_certificate(named_matrices(loops),
                                                             specification, b)))
    rows = {}
    for name, run in kinds:
        for _ in range(repeat):
            for label, early in SETTINGS:
                backend = Timed(ipm(early))
                certificate = run(backend)
                total = {"cpu": sum(c["cpu"] for c in backend.calls),
                         "wall": sum(c["wall"] for c in backend.calls),
                         "iterations": sum(c["iterations"] or 0 for c in backend.calls),
                         "status": "+".join(c["status"] for c in backend.calls),
                         "verdict": certificate.feasible}
                rows.setdefault((name, label), []).append(total)
        if printer is not None:
            printer(name, rows)
    return rows


def full_model_loops(path):
    """``(closed loops, specification)`` of a controller file on the 17 vertices of the
    fixed-order full-model case."""
    from tcscframe.lti.loops import closed_loop
    from tcscframe.modelio import read_controller_file
    from tcscframe.pipeline import Pipeline
    from tcscframe.schema import load_experiment
    from tcscframe.types import Specification

    case = Path(__file__).resolve().parents[1] / "cases" / \
        "kundur-tcsc-2007-fixed-order-full-model.yaml"
    models = Pipeline(load_experiment(case)).design_models()
    controller = read_controller_file(path, models[0].output_names[0],
                                      models[0].input_names[0])
    return [closed_loop(m, controller) for m in models], Specification(0.05)


def load_calls(args):
    import pickle

    from bench_verification import CASE, collect_loops

    from tcscframe.types import LinearModel

    if args.load:
        with open(args.load, "rb") as handle:
            return [([LinearModel(*matrices, name=name) for name, *matrices in loops],
                     specification) for loops, specification in pickle.load(handle)]
    calls = collect_loops(CASE)
    if args.save:
        with open(args.save, "wb") as handle:
            pickle.dump([([(m.name, m.A, m.B, m.C, m.D) for m in loops], specification)
                         for loops, specification in calls], handle)
    return calls


def print_rows(name, rows, suffix=""):
    """Print the two settings' medians of one LMI; ``(name, CPU ratio, iteration ratio)``."""
    medians = {}
    for label, _early in SETTINGS:
        entries = rows[(name, label)]
        cpu = statistics.median(e["cpu"] for e in entries)
        wall = statistics.median(e["wall"] for e in entries)
        iterations = statistics.median(e["iterations"] for e in entries)
        medians[label] = (cpu, iterations)
        verdicts = sorted({e["verdict"] for e in entries})
        print(f"{name + suffix:<34} {label:>7} {cpu:7.2f} {wall:7.2f} {iterations:5.0f} "
              f"{entries[-1]['status']:>20} {str(verdicts):>7}", flush=True)
    (cpu_e, it_e), (cpu_f, it_f) = medians["early"], medians["full"]
    return name + suffix, cpu_e / cpu_f, it_e / it_f


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--save")
    parser.add_argument("--load")
    parser.add_argument("--vertex-dependent", action="store_true")
    parser.add_argument("--full-model-controller")
    parser.add_argument("--verification-repeat", type=int, default=1)
    args = parser.parse_args(argv)
    print(f"load average at the start {os.getloadavg()[0]:.2f} (2 cores); repeats "
          f"{args.repeat}", flush=True)
    calls = load_calls(args)
    print(f"{'LMI':<34} {'setting':>7} {'CPU s':>7} {'wall s':>7} {'iter':>5} "
          f"{'status':>20} {'verdict':>7}", flush=True)
    ratios = []
    rows = design_rows(args.repeat)
    for name in dict.fromkeys(name for name, _label in rows):
        ratios.append(print_rows(name, rows))
    if args.full_model_controller:
        loops, specification = full_model_loops(args.full_model_controller)
        verification_rows([(loops, specification)], args.verification_repeat, False,
                          modal=False, printer=lambda name, found: ratios.append(
                              print_rows(name, found, ", 17 vertices")))
    printer = lambda name, found: ratios.append(print_rows(name, found))  # noqa: E731
    verification_rows(calls, args.verification_repeat, args.vertex_dependent,
                      printer=printer)
    print("\nratios early / full (medians): LMI, CPU, iterations")
    for name, cpu, iterations in ratios:
        print(f"  {name:<34} {cpu:5.2f} {iterations:5.2f}")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
