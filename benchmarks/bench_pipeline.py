"""Where every second of the README's main command goes (default: the paper case).

Usage::

    python benchmarks/bench_pipeline.py [cases/kundur-tcsc-2007.yaml] [--repeat 3]
                                        [--baseline DIR] [--no-inprocess] [--no-imports]
                                        [--workers N]

Prints, as medians over ``--repeat`` runs, with the load average beside them (the machine may
be shared: wall times then grow with the load, CPU times far less):

1. **The whole command** ``tcscframe run CASE --out DIR`` in fresh processes (warm: the file
   cache and compiled bytecode of an untimed first run of each version, whatever
   ``PYTHONDONTWRITEBYTECODE`` says): wall, CPU (user + sys of the command and
   of its worker processes), and their split: interpreter start-up (``python -c pass``),
   imports (``import tcscframe.cli``), plugin discovery (the registry), each stage of the run
   (``timings_s`` of the command's own ``result.json``: the concurrent stages' work is the
   sum of their tasks, beside the wall time they took together) and what is left outside the
   stages (loading the experiment, the record, writing the files); then the ratio to the
   target of 5 s wall (issue 23). With ``--baseline DIR`` (a checkout of another version,
   e.g. ``git worktree add DIR main``) the same command of that version runs alternately
   with this one, and the ratios of the medians are printed: the same load for both.
2. **Imports** (``python -X importtime``, one run each): the self time of every top-level
   package imported at start-up and by the whole command.
3. **In process** (unless ``--no-inprocess``): one run of the pipeline per repeat with its
   stage times and the CPU of this process and of the workers; then each figure of the
   report drawn again one at a time (CPU seconds each) and the deployable forms of each
   controller (CPU seconds each), the pieces the run's pool spreads over the cores.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 5.0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", nargs="?", default=str(ROOT / "cases" / "kundur-tcsc-2007.yaml"))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", type=Path, default=None,
                        help="a checkout of another version, timed alternately with this one")
    parser.add_argument("--no-inprocess", action="store_true")
    parser.add_argument("--workers", type=int, default=None,
                        help="TCSCFRAME_WORKERS for every run (default: the machine's)")
    parser.add_argument("--no-imports", action="store_true", help="skip the import times")
    args = parser.parse_args(argv)
    args.case = str(Path(args.case).resolve())
    if args.workers is not None:
        os.environ["TCSCFRAME_WORKERS"] = str(args.workers)
    versions = {"this": None} if args.baseline is None else {"baseline": args.baseline,
                                                             "this": None}
    print(f"case {args.case}; repeats {args.repeat}; load at start {_load()}")
    for checkout in versions.values():  # untimed: file cache and bytecode, as "warm" says
        _fresh_process_times(args.case, checkout)
    fresh = {name: defaultdict(list) for name in versions}
    for _ in range(args.repeat):
        for name, checkout in versions.items():
            for key, value in _fresh_process_times(args.case, checkout).items():
                fresh[name][key].append(value)
    for name in versions:
        _print_fresh(name, fresh[name])
    if args.baseline is not None:
        _print_ratios(fresh["baseline"], fresh["this"])
    for name, checkout in versions.items():
        if not args.no_imports:
            _print_imports(name, args.case, checkout)
    if not args.no_inprocess:
        _in_process(args.case, args.repeat)
    print(f"load at end {_load()}")
    return 0


def _load() -> str:
    return "/".join(f"{v:.1f}" for v in os.getloadavg())


def _environment(checkout: Path | None) -> dict:
    env = dict(os.environ)
    # warm means with the compiled bytecode of the previous run, as a user's second run has
    # it: a shell that sets PYTHONDONTWRITEBYTECODE would compile tcscframe's modules anew
    # in every process (about 0.2 s of start-up)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if checkout is not None:  # the other version's packages ahead of the installed ones
        env["PYTHONPATH"] = os.pathsep.join([str(checkout), str(checkout / "plugins")])
    return env


def _folder(checkout: Path | None) -> Path:
    """Where a command of ``checkout`` runs: ``python -c`` and ``-m`` put the working folder
    first on the path, ahead of ``PYTHONPATH``, so a baseline runs in its own checkout."""
    return ROOT if checkout is None else checkout.resolve()


def _timed(command, checkout) -> tuple[float, float, subprocess.CompletedProcess]:
    """Wall and CPU seconds (user + sys of the process and its children) of ``command``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=_environment(checkout),
                          cwd=_folder(checkout))
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    return wall, cpu, done


def _fresh_process_times(case, checkout) -> dict:
    python = sys.executable
    out = {}
    out["interpreter start-up (python -c pass)"], _, _ = _timed([python, "-c", "pass"], checkout)
    out["+ imports (import tcscframe.cli)"], _, _ = _timed(
        [python, "-c", "import tcscframe.cli"], checkout)
    out["+ plugin discovery (registry)"], _, _ = _timed(
        [python, "-c", "import tcscframe.cli; from tcscframe.registry import get_registry; "
                       "get_registry()"], checkout)
    with tempfile.TemporaryDirectory() as folder:
        result = Path(folder) / "out"
        wall, cpu, done = _timed([python, "-m", "tcscframe", "-q", "run", str(case), "--out",
                                  str(result)], checkout)
        if done.returncode not in (0, 3):
            raise SystemExit(f"the command ended with exit {done.returncode}: "
                             f"{done.stderr[-800:]}")
        import json

        timings = json.loads((result / "result.json").read_text())["timings_s"]
    out["whole command: wall"], out["whole command: CPU (user+sys, with workers)"] = wall, cpu
    out["load (1 min)"] = os.getloadavg()[0]
    for stage, seconds in timings.items():
        out[f"stage {stage}"] = seconds
    out["outside the stages (start-up, load, record, write)"] = wall - timings.get("total", 0)
    return out


def _print_fresh(name: str, values: dict) -> None:
    print(f"\nwhole command, fresh processes ({name}; median of {len(values['load (1 min)'])}, "
          f"wall seconds unless said):")
    for key, series in values.items():
        print(f"  {key:<56}{statistics.median(series):>8.2f}")
    wall = statistics.median(values["whole command: wall"])
    print(f"  ratio to the {TARGET_S:g} s target: {wall / TARGET_S:.2f}")


def _print_ratios(baseline: dict, this: dict) -> None:
    print("\nthis / baseline (medians of the same alternating runs):")
    for key in ("whole command: wall", "whole command: CPU (user+sys, with workers)",
                "+ plugin discovery (registry)"):
        print(f"  {key:<56}{statistics.median(this[key]) / statistics.median(baseline[key]):>8.2f}")


_IMPORT_LINE = re.compile(r"import time:\s+(\d+) \|\s+(\d+) \|(\s*)(\S+)")


def _import_self_times(command, checkout) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-X", "importtime", *command], capture_output=True,
                          text=True, env=_environment(checkout), cwd=_folder(checkout))
    totals: dict[str, float] = defaultdict(float)
    for line in done.stderr.splitlines():
        match = _IMPORT_LINE.match(line)
        if match:
            totals[match.group(4).split(".")[0]] += int(match.group(1)) / 1e6
    return totals


def _print_imports(name: str, case, checkout) -> None:
    start = _import_self_times(["-c", "import tcscframe.cli; from tcscframe.registry import "
                                      "get_registry; get_registry()"], checkout)
    with tempfile.TemporaryDirectory() as folder:
        whole = _import_self_times(["-m", "tcscframe", "-q", "run", str(case), "--out",
                                    str(Path(folder) / "out")], checkout)
    print(f"\nimports ({name}; python -X importtime, self seconds by top-level package, "
          f"load {_load()}):")
    print(f"  {'package':<28}{'start-up':>10}{'command':>10}")
    for package in sorted(whole, key=whole.get, reverse=True)[:14]:
        print(f"  {package:<28}{start.get(package, 0.0):>10.3f}{whole[package]:>10.3f}")
    print(f"  {'all':<28}{sum(start.values()):>10.3f}{sum(whole.values()):>10.3f}")


def _in_process(case, repeat: int) -> None:
    from tcscframe.pipeline import Progress, execute
    from tcscframe.registry import get_registry
    from tcscframe.schema import load_experiment

    registry = get_registry()
    runs = []
    for _ in range(repeat):
        loaded = load_experiment(case, registry)
        with tempfile.TemporaryDirectory() as folder:
            before, start = os.times(), time.perf_counter()
            state, record = execute(loaded, folder, None, registry, Progress(None))
            wall, after = time.perf_counter() - start, os.times()
        runs.append((wall, after.user + after.system - before.user - before.system,
                     after.children_user + after.children_system - before.children_user
                     - before.children_system, dict(record.timings_s)))
    print(f"\nin process (median of {repeat}; load {_load()}):")
    for stage in runs[0][3]:
        print(f"  stage {stage:<50}{statistics.median(r[3][stage] for r in runs):>8.2f}")
    print(f"  {'wall (stages, record, files)':<56}{statistics.median(r[0] for r in runs):>8.2f}")
    print(f"  {'CPU of this process':<56}{statistics.median(r[1] for r in runs):>8.2f}")
    print(f"  {'CPU of the worker processes':<56}{statistics.median(r[2] for r in runs):>8.2f}")
    _pieces(state)


def _pieces(state) -> None:
    """Each figure and each controller's deployable forms again, one at a time, CPU s."""
    from threadpoolctl import threadpool_limits

    from tcscframe.run.deploy import deployment_tasks
    from tcscframe.run.outputs import figure_tasks, plan_outputs, prepare_figures

    t0 = time.process_time()
    prepare_figures()
    print(f"\none at a time, in this process (CPU s; load {_load()}):")
    print(f"  {'import matplotlib (first time here)':<56}{time.process_time() - t0:>8.3f}")
    with threadpool_limits(limits=1, user_api="blas"):
        for key, task in figure_tasks(state, list(plan_outputs(state).figures)).items():
            t0 = time.process_time()
            task()
            print(f"  {'figure ' + key:<56}{time.process_time() - t0:>8.3f}")
        for label, task in deployment_tasks(state.experiment.outputs, state).items():
            t0 = time.process_time()
            task()
            print(f"  {'deployable forms of ' + label:<56}{time.process_time() - t0:>8.3f}")


if __name__ == "__main__":
    sys.exit(main())
