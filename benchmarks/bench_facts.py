"""What FACTS devices cost the psse-case plant, per stage (load flow + equilibrium, analytic
linearisation, eigenvalues; medians of ``repeat`` runs, ms), on Kundur's system from the shipped
RAW + DYR pairs: without devices, with the SVC of ``kundur-two-area-svc.raw/.dyr`` (CSVGN1 at
bus 8), and with that SVC and a TCSC on the first 7-8 circuit (``facts:``); plus the analytic
linear model against central differences of the same plant (largest entry difference of A
relative to its largest entry), the check the tests make.

Usage: ``python benchmarks/bench_facts.py [--repeat 15]``. Prints the load first; BLAS on one
thread, as in a run (the stage timing is ``bench_dynamic.measure``).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_dynamic import measure  # noqa: E402

from tcscframe.registry import get_registry  # noqa: E402
from tcscframe.types import OperatingPoint  # noqa: E402

TCSC = {"TCSC1": {"branch": "7-8/1", "reactance": 0.022, "time_constant": 0.02}}
CASES = {
    "Kundur": {"raw": "kundur-two-area.raw", "dyr": "kundur-two-area.dyr"},
    "Kundur+SVC": {"raw": "kundur-two-area-svc.raw", "dyr": "kundur-two-area-svc.dyr"},
    "Kundur+SVC+TCSC": {"raw": "kundur-two-area-svc.raw", "dyr": "kundur-two-area-svc.dyr",
                        "facts": TCSC},
}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args(argv)
    registry = get_registry()
    lineariser = registry.create("lineariser", "analytic")
    numeric = registry.create("lineariser", "central-difference")
    print(f"load: {os.getloadavg()[0]:.2f} (1-min average), repeat {args.repeat}")
    print(f"{'case':15s} {'buses':>5s} {'states':>6s} {'eq ms':>9s} {'lin ms':>9s} "
          f"{'eig ms':>9s} {'total ms':>9s} {'CPU ms':>9s} {'peak MB':>8s}")
    with threadpool_limits(1):
        plants = {label: measure(label, parameters, args.repeat, lineariser)[0]
                  for label, parameters in CASES.items()}
    for label, plant in plants.items():
        eq = plant.equilibrium(OperatingPoint("base"))
        a, n = lineariser.linearise(plant, eq).A, numeric.linearise(plant, eq).A
        print(f"{label}: analytic vs central-difference A, largest difference "
              f"{np.max(np.abs(a - n)) / np.max(np.abs(n)):.1e} of the largest entry")


if __name__ == "__main__":
    main()
