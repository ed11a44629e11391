"""The Kundur plant's f, g and h evaluated with the fewest numpy operations.

A simulation evaluates g tens of thousands of times (every evaluation of the state derivatives
solves the network equations by Newton's method) at 29 states and 30 algebraic variables, so
each call costs what its Python and numpy overhead costs, not what its arithmetic costs: the
first version, which built a dictionary of named views per call (:meth:`KundurTwoArea.unpack`,
still used by the Jacobians), spent 45 us per call of g (10 us now). Here everything that
depends only on the bound operating point is computed once (:class:`BoundResiduals`), and the
per-call work is a few vector operations on complex views of ``z``:

- ``z`` holds ``(Id, Iq)`` per machine and ``(Re V, Im V)`` per free bus, consecutively, so
  ``z[:2n]`` viewed as complex is ``Id + j Iq`` and ``z[2n:]`` the free buses' voltages; the
  residual ``g`` is written through the same complex view. Everything is in free-bus
  coordinates: a fixed bus (the infinite bus of the design variant) only adds the constant
  currents it drives into its neighbours;
- the constant-impedance part of the loads is a shunt admittance, folded into the bus
  admittance matrix once (the constant-current and constant-power parts stay per call);
- the machine-to-network rotation is one complex exponential per call, shared by the stator
  equations and the current injections; the flux equations, linear in the machine states, the
  currents and the field voltage, are one matrix product for all machines.

The machine equations are the grid library's (:class:`~tcscframe.grid.components.
machine_set.FluxMachineSet`: the set's flux matrices, stator reactances, torque and swing
form; ``docs/kundur.md``); what is the plugin's here is where the values sit in ``x`` and
``z`` and the network, TCSC and washout. ``tests/plugins/test_kundur_model.py`` checks this
module against the equations written out term by term from Sauer & Pai.
"""

from __future__ import annotations

import numpy as np

from tcscframe.errors import ModelError

from . import data
from .machines import MACHINE_STATES

OMEGA_S = 2 * np.pi * data.NOMINAL_FREQUENCY_HZ
#: Rows of f's per-machine table: the plant's machine states, then the stator currents.
MACHINE_ROWS = MACHINE_STATES + ("Id", "Iq")


class BoundResiduals:
    """f, g, h of one bound :class:`~tcscframe_kundur.plant.KundurTwoArea` (its setpoints fixed).

    Parameters
    ----------
    plant : KundurTwoArea
        A plant bound to an operating point (``plant.setpoints`` available).
    """

    def __init__(self, plant):
        p, sp = plant.parameters, plant.setpoints
        net = plant.network
        self.n = n = len(plant.machines)
        self.n_states = len(plant.state_names)
        self.n_algebraic = len(plant.algebraic_names)
        self.reference = plant.reference_index
        self.reference_angle = float(sp.reference_angle)
        # Gathering every machine state with one fancy index; a missing state (the reference
        # machine's angle, Efd without exciter) reads index 0 and is overwritten or unused.
        self.gather = plant._state_gather
        # ... and scattering the rates with one: missing states go to a spare last slot.
        self.scatter = np.where(plant._state_present, plant._state_table, self.n_states)
        self.exciter = p.field_voltage == "exciter"
        self.mechanical = np.array(sp.mechanical, float)
        machines = plant.machine_set
        self.machines = machines
        # One gather of every machine's states and currents from [x; z]: a missing state
        # (the reference machine's angle, Efd without exciter) reads index 0, is overwritten
        # or multiplied by zero.
        currents_index = self.n_states + np.arange(2 * n).reshape(n, 2).T
        self.machine_table = np.vstack([self.gather, currents_index])
        # Flux rates = [states | field | currents] @ (E'q, E'd, E''q, E''d, Efd, Id, Iq);
        # with a constant field voltage the field term is a constant instead.
        shared = machines.shared_flux_matrices()
        assert shared is not None, "the four generators share their machine data"
        states, currents, field = shared
        if self.exciter:
            self.flux_matrix = np.hstack([states, field[:, None], currents])
            self.flux_constant = 0.0
        else:
            self.flux_matrix = np.hstack([states, np.zeros((4, 1)), currents])
            self.flux_constant = np.outer(field, sp.field_voltage)
        self.exciters = plant.exciters
        self.voltage_reference = np.array(sp.voltage_reference, float)
        # the exciters' rows at the bound set point: Efd' = a Efd + b_vt |Vt| + offset
        self.exciter_offset = (self.exciters.b_ref * self.voltage_reference
                               + self.exciters.c)
        # stator: (E''d + j E''q) + Id (-Ra - j X''d) + Iq (X''q - j Ra) - (Vd + j Vq)
        #       = Es + (-Ra - j X''d) I + (X''q - X''d) Iq - (Vd + j Vq),   I = Id + j Iq
        self.stator_current = -machines.ra - 1j * machines.xd2
        self.gap = machines.xq2 - machines.xd2
        self.has_gap = bool(np.any(self.gap))
        # (E''d, E''q) pairs of every machine gathered side by side: viewed as E''d + j E''q
        slot_d, slot_q = machines.emf_slots()
        # f's table holds the flux states in the set's order after delta and omega
        assert tuple(MACHINE_ROWS[2:6]) == machines.flux_states
        self.emf_rows = 2 + int(slot_d[0]), 2 + int(slot_q[0])
        assert np.all(slot_d == slot_d[0]) and np.all(slot_q == slot_q[0])
        flux = np.vstack([plant.index[name] for name in machines.flux_states])
        columns = np.arange(n)
        self.stator_source = np.ravel(np.column_stack([flux[slot_d, columns],
                                                       flux[slot_q, columns]]))
        self.current_scale = machines.scale
        self.ix_tcsc = plant.ix_tcsc
        self.ix_washout = plant.ix_washout
        self.tcsc_time_constant = p.tcsc_time_constant
        self.washout_time_constant = p.washout_time_constant
        self.tcsc_bounds = (None if p.tcsc_limits is None else
                            tuple(limit * sp.tcsc_reactance for limit in p.tcsc_limits))
        self.xref_index = p.inputs.index("Xref") if "Xref" in p.inputs else None
        self.xsup_index = p.inputs.index("Xsup") if "Xsup" in p.inputs else None
        self.xref_default = float(sp.tcsc_reactance)
        self.outputs = tuple(p.output_names)
        self._network(plant, net, sp)

    def _network(self, plant, net, sp):
        """Everything on the free buses, whose voltages ``z`` holds: a fixed bus (the
        infinite bus of the design variant) only adds the constant currents it drives."""
        n = self.n
        free = plant.free_buses
        # The free buses' (Re V, Im V) follow the currents in z, in bus order, so that
        # z[2n:] viewed as complex is their voltage (the layout of _build_layout).
        columns = plant.bus_column[free]
        assert np.array_equal(columns, 2 * n + 2 * np.arange(free.size))
        position = np.full(net.n_buses, -1)
        position[free] = np.arange(free.size)
        for what, buses in (("machine", plant.machine_bus), ("load", plant.load_bus),
                            ("TCSC", [net.tcsc_from, net.tcsc_to])):
            # true for every variant: only a replaced generator's terminal bus is fixed
            assert np.all(position[buses] >= 0), f"a {what} bus is fixed"
        self.machine_bus = position[plant.machine_bus]
        self.load_bus = position[plant.load_bus]
        self.tcsc_from, self.tcsc_to = position[net.tcsc_from], position[net.tcsc_to]
        loads = plant.loads
        admittance = np.array(net.y_fixed_dense, complex)
        # the constant-impedance part of the loads is a shunt admittance
        np.add.at(admittance, (plant.load_bus, plant.load_bus), loads.impedance)
        # residual rows = injections = -(Y V) + machine currents - load currents
        self.negative_admittance = -admittance[np.ix_(free, free)]
        fixed = np.setdiff1d(np.arange(net.n_buses), free)
        self.fixed_injection = (-admittance[np.ix_(free, fixed)]
                                @ np.asarray(sp.fixed_voltage, complex)[fixed]
                                if fixed.size else None)
        # the constant-current and constant-power parts, evaluated per call when present
        self.nonlinear_loads = loads if np.any(loads.current) or np.any(loads.power) else None
        self.tcsc_line_impedance = complex(net.tcsc_line_impedance)

    # -- shared pieces ----------------------------------------------------------------------
    def _delta(self, x):
        """Rotor angles (rad); the reference machine's is fixed."""
        delta = x[self.gather[0]]
        if self.reference is not None:
            delta[self.reference] = self.reference_angle
        return delta

    def _tcsc(self, x):
        """The TCSC reactance as it acts (the state, clamped to its limits)."""
        value = float(x[self.ix_tcsc])
        if self.tcsc_bounds is not None:
            low, high = self.tcsc_bounds
            value = low if value < low else high if value > high else value
        return value

    def _branch_admittance(self, x_tcsc):
        impedance = self.tcsc_line_impedance - 1j * x_tcsc
        if abs(impedance) < 1e-9:
            raise ModelError(f"TCSC reactance {x_tcsc} cancels the bus 7-8 line impedance")
        return 1.0 / impedance

    def _tie_line(self, voltage, x_tcsc):
        vi, vk = complex(voltage[self.tcsc_from]), complex(voltage[self.tcsc_to])
        current = self._branch_admittance(x_tcsc) * (vi - vk)
        return (vi * current.conjugate()).real

    # -- the DAE ----------------------------------------------------------------------------
    def g(self, x, z):
        x, z = np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(z, dtype=float)
        n = self.n
        # r = e^{j(delta + pi/2)}: the stator reads (Vd + j Vq) = V e^{-j(delta - pi/2)}
        # = -V conj(r), a machine injects I e^{j(delta - pi/2)} = -I r into its bus
        rotation = 1j * np.exp(1j * self._delta(x))
        current = z[:2 * n].view(complex)
        voltage = z[2 * n:].view(complex)
        out = np.empty(self.n_algebraic)
        residual = out.view(complex)
        stator = (x[self.stator_source].view(complex) + self.stator_current * current
                  + voltage[self.machine_bus] * rotation.conjugate())
        if self.has_gap:
            stator += self.gap * current.imag
        residual[:n] = stator
        injection = residual[n:]
        np.matmul(self.negative_admittance, voltage, out=injection)
        if self.fixed_injection is not None:
            injection += self.fixed_injection
        i, k = self.tcsc_from, self.tcsc_to
        branch = self._branch_admittance(self._tcsc(x)) * complex(voltage[i] - voltage[k])
        injection[i] -= branch
        injection[k] += branch
        injection[self.machine_bus] -= (self.current_scale * current) * rotation
        if self.nonlinear_loads is not None:
            injection[self.load_bus] -= self.nonlinear_loads.currents(voltage[self.load_bus],
                                                                      impedance=False)
        return out

    def f(self, x, z, u):
        x, z = np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(z, dtype=float)
        n = self.n
        # rows delta, omega, E'q, E'd, E''q, E''d, Efd, Id, Iq of every machine
        table = np.concatenate([x, z[:2 * n]])[self.machine_table]
        omega, i_d, i_q = table[1], table[7], table[8]
        rates = np.empty((7, n))
        frame = omega[self.reference] if self.reference is not None else 1.0
        rates[0] = OMEGA_S * (omega - frame)
        row_d, row_q = self.emf_rows
        torque_e = self.machines.torque(table[row_d], table[row_q], i_d, i_q)
        rates[1] = self.machines.swing_rate(omega, self.mechanical, torque_e)
        rates[2:6] = self.flux_matrix @ table[2:9] + self.flux_constant
        voltage = z[2 * n:].view(complex)
        if self.exciter:
            terminal = np.abs(voltage[self.machine_bus])
            e = self.exciters
            rates[6] = e.a * table[6] + e.b_vt * terminal + self.exciter_offset
        dx = np.empty(self.n_states + 1)
        dx[self.scatter] = rates
        x_state = float(x[self.ix_tcsc])
        rate = (self._command(u) - x_state) / self.tcsc_time_constant
        if self.tcsc_bounds is not None:
            # Anti-windup: a state at its limit does not integrate further outwards.
            low, high = self.tcsc_bounds
            if (x_state >= high and rate > 0) or (x_state <= low and rate < 0):
                rate = 0.0
        dx[self.ix_tcsc] = rate
        if self.ix_washout is not None:
            p_tie = self._tie_line(voltage, self._tcsc(x))
            dx[self.ix_washout] = (p_tie - x[self.ix_washout]) / self.washout_time_constant
        return dx[:self.n_states]

    def _command(self, u):
        xref = self.xref_default if self.xref_index is None else float(u[self.xref_index])
        xsup = 0.0 if self.xsup_index is None else float(u[self.xsup_index])
        return xref + xsup

    def h(self, x, z):
        x, z = np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(z, dtype=float)
        p_tie = self._tie_line(z[2 * self.n:].view(complex), self._tcsc(x))
        values = {"Ptie": p_tie}
        if self.ix_washout is not None:
            values["Ptie_washout"] = p_tie - float(x[self.ix_washout])
        return np.array([values[name] for name in self.outputs])
