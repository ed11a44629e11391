"""Network devices: blocks connected to buses rather than to a generator (FACTS).

A :class:`NetworkDevice` is one block with terminals at one or more buses (an SVC at one, a
TCSC at the two ends of its branch). ``block.terminals`` names, per terminal, the two voltage
inputs and the two current outputs (``("V_re", "V_im", "I_re", "I_im")``; a second terminal
``("V2_re", "V2_im", "I2_re", "I2_im")``): the assembler feeds the bus voltage to the inputs
and adds the currents, injected into the network (pu on the system base), to the bus balance.
Every other input is a set point ``<device>.<port>`` (``SVC1.Vref``, ``TCSC1.Xref``) solved at
initialisation or held at its rest value; every output is a signal ``<device>.<port>``
(``SVC1.B``, ``TCSC1.X``).

:class:`DeviceLayout` is the assembler's bookkeeping for them: where their states and set
points live, their evaluation and their Jacobian blocks, the same algebra as a generator's
(Sauer & Pai 1998 sec. 8.2) without connections between blocks.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from tcscframe.errors import ModelError


@dataclass(frozen=True)
class NetworkDevice:
    """A block at ``buses`` (0-based, one per terminal of ``block.terminals``) with the
    values its initialisation takes from the plant (``known``: ``{"B": 0.3}`` for an SVC from
    the load flow, ``{"X": 0.02}`` for a TCSC's scheduled reactance; pu on the system base)."""

    name: str
    buses: tuple[int, ...]
    block: object
    known: Mapping[str, float] = field(default_factory=dict)


class DeviceLayout:
    """States, set points, inputs and Jacobian blocks of the network devices.

    Parameters
    ----------
    devices : sequence of NetworkDevice
    state_offset : int
        Index of the devices' first state in the system's state vector.
    setpoints : list of str
        The system's set-point names so far; the devices' are appended to it.
    """

    def __init__(self, devices: Sequence[NetworkDevice], state_offset: int,
                 setpoints: list[str]):
        self.devices = tuple(devices)
        self.slices, self.names, self.sources, self.ports = [], [], [], []
        self.current_rows, self.zcols = [], []
        offset = state_offset
        for device in self.devices:
            block = device.block
            terminals = getattr(block, "terminals", None)
            if terminals is None or len(terminals) != len(device.buses):
                raise ModelError(f"{device.name}: {len(device.buses)} buses given for "
                                 f"a block with {len(terminals or ())} terminals")
            if len(set(device.buses)) != len(device.buses):
                raise ModelError(f"{device.name}: its terminals are at the same bus")
            self.slices.append(slice(offset, offset + len(block.states)))
            self.names += [f"{device.name}.{s}" for s in block.states]
            offset += len(block.states)
            voltage = {port: 2 * t + part for t, ports in enumerate(terminals)
                       for part, port in enumerate(ports[:2])}
            sources, ports = [], {}
            for port in block.inputs:
                if port in voltage:
                    sources.append(("v", voltage[port]))
                else:
                    key = f"{device.name}.{port}"
                    if key in setpoints:
                        raise ModelError(f"set point {key!r} is named twice")
                    setpoints.append(key)
                    sources.append(("s", len(setpoints) - 1))
                    ports[port] = ("s", len(setpoints) - 1)
            for k, port in enumerate(block.outputs):
                ports[port] = ("y", k)
            current = [block.outputs.index(p) for ports_t in terminals for p in ports_t[2:]]
            self.sources.append(sources)
            self.ports.append(ports)
            self.current_rows.append(np.array(current, int))
            self.zcols.append(np.array([2 * b + part for b in device.buses for part in (0, 1)],
                                       int))
        self.n_states = offset - state_offset

    def inputs(self, k: int, voltage: np.ndarray, setpoints: np.ndarray) -> np.ndarray:
        local = np.column_stack([voltage.real, voltage.imag])[list(self.devices[k].buses)]
        local = local.ravel()
        return np.array([local[i] if kind == "v" else setpoints[i]
                         for kind, i in self.sources[k]], float)

    def evaluate(self, full, voltage, setpoints, rates, injection):
        """Write the devices' rates into ``rates``, add their currents to ``injection``;
        returns each device's outputs."""
        outputs = []
        for k, device in enumerate(self.devices):
            u = self.inputs(k, voltage, setpoints)
            x = full[self.slices[k]]
            evaluate = getattr(device.block, "evaluate", None)
            f, y = evaluate(x, u) if evaluate else (device.block.f(x, u),
                                                     device.block.h(x, u))
            rates[self.slices[k]] = f
            currents = y[self.current_rows[k]]
            np.add.at(injection, list(device.buses), currents[0::2] + 1j * currents[1::2])
            outputs.append(y)
        return outputs

    def initialise(self, voltage) -> tuple[list[np.ndarray], list[dict]]:
        """Each device's steady state and ports at the bus ``voltage``."""
        states, ports = [], []
        for device, sources in zip(self.devices, self.sources):
            known = dict(device.known)
            for port, (kind, i) in zip(device.block.inputs, sources):
                if kind == "v":
                    v = voltage[device.buses[i // 2]]
                    known[port] = float(v.real if i % 2 == 0 else v.imag)
            x0, solved = device.block.initialise(known)
            states.append(np.asarray(x0, float))
            ports.append({**known, **solved})
        return states, ports

    def jacobian_blocks(self, k, full, voltage, setpoints):
        """``(Fx, Fz, Fs, Hx, Hz, Hs, own)`` of device ``k``: its block's partials with the
        inputs resolved into bus voltages (columns ``zcols[k]``) and set points (``own``)."""
        u = self.inputs(k, voltage, setpoints)
        jac = self.devices[k].block.jacobians(full[self.slices[k]], u)
        v_cols = [j for j, (kind, _) in enumerate(self.sources[k]) if kind == "v"]
        s_cols = [j for j, (kind, _) in enumerate(self.sources[k]) if kind == "s"]
        order = [self.sources[k][j][1] for j in v_cols]
        T = np.zeros((len(u), len(self.zcols[k])))
        T[v_cols, order] = 1.0
        own = np.array([self.sources[k][j][1] for j in s_cols], int)
        fu, hu = np.asarray(jac.fu), np.asarray(jac.hu)
        return (np.asarray(jac.fx), fu @ T, fu[:, s_cols], np.asarray(jac.hx), hu @ T,
                hu[:, s_cols], own)
