"""A PST case's machines (``mac_con`` rows) as the grid library's machines.

Each row is the library's PST machine (:mod:`tcscframe.grid.components.machines`):
``mac_sub`` (R. P. Schulz's subtransient model as PST codes it) when ``x''d > 0``, else
``mac_tra`` (transient) when ``xd > 0``, else ``mac_em`` (classical), with PST's
substitutions (``x''q = x''d``, ``x'q = x'd`` for ``mac_tra``, zero ``T'qo``, ``T''qo`` as
999 s), PST's saturation ``E_Isat`` and its constant-torque swing; the plant evaluates them
together as a :class:`~tcscframe.grid.components.machine_set.FluxMachineSet` in the slots
:data:`FLUX_STATES` = PST's ``(eqprime, psikd, edprime, psikq)``. In PST's terms the
library's EMF rows are ``psi''d = a_q . s`` (+ ``e0 = |E'|`` of a ``mac_em`` machine, its
field voltage input) and ``psi''q = -a_d . s``.
"""

from __future__ import annotations

import numpy as np

from tcscframe.grid.components.machine_set import FluxMachineSet
from tcscframe.grid.components.machines import mac_em, mac_sub, mac_tra

SUB, TRA, EM = "mac_sub", "mac_tra", "mac_em"
FLUX_STATES = ("Eq_t", "psi_kd", "Ed_t", "psi_kq")


def machine_models(machine) -> np.ndarray:
    """The PST model of each machine from its data: x''d > 0 -> mac_sub; else xd > 0 ->
    mac_tra; else mac_em."""
    return np.where(machine["xd_st"] > 0, SUB, np.where(machine["xd"] > 0, TRA, EM))


def build_machines(machine, base_mva: float, labels=None,
                   frequency_hz: float = 60.0) -> FluxMachineSet:
    """The library machine of every ``mac_con`` row (``machine``: its columns by name)."""
    mac = {k: np.asarray(v, float) for k, v in machine.items() if not k.startswith("_")}
    models = machine_models(mac)
    blocks = []
    for k, model in enumerate(models):
        value = {key: float(column[k]) for key, column in mac.items()}
        name = labels[k] if labels is not None else f"G{k + 1}"
        bases = dict(machine_base_mva=value["base_mva"], system_base_mva=base_mva,
                     base_frequency_hz=frequency_hz)
        common = (name, value["h"], value["d0"] + value["d1"])
        if model == SUB:
            block = mac_sub(*common, value["xd"], value["xq"], value["xd_t"], value["xq_t"],
                            value["xd_st"], value["xl"], value["td0_t"], value["tq0_t"],
                            value["td0_st"], value["tq0_st"], value["s10"], value["s12"],
                            value["ra"], **bases)
        elif model == TRA:
            block = mac_tra(*common, value["xd"], value["xq"], value["xd_t"], value["td0_t"],
                            value["tq0_t"], value["s10"], value["s12"], value["ra"], **bases)
        else:
            block = mac_em(*common, value["xd_t"], value["ra"], **bases)
        blocks.append(block)
    return FluxMachineSet.from_machines(blocks, FLUX_STATES)
