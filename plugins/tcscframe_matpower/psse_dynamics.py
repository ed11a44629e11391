"""The dynamics of a psse-case plant's generators (:mod:`.psse`) from its DYR file: each
in-service generator's machine, exciter, stabiliser and governor blocks (the models of
``tcscframe.grid.components.assembly.dyr_models``), the CSVGN1 records that make a generator
an SVC, and a classical machine with the ``machines`` / ``default_machine`` data where the DYR
file names no machine. Every refusal names ``FILE:LINE``.

Units: machine data pu on ``MBASE``, the system base ``SBASE`` in MVA, times in s.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from tcscframe import grid
from tcscframe.errors import ModelError
from tcscframe.grid.components import assembly
from tcscframe.grid.components.machines import classical

from .plant import CASES_DIR

#: The order blocks of one generator are initialised in (a stabiliser's rest output before
#: the exciter that adds it; the governor from the machine's mechanical power).
KIND_ORDER = ("machine", "stabiliser", "exciter", "governor")


def resolve_dyr_file(name: str):
    """A DYR file: a path (absolute or relative to the current directory) or a shipped name."""
    from pathlib import Path

    path = Path(name).expanduser()
    if path.is_file():
        return path.resolve()
    for candidate in (CASES_DIR / name, CASES_DIR / f"{name}.dyr"):
        if candidate.is_file():
            return candidate
    shipped = ", ".join(sorted(p.name for p in CASES_DIR.glob("*.dyr")))
    raise ModelError(f"dyr: {name!r} not found (neither a file nor a shipped DYR file; "
                     f"shipped: {shipped})")


def dyr_blocks(plant, labels, on, rating):
    """``({generator row: {kind: block}}, {generator row: CSVGN1 record})`` from the DYR file
    (module docstring; ``labels`` and ``rating`` over the in-service generator rows ``on``)."""
    p, case = plant.parameters, plant.case
    found, svc = {}, {}
    if p.dyr is None:
        return found, svc
    models = assembly.dyr_models()
    index = {(int(case.gen[g, 0]), case.gen_ids[g]): k for k, g in enumerate(on)}
    seen = defaultdict(dict)
    ignored = {m.upper() for m in p.ignore_models}
    for record in grid.read_dyr(resolve_dyr_file(p.dyr)):
        if record.model in ignored:
            continue
        if record.model not in models:
            raise ModelError(f"{record.where}: DYR model {record.model!r} is not supported "
                             f"(supported: {', '.join(sorted(models))}); list it in "
                             "ignore_models to drop it")
        kind, factory = models[record.model]
        key = (record.bus, record.identifier)
        if key not in index:
            raise ModelError(f"{record.where}: {record.model} for bus {record.bus} machine "
                             f"{record.identifier!r}: no such generator in service in the "
                             "RAW file")
        k = index[key]
        if kind in seen[k]:
            raise ModelError(f"{record.where}: a second {kind} model for bus {record.bus} "
                             f"machine {record.identifier!r} (first on line {seen[k][kind]})")
        seen[k][kind] = record.line
        label = labels[k]
        if kind == "facts":
            # checked here (the factory's parameter errors name FILE:LINE); built as a
            # network device once its name is known
            svc[int(on[k])] = (record, factory(record, "SVC", rating[k],
                                               system_base_mva=case.base_mva))
            continue
        if kind == "machine":
            block = factory(record, label, rating[k],
                            source_impedance=complex(case.gen_source_impedance[on[k]]),
                            system_base_mva=case.base_mva,
                            base_frequency_hz=p.base_frequency_hz)
        else:
            # every control factory takes the system base (ESST3A's current input is on it)
            block = factory(record, f"{label}.{record.model}", rating[k],
                            system_base_mva=case.base_mva)
        found.setdefault(int(on[k]), {})[kind] = block
    for k, kinds in seen.items():
        if "facts" in kinds and len(kinds) > 1:
            other = min(line for kind, line in kinds.items() if kind != "facts")
            raise ModelError(f"{p.dyr}:{other}: {labels[k]} holds a CSVGN1 SVC (line "
                             f"{kinds['facts']}) and cannot also have machine or control "
                             "models")
    for g, blocks in found.items():
        k = int(np.flatnonzero(on == g)[0])
        if "machine" not in blocks:
            line = min(seen[k].values())
            raise ModelError(f"{p.dyr}:{line}: {labels[k]} has control models but no machine "
                             "model in the DYR file")
        for kind in ("exciter", "stabiliser"):
            if kind in blocks and blocks["machine"].field_row is None:
                raise ModelError(f"{p.dyr}:{seen[k][kind]}: {labels[k]} is a classical machine "
                                 f"(no field winding): its {kind} model has nothing to act on; "
                                 "list the model in ignore_models")
    return found, svc


def assemble_generators(plant, on, dyr):
    """Each in-service machine's blocks: the DYR file's, a classical machine with the
    parameters' data where it names no machine (module docstring)."""
    p, case = plant.parameters, plant.case
    rating = np.where(case.gen[on, 6] > 0, case.gen[on, 6], case.base_mva)
    generators = []
    for k, label in enumerate(plant.labels):
        blocks = dyr.get(int(on[k]), {})
        if "machine" not in blocks:
            data = p.machines.get(label, p.default_machine)
            source = complex(case.gen_source_impedance[on[k]]) \
                if case.gen_source_impedance is not None else 0j
            blocks["machine"] = classical(
                label, data.inertia_h, data.damping, data.transient_reactance,
                max(source.real, 0.0), machine_base_mva=rating[k],
                system_base_mva=case.base_mva, base_frequency_hz=p.base_frequency_hz)
        ordered = tuple(blocks[kind] for kind in KIND_ORDER if kind in blocks)
        generators.append(assembly.Generator(label, int(plant.machine_bus[k]), ordered))
    return generators


__all__ = ["KIND_ORDER", "assemble_generators", "dyr_blocks", "resolve_dyr_file"]
