"""Design and verification time of the 68-bus coordinated PSS case, and the cost of one
iterate of its optimiser.

Usage::

    python benchmarks/bench_coordinated.py [--repeat 1] [--evaluations 21] [--baseline DIR]
                                           [--no-run]

Prints, with the load average beside them (the 2 cores are shared: wall times grow with the
load, CPU times far less):

1. **One iterate** (median of ``--evaluations`` calls, CPU and wall): the soft-minimum merit
   and its gradient at the residue start (``smooth_merit``: the four closed loops' eigenvalues
   and eigenvectors, the mode matching, the gradients of the near-active margins), and the
   eigen-decompositions of the four closed loops alone (the floor of an iterate).
2. **The whole case** ``tcscframe run cases/pst-68bus-coordinated-damping.yaml`` in a fresh
   process, ``--repeat`` times (medians): wall and CPU of the command, the ``design`` and
   ``verify`` stages (``timings_s`` of its ``result.json``), their sum against the target of
   60 s (issue 21), the evaluations of the optimiser, the chosen start and its smallest
   specification margin, and the verdict.

With ``--baseline DIR`` (a checkout of another version, e.g. ``git worktree add DIR main``)
the same measurements of that version run alternately with this one and the ratios of the
medians are printed: the same load for both.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "pst-68bus-coordinated-damping.yaml"
TARGET_S = 60.0

#: Run in each version's own process: the per-iterate cost with that version's plugin.
ITERATE = r"""
import json, statistics, sys, time
import numpy as np
from threadpoolctl import threadpool_limits
from tcscframe import api
from tcscframe.schema import load_experiment
from tcscframe_alternatives import targeted
from tcscframe_alternatives.eigengrad import closed_loop_matrix
from tcscframe_alternatives.nonsmooth import Region

case, repeat = sys.argv[1], int(sys.argv[2])
exp = load_experiment(case).experiment
plant = api.plant("pst-case", **exp.plant.parameters)
models = [api.linearise(plant, p)[1] for p in exp.operating_points]
unc = api.uncertainty_set(models, exp.uncertainty.name, **exp.uncertainty.parameters)
models = tuple(unc.vertices())
syn = api.create("synthesiser", "coordinated", exp.synthesis.parameters)
p = syn.parameters
structure = syn.structure(models[0])
fastest = max(float(np.max(np.abs(m.poles()))) for m in models)
poles = models[0].poles()
region = Region(p.min_decay_rate, 10 * fastest, 1e-3, float(np.min(poles[poles.imag > 1e-6].imag)))
problem = targeted.SpecificationProblem(models, structure, exp.validation.modes.build(), region,
                                        p.penalty)
theta = syn.stable_start(structure, problem, syn.residue_start(structure, models, problem))


def median(function):
    cpu, wall = [], []
    for _ in range(repeat):
        c, w = time.process_time(), time.perf_counter()
        function()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
    return 1e3 * statistics.median(cpu), 1e3 * statistics.median(wall)


with threadpool_limits(1):
    loops = [closed_loop_matrix(plant, structure.matrices(theta)) for plant in problem.plants]
    out = {"states": int(loops[0].shape[0]),
           "iterate": median(lambda: targeted.smooth_merit(problem, theta, p.sharpness,
                                                           p.penalty, p.active_band)),
           "eig": median(lambda: [np.linalg.eig(a) for a in loops])}
print(json.dumps(out))
"""


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _environment(checkout: Path | None) -> dict:
    env = dict(os.environ)
    if checkout is not None:  # the other version's packages ahead of the installed ones
        env["PYTHONPATH"] = os.pathsep.join([str(checkout), str(checkout / "plugins")])
    return env


def _folder(checkout: Path | None) -> Path:
    """``python -c`` and ``-m`` put the working folder first on the path: a baseline runs in
    its own checkout."""
    return ROOT if checkout is None else checkout.resolve()


def _iterate(checkout, repeat) -> dict:
    done = subprocess.run([sys.executable, "-c", ITERATE, str(CASE), str(repeat)],
                          capture_output=True, text=True, env=_environment(checkout),
                          cwd=_folder(checkout), check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _run(checkout) -> dict:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "tcscframe.cli", "run", str(CASE), "--out",
                               str(Path(folder) / "out")], capture_output=True, text=True,
                              env=_environment(checkout), cwd=_folder(checkout))
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        result = json.loads((Path(folder) / "out" / "result.json").read_text(encoding="utf-8"))
    design = result["design"]
    diagnostics = design.get("diagnostics") or {}
    timings = result["timings_s"]
    return {"exit": done.returncode, "wall": wall,
            "cpu": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
            "design": timings.get("design", float("nan")),
            "verify": timings.get("verify", float("nan")),
            "evaluations": diagnostics.get("evaluations"),
            "start": diagnostics.get("chosen_start"),
            "margin": diagnostics.get("smallest_margin"),
            "verdict": design.get("message", "")[:160]}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="runs of the whole case")
    parser.add_argument("--evaluations", type=int, default=21, help="timed iterates")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="a checkout of another version, timed alternately with this one")
    parser.add_argument("--no-run", action="store_true", help="the per-iterate cost only")
    args = parser.parse_args(argv)
    versions = {"this": None} if args.baseline is None else {"baseline": args.baseline,
                                                             "this": None}
    print(f"case {CASE.name}; load at start {_load()}")
    iterates = {name: _iterate(checkout, args.evaluations) for name, checkout in versions.items()}
    print(f"\none iterate, median of {args.evaluations} (ms CPU / ms wall), closed loops of "
          f"{iterates['this']['states']} states, four vertices:")
    for name, got in iterates.items():
        print(f"  {name:9s} smooth merit + gradient {got['iterate'][0]:7.1f} / "
              f"{got['iterate'][1]:7.1f}   four eigen-decompositions {got['eig'][0]:6.1f} / "
              f"{got['eig'][1]:6.1f}")
    if args.baseline is not None:
        b, t = iterates["baseline"]["iterate"], iterates["this"]["iterate"]
        print(f"  ratio this/baseline: CPU {t[0] / b[0]:.2f}, wall {t[1] / b[1]:.2f}")
    print(f"load {_load()}")
    if args.no_run:
        return 0
    runs = {name: [] for name in versions}
    for _ in range(args.repeat):
        for name, checkout in versions.items():
            runs[name].append(_run(checkout))
            print(f"  {name}: {json.dumps(runs[name][-1])}  (load {_load()})")
    print(f"\nthe whole case, median of {args.repeat} (s):")
    medians = {}
    for name, got in runs.items():
        m = {k: statistics.median(r[k] for r in got) for k in ("wall", "cpu", "design",
                                                                "verify")}
        medians[name] = m
        print(f"  {name:9s} command wall {m['wall']:6.1f}  CPU {m['cpu']:6.1f}   design "
              f"{m['design']:6.1f} + verify {m['verify']:5.1f} = "
              f"{m['design'] + m['verify']:6.1f} (target {TARGET_S:.0f}: ratio "
              f"{(m['design'] + m['verify']) / TARGET_S:.2f}); evaluations "
              f"{got[-1]['evaluations']}, start {got[-1]['start']}, margin "
              f"{got[-1]['margin']:+.5f}, exit {got[-1]['exit']}")
    if args.baseline is not None:
        b, t = medians["baseline"], medians["this"]
        print("  ratio this/baseline: " + ", ".join(f"{k} {t[k] / b[k]:.2f}"
                                                   for k in ("wall", "cpu", "design")))
    print(f"load at end {_load()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
