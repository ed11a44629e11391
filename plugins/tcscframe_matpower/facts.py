"""FACTS devices of the psse-case plant: SVCs from DYR ``CSVGN1`` records and TCSCs from the
``facts:`` parameter.

- **SVC**: as in PSS/E, a ``CSVGN1`` record names a generator record of the RAW file (bus and
  machine ID) that holds the SVC in the load flow (a PV bus with ``PG = 0`` and its Q range;
  ``MBASE`` is the reactor rating). That generator is no machine: it becomes the network
  device ``SVC<k>`` (``k`` counting the CSVGN1 generators in RAW order) whose susceptance at
  the operating point is the load flow's ``Q / |V|^2``.
- **TCSC**: PSS/E has no standard DYR record for a TCSC (its FACTS records are load-flow data,
  refused by the RAW reader), so ``facts: {TCSC1: {branch: "7-8", reactance: 0.02,
  time_constant: 0.02, limits: [0.0, 0.05]}}`` puts one in series with a line's series
  impedance (:class:`~tcscframe.grid.components.facts.TCSC`), at ``reactance`` (pu on the
  system base, capacitive positive) in the load flow.

Units: pu on the system base ``SBASE``, times in s.
"""

from __future__ import annotations

import re

import numpy as np
from pydantic import PositiveFloat, model_validator

from tcscframe.errors import ModelError
from tcscframe.grid.components.devices import NetworkDevice
from tcscframe.grid.components.facts import TCSC
from tcscframe.interfaces import StrictParameters


#: Relative margin within which a scheduled reactance counts as on its limit: the component
#: library's for a steady state on a limit (``tcscframe.grid.components.control``).
ON_LIMIT = 1e-9


class TcscData(StrictParameters):
    """A TCSC in series with one branch: ``branch`` as ``lines_out`` names one
    (``"7-8"``: the only circuit between buses 7 and 8; ``"7-8/2"``: the second listed);
    ``reactance``: its scheduled reactance ``X_0`` (pu on SBASE, capacitive positive; the set
    point ``TCSC<k>.Xref`` is ``X_0`` at every operating point), within the limits, on one
    of them admitted (:func:`limit_reached`); ``time_constant``: the firing-control lag (s);
    ``limits``: ``[X_min, X_max]`` non-windup, ``X_min < X_max`` (pu; none by default)."""

    branch: str
    reactance: float = 0.0
    time_constant: PositiveFloat = 0.02
    limits: tuple[float, float] | None = None

    @model_validator(mode="after")
    def _within_limits(self):
        if self.limits is not None:
            low, high = self.limits
            if not low < high:
                raise ValueError(f"limits [{low}, {high}] must be [X_min, X_max] with "
                                 "X_min < X_max")
            if not low <= self.reactance <= high:
                raise ValueError(f"reactance {self.reactance} must lie within the limits "
                                 f"[{low}, {high}]")
        return self


def limit_reached(data: TcscData) -> str | None:
    """``"lower"`` or ``"upper"`` when the scheduled reactance is on that limit (within
    :data:`ON_LIMIT`, relative), else ``None``."""
    if data.limits is None:
        return None
    margin = ON_LIMIT * max(1.0, abs(data.reactance))
    low, high = data.limits
    if data.reactance <= low + margin:
        return "lower"
    return "upper" if data.reactance >= high - margin else None


def check_names(devices: dict) -> dict:
    """The ``facts:`` keys name TCSCs: ``TCSC1``, ``TCSC2``..."""
    for name in devices:
        if not re.fullmatch(r"TCSC[1-9][0-9]*", name):
            raise ValueError(f"{name!r}: a FACTS device is named TCSC<k> (k = 1, 2, ...)")
    return devices


def tcsc_branches(plant) -> dict[str, int]:
    """``{name: network branch index}`` of the ``facts:`` TCSCs, each on a line (no tap, no
    phase shift) in service, one device per branch."""
    found, br = {}, plant.network.branches
    for name, data in plant.parameters.facts.items():
        rows = plant._branch_rows(data.branch, field=f"facts: {name}: branch")
        if len(rows) != 1:
            raise ModelError(f"facts: {name}: branch {data.branch!r} names {len(rows)} "
                             "circuits; name one as '<from>-<to>/<circuit>'")
        k = int(rows[0])
        if not br.in_service[k]:
            raise ModelError(f"facts: {name}: branch {data.branch!r} is out of service")
        if (br.tap[k] not in (0.0, 1.0)) or br.shift[k] != 0.0:
            raise ModelError(f"facts: {name}: branch {data.branch!r} has an off-nominal tap "
                             "or a phase shift; a TCSC sits in series with a line")
        if k in found.values():
            raise ModelError(f"facts: {name}: branch {data.branch!r} already carries a TCSC")
        highest = data.reactance if data.limits is None else data.limits[1]
        if highest >= br.reactance[k]:
            raise ModelError(f"facts: {name}: reactance {highest:g} is not below the "
                             f"branch's series reactance {br.reactance[k]:g} pu (a TCSC "
                             "compensates part of it)")
        found[name] = k
    return found


def tcsc_devices(plant) -> list[NetworkDevice]:
    """The TCSC network devices (terminals: the branch's from and to bus), each with its
    scheduled reactance as the value its initialisation holds."""
    br, devices = plant.network.branches, []
    for name, k in plant.tcsc_branch.items():
        data = plant.parameters.facts[name]
        low, high = data.limits if data.limits is not None else (None, None)
        if limit_reached(data):
            # scheduled on a limit, its Xref is no input (check_driven_limits): X follows a
            # constant set point and never leaves X_0, so the limits never act; the component
            # library refuses a steady state on a limit (a limit holding a state the system
            # drives makes the linear model one-sided), which cannot happen to this one
            low = high = None
        block = TCSC(name, data.time_constant, float(br.resistance[k]),
                     float(br.reactance[k]), low, high)
        devices.append(NetworkDevice(name, (int(br.from_bus[k]), int(br.to_bus[k])), block,
                                     {"X": data.reactance}))
    return devices


def check_driven_limits(plant, inputs) -> None:
    """Refuse ``TCSC<k>.Xref`` among ``inputs`` for a TCSC scheduled on a limit: a controller
    modulating it would move ``X`` freely into the range and not at all beyond the limit,
    which no linear model represents."""
    for name, data in plant.parameters.facts.items():
        side = limit_reached(data)
        if side and f"{name}.Xref" in inputs:
            raise ModelError(f"inputs: {name}.Xref cannot be driven: {name}'s reactance "
                             f"{data.reactance:g} is on its {side} limit (limits "
                             f"{list(data.limits)}), which would hold X on one side of any "
                             "modulation; schedule it inside the limits to drive it")


def svc_generators(plant, records, on, row_of) -> dict[int, tuple]:
    """``{generator row: (name, record)}`` of the CSVGN1 generators, checked: no active power
    scheduled, no other generator in service at the bus, not the swing bus."""
    case, found = plant.case, {}
    buses = case.gen[on, 0].astype(int)
    for g in sorted(records):
        record = records[g]
        where = f"{case.file}:{case.gen_lines[g]}"
        if abs(case.gen[g, 1]) > 1e-9:
            raise ModelError(f"{where}: generator {int(case.gen[g, 0])} "
                             f"{case.gen_ids[g]!r} holds the SVC of {record.where} "
                             f"(CSVGN1) and must schedule PG = 0, not {case.gen[g, 1]:g}")
        bus = int(case.gen[g, 0])
        if np.count_nonzero(buses == bus) > 1:
            raise ModelError(f"{record.where}: the CSVGN1 SVC at bus {bus} shares its bus "
                             "with another generator in service; give it a bus of its own")
        if case.bus[row_of[bus], 1] == 3:
            raise ModelError(f"{record.where}: the CSVGN1 SVC is at the swing bus {bus}; the "
                             "swing bus needs a machine")
        found[g] = (f"SVC{len(found) + 1}", record)
    return found
