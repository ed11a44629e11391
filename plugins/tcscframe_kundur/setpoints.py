"""Setpoints of an operating point and the initialisation of every state from a power flow.

Machine initialisation is the grid library's (Sauer & Pai 1998, section 7.6:
:meth:`tcscframe.grid.components.machine_set.FluxMachineSet.initialise`); the exciter
reference, mechanical input, TCSC and washout states follow from zero derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from tcscframe.results import arrays_as_dict, arrays_from_dict

from . import data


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
        return arrays_as_dict(self.__dict__)

    @classmethod
    def from_dict(cls, raw: Mapping) -> "Setpoints":
        return cls(**arrays_from_dict(raw))



def initialise_machines(generator_set, flow) -> dict:
    """Steady state of every generator (all four, the library machine set
    ``generator_set``) from the power flow: ``{name: {"delta", "Eq_t", "Ed_t", "Eq_st",
    "Ed_st", "efd", "i_d", "i_q", "torque"}}``, machine base."""
    names = list(data.GENERATORS)
    buses = np.array([data.GENERATORS[n]["bus"] - 1 for n in names])
    voltage = flow.voltage[buses]
    power = np.array([flow.generator_p[n] + 1j * flow.generator_q[n] for n in names])
    # the current out of each machine, on its rating
    current = np.conj(power / voltage) / generator_set.scale
    rest = generator_set.initialise(voltage, current)
    init = {}
    for j, name in enumerate(names):
        values = dict(zip(generator_set.flux_states, rest.s[j].tolist()))
        values.update(delta=float(rest.delta[j]), efd=float(rest.efd[j]),
                      i_d=float(rest.i_d[j]), i_q=float(rest.i_q[j]),
                      torque=float(rest.torque[j]))
        init[name] = values
    return init


def initial_setpoints(plant, init, voltage, load_p, load_q) -> Setpoints:
    """Setpoints that make the initial states a rest point of ``plant``."""
    p = plant.parameters
    states = [init[n] for n in plant.machines]
    efd = np.array([s["efd"] for s in states])
    terminal = np.abs(voltage[plant.machine_bus])
    return Setpoints(
        mechanical=np.array([s["torque"] for s in states]),
        voltage_reference=plant.exciters.reference(efd, terminal), field_voltage=efd,
        load_p=np.asarray(load_p, float), load_q=np.asarray(load_q, float),
        load_v0=np.abs(voltage[plant.load_bus]), fixed_voltage=np.array(voltage, complex),
        reference_angle=init[p.reference_machine]["delta"] if p.variant == "full" else 0.0,
        tcsc_reactance=plant.tcsc_reactance)


def initial_vectors(plant, init, voltage, tie_line_power):
    """(x, z, u) at rest, in the plant's layout."""
    states = [init[n] for n in plant.machines]
    x = np.zeros(len(plant.state_names))
    values = {"delta": [s["delta"] for s in states], "omega": np.ones(len(states)),
              **{name: [s[name] for s in states] for name in plant.machine_set.flux_states},
              "Efd": [s["efd"] for s in states]}
    for key, value in values.items():
        mask = plant.index[key] >= 0
        x[plant.index[key][mask]] = np.asarray(value)[mask]
    x[plant.ix_tcsc] = plant.tcsc_reactance
    if plant.ix_washout is not None:
        x[plant.ix_washout] = tie_line_power
    z = np.zeros(len(plant.algebraic_names))
    z[0:2 * len(states):2] = [s["i_d"] for s in states]
    z[1:2 * len(states):2] = [s["i_q"] for s in states]
    cols = plant.bus_column[plant.free_buses]
    z[cols], z[cols + 1] = voltage[plant.free_buses].real, voltage[plant.free_buses].imag
    u = np.array([{"Xsup": 0.0, "Xref": plant.tcsc_reactance}[n] for n in plant.input_names])
    return x, z, u


def equilibrium_diagnostics(plant, flow, load_p, load_q, tie_line_power) -> dict:
    """JSON-able dispatch table, loads, tie-line flow and bus voltages."""
    base = data.SYSTEM_BASE_MVA
    voltage = flow.voltage

    def polar(bus):
        return {"v_pu": float(abs(voltage[bus])),
                "angle_deg": float(np.rad2deg(np.angle(voltage[bus])))}

    generators = {name: {"p_mw": flow.generator_p[name] * base,
                         "q_mvar": flow.generator_q[name] * base, **polar(g["bus"] - 1)}
                  for name, g in data.GENERATORS.items()}
    return {
        "power_flow": {"iterations": flow.iterations, "mismatch_pu": flow.mismatch,
                       "pickup_pu": flow.pickup, "policy": plant.parameters.load_pickup},
        "generators": generators,
        "loads": {n: {"p_mw": float(load_p[k] * base), "q_mvar": float(load_q[k] * base)}
                  for k, n in enumerate(data.LOADS)},
        "tie_line_mw": tie_line_power * base,
        # the same number under its earlier name, kept for readers of earlier result.json
        "tie_line_flow_mw": tie_line_power * base,
        "tcsc_reactance_pu": plant.tcsc_reactance,
        "bus_voltages": {f"bus{b + 1}": polar(b) for b in range(plant.network.n_buses)},
    }
