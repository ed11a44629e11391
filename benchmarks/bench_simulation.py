"""Speed and accuracy of the ``scipy-dae`` simulator on the paper's three simulations.

The paper case (``cases/kundur-tcsc-2007.yaml``) simulates the full four-machine Kundur model
(29 states, 30 algebraic variables) through both loads +10 % at t = 2 s, removed at 2.5 s, for
15 s: open loop, with the full-order controller and with the reduced one. This script runs
those three simulations exactly as the ``simulate`` stage does (same plant, events, duration,
simulator parameters from the case file), with the controllers designed by the case's own
stages (linearise, design, reduce; about as long as those stages take in a run) or read from
the folder of an earlier run (``--controllers DIR``: its ``controller-full.npz`` and
``controller-reduced.npz``).

Default mode: CPU time (``time.process_time``, median of ``--repeats``) and the work counters
of each simulation: integrator steps, evaluations of the state derivatives (``nfev``),
algebraic solves, residual evaluations of g, Jacobians; and the cost of one call of the plant's
f, g, h and of its Jacobians (as the simulator asks for them: at one equilibrium's
setpoints). Methods: Radau (the default) and BDF at the shipped tolerances.

``--accuracy``: each simulation by Radau and BDF at the shipped tolerances, by BDF at 100x
tighter ones, and by a reference (Radau at ``rtol`` 1e-9, ``atol`` 1e-11, algebraic tolerance
1e-13, steps <= 0.02 s); prints, per run, the largest error of every recorded signal (states,
outputs, inputs, controller states) relative to that signal's excursion over the run, and the
reported quantities of ``result.json`` (peak and final deviations, settling times, the
identified dominant mode) next to the reference's. The reference's algebraic tolerance must be
far below its integration tolerance: with the shipped 1e-9 the Newton noise in the derivatives
stalls Radau's Newton iteration at ``rtol`` 1e-9 (the previous version of this mode never
finished). A few minutes in all.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_simulation.py [--repeats 3] [--controllers DIR]
    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_simulation.py --accuracy [--controllers DIR]

On a shared 2-core machine a multi-threaded OpenBLAS spins against the other jobs; the run
sets one thread per process (``threadpoolctl``), as the pipeline does. Quote the load
(``uptime``) with the figures.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from tcscframe.modelio import read_controller_file
from tcscframe.pipeline import Pipeline, Progress
from tcscframe.registry import get_registry
from tcscframe.run.simulate import simulation_summary
from tcscframe.schema import LoadedExperiment, load_experiment
from tcscframe.types import Event, OperatingPoint

CASE = Path(__file__).resolve().parents[1] / "cases" / "kundur-tcsc-2007.yaml"
REFERENCE = {"method": "Radau", "rtol": 1e-9, "atol": 1e-11, "algebraic_tolerance": 1e-13,
             "max_step": 0.02, "max_wall_time": 3000.0}


class PaperSimulations:
    """The three simulations of a case's ``simulate`` stage, ready to run with any simulator
    parameters."""

    def __init__(self, case, controllers_dir=None):
        self.registry = get_registry()
        loaded = load_experiment(case, self.registry)
        experiment = loaded.experiment
        spec = self.spec = experiment.simulation
        plant_parameters = {**experiment.plant.parameters, **spec.plant_parameters}
        self.plant = self.registry.create("plant", experiment.plant.name, plant_parameters)
        points = {op.name: op for op in experiment.operating_points}
        point = points[spec.operating_point] if spec.operating_point else \
            experiment.operating_points[0]
        self.equilibrium = self.plant.equilibrium(OperatingPoint(point.name, point.parameters))
        self.events = [Event(e.time, e.changes, e.label) for e in spec.events]
        self.base_parameters = dict(spec.parameters)
        if controllers_dir is not None:
            # a controller reads the plant's first output and drives its first input
            measured, driven = self.plant.output_names[0], self.plant.input_names[0]
            folder = Path(controllers_dir)
            controllers = {label: read_controller_file(folder / f"controller-{label}.npz",
                                                       measured, driven)
                           for label in ("full", "reduced")}
        else:
            controllers = self._design(loaded)
        self.runs = {"open loop": None, **{f"closed loop ({label})": c
                                           for label, c in controllers.items()}}

    def _design(self, loaded):
        """The case's controllers from its own stages, without verification and simulation."""
        experiment = loaded.experiment.model_copy(update={"validation": None,
                                                          "simulation": None, "maps": []})
        stripped = LoadedExperiment(experiment, loaded.path, loaded.lines)
        state = Pipeline(stripped, self.registry, Progress(None)).run()
        return {role.label: controller for role, controller in state.controllers().items()
                if not role.compared}

    def simulate(self, label, parameters):
        """One simulation; returns (result, CPU seconds)."""
        simulator = self.registry.create("simulator", self.spec.name,
                                         {**self.base_parameters, **parameters})
        start = time.process_time()
        result = simulator.simulate(self.plant, self.equilibrium, self.runs[label],
                                    self.events, self.spec.duration)
        return result, time.process_time() - start

    def summary(self, results):
        return simulation_summary(results, self.spec)


def per_call_us(plant, eq, repeats=2000):
    """CPU microseconds of one call of the bound plant's f, g, h and of its Jacobians as the
    simulator asks for them (best of three batches)."""
    bound = plant.at(eq)
    calls = {name: (lambda function=getattr(bound, name): function(eq.x, eq.z, eq.u), repeats)
             for name in ("f", "g", "h")}
    calls["jacobians"] = (lambda: plant.jacobians(eq), max(1, repeats // 20))
    costs = {}
    for name, (call, count) in calls.items():
        best = np.inf
        for _ in range(3):
            start = time.process_time()
            for _ in range(count):
                call()
            best = min(best, (time.process_time() - start) / count * 1e6)
        costs[name] = best
    return costs


def speed(paper, repeats):
    cost = per_call_us(paper.plant, paper.equilibrium)
    print(f"one call (CPU): f {cost['f']:.1f} us, g {cost['g']:.1f} us, h {cost['h']:.1f} us, "
          f"jacobians {cost['jacobians']:.0f} us")
    for method in ("Radau", "BDF"):
        total = 0.0
        print(f"\n{method} at the shipped tolerances (rtol 1e-6, atol 1e-8):")
        for label in paper.runs:
            times, result = [], None
            for _ in range(repeats):
                result, cpu = paper.simulate(label, {"method": method})
                times.append(cpu)
            d, cpu = result.diagnostics, statistics.median(times)
            total += cpu
            print(f"  {label:22s} cpu {cpu:5.2f} s  steps {d['steps']:5d}  rhs {d['nfev']:5d}  "
                  f"solves {d['newton_solves']:5d}  g {d['algebraic_residuals']:5d}  "
                  f"jac {d['state_jacobians']:3d}  lu {d['nlu']:4d}")
        print(f"  {'the three':22s} cpu {total:5.2f} s")


def _relative_errors(result, reference):
    """Largest error over the run of each kind of recorded signal, relative to each signal's
    excursion in the reference: {kind: (error, signal name)}."""
    worst = {}
    names = {"x": result.state_names, "y": result.output_names, "u": result.input_names,
             "xc": [f"xc{i}" for i in range(result.xc.shape[1])]}
    for kind in ("x", "y", "u", "xc"):
        ours, theirs = getattr(result, kind), getattr(reference, kind)
        if theirs.size == 0:
            continue
        excursion = np.ptp(theirs, axis=0)
        relative = np.max(np.abs(ours - theirs), axis=0) / np.where(excursion > 0, excursion,
                                                                   np.inf)
        index = int(np.argmax(relative))
        worst[kind] = (float(relative[index]), names[kind][index])
    return worst


def _reported(summary, label):
    run = summary["runs"][label]
    values = {}
    for name, output in run["outputs"].items():
        values[f"{name} peak"] = output["max_abs_deviation"]
        values[f"{name} final"] = output["final_deviation"]
        values[f"{name} settling (s)"] = output["settling_time_s"]
    mode = run.get("dominant_mode", {})
    if "frequency_hz" in mode:
        values["mode f (Hz)"] = mode["frequency_hz"]
        values["mode zeta"] = mode["damping_ratio"]
    return values


def accuracy(paper):
    variants = {"reference": REFERENCE, "Radau": {"method": "Radau"},
                "BDF": {"method": "BDF"},
                "BDF x100": {"method": "BDF", "rtol": 1e-8, "atol": 1e-10,
                             "algebraic_tolerance": 1e-11}}
    results = {name: {} for name in variants}
    cpu = {name: 0.0 for name in variants}
    for name, parameters in variants.items():
        for label in paper.runs:
            results[name][label], seconds = paper.simulate(label, parameters)
            cpu[name] += seconds
    summaries = {name: paper.summary(runs) for name, runs in results.items()}
    print("reference: Radau rtol 1e-9, atol 1e-11, algebraic tolerance 1e-13, max_step 0.02 s")
    print("CPU of the three simulations: " + ", ".join(f"{name} {seconds:.2f} s"
                                                       for name, seconds in cpu.items()))
    print("\nlargest error relative to the signal's excursion (signal):")
    for label in paper.runs:
        print(f"  {label}")
        for name in list(variants)[1:]:
            worst = _relative_errors(results[name][label], results["reference"][label])
            print(f"    {name:9s}" + "".join(f"  {kind} {error:.1e} ({signal})"
                                             for kind, (error, signal) in worst.items()))
    print("\nreported quantities (result.json):")
    for label in paper.runs:
        print(f"  {label}")
        reference = _reported(summaries["reference"], label)
        print(f"    {'quantity':24s}" + "".join(f"{name:>14s}" for name in variants))
        for quantity, value in reference.items():
            cells = [_reported(summaries[name], label).get(quantity) for name in variants]
            print(f"    {quantity:24s}" + "".join(
                f"{'-':>14s}" if cell is None else f"{cell:14.6g}" for cell in cells))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default=str(CASE))
    parser.add_argument("--controllers", default=None,
                        help="folder of a run with controller-full.npz, controller-reduced.npz")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--accuracy", action="store_true")
    args = parser.parse_args()
    print(f"load: {os.getloadavg()[0]:.2f} (1-min average)")
    with threadpool_limits(limits=1, user_api="blas"):
        paper = PaperSimulations(args.case, args.controllers)
        print(f"{args.case}: {len(paper.plant.state_names)} states, "
              f"{len(paper.plant.algebraic_names)} algebraic, {paper.spec.duration:g} s, "
              f"runs {list(paper.runs)}")
        if args.accuracy:
            accuracy(paper)
        else:
            speed(paper, args.repeats)


if __name__ == "__main__":
    main()
