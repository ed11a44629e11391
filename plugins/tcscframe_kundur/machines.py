"""The four generators as the grid library's sixth-order machines, in the paper's states,
and their static exciters as the library's PST ``smpexc``.

Each generator is the library's Sauer & Pai subtransient machine
(:func:`tcscframe.grid.components.machines.sauer_pai`, Sauer & Pai 1998 eqs.
(6.110)-(6.116); equations in ``docs/kundur.md``) with the data of :class:`MachineData`,
rewritten (:meth:`~tcscframe.grid.components.flux_machine.FluxMachine.in_coordinates`) in
the flux states of Kuiava et al. 2007 eqs. (2)-(9): ``(E'q, E'd, E''q, E''d)`` with
``E''q = psi''d`` and ``E''d = -psi''q`` in place of the damper fluxes ``psi_1d, psi_2q``,
the states the paper's model and every shipped result name. The plant evaluates them together
as a :class:`~tcscframe.grid.components.machine_set.FluxMachineSet` (stator currents as
algebraic variables).

The exciter ``T_E Efd' = K_A (Vref - |Vt|) - Efd`` (paper sec. V) is the library's
:class:`~tcscframe.grid.components.pst_controls.PSTSimpleExciter` with ``T_R = T_B = T_C = 0``
and no limits, a linear block: the plant evaluates all of them through their state-space
rows (:func:`tcscframe.grid.components.linear.affine_form`), since one Python call per block
and evaluation costs more than the whole of the plant's ``f`` (85 us against 77 us for the
design plant's three exciters, measured when they were first tried block by block).

References
----------
P. W. Sauer, M. A. Pai, *Power System Dynamics and Stability*, Prentice Hall 1998, ch. 6-7.
R. Kuiava, R. A. Ramos, N. G. Bretas, IEEE PES General Meeting 2007, eqs. (2)-(9).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from tcscframe.grid.components.linear import affine_form
from tcscframe.grid.components.machine_set import FluxMachineSet
from tcscframe.grid.components.machines import sauer_pai
from tcscframe.grid.components.pst_controls import PSTSimpleExciter

from . import data

#: The flux states in the paper's order (E'q, E'd, E''q, E''d).
FLUX_STATES = ("Eq_t", "Ed_t", "Eq_st", "Ed_st")
#: Every state of a generator, in the plant's order (``Efd``: the exciter's, when modelled).
MACHINE_STATES = ("delta", "omega") + FLUX_STATES + ("Efd",)

#: The plant's swing form per ``mechanical_input``: constant mechanical power (torque
#: ``P_m/omega``) or constant torque, damping ``K_D (omega - 1)`` a torque in both.
SWING = {"power": "mechanical_power", "torque": "torque"}


def machine(name: str, m: data.MachineData, mechanical_input: str = "power"):
    """Generator ``name`` (:data:`data.GENERATORS`) as a library machine in
    :data:`FLUX_STATES`, pu on its rating ``m.rating_mva``."""
    block = sauer_pai(name, data.GENERATORS[name]["inertia_s"], m.damping, m.xd, m.xq,
                      m.xd_transient, m.xq_transient, m.xd_subtransient, m.xq_subtransient,
                      m.xl, m.td0_transient, m.tq0_transient, m.td0_subtransient,
                      m.tq0_subtransient, m.ra, machine_base_mva=m.rating_mva,
                      system_base_mva=data.SYSTEM_BASE_MVA,
                      base_frequency_hz=data.NOMINAL_FREQUENCY_HZ)
    # (E'q, psi_1d, E'd, psi_2q) -> (E'q, E'd, E''q = a_q . s, E''d = a_d . s)
    unit = np.eye(4)
    transform = np.vstack([unit[0], unit[2], block.aq, block.ad])
    return replace(block.in_coordinates(FLUX_STATES, transform),
                   swing=SWING[mechanical_input])


def machine_set(names: Sequence[str], m: data.MachineData,
                mechanical_input: str = "power") -> FluxMachineSet:
    """The generators ``names`` as one library machine set (built once per data: a plant is
    constructed for every parameter variant a run tries, and building the blocks costs more
    than the rest of a plant)."""
    return _machine_set(tuple(names), m.model_dump_json(), mechanical_input)


@lru_cache(maxsize=64)
def _machine_set(names: tuple, machine_json: str, mechanical_input: str) -> FluxMachineSet:
    m = data.MachineData.model_validate_json(machine_json)
    return _read_only(FluxMachineSet.from_machines([machine(n, m, mechanical_input)
                                                    for n in names]))


def _read_only(value):
    """``value`` with its array fields made read-only: cached objects are shared by plants."""
    for item in vars(value).values():
        if isinstance(item, np.ndarray):
            item.setflags(write=False)
    return value


@dataclass(frozen=True)
class ExciterRows:
    """The exciters' rate rows ``Efd' = a Efd + b_vt |Vt| + b_ref Vref + c`` (arrays over
    machines; 1/s), from the library blocks' state-space form."""

    a: np.ndarray
    b_vt: np.ndarray
    b_ref: np.ndarray
    c: np.ndarray

    def reference(self, efd, terminal):
        """``Vref`` that puts each exciter at rest at ``efd`` and ``|Vt| = terminal``."""
        return -(self.a * efd + self.b_vt * terminal + self.c) / self.b_ref


def exciter_rows(names: Sequence[str], gains, time_constants) -> ExciterRows:
    """The static exciters of generators ``names`` (gains ``K_A``, time constants ``T_E``,
    s) as library blocks, in their state-space rows (built once per data, as
    :func:`machine_set`)."""
    return _exciter_rows(tuple(names), tuple(float(g) for g in gains),
                         tuple(float(t) for t in time_constants))


@lru_cache(maxsize=64)
def _exciter_rows(names: tuple, gains: tuple, time_constants: tuple) -> ExciterRows:
    rows = []
    for name, gain, time_constant in zip(names, gains, time_constants):
        block = PSTSimpleExciter(f"{name}.exc", 0.0, float(gain), float(time_constant), 0.0,
                                 0.0)
        assert block.states == ("Efd",) and block.inputs == ("Vt", "Vref", "Vs")
        form = affine_form(block, [1.0], [1.0, 1.0, 0.0])
        rows.append((form.A[0, 0], form.B[0, 0], form.B[0, 1], form.c[0]))
    a, b_vt, b_ref, c = (np.array(column, float) for column in zip(*rows)) if rows else \
        (np.zeros(0),) * 4
    return _read_only(ExciterRows(a, b_vt, b_ref, c))
