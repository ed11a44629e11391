"""The RAW case of a psse-case plant (:mod:`.psse`) at an operating point: loads and
generation scaled, lines out (a branch named ``"f-t"`` or ``"f-t/k"``), the admittance
matrices of the dynamic system and of the load flow, and each machine's share of its bus's
solved generation.

Units: pu on the system base ``SBASE``.
"""

from __future__ import annotations

import numpy as np

from tcscframe import grid
from tcscframe.errors import ModelError

from .psse_parameters import PsseOperatingPoint


def network_at(plant, op: PsseOperatingPoint):
    """Branches, the dynamic system's and the load flow's admittance matrices, loads
    (constant power, and the RAW file's constant-current and constant-admittance parts,
    all scaled alike) and generation of an operating point."""
    net = plant.network
    zero = np.zeros(len(net.buses), complex)
    parts = [net.load, zero if net.load_current is None else net.load_current,
             zero if net.load_admittance is None else net.load_admittance]
    scale = np.full(len(net.buses), op.load_scale * (1 + 1j))
    numbers = {name[3:]: k for k, name in enumerate(net.names)}
    for bus, factor in op.loads.items():
        if bus not in numbers or set(factor) - {"p", "q"}:
            raise ModelError(f"loads: {bus!r} is not a bus of {plant.case.file} (or not "
                             "{p, q} scalings)")
        k = numbers[bus]
        scale[k] = scale[k].real * factor.get("p", 1.0) \
            + 1j * scale[k].imag * factor.get("q", 1.0)
    load = tuple(part.real * scale.real + 1j * part.imag * scale.imag for part in parts)
    generation = net.generation.copy()
    scaled = net.bus_type != grid.BusType.SLACK
    generation[scaled] = generation[scaled].real * op.generation_scale \
        + 1j * generation[scaled].imag
    service = net.branches.in_service.copy()
    for line in op.lines_out:
        rows = branch_rows(plant, line)
        carrying = [n for n, k in plant.tcsc_branch.items() if k in rows]
        if carrying:
            raise ModelError(f"lines_out: {line!r} carries {carrying[0]}; a line with a "
                             "TCSC cannot be taken out")
        service[rows] = False
    branches = net.branches.with_service(service)
    # sparse: the load flow's sparse Newton steps are the faster from ~100 buses on
    # (benchmarks/bench_grid.py); the assembler densifies it for the network Jacobian
    network = plant._network(branches)
    ybus = network.admittance_matrix([plant.parameters.facts[n].reactance
                                      for n in plant.tcsc_branch])
    return branches, network.fixed, ybus, load, generation


def branch_rows(plant, line: str, field: str = "lines_out"):
    """The network branch indices ``line`` names: ``"f-t"`` every circuit between RAW buses
    ``f`` and ``t``, ``"f-t/k"`` the ``k``-th listed; an error naming ``field`` otherwise."""
    ends, _, circuit = line.partition("/")
    numbers = {name[3:]: k for k, name in enumerate(plant.network.names)}
    parts = ends.split("-")
    br = plant.network.branches
    if len(parts) == 2 and all(b in numbers for b in parts):
        f, t = (numbers[b] for b in parts)
        rows = np.flatnonzero(((br.from_bus == f) & (br.to_bus == t))
                              | ((br.from_bus == t) & (br.to_bus == f)))
        if circuit:
            rows = rows[int(circuit) - 1:int(circuit)] if circuit.isdigit() else []
        if len(rows):
            return rows
    raise ModelError(f"{field}: {line!r} is not a branch of {plant.case.file} "
                     "('<from>-<to>' or '<from>-<to>/<circuit>')")


def machine_powers(plant, bus_generation, generation_scale):
    """Each machine's share of its bus's solved generation (pu): several machines at a bus
    share P as scheduled (at the swing bus, the solved total in proportion to the schedule,
    equally if all are 0) and Q in proportion to their Q ranges ``QT - QB`` (equally when a
    range is not finite or all are 0), as MATPOWER's ``pfsoln`` divides Q."""
    gen, base = plant.case.gen[plant._gen_rows], plant.case.base_mva
    bus = plant.machine_bus
    powers = bus_generation[bus].copy()
    for b in np.unique(bus):
        at = np.flatnonzero(bus == b)
        if at.size == 1:
            continue
        total = bus_generation[b]
        scheduled = gen[at, 1] / base
        if plant.network.bus_type[b] != grid.BusType.SLACK:
            scheduled = scheduled * generation_scale
        share_p = scheduled / scheduled.sum() if scheduled.sum() else np.full(at.size,
                                                                              1 / at.size)
        spread = gen[at, 3] - gen[at, 4]
        share_q = spread / spread.sum() if np.all(np.isfinite(spread)) and spread.sum() > 0 \
            else np.full(at.size, 1 / at.size)
        powers[at] = total.real * share_p + 1j * total.imag * share_q
    return powers


__all__ = ["branch_rows", "machine_powers", "network_at"]
