"""Wall time of a whole experiment, stage by stage (default: the paper case).

Usage::

    python benchmarks/bench_pipeline.py [cases/kundur-tcsc-2007.yaml] [--repeat 1]
                                        [--workers 1 2] [--command]

Prints where every second of a run goes (median over repeats): each stage's time from
``result.json``, the record's deployable forms (lead-lag fits, discretisation), the report
(controller and deployment files, figures, time series, ``result.json``, report pages), the
wall of the whole run, the CPU time of this process and of the worker processes of the
concurrent stages, and the ratio to the paper's 4 800 s MATLAB design (Kuiava, Ramos & Bretas
2007: "approximately 1 hour and 20 minutes" on a Pentium IV 2.4 GHz). With several
``--workers`` values the runs alternate (``1`` = every stage serial) and the ratio of the
median walls is printed: the same load for both.

``--command`` also times, in fresh processes, the start-up (``import tcscframe.cli`` and the
plugin registry) and the README's whole command ``tcscframe run CASE --out DIR`` (warm: the
file cache and compiled bytecode of a previous run), alternating with the in-process runs.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

import tcscframe.pipeline as pipeline_module
import tcscframe.report.document as document_module
import tcscframe.run.record as record_module
from tcscframe.errors import InfeasibleError
from tcscframe.pipeline import Progress, run_experiment

PAPER_DESIGN_TIME_S = 4800.0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", nargs="?", default=str(Path(__file__).resolve().parents[1]
                                                          / "cases" / "kundur-tcsc-2007.yaml"))
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--workers", type=int, nargs="+", default=[None],
                        help="processes for the concurrent stages (default: the machine's)")
    parser.add_argument("--command", action="store_true",
                        help="also time start-up and the whole `tcscframe run` command")
    args = parser.parse_args(argv)
    by_workers = {w: [] for w in args.workers}
    commands = defaultdict(list)
    for _ in range(args.repeat):
        if args.command:
            for name, seconds in _command_times(args.case).items():
                commands[name].append(seconds)
        for workers in args.workers:
            outcome = _run(args.case, workers)
            if outcome is None:
                return 3
            by_workers[workers].append(outcome)
    for workers, runs in by_workers.items():
        _print(args, workers, runs)
    if commands:
        print(f"fresh processes (median of {args.repeat}, load {os.getloadavg()[0]:.1f}):")
        for name, values in commands.items():
            print(f"  {name:<44}{statistics.median(values):>8.2f} s")
    if len(by_workers) > 1:
        walls = {w: statistics.median(r[0] for r in runs) for w, runs in by_workers.items()}
        first = args.workers[0]
        print("wall ratios: " + ", ".join(f"workers={w}: {walls[w] / walls[first]:.2f}"
                                          for w in args.workers))
    return 0


def _command_times(case) -> dict:
    """Wall seconds of the start-up and of the whole command, each in a fresh process."""
    out = {}
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import tcscframe.cli; from tcscframe.registry "
                    "import get_registry; get_registry()"], check=True)
    out["start-up (import tcscframe.cli, registry)"] = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "tcscframe", "run", str(case), "--out",
                               str(Path(folder) / "x")], capture_output=True, text=True)
        out["whole command `tcscframe run CASE --out DIR`"] = time.perf_counter() - start
    if done.returncode != 0:
        print(f"the command ended with exit {done.returncode}: {done.stderr[-500:]}",
              file=sys.stderr)
    return out


@contextmanager
def _timed(module, name: str, seconds: dict, key: str):
    """Time every call of ``module.name`` into ``seconds[key]`` (added up)."""
    original = getattr(module, name)

    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            seconds[key] = seconds.get(key, 0.0) + time.perf_counter() - t0

    setattr(module, name, wrapper)
    try:
        yield
    finally:
        setattr(module, name, original)


def _run(case, workers):
    parts = {}
    with tempfile.TemporaryDirectory() as folder, \
            _timed(record_module, "deployment_summary", parts, "record: deployable forms"), \
            _timed(pipeline_module.Pipeline, "record", parts, "record (all)"), \
            _timed(document_module, "_draw_figures", parts, "report: figures"), \
            _timed(document_module, "write_outputs", parts, "report (all files)"), \
            _timed(pipeline_module, "load_experiment", parts, "load experiment"):
        before = os.times()
        start = time.perf_counter()
        try:
            result = run_experiment(case, Path(folder) / "out", progress=Progress(None),
                                    workers=workers)
        except InfeasibleError as exc:
            print(f"infeasible: {exc}", file=sys.stderr)
            return None
        wall = time.perf_counter() - start
        after = os.times()
    cpu_self = after.user + after.system - before.user - before.system
    cpu_workers = (after.children_user + after.children_system - before.children_user
                   - before.children_system)
    return wall, result, cpu_self, cpu_workers, parts


def _print(args, workers, runs):
    stages = runs[0][1].timings_s.keys()
    print(f"case: {args.case}   repeats: {args.repeat}   workers: "
          f"{'default' if workers is None else workers}   load: {os.getloadavg()[0]:.1f}")
    print(f"{'stage':<28}{'median (s)':>12}")
    for stage in stages:
        print(f"{stage:<28}{statistics.median(r[1].timings_s[stage] for r in runs):>12.2f}")
    for part in runs[0][4]:
        print(f"{part:<28}{statistics.median(r[4].get(part, 0.0) for r in runs):>12.2f}")
    wall = statistics.median(r[0] for r in runs)
    print(f"{'wall (incl. report)':<28}{wall:>12.2f}")
    print(f"CPU (s): this process {statistics.median(r[2] for r in runs):.2f}, worker "
          f"processes {statistics.median(r[3] for r in runs):.2f}")
    design = runs[0][1].design  # the record of the run (tcscframe.record.RunRecord)
    design_time = sum(s.wall_time_s for s in getattr(design, "stages", []))
    if design_time:
        print(f"design (synthesis stages): {design_time:.2f} s with backend "
              f"{design.backend}; ratio to the paper's {PAPER_DESIGN_TIME_S:.0f} s: "
              f"1/{PAPER_DESIGN_TIME_S / design_time:.0f}")
    print(f"whole run vs the paper's design alone: 1/{PAPER_DESIGN_TIME_S / wall:.0f}")


if __name__ == "__main__":
    sys.exit(main())
