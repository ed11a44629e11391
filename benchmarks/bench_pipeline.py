"""Wall time of a whole experiment, stage by stage (default: the paper case).

Usage::

    python benchmarks/bench_pipeline.py [cases/kundur-tcsc-2007.yaml] [--repeat 1]

Prints each stage's time from ``result.json`` (median over repeats), the total, and the ratio
to the paper's 4 800 s MATLAB design (Kuiava, Ramos & Bretas 2007: "approximately 1 hour and
20 minutes" on a Pentium IV 2.4 GHz).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from tcscframe.errors import InfeasibleError
from tcscframe.pipeline import Progress, run_experiment

PAPER_DESIGN_TIME_S = 4800.0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", nargs="?", default=str(Path(__file__).resolve().parents[1]
                                                          / "cases" / "kundur-tcsc-2007.yaml"))
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args(argv)
    runs = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as folder:
            start = time.perf_counter()
            try:
                result = run_experiment(args.case, Path(folder) / "out", progress=Progress(None))
            except InfeasibleError as exc:
                print(f"infeasible: {exc}", file=sys.stderr)
                return 3
            runs.append((time.perf_counter() - start, result))
    stages = runs[0][1]["timings_s"].keys()
    print(f"case: {args.case}   repeats: {args.repeat}")
    print(f"{'stage':<14}{'median (s)':>12}")
    for stage in stages:
        print(f"{stage:<14}{statistics.median(r['timings_s'][stage] for _, r in runs):>12.2f}")
    wall = statistics.median(w for w, _ in runs)
    print(f"{'wall (incl. report)':<20}{wall:>6.2f}")
    design = runs[0][1].get("design", {})
    design_time = sum(s["wall_time_s"] for s in design.get("stages", []))
    if design_time:
        print(f"design (synthesis stages): {design_time:.2f} s with backend "
              f"{design.get('backend')}; ratio to the paper's {PAPER_DESIGN_TIME_S:.0f} s: "
              f"1/{PAPER_DESIGN_TIME_S / design_time:.0f}")
    print(f"whole run vs the paper's design alone: 1/{PAPER_DESIGN_TIME_S / wall:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
