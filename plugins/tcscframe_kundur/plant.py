"""The Kundur two-area plant with a TCSC: equilibrium, DAE residuals f, g and outputs h.

See ``docs/kundur.md`` for the equations, their sources, where the TCSC sits and what is
neglected. Analytic Jacobians are in :mod:`tcscframe_kundur.jacobian`.

Units: angles in rad, speeds in pu (1 = synchronous), machine quantities in pu on the machine
rating (900 MVA), network voltages and currents in pu on 100 MVA / 230 kV (rectangular
components in the power-flow frame), TCSC reactance in pu on 100 MVA (positive = capacitive),
Ptie in pu on 100 MVA.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from tcscframe.errors import ModelError
from tcscframe.interfaces import Plant
from tcscframe.types import Equilibrium, OperatingPoint

from . import data
from .machine import (MachineCoefficients, electrical_torque, flux_derivatives,
                      initialise_machine, park)
from .network import build_network, solve_power_flow
from .params import KundurParameters, OperatingPointParameters

OMEGA_S = 2 * np.pi * data.NOMINAL_FREQUENCY_HZ
MACHINE_STATES = ("delta", "omega", "Eq_t", "Ed_t", "Eq_st", "Ed_st", "Efd")


@dataclass(frozen=True)
class Setpoints:
    """What an operating point fixes besides the states: mechanical input and voltage
    reference of each dynamic machine, load characteristics, infinite-bus voltage, reference
    angle, TCSC steady-state reactance. JSON-able via :meth:`as_dict`."""

    mechanical: np.ndarray      # Pm (power mode) or Tm (torque mode), machine base
    voltage_reference: np.ndarray
    field_voltage: np.ndarray   # Efd held constant when field_voltage == "constant"
    load_p: np.ndarray          # pu on 100 MVA at the load's reference voltage
    load_q: np.ndarray
    load_v0: np.ndarray
    fixed_voltage: np.ndarray   # complex voltage of every bus (only fixed buses are used)
    reference_angle: float
    tcsc_reactance: float

    def as_dict(self) -> dict:
        out = {}
        for key, value in self.__dict__.items():
            if np.iscomplexobj(value):
                out[key] = {"re": np.real(value).tolist(), "im": np.imag(value).tolist()}
            else:
                out[key] = np.asarray(value).tolist() if np.ndim(value) else float(value)
        return out

    @classmethod
    def from_dict(cls, raw: Mapping) -> "Setpoints":
        values = {}
        for key, value in raw.items():
            if isinstance(value, Mapping):
                values[key] = np.asarray(value["re"]) + 1j * np.asarray(value["im"])
            else:
                values[key] = np.asarray(value, float) if isinstance(value, (list, tuple)) \
                    else float(value)
        return cls(**values)


class KundurTwoArea(Plant):
    """Kundur's two-area, four-machine system with a TCSC in the tie-line.

    Sixth-order machines (Sauer & Pai 1998), first-order static exciters, first-order TCSC
    (Kuiava et al. 2007, Fig. 2), static ZIP loads, algebraic network. Variant ``design``
    replaces one generator (``infinite_bus``, default G3) by an infinite bus at its terminal:
    3 x (6 + 1) + TCSC + washout = 23 states. Variant ``full`` keeps all four machines, with
    rotor angles relative to ``reference_machine`` (its angle state dropped; the network
    frame rotates with it), so no zero eigenvalue from the rotational symmetry remains.

    A plant is bound to one operating point by :meth:`at` (the setpoints that make
    ``f = g = 0`` at the equilibrium): ``plant.at(plant.equilibrium(op)).f(x, z, u)``.
    """

    name = "kundur-two-area"
    summary = "Kundur two-area system, sixth-order machines, static exciters, TCSC in tie-line"
    Parameters = KundurParameters
    OperatingPointParameters = OperatingPointParameters

    def __init__(self, parameters=None, setpoints: Setpoints | None = None):
        super().__init__(parameters)
        p = self.parameters
        self.network = build_network(p.network, p.machine.rating_mva)
        self.coefficients = MachineCoefficients.from_data(p.machine)
        self._setpoints = setpoints
        tcsc_x = p.tcsc_compensation * self.network.tie_line_reactance
        if tcsc_x >= 0.95 * self.network.tcsc_line_impedance.imag:
            raise ModelError(
                f"TCSC reactance {tcsc_x:.4f} pu ({p.tcsc_compensation:.0%} of the corridor's "
                f"{self.network.tie_line_reactance:.3f} pu) would cancel the bus 7-8 circuit "
                f"reactance {self.network.tcsc_line_impedance.imag:.4f} pu (series resonance)")
        self.tcsc_reactance = tcsc_x
        self._build_layout()

    # -- layout ---------------------------------------------------------------------------
    def _build_layout(self):
        p = self.parameters
        names = list(data.GENERATORS)
        if p.variant == "design":
            self.machines = tuple(n for n in names if n != p.infinite_bus)
            fixed_buses = {data.GENERATORS[p.infinite_bus]["bus"] - 1}
        else:
            self.machines = tuple(names)
            fixed_buses = set()
        self.machine_bus = np.array([data.GENERATORS[n]["bus"] - 1 for n in self.machines])
        self.inertia = np.array([data.GENERATORS[n]["inertia_s"] for n in self.machines])
        per_machine = [s for s in MACHINE_STATES if s != "Efd" or p.field_voltage == "exciter"]
        self.reference_index = (self.machines.index(p.reference_machine)
                                if p.variant == "full" else None)
        state_names, index = [], {s: np.full(len(self.machines), -1) for s in MACHINE_STATES}
        for k, machine in enumerate(self.machines):
            for s in per_machine:
                if s == "delta" and k == self.reference_index:
                    continue
                index[s][k] = len(state_names)
                state_names.append(f"{machine}.{s}")
        self.index = index
        self.has_delta = index["delta"] >= 0
        self.ix_tcsc = len(state_names)
        state_names.append("TCSC.X")
        self.ix_washout = None
        if p.washout:
            self.ix_washout = len(state_names)
            state_names.append("washout.x")
        self._state_names = tuple(state_names)
        # Algebraic variables: (Id, Iq) per machine, then (Re V, Im V) per free bus.
        alg = []
        for machine in self.machines:
            alg += [f"{machine}.Id", f"{machine}.Iq"]
        self.free_buses = np.array([b for b in range(self.network.n_buses)
                                    if b not in fixed_buses])
        self.bus_column = np.full(self.network.n_buses, -1)
        for b in self.free_buses:
            self.bus_column[b] = len(alg)
            alg += [f"V{b + 1}.re", f"V{b + 1}.im"]
        self._algebraic_names = tuple(alg)
        self.load_bus = np.array([d["bus"] - 1 for d in data.LOADS.values()])

    @property
    def state_names(self):
        return self._state_names

    @property
    def algebraic_names(self):
        return self._algebraic_names

    @property
    def input_names(self):
        return tuple(self.parameters.inputs)

    @property
    def output_names(self):
        return self.parameters.output_names

    # -- binding to an operating point ------------------------------------------------------
    @property
    def setpoints(self) -> Setpoints:
        if self._setpoints is None:
            raise ModelError("this KundurTwoArea plant is not bound to an operating point: "
                             "use plant.at(plant.equilibrium(operating_point))")
        return self._setpoints

    def at(self, equilibrium: Equilibrium) -> "KundurTwoArea":
        """A copy bound to the setpoints of ``equilibrium`` (from :meth:`equilibrium`)."""
        try:
            raw = equilibrium.diagnostics["setpoints"]
        except KeyError:
            raise ModelError("equilibrium was not produced by KundurTwoArea.equilibrium "
                             "(no setpoints in its diagnostics)") from None
        return type(self)(self.parameters, Setpoints.from_dict(raw))

    def perturbed(self, changes: Mapping[str, Any]) -> "KundurTwoArea":
        """Scale loads of the current operating point, e.g. ``{"loads": {"L7": {"p": 1.1}}}``.
        States stay; the load characteristics keep their reference voltages."""
        try:
            scaling = OperatingPointParameters(**dict(changes))
        except Exception as exc:
            raise ModelError(f"invalid plant change {dict(changes)!r}: {exc}") from None
        sp = self.setpoints
        p_scale = np.array([scaling.loads[n].p if n in scaling.loads else 1.0
                            for n in data.LOADS])
        q_scale = np.array([scaling.loads[n].q if n in scaling.loads else 1.0
                            for n in data.LOADS])
        return type(self)(self.parameters, replace(sp, load_p=sp.load_p * p_scale,
                                                   load_q=sp.load_q * q_scale))

    def linear_metadata(self):
        return {
            "speed_states": {f"{m}.omega": data.GENERATORS[m]["area"] for m in self.machines},
            "plant": self.name,
            "variant": self.parameters.variant,
            "units": {"Xsup": "pu reactance on 100 MVA (capacitive positive)",
                      "Xref": "pu reactance on 100 MVA (capacitive positive)",
                      "Ptie": "pu active power on 100 MVA", "Ptie_washout": "pu on 100 MVA",
                      "time": "s"},
            "system_base_mva": data.SYSTEM_BASE_MVA,
            "machine_base_mva": self.parameters.machine.rating_mva,
        }
