"""The Kundur two-area plant with a TCSC: equilibrium, DAE residuals f, g and outputs h.

See ``docs/kundur.md`` for the equations, their sources, where the TCSC sits and what is
neglected. Analytic Jacobians are in :mod:`tcscframe_kundur.jacobian`.

Units: angles in rad, speeds in pu (1 = synchronous), machine quantities in pu on the machine
rating (900 MVA), network voltages and currents in pu on 100 MVA / 230 kV (rectangular
components in the power-flow frame), TCSC reactance in pu on 100 MVA (positive = capacitive),
Ptie in pu on 100 MVA.
"""

from __future__ import annotations

import copy
from dataclasses import replace
from typing import Any, Mapping

import numpy as np

from tcscframe.errors import ModelError
from tcscframe.grid.loads import ZipLoads, ZipShares
from tcscframe.interfaces import Plant, PlantVocabulary
from tcscframe.types import Equilibrium, OperatingPoint

from . import data
from .machines import MACHINE_STATES, exciter_rows, machine_set
from .network import build_network, solve_power_flow
from .params import KundurParameters, OperatingPointParameters
from .residuals import OMEGA_S, BoundResiduals
from .setpoints import (Setpoints, equilibrium_diagnostics, initial_setpoints,
                        initial_vectors, initialise_machines)



class KundurTwoArea(Plant):
    """Kundur's two-area, four-machine system with a TCSC in the tie-line.

    Sixth-order machines (Sauer & Pai 1998), first-order static exciters, first-order TCSC
    (Kuiava et al. 2007, Fig. 2), static ZIP loads, algebraic network. Variant ``design``
    replaces one generator (``infinite_bus``, default G3) by an infinite bus at its terminal:
    3 x (6 + 1) + TCSC + washout = 23 states. Variant ``full`` keeps all four machines, with
    rotor angles relative to ``reference_machine`` (its angle state dropped; the network
    frame rotates with it), so no zero eigenvalue from the rotational symmetry remains.

    A plant is bound to one operating point by :meth:`at` (the setpoints that make
    ``f = g = 0`` at the equilibrium): ``plant.at(plant.equilibrium(op)).f(x, z, u)``. An
    unbound plant's ``f``, ``g``, ``h`` raise a :class:`ModelError` that says so.
    """

    name = "kundur-two-area"
    summary = "Kundur two-area system, sixth-order machines, static exciters, TCSC in tie-line"
    Parameters = KundurParameters
    OperatingPointParameters = OperatingPointParameters

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        """The paper's design plant, the full model, and a full model with ZIP loads, constant
        field voltage and no washout (so the conformance suites see every code path)."""
        return [{}, {"variant": "full"},
                {"variant": "full", "field_voltage": "constant", "washout": False,
                 "load_model": {"p": {"impedance": 0.3, "current": 0.3, "power": 0.4}}}]

    def __init__(self, parameters=None, setpoints: Setpoints | None = None):
        super().__init__(parameters)
        p = self.parameters
        self.network = build_network(p.network, p.machine.rating_mva)
        # all four generators, whose rest states the power flow fixes (the design variant's
        # infinite bus too: its angle and voltage are part of the setpoints)
        self.generator_set = machine_set(tuple(data.GENERATORS), p.machine,
                                         p.mechanical_input)
        self._setpoints = setpoints
        self._residuals = None
        self._loads = None
        self._bound = None
        self._fixed_network_gz = None
        self._constant_jacobians = None
        tcsc_x = p.tcsc_compensation * self.network.tie_line_reactance
        if tcsc_x >= self.network.max_tcsc_reactance:  # KundurParameters refuses it first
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
        self.machine_set = machine_set(self.machines, p.machine, p.mechanical_input)
        self.exciter_gain = np.array(p.per_machine("exciter_gain", self.machines))
        self.exciter_time_constant = np.array(p.per_machine("exciter_time_constant",
                                                            self.machines))
        self.exciters = exciter_rows(self.machines, self.exciter_gain,
                                     self.exciter_time_constant)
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
        # Precomputed once: f and g run thousands of times per simulation.
        self.free_columns = self.bus_column[self.free_buses]
        self._delta_source = np.maximum(index["delta"], 0)
        # (7, machines) table of state indices (-1 where a machine lacks that state) so that f
        # gathers and scatters all machine states with one fancy index each.
        self._state_table = np.vstack([index[name] for name in MACHINE_STATES])
        self._state_present = self._state_table >= 0
        self._state_gather = np.maximum(self._state_table, 0)
        # each machine's E''d, E''q as (state indices, coefficients): the nonzeros of its EMF
        # rows, which the Jacobian sets entry by entry
        flux = np.vstack([index[name] for name in self.machine_set.flux_states])
        self.emf_columns = [
            tuple((flux[np.flatnonzero(row), j].tolist(), row[np.flatnonzero(row)].tolist())
                  for row in (self.machine_set.ad[j], self.machine_set.aq[j]))
            for j in range(len(self.machines))]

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
        """The bound operating point's setpoints. An unbound plant has none and says so: the
        first session fell back on the latest :meth:`equilibrium`, which silently mixed
        operating points when several were in play."""
        if self._setpoints is not None:
            return self._setpoints
        raise ModelError("this KundurTwoArea plant is not bound to an operating point: use "
                         "plant.at(plant.equilibrium(operating_point))")

    def at(self, equilibrium: Equilibrium) -> "KundurTwoArea":
        """A copy bound to the setpoints of ``equilibrium`` (from :meth:`equilibrium`)."""
        try:
            raw = equilibrium.diagnostics["setpoints"]
        except KeyError:
            raise ModelError("equilibrium was not produced by KundurTwoArea.equilibrium "
                             "(no setpoints in its diagnostics)") from None
        # The simulator asks for Jacobians at hundreds of points with one equilibrium's
        # (read-only) diagnostics: the copy bound to them is kept, with its loads and
        # network block, instead of being rebuilt per call (a quarter of a Jacobian's cost).
        cached = self._bound
        if cached is not None and cached[0] is raw:
            return cached[1]
        bound = self._with_setpoints(Setpoints.from_dict(raw))
        self._bound = (raw, bound)
        return bound

    def _with_setpoints(self, setpoints: Setpoints) -> "KundurTwoArea":
        """A copy bound to ``setpoints``: the network, coefficients and layout depend on the
        parameters only and are shared (the simulator asks for Jacobians at hundreds of points,
        each through :meth:`at`; rebuilding them took a third of a millisecond per call)."""
        bound = copy.copy(self)
        bound._setpoints = setpoints
        bound._residuals = None
        bound._loads = None
        bound._bound = None
        return bound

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
        return self._with_setpoints(replace(sp, load_p=sp.load_p * p_scale,
                                            load_q=sp.load_q * q_scale))

    def summary_quantities(self, equilibrium):
        """The tie-line flow from area 1 to area 2 (MW), the quantity the operating points of
        the design polytope vary (Kuiava et al. 2007, Table 1)."""
        return {"tie-line flow (MW)": float(equilibrium.diagnostics["tie_line_mw"])}

    def vocabulary(self) -> PlantVocabulary:
        """Signals a simulation records (outputs, states, inputs) and the shape of an event's
        ``changes`` (load scalings of L7 and L9, as :meth:`perturbed` takes them)."""
        return PlantVocabulary(signals=self.output_names + self.state_names + self.input_names,
                               event_changes=OperatingPointParameters)

    def linear_metadata(self):
        reference = ({"reference_area": data.GENERATORS[self.parameters.infinite_bus]["area"]}
                     if self.parameters.variant == "design" else {})
        return {**reference,
            "speed_states": {f"{m}.omega": data.GENERATORS[m]["area"] for m in self.machines},
            "plant": self.name,
            "variant": self.parameters.variant,
            "units": {"Xsup": "pu reactance on 100 MVA (capacitive positive)",
                      "Xref": "pu reactance on 100 MVA (capacitive positive)",
                      "Ptie": "pu active power on 100 MVA", "Ptie_washout": "pu on 100 MVA",
                      "TCSC.X": "pu reactance on 100 MVA",
                      **{f"{m}.omega": "pu speed, 1 = synchronous" for m in self.machines},
                      "time": "s"},
            "system_base_mva": data.SYSTEM_BASE_MVA,
            "machine_base_mva": self.parameters.machine.rating_mva,
        }

    # -- the DAE ----------------------------------------------------------------------------
    def unpack(self, x, z, u) -> dict:
        """Named views of ``x, z, u``: machine arrays, effective TCSC reactance, bus voltages."""
        p, sp = self.parameters, self.setpoints
        x, z, u = (np.asarray(v, float) for v in (x, z, u))
        table = x[self._state_gather]
        s = dict(zip(MACHINE_STATES, table))
        s["fluxes"] = table[2:6]
        delta = table[0]
        if self.reference_index is not None:
            delta[self.reference_index] = sp.reference_angle
        s["delta"] = delta
        if p.field_voltage != "exciter":
            s["Efd"] = sp.field_voltage
        s["Id"], s["Iq"] = z[0:2 * len(self.machines):2], z[1:2 * len(self.machines):2]
        voltage = sp.fixed_voltage.copy()
        cols = self.free_columns
        voltage[self.free_buses] = z[cols] + 1j * z[cols + 1]
        s["V"] = voltage
        inputs = {"Xsup": 0.0, "Xref": sp.tcsc_reactance}
        inputs.update(zip(p.inputs, u))
        s["inputs"] = inputs
        s["X"] = x[self.ix_tcsc]
        s["X_eff"] = s["X"]
        if p.tcsc_limits is not None:
            s["X_eff"] = min(max(s["X"], p.tcsc_limits[0] * sp.tcsc_reactance),
                             p.tcsc_limits[1] * sp.tcsc_reactance)
        return s

    def tie_line_power(self, voltage, x_tcsc) -> float:
        """Active power into the series branch of the bus 7-8 circuit at bus 7 (through the
        TCSC), pu on 100 MVA."""
        net = self.network
        vi, vk = voltage[net.tcsc_from], voltage[net.tcsc_to]
        current = net.tcsc_branch_admittance(x_tcsc) * (vi - vk)
        return float((vi * np.conj(current)).real)

    @property
    def loads(self) -> ZipLoads:
        """L7 and L9 as the library's ZIP loads (:mod:`tcscframe.grid.loads`): ``P0 + j Q0``
        of the bound operating point at the load-flow voltage ``V0``, split by the
        ``load_model`` shares (cached: f and g are called many times per simulation)."""
        if self._loads is None:
            sp, lm = self.setpoints, self.parameters.load_model
            shares = ZipShares(lm.p.impedance, lm.p.current, lm.p.power, lm.q.impedance,
                               lm.q.current, lm.q.power)
            self._loads = ZipLoads.from_powers(self.load_bus, sp.load_p, sp.load_q,
                                               sp.load_v0, shares)
        return self._loads

    def load_currents(self, voltage) -> np.ndarray:
        """Current drawn by each load (complex, pu on 100 MVA) at the bus voltages
        ``voltage`` (every bus)."""
        return self.loads.currents(voltage[self.load_bus])

    def residuals(self) -> "BoundResiduals":
        """The fast evaluation of f, g, h for the bound operating point (built once)."""
        if self._residuals is None:
            self._residuals = BoundResiduals(self)
        return self._residuals

    def f(self, x, z, u):
        return self.residuals().f(x, z, u)

    def g(self, x, z, u):
        return self.residuals().g(x, z)

    def h(self, x, z, u):
        return self.residuals().h(x, z)

    def jacobians(self, equilibrium: Equilibrium):
        """Analytic Jacobians at ``equilibrium`` (see :mod:`tcscframe_kundur.jacobian`)."""
        from .jacobian import analytic_jacobians

        plant = self.at(equilibrium)
        return analytic_jacobians(plant, equilibrium.x, equilibrium.z, equilibrium.u)

    # -- equilibrium ------------------------------------------------------------------------
    def _power_flow(self, load_p, load_q):
        p = self.parameters
        load_power = np.zeros(self.network.n_buses, complex)
        np.add.at(load_power, self.load_bus, load_p + 1j * load_q)
        generators = {name: (g["bus"] - 1, g["p_mw"] / data.SYSTEM_BASE_MVA, g["v_pu"])
                      for name, g in data.GENERATORS.items()}
        participation = None
        if p.load_pickup != "slack":
            # Scheduled powers are the base case's, so the base case is the same under
            # every policy; the listed generators share the change equally.
            base = self._base_power_flow()
            generators = {name: (bus, base.generator_p[name], v)
                          for name, (bus, _, v) in generators.items()}
            participation = {name: 1.0 / len(p.load_pickup) for name in p.load_pickup}
        return solve_power_flow(self.network.admittance_matrix(self.tcsc_reactance),
                                load_power, generators, p.slack_generator, participation,
                                np.deg2rad(data.SLACK_ANGLE_DEG), p.power_flow_max_iterations,
                                p.power_flow_tolerance)

    def _base_power_flow(self):
        if getattr(self, "_base_cache", None) is None:
            base = replace_parameters(self, load_pickup="slack")
            self._base_cache = base._power_flow(*_base_loads())
        return self._base_cache

    def equilibrium(self, operating_point: OperatingPoint) -> Equilibrium:
        """Power flow at the operating point's loads, then every state initialised from it.

        Diagnostics: ``power_flow`` (iterations, mismatch), ``generators`` (P MW, Q MVAr,
        |V| pu, angle deg), ``tie_line_mw`` (through the TCSC), ``tcsc_reactance_pu``,
        ``bus_voltages`` and ``setpoints`` (used by :meth:`at`).
        """
        p = self.parameters
        try:
            op = OperatingPointParameters(**dict(operating_point.parameters))
        except Exception as exc:
            raise ModelError(f"operating point {operating_point.name!r}: {exc}") from None
        base_p, base_q = _base_loads()
        load_p = base_p * np.array([op.loads[n].p if n in op.loads else 1.0 for n in data.LOADS])
        load_q = base_q * np.array([op.loads[n].q if n in op.loads else 1.0 for n in data.LOADS])
        try:
            flow = self._power_flow(load_p, load_q)
        except ModelError as exc:
            raise ModelError(f"operating point {operating_point.name!r}: {exc}") from None
        init = initialise_machines(self.generator_set, flow)
        setpoints = initial_setpoints(self, init, flow.voltage, load_p, load_q)
        bound = self._with_setpoints(setpoints)
        p_tie = bound.tie_line_power(flow.voltage, self.tcsc_reactance)
        x, z, u = initial_vectors(self, init, flow.voltage, p_tie)
        diagnostics = equilibrium_diagnostics(self, flow, load_p, load_q, p_tie)
        diagnostics["setpoints"] = setpoints.as_dict()
        return Equilibrium(operating_point, x, z, u, bound.h(x, z, u), diagnostics)


def _base_loads():
    p = np.array([d["p_mw"] for d in data.LOADS.values()]) / data.SYSTEM_BASE_MVA
    q = np.array([d["q_mvar"] for d in data.LOADS.values()]) / data.SYSTEM_BASE_MVA
    return p, q


def replace_parameters(plant: KundurTwoArea, **changes) -> KundurTwoArea:
    """A new unbound plant with some parameters changed (validated again)."""
    raw = plant.parameters.model_dump()
    raw.update(changes)
    return type(plant)(KundurParameters(**raw))
