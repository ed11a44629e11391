"""The psse-case plant: a PSS/E RAW case with the dynamic models of its DYR file, assembled by
:mod:`tcscframe.grid.components.assembly`.

Every in-service generator of the RAW file gets the blocks its DYR records name
(``IBUS 'MODEL' ID``): one machine (``GENCLS``, ``GENROU``, ``GENSAL`` and any other machine in
``tcscframe.grid.components.machines.DYR_MODELS``) and, where the library has them, an
exciter, a stabiliser and a governor (the ``DYR_MODELS`` of the exciter, stabiliser and
governor modules). A generator without a machine record is a classical machine with
``machines`` / ``default_machine`` data (``H``, ``D``, ``X'd`` on ``MBASE``). A record of a
model the library does not have is an error naming ``FILE:LINE`` unless its model is listed
in ``ignore_models``. Machine data are on ``MBASE``; ``ZSORCE = ZR + jZX`` of the RAW generator
record gives the armature resistance (and GENCLS's ``X'd``).

FACTS devices (:mod:`.facts`): a ``CSVGN1`` record makes its RAW generator an SVC
(``SVC<k>``, a network device, not a machine), the ``facts`` parameter puts TCSCs
(``TCSC<k>``) in series with lines; their set points (``SVC<k>.Vref``, ``SVC<k>.Vs``,
``TCSC<k>.Xref``) are inputs and their ports (``SVC<k>.B``, ``.Q``, ``.V``; ``TCSC<k>.X``,
``.P``) signals like a generator's.

Without an exciter a machine's field voltage is a set point (``G<n>.Efd``), without a governor
its mechanical power (``G<n>.Pm``); an exciter's ``Vref`` (``G<n>.Vref``) and a governor's
``Pref`` (``G<n>.Pref``) are set points solved at each operating point. The plant's inputs are
set points (their values add to the solved ones), its outputs any signal of the assembled
system (``G<n>.<port>``, ``bus<k>.V``, ``bus<k>.angle``, ``line<f>-<t>.P``, ``.Q``). Loads are ZIP loads at their
load-flow voltage (``load_model``, constant admittance by default, PSS/E's conversion for
dynamic simulation); the RAW file's constant-current and constant-admittance parts stay so. Angles are relative to ``reference_generator`` (default: the swing bus's).

Units: as :mod:`tcscframe.grid.components.base` (machine quantities pu on ``MBASE``, network
pu on the system base ``SBASE``, angles rad, speeds pu).
"""

from __future__ import annotations

import copy
import dataclasses
from collections import defaultdict

import numpy as np
from pydantic import Field, NonNegativeFloat, PositiveFloat, field_validator, model_validator

from tcscframe import grid
from tcscframe.errors import ModelError
from tcscframe.grid.components import assembly
from tcscframe.grid.components.machines import classical
from tcscframe.interfaces import Plant, PlantVocabulary, StrictParameters
from tcscframe.types import Equilibrium, OperatingPoint

from .facts import (TcscData, check_driven_limits, check_names, limit_reached,
                    svc_generators, tcsc_branches, tcsc_devices)
from .plant import CASES_DIR, MachineData, resolve_case_file

#: The order blocks of one generator are initialised in (a stabiliser's rest output before
#: the exciter that adds it; the governor from the machine's mechanical power).
KIND_ORDER = ("machine", "stabiliser", "exciter", "governor")


class ZipShares(StrictParameters):
    """Shares of a load's P (or Q) held as constant impedance, current and power."""

    impedance: NonNegativeFloat = 1.0
    current: NonNegativeFloat = 0.0
    power: NonNegativeFloat = 0.0

    @model_validator(mode="after")
    def _sums_to_one(self):
        if abs(self.impedance + self.current + self.power - 1.0) > 1e-9:
            raise ValueError("ZIP shares must sum to 1")
        return self


class LoadModel(StrictParameters):
    p: ZipShares = ZipShares()
    q: ZipShares = ZipShares()


class PsseParameters(StrictParameters):
    """``raw``: a shipped RAW file (``case14.raw``, ``kundur-two-area.raw``) or a path; ``dyr``:
    an optional DYR file (shipped name or path); ``ignore_models``: DYR models to drop;
    ``default_machine`` / ``machines``: classical data of generators without a machine
    record; ``inputs``: set points (``G<n>.Pm``, ``G<n>.Efd``, ``G<n>.Vref``...); ``outputs``:
    signals."""

    raw: str = "case14.raw"
    dyr: str | None = None
    ignore_models: list[str] = Field(default_factory=list)
    default_machine: MachineData = MachineData()
    machines: dict[str, MachineData] = Field(default_factory=dict)
    reference_generator: str | None = Field(None, description="default: the swing bus's")
    base_frequency_hz: PositiveFloat = 60.0
    q_limits: bool = False
    load_model: LoadModel = LoadModel()
    facts: dict[str, TcscData] = Field(
        default_factory=dict, description="TCSCs in series with lines (TCSC<k>: {branch, "
        "reactance, time_constant, limits}); SVCs come from CSVGN1 records of the DYR file")
    inputs: list[str] = Field(default_factory=lambda: ["G1.Pm"])
    outputs: list[str] = Field(default_factory=lambda: ["G1.omega"])

    @field_validator("facts")
    @classmethod
    def _facts_names(cls, devices):
        return check_names(devices)


class PsseOperatingPoint(StrictParameters):
    """``load_scale`` multiplies every load (P and Q); ``loads`` single buses' loads
    (``{"7": {"p": 1.1, "q": 1.1}}``, RAW bus numbers); ``generation_scale`` the scheduled P of
    every generator but the swing bus's; ``lines_out`` takes branches out of service (``"7-8"``:
    every circuit between buses 7 and 8; ``"7-8/2"``: the second one listed)."""

    load_scale: PositiveFloat = 1.0
    loads: dict[str, dict[str, NonNegativeFloat]] = Field(default_factory=dict)
    generation_scale: PositiveFloat = 1.0
    lines_out: list[str] = Field(default_factory=list)


class EventChanges(PsseOperatingPoint):
    """The ``changes`` of a simulation event: load scalings and lines out relative to the
    bound operating point; the generation cannot be rescaled by an event (the mechanical
    powers are set points: use ``G<n>.Pm`` inputs)."""

    @model_validator(mode="after")
    def _generation_fixed(self):
        if self.generation_scale != 1.0:
            raise ValueError("a disturbance cannot rescale the generation; use G<n>.Pm inputs")
        return self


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


def _dyr_blocks(plant, labels, on, rating):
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


class PsseCasePlant(Plant):
    """A PSS/E RAW + DYR case on the component library (module docstring)."""

    name = "psse-case"
    summary = "PSS/E RAW case (v32/v33) with its DYR dynamics (GENCLS, GENROU, GENSAL, ...)"
    Parameters = PsseParameters
    OperatingPointParameters = PsseOperatingPoint

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        return [{"raw": "case14.raw", "inputs": ["G3.Pm"], "outputs": ["G3.Pe", "bus4.V"]},
                {"raw": "kundur-two-area.raw", "dyr": "kundur-two-area.dyr",
                 "inputs": ["G1.Efd"], "outputs": ["line7-8.P", "G1.omega"]},
                {"raw": "kundur-two-area-svc.raw", "dyr": "kundur-two-area-svc.dyr",
                 "facts": {"TCSC1": {"branch": "7-8/1", "reactance": 0.022}},
                 "inputs": ["TCSC1.Xref", "SVC1.Vref"], "outputs": ["TCSC1.P", "SVC1.B"]}]

    def __init__(self, parameters=None):
        super().__init__(parameters)
        p = self.parameters
        path = resolve_case_file(p.raw)
        if path.suffix.lower() != ".raw":
            raise ModelError(f"raw: {p.raw!r} is not a .raw file")
        self.case = grid.read_psse_raw(path)
        self.network = grid.matpower_network(self.case)
        gen = self.case.gen
        row_of = {int(b): k for k, b in enumerate(self.case.bus[self.network.buses, 0])}
        on = np.flatnonzero((gen[:, 7] > 0) & np.isin(gen[:, 0], list(row_of)))
        rating = np.where(gen[on, 6] > 0, gen[on, 6], self.case.base_mva)
        dyr, svc = _dyr_blocks(self, [f"G{g + 1}" for g in on], on, rating)
        case_row = {int(b): k for k, b in enumerate(self.case.bus[:, 0])}
        self.svc = svc_generators(self, {g: r for g, (r, _) in svc.items()}, on,
                                  case_row)
        # each SVC's block, named once its number is known
        self._svc_blocks = {g: dataclasses.replace(svc[g][1], name=name)
                            for g, (name, _) in self.svc.items()}
        self._svc_bus = {g: row_of[int(gen[g, 0])] for g in self.svc}
        on = np.array([g for g in on if g not in self.svc], int)
        self.labels = tuple(f"G{g + 1}" for g in on)
        self.machine_bus = np.array([row_of[int(gen[g, 0])] for g in on], int)
        self._gen_rows = on
        unknown = sorted(set(p.machines) - set(self.labels))
        if unknown:
            raise ModelError(f"machines: {unknown[0]!r} is not an in-service generator "
                             f"(generators: {', '.join(self.labels)})")
        self.generators = self._generators(on, dyr)
        self.tcsc_branch = tcsc_branches(self)
        slack_bus = int(np.flatnonzero(self.network.bus_type == grid.BusType.SLACK)[0])
        self.reference = p.reference_generator or self.labels[
            int(np.flatnonzero(self.machine_bus == slack_bus)[0])]
        if self.reference not in self.labels:
            raise ModelError(f"reference_generator {self.reference!r} is not an in-service "
                             "generator")
        self._bound = None
        net = self._network(self.network.branches)
        self._template = self._system(net.fixed.toarray(),
                                      assembly.Loads(*np.zeros((3, len(self.network.buses)))))
        self._signals()

    def _generators(self, on, dyr):
        """Each in-service machine's blocks: the DYR file's, a classical machine with the
        parameters' data where it names no machine (module docstring)."""
        p, case = self.parameters, self.case
        rating = np.where(case.gen[on, 6] > 0, case.gen[on, 6], case.base_mva)
        generators = []
        for k, label in enumerate(self.labels):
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
            generators.append(assembly.Generator(label, int(self.machine_bus[k]), ordered))
        return generators

    # -- the assembled system ---------------------------------------------------------------
    def _devices(self, susceptance=None):
        """The FACTS network devices: the SVCs (each initialised at its load-flow
        susceptance ``susceptance[g]``, pu; 0 when not given) and the TCSCs."""
        susceptance = susceptance or {}
        devices = []
        for g, (name, _) in self.svc.items():
            devices.append(assembly.NetworkDevice(name, (self._svc_bus[g],),
                                                  self._svc_blocks[g],
                                                  {"B": susceptance.get(g, 0.0)}))
        return devices + tcsc_devices(self)

    def _network(self, branches):
        """The network with the TCSCs' branches as series devices: ``fixed`` is the Y-bus
        without their series elements (the dynamic system's, the TCSCs carry that current),
        ``admittance_matrix(X)`` the load flow's with each TCSC at its reactance."""
        return grid.build_network(len(self.network.buses), branches, self.network.shunt,
                                  device_branches=list(self.tcsc_branch.items()))

    def _system(self, ybus, loads, branches=None, susceptance=None):
        branches = self.network.branches if branches is None else branches
        return assembly.DynamicSystem(
            self.generators, ybus, self.network.names, loads, reference=self.reference,
            branches=grid.branch_admittances(branches, list(self.tcsc_branch.values())),
            devices=self._devices(susceptance))

    def _signals(self):
        p, system = self.parameters, self._template
        bad = [name for name in p.inputs if name not in system.setpoint_names]
        if bad:
            raise ModelError(f"inputs: {bad[0]!r} is not an input of this case (inputs are set "
                             f"points: {', '.join(system.setpoint_names[:8])}...)")
        check_driven_limits(self, p.inputs)
        self._input_columns = [system.setpoint_names.index(name) for name in p.inputs]
        try:
            self._outputs = system.signal_index(p.outputs)
        except ModelError as exc:
            raise ModelError(f"outputs: {exc}") from None

    def _network_at(self, op: PsseOperatingPoint):
        """Branches, the dynamic system's and the load flow's admittance matrices, loads
        (constant power, and the RAW file's constant-current and constant-admittance parts,
        all scaled alike) and generation of an operating point."""
        net = self.network
        zero = np.zeros(len(net.buses), complex)
        parts = [net.load, zero if net.load_current is None else net.load_current,
                 zero if net.load_admittance is None else net.load_admittance]
        scale = np.full(len(net.buses), op.load_scale * (1 + 1j))
        numbers = {name[3:]: k for k, name in enumerate(net.names)}
        for bus, factor in op.loads.items():
            if bus not in numbers or set(factor) - {"p", "q"}:
                raise ModelError(f"loads: {bus!r} is not a bus of {self.case.file} (or not "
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
            rows = self._branch_rows(line)
            carrying = [n for n, k in self.tcsc_branch.items() if k in rows]
            if carrying:
                raise ModelError(f"lines_out: {line!r} carries {carrying[0]}; a line with a "
                                 "TCSC cannot be taken out")
            service[rows] = False
        branches = net.branches.with_service(service)
        # sparse: the load flow's sparse Newton steps are the faster from ~100 buses on
        # (benchmarks/bench_grid.py); the assembler densifies it for the network Jacobian
        network = self._network(branches)
        ybus = network.admittance_matrix([self.parameters.facts[n].reactance
                                          for n in self.tcsc_branch])
        return branches, network.fixed, ybus, load, generation

    def _branch_rows(self, line: str, field: str = "lines_out"):
        ends, _, circuit = line.partition("/")
        numbers = {name[3:]: k for k, name in enumerate(self.network.names)}
        parts = ends.split("-")
        br = self.network.branches
        if len(parts) == 2 and all(b in numbers for b in parts):
            f, t = (numbers[b] for b in parts)
            rows = np.flatnonzero(((br.from_bus == f) & (br.to_bus == t))
                                  | ((br.from_bus == t) & (br.to_bus == f)))
            if circuit:
                rows = rows[int(circuit) - 1:int(circuit)] if circuit.isdigit() else []
            if len(rows):
                return rows
        raise ModelError(f"{field}: {line!r} is not a branch of {self.case.file} "
                         "('<from>-<to>' or '<from>-<to>/<circuit>')")

    # -- names --------------------------------------------------------------------------
    @property
    def state_names(self):
        return self._template.state_names

    @property
    def algebraic_names(self):
        return self._template.algebraic_names

    @property
    def input_names(self):
        return tuple(self.parameters.inputs)

    @property
    def output_names(self):
        return tuple(self.parameters.outputs)

    def vocabulary(self) -> PlantVocabulary:
        return PlantVocabulary(signals=tuple(dict.fromkeys(
            self.output_names + self.state_names + self.input_names)),
            event_changes=EventChanges)

    def perturbed(self, changes) -> "PsseCasePlant":
        """The bound plant with loads scaled further (``{"load_scale": 1.1}``,
        ``{"loads": {"9": {"p": 1.1}}}``) or lines out (``{"lines_out": ["8-9/1"]}``); the
        loads keep their model (ZIP coefficients from the load-flow voltages), states and set
        points stay."""
        self._require_bound()
        try:
            change = EventChanges(**dict(changes))
        except Exception as exc:
            raise ModelError(f"invalid plant change {dict(changes)!r}: {exc}") from None
        op = self._bound_op
        loads = {bus: dict(scale) for bus, scale in op.loads.items()}
        for bus, scale in change.loads.items():
            entry = loads.setdefault(bus, {})
            for part, value in scale.items():
                entry[part] = entry.get(part, 1.0) * value
        new = op.model_copy(update={"load_scale": op.load_scale * change.load_scale,
                                    "loads": loads,
                                    "lines_out": op.lines_out + change.lines_out})
        system, setpoints = self._bound
        bound = self._bind(new.model_dump(), self._bound_voltage, setpoints,
                           system.reference_angle)
        if change.lines_out:
            swing = np.flatnonzero(self.network.bus_type == grid.BusType.SLACK)
            # the full Y-bus: the dynamic system's leaves out the TCSCs' series elements
            full = self._network_at(new)[2]
            grid.check_single_island(full, self.network.names, swing)
        return bound

    def candidate_signals(self):
        """Every exciter's ``Vref`` (the field voltage ``Efd`` of a machine without exciter),
        every SVC's ``Vref`` and every TCSC's ``Xref`` (but one scheduled on a limit) as
        inputs; every machine's speed, every SVC's voltage and every TCSC's power as outputs
        (line flows can be named: :meth:`with_signals`)."""
        names = set(self._template.setpoint_names)
        inputs = [f"{g}.Vref" if f"{g}.Vref" in names else f"{g}.Efd" for g in self.labels
                  if f"{g}.Vref" in names or f"{g}.Efd" in names]
        # a FACTS device's own signal for "local" pairing: its bus voltage, its power flow
        inputs += [f"{name}.Vref" for name, _ in self.svc.values()]
        # a TCSC scheduled on a limit cannot be modulated (facts.check_driven_limits)
        inputs += [f"{name}.Xref" for name in self.tcsc_branch
                   if not limit_reached(self.parameters.facts[name])]
        outputs = [f"{g}.omega" for g in self.labels]
        outputs += [f"{name}.V" for name, _ in self.svc.values()]
        outputs += [f"{name}.P" for name in self.tcsc_branch]
        return tuple(inputs), tuple(outputs)

    def with_signals(self, inputs, outputs) -> "PsseCasePlant":
        other = copy.copy(self)
        other.parameters = self.parameters.model_copy(
            update={"inputs": list(inputs), "outputs": list(outputs)})
        other._signals()
        return other

    def linear_metadata(self):
        # the RAW file's bus areas name the machines' areas (inter-area or local modes)
        area = self.case.bus[self.network.buses, 6][self.machine_bus]
        return {"speed_states": {f"{label}.omega": f"area{int(a)}"
                                 for label, a in zip(self.labels, area)},
                "plant": self.name, "case_file": self.case.file,
                "reference_machine": self.reference, "system_base_mva": self.case.base_mva,
                "units": {"omega": "pu speed", "delta": "rad", "Pe": "pu on MBASE",
                          "Pm": "pu on MBASE", "V": "pu", "P": "pu on SBASE", "time": "s"}}

    # -- binding and equations -------------------------------------------------------------
    def _bind(self, op_parameters, voltage, setpoints, reference_angle, susceptance=None):
        op = PsseOperatingPoint(**dict(op_parameters))
        branches, ybus, _, (load, current, admittance), _ = self._network_at(op)
        p = self.parameters
        loads = assembly.Loads.zip(load, voltage,
                                   (p.load_model.p.impedance, p.load_model.p.current,
                                    p.load_model.p.power),
                                   (p.load_model.q.impedance, p.load_model.q.current,
                                    p.load_model.q.power))
        # load_model converts the constant-power part; the RAW file's constant-current and
        # constant-admittance parts stay what they are (S = conj(c) |V|^k at |V|)
        loads = assembly.Loads(loads.admittance + np.conj(admittance),
                               loads.current + np.conj(current), loads.power)
        system = self._system(ybus, loads, branches, susceptance)
        system.reference_angle = reference_angle
        bound = copy.copy(self)
        bound._bound = (system, np.asarray(setpoints, float))
        bound._bound_to = None
        bound._bound_op, bound._bound_voltage = op, np.asarray(voltage, complex)
        return bound

    def _require_bound(self):
        if self._bound is None:
            raise ModelError("this psse-case plant is not bound to an operating point: use "
                             "plant.at(plant.equilibrium(operating_point))")
        return self._bound

    def at(self, equilibrium: Equilibrium) -> "PsseCasePlant":
        if getattr(self, "_bound_to", None) is equilibrium:
            return self           # bound to it already (a lineariser binds, then linearises)
        d = equilibrium.diagnostics
        voltage = np.asarray(equilibrium.z, float).view(complex)
        bound = self._bind(equilibrium.operating_point.parameters, voltage, d["setpoints"],
                           d["reference_angle"])
        bound._bound_to = equilibrium
        return bound

    def _setpoints(self, u):
        system, setpoints = self._require_bound()
        s = setpoints.copy()
        np.add.at(s, self._input_columns, np.asarray(u, float))
        return system, s

    def f(self, x, z, u):
        system, s = self._setpoints(u)
        return system.f(x, z, s)

    def g(self, x, z, u):
        system, s = self._setpoints(u)
        return system.g(x, z, s)

    def h(self, x, z, u):
        system, s = self._setpoints(u)
        return system.h(x, z, s, self._outputs)

    def jacobians(self, equilibrium: Equilibrium):
        bound = self.at(equilibrium)
        system, s = bound._setpoints(equilibrium.u)
        j = system.jacobians(equilibrium.x, equilibrium.z, s, bound._outputs)
        cols = bound._input_columns
        return {"fx": j["fx"], "fz": j["fz"], "fu": j["fs"][:, cols], "gx": j["gx"],
                "gz": j["gz"], "gu": j["gs"][:, cols], "hx": j["hx"], "hz": j["hz"],
                "hu": j["hs"][:, cols]}

    def _machine_powers(self, bus_generation, generation_scale):
        """Each machine's share of its bus's solved generation (pu): several machines at a bus
        share P as scheduled (at the swing bus, the solved total in proportion to the schedule,
        equally if all are 0) and Q in proportion to their Q ranges ``QT - QB`` (equally when a
        range is not finite or all are 0), as MATPOWER's ``pfsoln`` divides Q."""
        gen, base = self.case.gen[self._gen_rows], self.case.base_mva
        bus = self.machine_bus
        powers = bus_generation[bus].copy()
        for b in np.unique(bus):
            at = np.flatnonzero(bus == b)
            if at.size == 1:
                continue
            total = bus_generation[b]
            scheduled = gen[at, 1] / base
            if self.network.bus_type[b] != grid.BusType.SLACK:
                scheduled = scheduled * generation_scale
            share_p = scheduled / scheduled.sum() if scheduled.sum() else np.full(at.size,
                                                                                  1 / at.size)
            spread = gen[at, 3] - gen[at, 4]
            share_q = spread / spread.sum() if np.all(np.isfinite(spread)) and spread.sum() > 0 \
                else np.full(at.size, 1 / at.size)
            powers[at] = total.real * share_p + 1j * total.imag * share_q
        return powers

    def equilibrium(self, operating_point: OperatingPoint) -> Equilibrium:
        op = PsseOperatingPoint(**dict(operating_point.parameters))
        net = self.network
        _, _, ybus, (load, current, admittance), generation = self._network_at(op)
        limits = {"q_min": net.q_min, "q_max": net.q_max} if self.parameters.q_limits else {}
        flow = grid.solve_load_flow(ybus, net.bus_type, generation, load,
                                    (net.magnitude, net.angle), bus_names=net.names,
                                    load_current=current, load_admittance=admittance,
                                    regulated=net.regulated, **limits)
        voltage = flow.voltage
        generation = self._machine_powers(flow.generation, op.generation_scale)
        currents = np.conj(generation / voltage[self.machine_bus])
        # an SVC is its bus's only generator: its susceptance B = Q / |V|^2
        susceptance = {g: float(flow.generation[b].imag / abs(voltage[b]) ** 2)
                       for g, b in self._svc_bus.items()}
        bound = self._bind(operating_point.parameters, voltage,
                           np.zeros(len(self._template.setpoint_names)), 0.0, susceptance)
        system = bound._bound[0]
        x, z, setpoints = system.initialise(voltage, currents)
        bound._bound = (system, setpoints)
        u = np.zeros(len(self.input_names))
        diagnostics = {
            "setpoints": setpoints.tolist(), "reference_angle": system.reference_angle,
            "setpoint_names": list(system.setpoint_names),
            "load_flow": {"iterations": flow.iterations, "mismatch_pu": flow.mismatch,
                          "limited_buses": [net.names[k] for k in flow.limited]},
            "generators": {label: {"p_mw": float(s.real * self.case.base_mva),
                                   "q_mvar": float(s.imag * self.case.base_mva)}
                           for label, s in zip(self.labels, generation)}}
        return Equilibrium(operating_point, x, z, u, bound.h(x, z, u), diagnostics=diagnostics)
