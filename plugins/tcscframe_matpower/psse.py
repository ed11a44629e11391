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
system (``G<n>.<port>``, ``bus<k>.V``, ``bus<k>.angle``, ``line<f>-<t>.P``, ``.Q``). Loads are
ZIP loads at their load-flow voltage (``load_model``, constant admittance by default, PSS/E's
conversion for dynamic simulation); the RAW file's constant-current and constant-admittance
parts stay so. Angles are relative to ``reference_generator`` (default: the swing bus's).

This module assembles the plant and holds its equations; the parameters are in
:mod:`.psse_parameters`, the generators' blocks from the DYR file in :mod:`.psse_dynamics`,
the RAW case at an operating point (loads, generation, lines out, admittance matrices) in
:mod:`.psse_network`.

Units: as :mod:`tcscframe.grid.components.base` (machine quantities pu on ``MBASE``, network
pu on the system base ``SBASE``, angles rad, speeds pu).
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np

from tcscframe import grid
from tcscframe.errors import ModelError
from tcscframe.grid.components import assembly
from tcscframe.interfaces import Plant, PlantVocabulary
from tcscframe.types import Equilibrium, OperatingPoint

from .facts import (check_driven_limits, limit_reached, svc_generators, tcsc_branches,
                    tcsc_devices)
from .plant import resolve_case_file
from .psse_dynamics import assemble_generators, dyr_blocks
from .psse_network import branch_rows, machine_powers, network_at
from .psse_parameters import EventChanges, PsseOperatingPoint, PsseParameters


class PsseCasePlant(Plant):
    """A PSS/E RAW + DYR case on the component library (module docstring)."""

    name = "psse-case"
    summary = "PSS/E RAW case (v32/v33) with its DYR dynamics (GENCLS, GENROU, GENSAL, ...)"
    Parameters = PsseParameters
    OperatingPointParameters = PsseOperatingPoint
    # the RAW case at an operating point (.psse_network), as methods of the plant
    _network_at = network_at
    _branch_rows = branch_rows
    _machine_powers = machine_powers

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
        dyr, svc = dyr_blocks(self, [f"G{g + 1}" for g in on], on, rating)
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
        self.generators = assemble_generators(self, on, dyr)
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
