"""The psse-case plant on the component assembler, per stage: load flow + equilibrium, analytic
linearisation (Jacobians and network elimination), eigenvalues, with the state count and peak
memory, on a 14-bus, a 39-bus, a 68-bus and 599-state systems.

Cases (RAW v33 + DYR; the last three written to a temporary folder by this script):

- ``case14``: the shipped ``case14.raw`` with classical machines (no DYR);
- ``39-bus``: PST's ``datane`` (New England) with GENROU machines: PST's transient data plus
  typical subtransient data (``X''d = Xl + 0.7 (X'd - Xl)``, ``T''do = 0.03 s``,
  ``T''qo = 0.05 s``; PST's case has none), for timing only;
- ``68-bus``: PST's ``data16m`` (NETS-NYPS) with GENROU from its mac_sub data (the same
  model but for PST's constant mechanical torque in the swing); its oscillatory modes are
  compared with the pst-case plant's (exciters, stabilisers and load models removed);
- ``x15+SEXS+TGOV1`` (when the library's exciters and governors are present): 15 such copies
  with a SEXS exciter and a TGOV1 governor on each of the 60 machines, 599 states;
- ``Kundur x25``: 25 copies of the shipped Kundur RAW + DYR tied in a ladder by 25 km lines
  between buses 6 and 10 of neighbouring copies (one swing bus): 100 GENROU machines, 275
  buses, 599 states.

Usage: ``python benchmarks/bench_dynamic.py [--repeat 7]``. Prints the load (``uptime``)
first, then per case the median wall times (ms) of ``repeat`` runs of each stage, of their sum
and the median CPU time of the three (less sensitive to the shared machine's load), and the
peak memory of one pass (tracemalloc).
BLAS runs on one thread (threadpoolctl), as in a run.
"""

from __future__ import annotations

import argparse
import os
import sys
import statistics
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from tcscframe.registry import get_registry
from tcscframe.types import OperatingPoint

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from pst_to_psse import pst_to_psse  # noqa: E402  (a script beside this one, not a package)

CASES = Path(__file__).resolve().parents[1] / "plugins" / "tcscframe_matpower" / "cases"


def kundur_chain(copies: int, folder: Path, controls: tuple = ()):
    """``copies`` Kundur systems (bus numbers + 100 c), buses 6 and 10 of neighbours tied by
    25 km lines (a ladder); only copy 0 keeps its swing bus."""
    text = (CASES / "kundur-two-area.raw").read_text().splitlines()
    sections, current = {}, None
    header, body = text[:3], text[3:]
    order = ["bus", "load", "shunt", "gen", "branch", "transformer"]
    section = 0
    for line in body:
        if line.startswith("0 /") or line in ("0", "Q"):
            section += 1
            continue
        if section < len(order):
            sections.setdefault(order[section], []).append(line)
    out = list(header)

    def shift(line, c, fields=1):
        parts = line.split(", ")
        for k in range(fields):
            parts[k] = str(int(parts[k]) + 100 * c)
        return ", ".join(parts)

    for name in order:
        for c in range(copies):
            lines = sections[name]
            k = 0
            while k < len(lines):
                line = lines[k]
                if name == "bus":
                    line = shift(line, c)
                    if c and line.split(", ")[3] == "3":
                        parts = line.split(", ")
                        parts[3] = "2"
                        line = ", ".join(parts)
                    out.append(line)
                elif name in ("branch", "transformer"):
                    out.append(shift(line, c, 2))
                    if name == "transformer":
                        out += lines[k + 1:k + 4]
                        k += 3
                else:
                    out.append(shift(line, c))
                k += 1
        if name == "branch":
            for c in range(copies - 1):
                for bus in (6, 10):
                    out.append(f"{bus + 100 * c}, {bus + 100 * (c + 1)}, '1', 0.0025, 0.025, "
                               "0.04375, 0, 0, 0, 0, 0, 0, 0, 1, 1, 25.0, 1, 1")
        out.append(f"0 / END OF {name.upper()} DATA")
    out += ["0 / END OF AREA DATA"] + ["0"] * 12 + ["Q"]
    raw = folder / "kundur-chain.raw"
    raw.write_text("\n".join(out) + "\n")
    records = [line for line in (CASES / "kundur-two-area.dyr").read_text().splitlines()
               if not line.startswith("/")]
    records += [f"{bus} {control} /" for bus in (1, 2, 3, 4) for control in controls]
    dyr = folder / "kundur-chain.dyr"
    dyr.write_text("\n".join(f"{int(r.split()[0]) + 100 * c} " + r.split(None, 1)[1]
                             for c in range(copies) for r in records) + "\n")
    return raw, dyr


def _controls_present() -> bool:
    import importlib.util

    return all(importlib.util.find_spec(f"tcscframe.grid.components.{m}") is not None
               for m in ("exciters", "governors"))


def stages(plant, lineariser):
    """Wall times of the three stages and the CPU time of all three (s)."""
    op = OperatingPoint("base")
    c0, t0 = time.process_time(), time.perf_counter()
    eq = plant.equilibrium(op)
    t1 = time.perf_counter()
    model = lineariser.linearise(plant, eq)
    t2 = time.perf_counter()
    eigenvalues = np.linalg.eigvals(model.A)
    t3, c3 = time.perf_counter(), time.process_time()
    return (t1 - t0, t2 - t1, t3 - t2, c3 - c0), eigenvalues


def measure(label, parameters, repeat, lineariser):
    plant = get_registry().create("plant", "psse-case", parameters)
    times = [stages(plant, lineariser)[0] for _ in range(repeat)]
    tracemalloc.start()
    _, eigenvalues = stages(plant, lineariser)
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    medians = [1e3 * statistics.median(t[k] for t in times) for k in range(4)]
    total = 1e3 * statistics.median(sum(t[:3]) for t in times)
    print(f"{label:15s} {len(plant.network.buses):5d} {len(plant.state_names):6d} "
          + " ".join(f"{m:9.1f}" for m in medians[:3]) + f" {total:9.1f} {medians[3]:9.1f} "
          f"{peak:8.1f}")
    return plant, eigenvalues


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    with threadpool_limits(1):
        run(args)


def run(args):
    registry = get_registry()
    lineariser = registry.create("lineariser", "analytic")
    print(f"load: {os.getloadavg()[0]:.2f} (1-min average), repeat {args.repeat}")
    print(f"{'case':15s} {'buses':>5s} {'states':>6s} {'eq ms':>9s} {'lin ms':>9s} "
          f"{'eig ms':>9s} {'total ms':>9s} {'CPU ms':>9s} {'peak MB':>8s}")
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        measure("case14", {"raw": "case14.raw", "outputs": ["G1.omega"]}, args.repeat,
                lineariser)
        raw, dyr = pst_to_psse("datane", folder, typical_subtransient=True)
        measure("39-bus", {"raw": str(raw), "dyr": str(dyr)}, args.repeat, lineariser)
        raw, dyr = pst_to_psse("data16m", folder)
        _, ours = measure("68-bus", {"raw": str(raw), "dyr": str(dyr)}, args.repeat,
                          lineariser)
        raw, dyr = kundur_chain(25, folder)
        measure("Kundur x25", {"raw": str(raw), "dyr": str(dyr)}, args.repeat, lineariser)
        if _controls_present():
            # 60 machines with GENROU + SEXS + TGOV1: 10 states each
            raw, dyr = kundur_chain(15, folder, ("'SEXS' 1 0.1 10 200 0.01 -10 10",
                                                 "'TGOV1' 1 0.05 0.5 1.2 0.0 2.1 7.0 0.0"))
            measure("x15+SEXS+TGOV1", {"raw": str(raw), "dyr": str(dyr),
                                       "inputs": ["G1.Pref"]}, args.repeat,
                    lineariser)
    pst = registry.create("plant", "pst-case", {
        "file": "data16m", "overrides": {"exc_con": [], "pss_con": [], "load_con": [],
                                         "ignore_tables": ["tg_con", "lmod_con", "rlmod_con"]}})
    theirs = np.linalg.eigvals(lineariser.linearise(
        pst, pst.equilibrium(OperatingPoint("base"))).A)
    frequency, damping = [], []
    for mode in theirs[theirs.imag > 0.5]:
        near = ours[np.argmin(np.abs(ours - mode))]
        frequency.append(abs(near.imag - mode.imag) / mode.imag)
        damping.append(abs(near.real / abs(near) - mode.real / abs(mode)))
    print(f"68-bus GENROU (psse-case) vs mac_sub (pst-case), {len(frequency)} oscillatory "
          f"modes: frequency within {100 * max(frequency):.2f} %, damping within "
          f"{100 * max(damping):.2f} points")


if __name__ == "__main__":
    main()
