"""Many flux-linear machines evaluated as arrays, their stator currents kept as unknowns.

A plant whose algebraic variables include every machine's stator currents ``(i_d, i_q)``
(the semi-explicit form of Sauer & Pai 1998 sec. 7.4: two stator equations per machine
beside the network's current balance) evaluates its machines' equations as arrays over
machines, not block by block (a simulation calls ``f`` and ``g`` tens of thousands of times,
and a per-machine Python loop would cost more than the arithmetic). :class:`FluxMachineSet`
stacks the constants of :class:`~tcscframe.grid.components.flux_machine.FluxMachine` blocks
(:mod:`~tcscframe.grid.components.machines` builds them) and gives their equations, there
written with the stator solved for the currents, here with the stator as two residuals:

    E''_d = a_d . s,    E''_q = a_q . s + k_f E_fd,
    stator residuals    r_d = E''_d + X''_q i_q - R_a i_d - v_d,
                        r_q = E''_q - X''_d i_d - R_a i_q - v_q,
    T_e = E''_d i_d + E''_q i_q + (X''_q - X''_d) i_d i_q,
    s' = M s + N (i_d, i_q) + F E_fd + sat(s),
    2H omega' by the machines' swing form (:data:`SWING_FORMS`),

pu on each machine's base; ``(v_d + j v_q) = V e^{-j(delta - pi/2)}`` (Sauer & Pai eq.
(7.30), :func:`park`). Machines with fewer flux states than others have their states in
*slots* of one common list (``flux_states``); an absent slot (``present`` false) has zero
rows and columns and stays zero.

References
----------
P. W. Sauer, M. A. Pai, *Power System Dynamics and Stability*, Prentice Hall 1998, ch. 6-7.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tcscframe.errors import ModelError

from .flux_machine import SWING_FORMS, FluxMachine

__all__ = ["FluxMachineSet", "MachineRest", "park"]


def park(delta, phasor):
    """Network-frame phasors to ``(d, q)`` components, ``d + j q = V e^{-j(delta - pi/2)}``
    (Sauer & Pai eq. (7.30)); arrays over machines."""
    rotated = phasor * np.exp(-1j * (delta - np.pi / 2))
    return rotated.real, rotated.imag


@dataclass(frozen=True)
class MachineRest:
    """Rest state of every machine of a set (arrays over machines, machine base).

    Attributes
    ----------
    delta : rotor angle, rad (network frame).
    s : flux states, shape ``(n, k)`` in the set's slots (absent slots 0).
    efd : field voltage, pu.
    i_d, i_q : stator currents, pu.
    torque : air-gap torque ``T_e`` = the mechanical input at rest (omega = 1), pu.
    """

    delta: np.ndarray
    s: np.ndarray
    efd: np.ndarray
    i_d: np.ndarray
    i_q: np.ndarray
    torque: np.ndarray


@dataclass(frozen=True, eq=False)
class FluxMachineSet:
    """The constants of ``n`` flux-linear machines as arrays (module docstring).

    Attributes
    ----------
    names : tuple of str
    flux_states : tuple of str
        Names of the ``k`` flux slots.
    present : ndarray of bool, shape (n, k)
    M, N, F : ndarray, shapes (n, k, k), (n, k, 2), (n, k)
        Flux-rate matrices, 1/s.
    ad, aq : ndarray, shape (n, k)
        Subtransient EMF rows.
    field_gain, xd2, xq2, ra, inertia, damping, scale, omega_b, xq_angle, field_time :
        ndarray, shape (n,); as :class:`FluxMachine` (``H`` in s, reactances pu on the
        machine base, ``scale = S_n / S_base``, ``omega_b`` rad/s).
    swing : str
        The swing form of every machine (one of :data:`SWING_FORMS`).
    saturations : tuple
        Per machine ``None`` or ``(Saturation, slots of its own states)``.
    machines : tuple of FluxMachine
        The blocks stacked.
    field_saturation : tuple
        ``(machines, coefficients (m, 3), slot, gain)`` of the ``m`` machines with PST's
        ``E_Isat`` saturation, evaluated as arrays (the others' machine by machine).
    """

    names: tuple
    flux_states: tuple
    present: np.ndarray
    M: np.ndarray
    N: np.ndarray
    F: np.ndarray
    ad: np.ndarray
    aq: np.ndarray
    field_gain: np.ndarray
    xd2: np.ndarray
    xq2: np.ndarray
    ra: np.ndarray
    inertia: np.ndarray
    damping: np.ndarray
    scale: np.ndarray
    omega_b: np.ndarray
    xq_angle: np.ndarray
    field_time: np.ndarray
    swing: str
    saturations: tuple
    machines: tuple
    field_saturation: tuple

    @classmethod
    def from_machines(cls, machines: Sequence[FluxMachine],
                      flux_states: Sequence[str] | None = None) -> "FluxMachineSet":
        """Stack ``machines``; ``flux_states`` names the slots (default: the first
        machine's states, which every machine must then have, in that order).

        Raises
        ------
        ModelError
            A machine with a state not among the slots, or machines of different swing forms.
        """
        machines = tuple(machines)
        slots = tuple(flux_states if flux_states is not None else machines[0].flux_states)
        n, k = len(machines), len(slots)
        swings = {m.swing for m in machines}
        if len(swings) != 1:
            raise ModelError(f"a machine set takes one swing form, got {sorted(swings)}")
        present = np.zeros((n, k), bool)
        M, N, F = np.zeros((n, k, k)), np.zeros((n, k, 2)), np.zeros((n, k))
        ad, aq = np.zeros((n, k)), np.zeros((n, k))
        saturations = []
        for j, m in enumerate(machines):
            missing = [s for s in m.flux_states if s not in slots]
            if missing:
                raise ModelError(f"{m.name}: flux state(s) {missing} not among {list(slots)}")
            own = np.array([slots.index(s) for s in m.flux_states], int)
            present[j, own] = True
            M[j][np.ix_(own, own)] = m.M
            N[j, own], F[j, own], ad[j, own], aq[j, own] = m.N, m.F, m.ad, m.aq
            saturations.append((m.saturation, own) if m.saturation.kind != "none" else None)
        column = lambda name: np.array([float(getattr(m, name)) for m in machines])  # noqa: E731
        field_time = np.array([m.field_time if m.field_row is not None else 0.0
                               for m in machines])
        pst = [j for j, m in enumerate(machines) if m.saturation.kind == "pst"]
        field_saturation = (np.array(pst, int),
                            np.array([machines[j].saturation.coefficients for j in pst]
                                     ).reshape(len(pst), 3),
                            np.array([slots.index(machines[j].flux_states[0]) for j in pst],
                                     int),
                            np.array([machines[j].saturation.gains[0] for j in pst]))
        for j in pst:      # PST's E_Isat enters the E'q row, the first state, alone
            assert machines[j].saturation.rows == (0,)
        return cls(tuple(m.name for m in machines), slots, present, M, N, F, ad, aq,
                   column("field_gain"), column("xd2"), column("xq2"), column("ra"),
                   column("inertia"), column("damping"), column("scale"), column("omega_b"),
                   column("xq_angle"), field_time, swings.pop(), tuple(saturations),
                   machines, field_saturation)

    def __post_init__(self):
        # constants of the per-call equations, computed once (f runs thousands of times)
        object.__setattr__(self, "_gap", self.xq2 - self.xd2)
        object.__setattr__(self, "_has_gap", bool(np.any(self._gap)))
        object.__setattr__(self, "_two_h", 2 * self.inertia)
        object.__setattr__(self, "_swing", SWING_FORMS[self.swing])
        object.__setattr__(self, "_emf_slots", self.emf_slots())
        object.__setattr__(self, "_rows", np.arange(len(self.names)))

    @property
    def size(self) -> int:
        return len(self.names)

    def shared_flux_matrices(self):
        """``(M, N, F)`` of every machine when all machines have the same ones (a plant of
        identical machines writes the flux rates of all of them as one matrix product);
        ``None`` otherwise."""
        M, N, F = self.M[0], self.N[0], self.F[0]
        if (np.array_equal(self.M, np.broadcast_to(M, self.M.shape))
                and np.array_equal(self.N, np.broadcast_to(N, self.N.shape))
                and np.array_equal(self.F, np.broadcast_to(F, self.F.shape))):
            return M, N, F
        return None

    def emf_slots(self):
        """``(slot_d, slot_q)``: the flux slot that *is* ``E''_d`` and ``E''_q`` of every
        machine (unit rows ``a_d``, ``a_q``, no field term), so that a plant reads them
        directly; ``None`` when some machine's EMF is a combination of its states."""
        slots = []
        for rows in (self.ad, self.aq):
            slot = np.argmax(np.abs(rows), axis=1) if rows.shape[1] else None
            if slot is None or not np.array_equal(rows, np.eye(rows.shape[1])[slot]):
                return None
            slots.append(slot)
        if np.any(self.field_gain):
            return None
        return slots[0], slots[1]

    # -- equations ---------------------------------------------------------------------------
    def emf(self, s, efd):
        """``(E''_d, E''_q)`` of every machine from its flux slots ``s`` (n, k) and ``E_fd``."""
        if self._emf_slots is not None:        # the EMFs are states: read them
            slot_d, slot_q = self._emf_slots
            return s[self._rows, slot_d], s[self._rows, slot_q]
        ed = np.einsum("kj,kj->k", self.ad, s)
        eq = np.einsum("kj,kj->k", self.aq, s) + self.field_gain * efd
        return ed, eq

    def stator_residuals(self, ed, eq, i_d, i_q, v_d, v_q):
        """``(r_d, r_q)`` of the stator equations (module docstring); zero at a solution."""
        return (ed + self.xq2 * i_q - self.ra * i_d - v_d,
                eq - self.xd2 * i_d - self.ra * i_q - v_q)

    def torque(self, ed, eq, i_d, i_q):
        """Air-gap torque ``T_e`` (pu on the machine base)."""
        torque = ed * i_d + eq * i_q
        if self._has_gap:       # X''q = X''d for most models: the term is zero
            torque += self._gap * i_d * i_q
        return torque

    def torque_partials(self, ed, eq, i_d, i_q):
        """``dT_e / d(E''_d, E''_q, i_d, i_q)``, four arrays."""
        gap = self.xq2 - self.xd2
        return i_d, i_q, ed + gap * i_q, eq + gap * i_d

    def swing_rate(self, omega, pm, te):
        """``omega'`` (1/s) by :attr:`swing`: ``pm`` is the mechanical power (``power``,
        ``classical``, ``mechanical_power``) or torque (``torque``), machine base."""
        return self._swing.rate(omega, pm, te, self.damping) / self._two_h

    def swing_partials(self, omega, pm, te):
        """``d omega' / d(omega, T_e, P_m)`` at ``omega``, ``pm``, ``te`` (three arrays)."""
        form = SWING_FORMS[self.swing]
        d_omega, d_te, d_pm = form.partials(omega, pm, te, self.damping)
        two_h = 2 * self.inertia
        return d_omega / two_h, d_te / two_h, d_pm / two_h

    def flux_rates(self, s, i_d, i_q, efd):
        """``s'`` (n, k): ``M s + N i + F E_fd + sat(s)``."""
        rates = (np.einsum("kij,kj->ki", self.M, s)
                 + np.einsum("kij,kj->ki", self.N, np.column_stack([i_d, i_q]))
                 + self.F * np.asarray(efd, float)[:, None])
        if any(self.saturations):
            rates += self.saturation(s, slopes=False)[0]
        return rates

    def saturation(self, s, slopes: bool = True):
        """``sat(s)`` (n, k) and its Jacobian ``d sat / ds`` (n, k, k; ``None`` unless
        ``slopes``): each machine's :class:`~tcscframe.grid.components.flux_machine.
        Saturation` on its own slots, PST's ``E_Isat`` as arrays over machines."""
        term = np.zeros(s.shape)
        slope = np.zeros(s.shape + (s.shape[1],)) if slopes else None
        index, (a, b, c), slot, gain = (self.field_saturation[0], self.field_saturation[1].T,
                                        self.field_saturation[2], self.field_saturation[3])
        if index.size:
            # Saturation "pst" (flux_machine.py): -gain (a E'q^2 + (b - 1) E'q + c) at
            # E'q >= 0.8
            eq = s[index, slot]
            active = eq >= 0.8
            term[index, slot] = np.where(active, -gain * (a * eq ** 2 + (b - 1.0) * eq + c),
                                         0.0)
            if slopes:
                slope[index, slot, slot] = np.where(active, -gain * (2 * a * eq + b - 1.0),
                                                    0.0)
        for j, entry in enumerate(self.saturations):
            if entry is None or entry[0].kind == "pst":
                continue
            sat, own = entry
            value, jac = sat(s[j, own], self.ad[j, own], self.aq[j, own])
            term[j, own] = value
            if slopes:
                slope[j][np.ix_(own, own)] = jac
        return term, slope

    def field_current(self, s, i_d, i_q, efd):
        """``X_ad I_fd = E_fd - T'_d0 E'_q'`` (the first flux slot is ``E'_q`` for every
        machine with a field winding; ``E_fd`` for a classical machine)."""
        rate = self.flux_rates(s, i_d, i_q, efd)[:, 0] if s.shape[1] else 0.0
        return efd - self.field_time * rate

    def field_current_partials(self, s):
        """``d(X_ad I_fd) / d s`` (n, k) and ``/ d(i_d, i_q)`` (n, 2) of
        :meth:`field_current` (its ``E_fd`` terms cancel: ``E_fd - T'_d0 F E_fd = 0``)."""
        slope = self.saturation(s)[1] if any(self.saturations) else None
        d_s = self.M[:, 0, :].copy() if s.shape[1] else np.zeros((self.size, 0))
        if slope is not None:
            d_s += slope[:, 0, :]
        time = self.field_time[:, None]
        d_i = self.N[:, 0, :] if s.shape[1] else np.zeros((self.size, 2))
        return -time * d_s, -time * d_i

    # -- steady state ------------------------------------------------------------------------
    def initialise(self, voltage, current) -> MachineRest:
        """Rest state of every machine from its terminal voltage and the current it injects
        (complex, network frame, *machine* base): the rotor angle of
        ``V + (R_a + j X) I`` (``X`` = ``xq_angle``, Sauer & Pai eq. (7.84)), the stator
        currents and EMFs in Park's frame, then the flux slots and ``E_fd`` from
        ``s' = 0`` and ``E''_q`` (a linear system per machine); a saturated machine by its
        block's Newton's method (:meth:`FluxMachine.initialise`).

        Raises
        ------
        ModelError
            When a saturated machine has no steady state.
        """
        voltage, current = np.asarray(voltage, complex), np.asarray(current, complex)
        delta = np.angle(voltage + (self.ra + 1j * self.xq_angle) * current)
        v_d, v_q = park(delta, voltage)
        i_d, i_q = park(delta, current)
        e_q = v_q + self.xd2 * i_d + self.ra * i_q
        n, k = self.present.shape
        # [M F; a_q k_f] [s; E_fd] = [-N i; E''_q], absent slots pinned to zero
        lhs = np.zeros((n, k + 1, k + 1))
        lhs[:, :k, :k], lhs[:, :k, k] = self.M, self.F
        lhs[:, k, :k], lhs[:, k, k] = self.aq, self.field_gain
        machine, slot = np.nonzero(~self.present)
        lhs[machine, slot, slot] = 1.0
        rhs = np.zeros((n, k + 1))
        rhs[:, :k] = -np.einsum("kij,kj->ki", self.N, np.column_stack([i_d, i_q]))
        rhs[:, k] = e_q
        unknown = np.linalg.solve(lhs, rhs[:, :, None])[:, :, 0]
        s, efd = unknown[:, :k], unknown[:, k]
        if any(self.saturations):
            # a saturation in the field row alone, of E'q alone (PST's E_Isat, GENSAL's),
            # leaves the fluxes where they are and moves E_fd; any other moves the rotor
            # angle too (GENROU's q axis): the block's own Newton's method on all of them
            term = self.saturation(s, slopes=False)[0]
            for j, entry in enumerate(self.saturations):
                if entry is None:
                    continue
                if entry[0].kind in ("pst", "eq"):
                    slot = entry[1][0]
                    efd[j] -= term[j, slot] / self.F[j, slot]
                else:
                    delta[j], s[j], efd[j] = self._saturated_rest(j, voltage[j], current[j])
        i_d, i_q = park(delta, current)
        ed, eq = self.emf(s, efd)
        return MachineRest(delta, s, efd, i_d, i_q, self.torque(ed, eq, i_d, i_q))

    def _saturated_rest(self, j, voltage, current):
        """Rest of saturated machine ``j`` by :meth:`FluxMachine.initialise` (system-base
        current), its states put in the set's slots."""
        block, own = self.machines[j], self.saturations[j][1]
        injected = current * self.scale[j]
        x, ports = block.initialise({"V_re": voltage.real, "V_im": voltage.imag,
                                     "I_re": injected.real, "I_im": injected.imag})
        s = np.zeros(self.present.shape[1])
        s[own] = x[2:]
        return x[0], s, ports["Efd"]
