"""Time of the shipped 39-bus coordinated PSS case, the whole command, against the issue's 60 s.

Usage: ``python benchmarks/bench_pst_39bus_coordinated.py [--repeat 3]``. Runs
``tcscframe run cases/pst-39bus-coordinated-damping.yaml`` as a fresh process ``repeat``
times (Python start-up and plugin discovery included, as a user runs it) and prints per run
the command's wall time, its CPU (user + system of the child), the run's own clock from
``result.json`` (``timings_s``: design, verification, total) and the design's smallest
specification margin; then the medians and the ratio of the median wall time to 60 s. The
load (``os.getloadavg``) is printed before each run: the 2 cores are shared, and a run's wall
time follows the load while its CPU does not (docs/pst-cases.md section 9).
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

REPO = Path(__file__).resolve().parents[1]
CASE = REPO / "cases" / "pst-39bus-coordinated-damping.yaml"
TARGET_S = 60.0


def child_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def one_run(folder: Path) -> dict:
    """One fresh ``tcscframe run`` of the case into ``folder``: its times and margin."""
    command = [sys.executable, "-m", "tcscframe.cli", "-q", "run", str(CASE), "--out",
               str(folder)]
    cpu, start = child_cpu_s(), time.perf_counter()
    subprocess.run(command, check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    wall, cpu = time.perf_counter() - start, child_cpu_s() - cpu
    result = json.loads((folder / "result.json").read_text(encoding="utf-8"))
    timings = result["timings_s"]
    return {"wall": wall, "cpu": cpu, "design": timings["design"],
            "verify": timings["verify"], "total": timings["total"],
            "margin": result["design"]["diagnostics"]["smallest_margin"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    runs = []
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(args.repeat):
            load = os.getloadavg()[0]
            run = one_run(Path(scratch) / f"run-{k}")
            runs.append(run)
            print(f"run {k + 1}: load {load:.1f}  wall {run['wall']:.1f} s  cpu "
                  f"{run['cpu']:.1f} s  run clock: design {run['design']:.1f} s, verify "
                  f"{run['verify']:.2f} s, total {run['total']:.1f} s  margin "
                  f"{run['margin']:+.6f}", flush=True)
    median = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
    print(f"median of {len(runs)}: wall {median['wall']:.1f} s, cpu {median['cpu']:.1f} s, "
          f"design {median['design']:.1f} s, verify {median['verify']:.2f} s, total "
          f"{median['total']:.1f} s")
    print(f"median wall / {TARGET_S:.0f} s target: {median['wall'] / TARGET_S:.2f}; "
          f"cpu / target: {median['cpu'] / TARGET_S:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
