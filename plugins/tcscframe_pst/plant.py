"""The ``pst-case`` plant: a multimachine DAE built from a PST case file.

Units: angles in rad, speeds in pu (1 = synchronous), machine quantities (fluxes, id, iq,
field voltage, mechanical and air-gap power) in pu on each machine's base, network voltages
and currents in pu on the system base (100 MVA) in the load-flow frame (which rotates with
the reference machine when there is one), powers of outputs (``Pe``, line flows) in pu on
the system base. See ``docs/pst-cases.md`` for the equations and their PST sources.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Mapping

import numpy as np
from pydantic import model_validator

from tcscframe.errors import ModelError
from tcscframe.grid.loads import ZipLoads
from tcscframe.interfaces import Plant, PlantVocabulary
from tcscframe.results import arrays_as_dict, arrays_from_dict
from tcscframe.types import Equilibrium, OperatingPoint

from .case import PstCase, load_case, remove_lines
from .controls import SIGNALS, Controls
from .governors import Governors
from .layout import (CANDIDATE_TCSC_TIME_CONSTANT_S, build_layout, machine_labels,
                     parse_inputs, parse_outputs)
from .machines import build_machines, machine_models
from .network import admittance_matrix, branch_admittances, check_connected, solve_load_flow
from .params import EventChanges, OperatingPointParameters, PstParameters


@dataclass(frozen=True)
class Setpoints:
    """What an operating point fixes besides the states (JSON-able via :meth:`as_dict`)."""

    pm: np.ndarray            # mechanical power, machine base
    vref: np.ndarray          # exciter references
    efd: np.ndarray           # field voltage of machines without exciter
    e0: np.ndarray            # |E'| of classical machines
    load_z: np.ndarray        # complex ZIP coefficients c_z, c_i, c_p per bus
    load_i: np.ndarray        # (tcscframe.grid.loads.ZipLoads; PstCasePlant.loads)
    load_p: np.ndarray
    in_service: np.ndarray    # bool per line
    reference_angle: float
    svc_vref: np.ndarray      # SVC voltage references
    pref: np.ndarray = field(default_factory=lambda: np.zeros(0))   # governors' P_ref

    def as_dict(self) -> dict:
        return arrays_as_dict(self.__dict__)

    @classmethod
    def from_dict(cls, raw: Mapping) -> "Setpoints":
        return cls(**arrays_from_dict(raw, boolean=("in_service",)))


class PstCasePlant(Plant):
    """A multimachine power system read from a PST case file (``mac_sub``, ``mac_tra``,
    ``mac_em`` machines; ``smpexc``, ``exc_dc12``, ``exc_st3`` exciters; ``pss``; ``tg``,
    ``tg_hydro`` turbine-governors; non-conforming loads; ``tcsc``, ``svc``), with PST's load
    flow, its network conventions and its named signals.

    Bind to an operating point with :meth:`at` (``plant.at(plant.equilibrium(op))``).
    """

    name = "pst-case"
    summary = "multimachine plant from a Power System Toolbox case file (68-bus, 39-bus...)"
    Parameters = PstParameters
    OperatingPointParameters = OperatingPointParameters

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        """The 68-bus small-signal variant (subtransient machines, DC1 exciters), the 39-bus
        system (transient machines, DC1 exciters), Kundur's case with the file's PSS and
        turbine-governors (smpexc with PSS, tg, constant-current loads), and the SMIB case
        (ST3 exciter, TCSC, classical machine)."""
        return [{"file": "data16m", "overrides": {"exc_con": dc1_exciters(range(1, 10), 30.0),
                                                  "pss_con": []},
                 "inputs": ["G9.Vref"], "outputs": ["G9.omega", "line1-2.P"]},
                {"file": "datane"},
                {"file": "d2asbegp", "overrides": {"ignore_tables": ["lmod_con", "rlmod_con"]},
                 "inputs": ["G1.Vref", "G3.Pm"], "outputs": ["G1.Pe", "bus13.V", "line3-4.Q"]},
                {"file": "datasmib_tcsc", "overrides": {"ignore_tables": ["tg_con", "ibus_con"]},
                 "inputs": ["G1.Vref", "TCSC1.B"], "outputs": ["G1.omega", "line3-2.P"]}]

    def __init__(self, parameters=None, setpoints: Setpoints | None = None):
        super().__init__(parameters)
        p = self.parameters
        self.case: PstCase = load_case(p.file, p.overrides)
        case = self.case
        self.labels = machine_labels(case)
        self.machines = build_machines(case.machine, case.base_mva, self.labels,
                                       p.frequency_hz)
        self.machine_models = machine_models(case.machine)
        self.controls = Controls(case, self.labels, 1.0 / self.machines.scale)
        self.governors = Governors(case, self.labels)
        self.reference = self._reference_machine()
        n_e = self.controls.n_exciters
        default_inputs = ([f"{self.labels[m]}.Vref" for m in self.controls.machines] if n_e
                          else [f"{g}.Pm" for g in self.labels])
        self._inputs = parse_inputs(case, p.inputs if p.inputs is not None else default_inputs)
        # the lines whose candidate TCSC is an input (line<f>-<t>.B), in input order
        self.modulated_lines = np.array([s.index for s in self._inputs if s.kind == "line"],
                                        int)
        self.layout = build_layout(case, self.machines, self.controls, self.governors,
                                   self.reference, self.modulated_lines)
        self.machine_bus = case.bus_index(case.machine["bus"])
        self.omega_s = 2 * np.pi * p.frequency_hz
        outputs = p.outputs if p.outputs is not None else [f"{g}.omega" for g in self.labels]
        self._outputs = parse_outputs(case, outputs)
        for names, what in ((p.inputs, "inputs"), (p.outputs, "outputs")):
            if names is not None and (not names or len(set(names)) != len(names)):
                raise ModelError(f"{what} must be a non-empty list of distinct names")
        self.tcsc_from = case.bus_index(case.tcsc["from_bus"]) if len(case.tcsc["number"]) \
            else np.zeros(0, int)
        self.tcsc_to = case.bus_index(case.tcsc["to_bus"]) if len(case.tcsc["number"]) \
            else np.zeros(0, int)
        self.line_from = case.bus_index(case.line["from_bus"])
        self.line_to = case.bus_index(case.line["to_bus"])
        self.svc_bus = case.bus_index(case.svc["bus"]) if len(case.svc["number"]) \
            else np.zeros(0, int)
        svc = case.svc
        # PST's lead-lag ratio T_C/T_B of each SVC (1 without a lead-lag)
        self.svc_ratio = np.where(svc["tb"] > 0, svc["tc"] / np.where(svc["tb"] > 0,
                                                                      svc["tb"], 1), 1.0)
        self._setpoints = setpoints
        known = set(int(n) for n in case.machine["number"])
        for area, numbers in (p.areas or {}).items():
            unknown = sorted(set(int(n) for n in numbers) - known)
            if unknown:
                raise ModelError(f"areas.{area}: machines {unknown} are not in mac_con")

    def _reference_machine(self) -> int | None:
        ref = self.parameters.reference_machine
        if ref == "none":
            return None
        if ref == "swing":
            swing = int(np.flatnonzero(self.case.bus["type"].astype(int) == 1)[0])
            at_swing = np.flatnonzero(self.case.bus_index(self.case.machine["bus"]) == swing)
            if not at_swing.size:
                raise ModelError(f"{self.case.file}: reference_machine 'swing': no machine at "
                                 "the swing bus; name one")
            return int(at_swing[0])
        return int(self.case.machine_index([ref])[0])

    # -- names ------------------------------------------------------------------------------
    @property
    def state_names(self):
        return self.layout.state_names

    @property
    def algebraic_names(self):
        return self.layout.algebraic_names

    @property
    def input_names(self):
        return tuple(s.name for s in self._inputs)

    @property
    def output_names(self):
        return tuple(s.name for s in self._outputs)

    def vocabulary(self) -> PlantVocabulary:
        """Signals a simulation records (outputs, states, inputs) and the shape of an event's
        ``changes`` (:class:`~tcscframe_pst.params.EventChanges`), with its load buses and
        lines checked against this case, so that ``validate`` reports a bus or line the case
        does not have at its YAML line."""
        plant = self

        class CaseEventChanges(EventChanges):
            @model_validator(mode="after")
            def _in_this_case(self):
                try:
                    plant._load_scales(self)
                    keep = remove_lines(plant.case.line, plant.case.line_labels,
                                        self.lines_out, plant.case.file)
                    if self.lines_out:
                        check_connected(plant.case, keep, f"with lines_out {self.lines_out}: ")
                except ModelError as exc:
                    raise ValueError(str(exc)) from None
                return self

        signals = dict.fromkeys(self.output_names + self.state_names + self.input_names)
        return PlantVocabulary(signals=tuple(signals), event_changes=CaseEventChanges)

    def candidate_signals(self):
        """Every exciter's ``Vref``, TCSC's ``B`` and SVC's ``Vref`` as inputs; every machine's
        speed as outputs; and for each line of ``tcsc_candidate_lines`` (a TCSC's possible
        sites) its series susceptance ``line<f>-<t>.B`` as an input and its active power
        ``line<f>-<t>.P`` as an output, the TCSC's local signal (other line flows and bus
        angles can be named: :meth:`with_signals`)."""
        case = self.case
        inputs = [f"{self.labels[m]}.Vref" for m in self.controls.machines]
        inputs += [f"TCSC{int(n)}.B" for n in case.tcsc["number"]]
        inputs += [f"SVC{int(n)}.Vref" for n in case.svc["number"]]
        outputs = [f"{g}.omega" for g in self.labels]
        lines = self.tcsc_candidate_lines()
        return (tuple(inputs + [f"line{label}.B" for label in lines]),
                tuple(outputs + [f"line{label}.P" for label in lines]))

    def tcsc_candidate_lines(self) -> tuple[str, ...]:
        """The lines of the ``tcsc_candidate_lines`` parameter; ``"all"``: every branch that is
        a transmission line, i.e. neither a transformer with an off-nominal tap (PST's tap
        column not 0 or 1) nor a generator's step-up branch (ending at a machine's bus): series
        compensation sits on lines."""
        wanted = self.parameters.tcsc_candidate_lines
        if wanted != "all":
            return tuple(wanted)
        case = self.case
        tap = case.line["tap"]
        machine_buses = set(self.machine_bus.tolist())
        return tuple(label for k, label in enumerate(case.line_labels)
                     if tap[k] in (0.0, 1.0) and case.line["phase"][k] == 0
                     and int(self.line_from[k]) not in machine_buses
                     and int(self.line_to[k]) not in machine_buses)

    def with_signals(self, inputs, outputs) -> "PstCasePlant":
        """This plant with ``inputs`` and ``outputs`` (names as in the parameters)."""
        parameters = self.parameters.model_copy(update={"inputs": list(inputs),
                                                        "outputs": list(outputs)})
        return type(self)(parameters, self._setpoints)

    def linear_metadata(self):
        area_of = {}
        for area, numbers in (self.parameters.areas or {}).items():
            for number in numbers:
                area_of[int(number)] = area
        areas = {f"{g}.omega": area_of.get(int(n), "system")
                 for g, n in zip(self.labels, self.case.machine["number"])}
        return {"speed_states": areas, "plant": self.name, "case_file": self.case.file,
                "reference_machine": (self.labels[self.reference] if self.reference is not None
                                      else None),
                "system_base_mva": self.case.base_mva,
                "units": {"omega": "pu speed", "Pe": "pu on the system base",
                          "line P/Q": "pu on the system base, from end", "V": "pu",
                          "angle": "rad", "Vref": "pu (added to the exciter reference)",
                          "Pm": "pu on the machine base (added to the mechanical power)",
                          "TCSC.B": "pu susceptance on the system base", "time": "s"}}

    # -- binding ----------------------------------------------------------------------------
    @property
    def setpoints(self) -> Setpoints:
        if self._setpoints is None:
            raise ModelError("this pst-case plant is not bound to an operating point: use "
                             "plant.at(plant.equilibrium(operating_point))")
        return self._setpoints

    def at(self, equilibrium: Equilibrium) -> "PstCasePlant":
        try:
            raw = equilibrium.diagnostics["setpoints"]
        except KeyError:
            raise ModelError("equilibrium was not produced by a pst-case plant (no setpoints "
                             "in its diagnostics)") from None
        bound = type(self).__new__(type(self))
        bound.__dict__.update({k: v for k, v in self.__dict__.items()
                               if k not in ("_network_cache",)})
        bound._setpoints = Setpoints.from_dict(raw)
        bound._network_cache = getattr(self, "_network_cache", {})
        bound._perturbed = False
        return bound

    def perturbed(self, changes: Mapping[str, Any]) -> "PstCasePlant":
        """Scale loads of the bound operating point (``{"load_scale": 1.1}``,
        ``{"loads": {"20": {"p": 1.1}}}``) or take lines out (``{"lines_out": ["8-9"]}``);
        states stay."""
        try:
            change = EventChanges(**dict(changes))
        except Exception as exc:
            raise ModelError(f"invalid plant change {dict(changes)!r}: {exc}") from None
        sp = self.setpoints
        p_scale, q_scale = self._load_scales(change)
        in_service = sp.in_service & remove_lines(self.case.line, self.case.line_labels,
                                                  change.lines_out, self.case.file)

        loads = self.loads.scaled(p_scale, q_scale)
        new = Setpoints(sp.pm, sp.vref, sp.efd, sp.e0, loads.impedance, loads.current,
                        loads.power, in_service, sp.reference_angle, sp.svc_vref, sp.pref)
        bound = type(self).__new__(type(self))
        bound.__dict__.update(self.__dict__)
        bound._setpoints = new
        bound._perturbed = True
        return bound

    # -- network ----------------------------------------------------------------------------
    def network(self, in_service: np.ndarray):
        """(branches, Ybus) for a set of lines in service (cached per set)."""
        cache = self.__dict__.setdefault("_network_cache", {})
        key = np.asarray(in_service, bool).tobytes()
        if key not in cache:
            check_connected(self.case, np.asarray(in_service, bool),
                            "" if np.all(in_service) else "with the lines out: ")
            branches = branch_admittances(self.case, np.asarray(in_service, bool))
            cache[key] = (branches, admittance_matrix(self.case, np.asarray(in_service, bool)))
        return cache[key]

    def _load_scales(self, op: OperatingPointParameters):
        n = self.case.n_buses
        p_scale = np.full(n, op.load_scale)
        q_scale = np.full(n, op.load_scale)
        for bus, factors in op.loads.items():
            try:
                k = int(self.case.bus_index([int(bus)])[0])
            except (ValueError, ModelError):
                raise ModelError(f"operating point loads: {bus!r} is not a bus of the case") \
                    from None
            p_scale[k] *= factors.get("p", 1.0)
            q_scale[k] *= factors.get("q", 1.0)
        return p_scale, q_scale

    # -- evaluation -------------------------------------------------------------------------
    def unpack(self, x, z, u) -> dict:
        """Named arrays of the machines, controls, network and inputs at (x, z, u)."""
        lay, sp, ms = self.layout, self.setpoints, self.machines
        x, z, u = (np.asarray(v, float) for v in (x, z, u))
        delta = np.where(lay.delta >= 0, x[np.maximum(lay.delta, 0)], sp.reference_angle)
        omega = x[lay.omega]
        s = np.where(lay.flux >= 0, x[np.maximum(lay.flux, 0)], 0.0)
        i_d, i_q = z[lay.z_id()], z[lay.z_iq()]
        voltage = z[lay.z_re()] + 1j * z[lay.z_im()]
        sin, cos = np.sin(delta), np.cos(delta)
        vb = voltage[self.machine_bus]
        v_d = vb.real * sin - vb.imag * cos
        v_q = vb.real * cos + vb.imag * sin
        # the library's E''d, E''q (a mac_em machine's constant |E'| = e0 its field input);
        # PST's subtransient fluxes psi''d = E''q, psi''q = -E''d
        e_d, e_q = ms.emf(s, sp.e0)
        psi_d, psi_q = e_q, -e_d
        n_e = self.controls.n_exciters
        vref_sig, pm_sig = np.zeros(n_e), np.zeros(lay.n_m)
        tcsc_sig = np.zeros(len(lay.tcsc))
        svc_sig = np.zeros(len(lay.svc))
        line_sig = np.zeros(len(lay.line_tcsc))
        for value, signal in zip(u, self._inputs):
            if signal.kind == "line":    # the candidate TCSCs are in input order
                line_sig[list(self.modulated_lines).index(signal.index)] += value
                continue
            {"Vref": vref_sig, "Pm": pm_sig, "tcsc": tcsc_sig,
             "svc": svc_sig}[signal.kind][signal.index] += value
        vt = np.abs(vb)
        pe_gen = v_d * i_d + v_q * i_q
        return dict(delta=delta, omega=omega, s=s, i_d=i_d, i_q=i_q, V=voltage, sin=sin,
                    cos=cos, v_d=v_d, v_q=v_q, e_d=e_d, e_q=e_q, psi_d=psi_d, psi_q=psi_q,
                    xc=x[lay.controls], xg=x[lay.governors],
                    vref=sp.vref + vref_sig,
                    pm_sig=pm_sig, tcsc_sig=tcsc_sig, B=x[lay.tcsc], vt=vt, pe_gen=pe_gen,
                    svc_sig=svc_sig, B_svc=x[lay.svc],
                    # a candidate TCSC acts only while its line is in service
                    line_sig=line_sig, line_B=x[lay.line_tcsc] * sp.in_service[
                        self.modulated_lines],
                    B_con=np.where(lay.svc_lead >= 0, x[np.maximum(lay.svc_lead, 0)], 0.0))

    def control_signals(self, q) -> np.ndarray:
        """What the exciters and stabilisers read (:data:`tcscframe_pst.controls.SIGNALS`,
        one column per exciter) from the named arrays of :meth:`unpack`; the field current
        and the phasors only for ``exc_st3``."""
        c, ms = self.controls, self.machines
        m = c.machines
        signals = np.zeros((len(SIGNALS), c.n_exciters))
        signals[0], signals[1], signals[2] = q["vt"][m], q["omega"][m], q["pe_gen"][m]
        signals[3] = q["vref"]
        st3 = np.flatnonzero(c.st3)
        if st3.size:
            rows = m[st3]
            # PST's fldcur; E_fd = 0 as it cancels (the exciter's output is not known yet)
            signals[4, st3] = ms.field_current(q["s"], q["i_d"], q["i_q"],
                                               np.zeros(ms.size))[rows]
            voltage = q["V"][self.machine_bus[rows]]
            current = (ms.scale * (q["i_d"] + 1j * q["i_q"]) * (q["sin"] - 1j * q["cos"]))[rows]
            signals[5:, st3] = voltage.real, voltage.imag, current.real, current.imag
        return signals

    @property
    def loads(self) -> ZipLoads:
        """The bound operating point's load at every bus: PST's ``nc_load`` as the library's
        ZIP load (:mod:`tcscframe.grid.loads`), ``I = c_z V + c_i V/|V| + c_p V/|V|^2``."""
        sp = self.setpoints
        return ZipLoads(np.arange(self.case.n_buses), sp.load_z, sp.load_i, sp.load_p)

    def load_currents(self, voltage):
        """Load current of every bus (complex, pu on the system base)."""
        return self.loads.currents(voltage)

    def f(self, x, z, u):
        lay, sp, ms, c = self.layout, self.setpoints, self.machines, self.controls
        q = self.unpack(x, z, u)
        dx = np.zeros(len(lay.state_names))
        efd = sp.efd.copy()
        if c.n_exciters:
            dx[lay.controls], efd[c.machines] = c.evaluate(q["xc"], self.control_signals(q))
        frame = q["omega"][self.reference] if self.reference is not None else 1.0
        has = lay.delta >= 0
        dx[lay.delta[has]] = self.omega_s * (q["omega"][has] - frame)
        te = ms.torque(q["e_d"], q["e_q"], q["i_d"], q["i_q"])
        dx[lay.omega] = ms.swing_rate(q["omega"], self.mechanical_power(q, dx) + q["pm_sig"],
                                      te)
        rate = ms.flux_rates(q["s"], q["i_d"], q["i_q"], efd)
        present = lay.flux >= 0
        dx[lay.flux[present]] = rate[present]
        if len(lay.tcsc):
            t = self.case.tcsc
            dx[lay.tcsc] = (t["gain"] * q["tcsc_sig"] - q["B"]) / t["t"]
        if len(lay.line_tcsc):
            # a candidate TCSC (line<f>-<t>.B): PST's tcsc with K = 1 and T = the constant
            dx[lay.line_tcsc] = ((q["line_sig"] - x[lay.line_tcsc])
                                 / CANDIDATE_TCSC_TIME_CONSTANT_S)
        if len(lay.svc):
            # PST svc.m: err = sig + Vref - |V|; T_B B_con' = (1 - r) err - B_con;
            # T B' = K (r err + B_con) - B, r = T_C/T_B
            v = self.case.svc
            err = q["svc_sig"] + sp.svc_vref - np.abs(q["V"][self.svc_bus])
            r = self.svc_ratio
            dx[lay.svc] = (v["gain"] * (r * err + q["B_con"]) - q["B_svc"]) / v["t"]
            lead = lay.svc_lead >= 0
            dx[lay.svc_lead[lead]] = (((1 - r) * err - q["B_con"]) / np.where(
                lead, v["tb"], 1.0))[lead]
        return dx

    def mechanical_power(self, q, dx=None) -> np.ndarray:
        """Every machine's mechanical power (machine base, without the ``G<n>.Pm`` inputs):
        a governed machine's from its turbine-governor (whose state derivatives go into
        ``dx`` when given), the others' the operating point's."""
        pm = self.setpoints.pm.copy()
        g = self.governors
        if len(g):
            rates, pm[g.machines] = g.evaluate(q["xg"], q["omega"], self.setpoints.pref)
            if dx is not None:
                dx[self.layout.governors] = rates
        return pm

    def network_residual(self, q) -> np.ndarray:
        """Current balance of every bus (complex): generation - loads - Y V - TCSC."""
        sp, ms = self.setpoints, self.machines
        _, ybus = self.network(sp.in_service)
        voltage = q["V"]
        injection = -(ybus @ voltage) - self.load_currents(voltage)
        gen = ms.scale * (q["i_d"] + 1j * q["i_q"]) * (q["sin"] - 1j * q["cos"])
        np.add.at(injection, self.machine_bus, gen)
        if len(self.tcsc_from):
            flow = 1j * q["B"] * (voltage[self.tcsc_from] - voltage[self.tcsc_to])
            np.add.at(injection, self.tcsc_from, -flow)
            np.add.at(injection, self.tcsc_to, flow)
        if len(self.svc_bus):
            np.add.at(injection, self.svc_bus, -1j * q["B_svc"] * voltage[self.svc_bus])
        if self.modulated_lines.size:
            # line<f>-<t>.B: a candidate TCSC beside the line, as PST's tcsc
            lines = self.modulated_lines
            f_bus, t_bus = self.line_from[lines], self.line_to[lines]
            flow = 1j * q["line_B"] * (voltage[f_bus] - voltage[t_bus])
            np.add.at(injection, f_bus, -flow)
            np.add.at(injection, t_bus, flow)
        return injection

    def g(self, x, z, u):
        ms = self.machines
        q = self.unpack(x, z, u)
        # PST's stator rows (ed, eq of mac_*.m) are minus the library's residuals
        stator_d, stator_q = ms.stator_residuals(q["e_d"], q["e_q"], q["i_d"], q["i_q"],
                                                 q["v_d"], q["v_q"])
        injection = self.network_residual(q)
        return np.concatenate([-stator_d, -stator_q, injection.real, injection.imag])

    def line_flow(self, q, line: int) -> complex:
        """Complex power into line ``line`` at its from end (charging included), pu."""
        branches, _ = self.network(self.setpoints.in_service)
        vf, vt = q["V"][branches.from_bus[line]], q["V"][branches.to_bus[line]]
        return complex(vf * np.conj(branches.yff[line] * vf + branches.yft[line] * vt))

    def h(self, x, z, u):
        q = self.unpack(x, z, u)
        ms = self.machines
        out = np.zeros(len(self._outputs))
        for r, sig in enumerate(self._outputs):
            k = sig.index
            if sig.kind == "omega":
                out[r] = q["omega"][k]
            elif sig.kind == "delta":
                out[r] = q["delta"][k]
            elif sig.kind == "Pe":
                out[r] = q["pe_gen"][k] * ms.scale[k]
            elif sig.kind == "Qe":
                out[r] = (q["v_q"][k] * q["i_d"][k] - q["v_d"][k] * q["i_q"][k]) * ms.scale[k]
            elif sig.kind == "V":
                out[r] = abs(q["V"][k])
            elif sig.kind == "angle":
                out[r] = np.angle(q["V"][k])
            elif sig.kind == "lineP":
                out[r] = self.line_flow(q, k).real
            elif sig.kind == "lineQ":
                out[r] = self.line_flow(q, k).imag
            elif sig.kind == "svc":
                out[r] = q["B_svc"][k]
            else:
                out[r] = q["B"][k]
        return out

    def jacobians(self, equilibrium: Equilibrium):
        """The partial derivatives at ``equilibrium``'s point, with its setpoints; a plant
        after an event (:meth:`perturbed`) keeps its own (the simulator passes the setpoints
        the run started from, which after a line trip belong to another network: a chord
        Newton on that Jacobian stalls)."""
        from .jacobian import analytic_jacobians

        plant = self if self.__dict__.get("_perturbed") else self.at(equilibrium)
        return analytic_jacobians(plant, equilibrium.x, equilibrium.z, equilibrium.u)

    # -- equilibrium ------------------------------------------------------------------------
    def equilibrium(self, operating_point: OperatingPoint) -> Equilibrium:
        """Load flow at the operating point, then every state from it (PST's initialisation
        of each model); the exciter references and states by solving the exciter equations
        at rest for the machines' field voltages."""
        from .equilibrium import solve_equilibrium

        try:
            op = OperatingPointParameters(**dict(operating_point.parameters))
        except Exception as exc:
            raise ModelError(f"operating point {operating_point.name!r}: {exc}") from None
        try:
            return solve_equilibrium(self, operating_point, op)
        except ModelError as exc:
            raise ModelError(f"operating point {operating_point.name!r}: {exc}") from None


def dc1_exciters(machines, gain: float) -> list[list[float]]:
    """``exc_con`` rows of the 68-bus small-signal variant: DC1 (``exc_dc12`` type 1) with the
    parameters of ``data16m.m``'s "modified exc_con" rows and regulator gain ``gain``."""
    return [[1, m, 0, gain, 0.02, 0, 0, 10.0, -10.0, 1.0, 0.785, 3.9267, 0.070, 5.2356, 0.910,
             0.030, 1.0] for m in machines]
