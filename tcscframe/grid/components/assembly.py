"""One assembler: blocks per generator, connected by port name, closed by the network.

A :class:`DynamicSystem` holds, per generator, its blocks (the machine first, then whatever
the case gives it: stabiliser, exciter, governor), a bus admittance matrix and the loads. It

- lays out the states (``G<n>.<state>`` for the machine, ``<block name>.<state>`` for the
  others) and the algebraic variables, the bus voltages ``bus<k>.e``, ``bus<k>.f`` (real and
  imaginary part, pu on the system base);
- connects every block input to the output of the same name at the same generator (the
  machine's ``Efd`` to its exciter's ``Efd``, ``Pm`` to its governor's, an exciter's ``Vs``
  to its stabiliser's), or to the bus voltage (``V_re``, ``V_im``), or else holds it at a set
  point (``G<n>.Efd`` without exciter, ``G<n>.Vref``, ``G<n>.Pref``...) solved at
  initialisation;
- closes the network: the machines' injected currents (their outputs ``I_re``, ``I_im``, system
  base) balance ``Y V`` plus the load currents (:class:`Loads`: constant admittance, constant
  current, constant power);
- initialises from a load flow (:meth:`DynamicSystem.initialise`: machine from its terminal
  voltage and current, then each further block from the ports solved so far);
- names every signal: block ports ``G<n>.<port>`` (``G3.omega``, ``G3.Vref``, ``G3.Efd``),
  ``bus<k>.V`` (magnitude, pu), ``bus<k>.angle`` (rad, in the reference machine's frame) and
  ``line<f>-<t>.P``, ``line<f>-<t>.Q`` (active and reactive power leaving bus ``f`` towards
  bus ``t`` over every circuit joining them, pu on the system base);
- gives the Jacobians of ``f`` (states), ``g`` (network) and ``h`` (signals) analytically
  from the blocks' own (:meth:`DynamicSystem.jacobians`), and the state-space model after
  eliminating the network (:func:`state_space`).

Angles are measured in the frame of a reference machine (``reference``): its rotor angle is
not a state and every other machine's angle obeys ``delta' = omega_b (omega - omega_ref)``,
so the rotation of all angles together leaves no zero eigenvalue (as in the Kundur and
classical plants). Without a reference the network frame turns at rated speed.

:func:`dyr_models` gathers the ``DYR_MODELS`` of the component modules (machines, exciters,
stabilisers, governors: those that exist), so a plant reading DYR files sees every model the
library has.

References
----------
P. W. Sauer, M. A. Pai, *Power System Dynamics and Stability*, 1998, sec. 7.4 (the network
equations in the common reference frame) and sec. 8.2 (linearisation).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

from tcscframe.errors import ModelError

from .devices import DeviceLayout, NetworkDevice

#: Component modules whose ``DYR_MODELS`` a DYR reader may use, with the kind of device.
COMPONENT_MODULES = (("machines", "machine"), ("exciters", "exciter"),
                     ("stabilisers", "stabiliser"), ("governors", "governor"),
                     ("facts", "facts"))
_NETWORK_PORTS = {"V_re": 0, "V_im": 1}


def dyr_models() -> dict[str, tuple[str, object]]:
    """``{MODEL: (kind, factory)}`` from the ``DYR_MODELS`` of every component module present
    (a module not written yet is skipped)."""
    found = {}
    for module, kind in COMPONENT_MODULES:
        name = f"{__package__}.{module}"
        try:
            loaded = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        for model, factory in getattr(loaded, "DYR_MODELS", {}).items():
            found[model.upper()] = (kind, factory)
    return found


@dataclass(frozen=True)
class Generator:
    """The blocks of one generator: ``blocks[0]`` is its machine (states ``delta`` and
    ``omega``, outputs ``I_re``, ``I_im`` into bus ``bus``, 0-based), the rest connect to it
    and to each other by port name."""

    name: str
    bus: int
    blocks: tuple


@dataclass(frozen=True)
class Loads:
    """Load currents drawn at each bus (arrays over buses, pu on the system base):
    ``I = admittance V + current V/|V| + power V/|V|^2`` (``current = conj(S_I)/|V_0|`` and
    ``power = conj(S_P)`` for a constant-current part ``S_I`` and constant-power part
    ``S_P`` at the load-flow voltage ``V_0``)."""

    admittance: np.ndarray
    current: np.ndarray
    power: np.ndarray

    @classmethod
    def zip(cls, load: np.ndarray, voltage: np.ndarray, p=(1.0, 0.0, 0.0), q=(1.0, 0.0, 0.0)):
        """ZIP loads from the load-flow loads ``S = P + jQ`` (pu) at voltages ``V_0``, with the
        shares ``(impedance, current, power)`` of P and of Q (each summing to 1)."""
        load = np.asarray(load, complex)
        magnitude = np.abs(voltage)
        parts = [load.real * a + 1j * load.imag * b for a, b in zip(p, q)]
        return cls(np.conj(parts[0]) / magnitude ** 2, np.conj(parts[1]) / magnitude,
                   np.conj(parts[2]))

    def currents(self, v):
        m = np.abs(v)
        return self.admittance * v + self.current * v / m + self.power * v / m ** 2

    def derivatives(self, v):
        """``dI/dRe V`` and ``dI/dIm V`` per bus (complex)."""
        m = np.abs(v)
        d_re = (self.admittance + self.current * (1 / m - v * v.real / m ** 3)
                + self.power * (1 / m ** 2 - 2 * v * v.real / m ** 4))
        d_im = (1j * self.admittance + self.current * (1j / m - v * v.imag / m ** 3)
                + self.power * (1j / m ** 2 - 2 * v * v.imag / m ** 4))
        return d_re, d_im


class _Layout:
    """Where each generator's states, outputs and inputs live (built once)."""

    def __init__(self, generators: Sequence[Generator]):
        self.state_slices, self.names, self.setpoints = [], [], []
        setpoint_index: dict[str, int] = {}
        self.sources, self.ports = [], []
        offset = 0
        for gen in generators:
            machine = gen.blocks[0]
            for needed in ("delta", "omega"):
                if needed not in machine.states:
                    raise ModelError(f"{gen.name}: the first block ({machine.name}) is not a "
                                     f"machine (no state {needed!r})")
            slices, out_offset, outputs = [], 0, {}
            for b, block in enumerate(gen.blocks):
                slices.append(slice(offset, offset + len(block.states)))
                prefix = gen.name if b == 0 else block.name
                self.names += [f"{prefix}.{s}" for s in block.states]
                offset += len(block.states)
                for k, port in enumerate(block.outputs):
                    if port in outputs and port not in ("I_re", "I_im"):
                        raise ModelError(f"{gen.name}: {block.name} and another block both "
                                         f"output {port!r}")
                    outputs.setdefault(port, out_offset + k)
                out_offset += len(block.outputs)
            # inputs: ("y", local output) | ("v", 0/1) | ("s", set point index)
            sources, ports = [], {p: ("y", k) for p, k in outputs.items()}
            for b, block in enumerate(gen.blocks):
                row = []
                for port in block.inputs:
                    if port in outputs:       # I_re, I_im: the machine's (the first listed)
                        row.append(("y", outputs[port]))
                    elif port in _NETWORK_PORTS:
                        row.append(("v", _NETWORK_PORTS[port]))
                    else:
                        key = f"{gen.name}.{port}"
                        if key not in setpoint_index:
                            setpoint_index[key] = len(self.setpoints)
                            self.setpoints.append(key)
                        row.append(("s", setpoint_index[key]))
                        ports[port] = ("s", setpoint_index[key])
                sources.append(row)
            self.state_slices.append(slices)
            self.sources.append(sources)
            self.ports.append(ports)
        self.n_states = offset


def _connection(gen: Generator, sources):
    """The constant matrices of ``u = S y + T v + R s_g`` for one generator, ``s_g`` its own
    set points (global indices ``own``)."""
    n_u = sum(len(b.inputs) for b in gen.blocks)
    n_y = sum(len(b.outputs) for b in gen.blocks)
    own = sorted({index for row in sources for kind, index in row if kind == "s"})
    S, T, R = np.zeros((n_u, n_y)), np.zeros((n_u, 2)), np.zeros((n_u, len(own)))
    row = 0
    for block_sources in sources:
        for kind, index in block_sources:
            if kind == "s":
                R[row, own.index(index)] = 1.0
            else:
                {"y": S, "v": T}[kind][row, index] = 1.0
            row += 1
    return S, T, R, np.array(own, int)


def _block_diagonal(matrices):
    """``scipy.linalg.block_diag`` without its per-call overhead (hundreds of small blocks
    per linearisation)."""
    rows = sum(m.shape[0] for m in matrices)
    cols = sum(m.shape[1] for m in matrices)
    out = np.zeros((rows, cols))
    r = c = 0
    for m in matrices:
        out[r:r + m.shape[0], c:c + m.shape[1]] = m
        r, c = r + m.shape[0], c + m.shape[1]
    return out


class DynamicSystem:
    """Generators, network and loads as one DAE (module docstring).

    Parameters
    ----------
    generators : sequence of Generator
    ybus : ndarray or sparse (n_bus, n_bus) complex
        Bus admittance matrix, pu on the system base.
    bus_names : sequence of str
        ``bus<k>`` per bus.
    loads : Loads
    reference : str or None
        The generator whose rotor angle is the frame's.
    branches : BranchAdmittances, optional
        For the ``line<f>-<t>.P`` signals.
    devices : sequence of NetworkDevice, optional
        Blocks at buses (FACTS, :mod:`~tcscframe.grid.components.devices`): states
        ``<device>.<state>`` after the generators', set points and signals
        ``<device>.<port>``.
    """

    def __init__(self, generators: Sequence[Generator], ybus, bus_names: Sequence[str],
                 loads: Loads, reference: str | None = None, branches=None,
                 devices: Sequence[NetworkDevice] = ()):
        self.generators = tuple(generators)
        self.ybus = sp.csr_matrix(ybus) if sp.issparse(ybus) else np.asarray(ybus, complex)
        self.bus_names = tuple(bus_names)
        self.n_bus = len(self.bus_names)
        self.loads = loads
        self.branches = branches
        self.layout = layout = _Layout(self.generators)
        self.devices = DeviceLayout(devices, layout.n_states, layout.setpoints)
        layout.names += self.devices.names
        layout.n_states += self.devices.n_states
        self.connections = [_connection(g, s) for g, s in zip(self.generators, layout.sources)]
        names = [g.name for g in self.generators]
        if reference is not None and reference not in names:
            raise ModelError(f"reference generator {reference!r} is not one of "
                             f"{', '.join(names)}")
        self.reference = None if reference is None else names.index(reference)
        self.delta_index = np.array([layout.state_slices[k][0].start
                                     + g.blocks[0].states.index("delta")
                                     for k, g in enumerate(self.generators)], int)
        self.omega_index = np.array([layout.state_slices[k][0].start
                                     + g.blocks[0].states.index("omega")
                                     for k, g in enumerate(self.generators)], int)
        self.omega_b = np.array([g.blocks[0].omega_b for g in self.generators])
        keep = np.ones(layout.n_states, bool)
        if self.reference is not None:
            keep[self.delta_index[self.reference]] = False
        self.keep = np.flatnonzero(keep)
        self.state_names = tuple(np.array(layout.names, object)[self.keep])
        self.algebraic_names = tuple(f"{b}.{part}" for b in self.bus_names for part in "ef")
        self.setpoint_names = tuple(layout.setpoints)
        self.reference_angle = 0.0

    # -- evaluation ------------------------------------------------------------------------
    def _full(self, x):
        full = np.empty(self.layout.n_states)
        full[self.keep] = x
        if self.reference is not None:
            full[self.delta_index[self.reference]] = self.reference_angle
        return full

    def _generator(self, k, full, voltage, setpoints):
        """Inputs and outputs of generator ``k``'s blocks: Gauss-Seidel passes over the
        blocks, exact after as many passes as blocks when no loop of direct feedthrough
        exists (a block's output computed from inputs already final)."""
        gen, slices, sources = self.generators[k], self.layout.state_slices[k], \
            self.layout.sources[k]
        v = voltage[gen.bus]
        values = {"v": (v.real, v.imag), "s": setpoints}
        outputs = np.zeros(sum(len(b.outputs) for b in gen.blocks))
        inputs = [np.zeros(len(b.inputs)) for b in gen.blocks]
        offsets = np.cumsum([0] + [len(b.outputs) for b in gen.blocks])
        for _ in range(len(gen.blocks)):
            for b, block in enumerate(gen.blocks):
                for j, (kind, index) in enumerate(sources[b]):
                    inputs[b][j] = outputs[index] if kind == "y" else values[kind][index]
                outputs[offsets[b]:offsets[b + 1]] = block.h(full[slices[b]], inputs[b])
        return inputs, outputs

    def _evaluate(self, x, z, setpoints):
        full = self._full(np.asarray(x, float))
        voltage = np.asarray(z, float).view(complex)
        rates = np.empty(self.layout.n_states)
        injection = np.zeros(self.n_bus, complex)
        per_generator = []
        for k, gen in enumerate(self.generators):
            inputs, outputs = self._generator(k, full, voltage, setpoints)
            for b, block in enumerate(gen.blocks):
                rates[self.layout.state_slices[k][b]] = block.f(
                    full[self.layout.state_slices[k][b]], inputs[b])
            injection[gen.bus] += outputs[0] + 1j * outputs[1]
            per_generator.append((inputs, outputs))
        per_generator += [(None, y) for y in self.devices.evaluate(full, voltage, setpoints,
                                                                    rates, injection)]
        if self.reference is not None:
            frame = full[self.omega_index[self.reference]] - 1.0
            rates[self.delta_index] -= self.omega_b * frame
        mismatch = injection - self.ybus @ voltage - self.loads.currents(voltage)
        return rates[self.keep], np.column_stack([mismatch.real, mismatch.imag]).ravel(), \
            per_generator

    def f(self, x, z, setpoints):
        """State derivatives (``setpoints`` over :attr:`setpoint_names`)."""
        return self._evaluate(x, z, setpoints)[0]

    def g(self, x, z, setpoints):
        """Network current mismatch, ``(Re, Im)`` per bus, pu."""
        return self._evaluate(x, z, setpoints)[1]

    def signal_index(self, names: Sequence[str]):
        """What each signal name is: ``("port", generator, kind, index)``, ``("V", bus)``,
        ``("angle", bus)``, ``("P", from, to)`` or ``("Q", from, to)``; a one-line error lists
        the kinds of signal for an unknown one."""
        generators = {g.name: k for k, g in enumerate(self.generators)}
        ports = list(self.layout.ports) + list(self.devices.ports)
        generators.update({d.name: len(self.generators) + k
                           for k, d in enumerate(self.devices.devices)})
        buses = {b: k for k, b in enumerate(self.bus_names)}
        found = []
        for name in names:
            head, _, port = name.rpartition(".")
            if head in generators and port in ports[generators[head]]:
                found.append(("port", generators[head]) + ports[generators[head]][port])
            elif head in buses and port in ("V", "angle"):
                found.append((port, buses[head]))
            elif head.startswith("line") and port in ("P", "Q") and self.branches is not None \
                    and self._line(head) is not None:
                found.append((port,) + self._line(head))
            else:
                raise ModelError(f"signal {name!r} is not one of this system's (G<n>.<port> "
                                 "of a generator's blocks, <device>.<port> of a FACTS "
                                 "device, bus<k>.V, bus<k>.angle, line<f>-<t>.P, "
                                 "line<f>-<t>.Q)")
        return found

    def _line(self, head):
        ends = head[4:].split("-")
        buses = {b: k for k, b in enumerate(self.bus_names)}
        if len(ends) != 2 or any(f"bus{e}" not in buses for e in ends):
            return None
        f, t = (buses[f"bus{e}"] for e in ends)
        joined = ((self.branches.from_bus == f) & (self.branches.to_bus == t)) | \
                 ((self.branches.from_bus == t) & (self.branches.to_bus == f))
        return (f, t) if np.any(joined) else None

    def _line_flow(self, f, t, voltage, derivative=False, part=np.real):
        """P (``part=np.real``) or Q (``np.imag``) leaving bus f towards t over every circuit
        joining them, and its gradient over ``(Re V_f, Im V_f, Re V_t, Im V_t)``."""
        br = self.branches
        total, grad = 0.0, np.zeros(4)
        for forward in (True, False):
            at = np.flatnonzero((br.from_bus == f) & (br.to_bus == t) if forward
                                else (br.from_bus == t) & (br.to_bus == f))
            yself = (br.yff if forward else br.ytt)[at]
            yother = (br.yft if forward else br.ytf)[at]
            vf, vt = voltage[f], voltage[t]
            current = yself * vf + yother * vt
            total += float(np.sum(part(vf * np.conj(current))))
            for col, dvf, dvt in ((0, 1, 0), (1, 1j, 0), (2, 0, 1), (3, 0, 1j)):
                dcur = yself * dvf + yother * dvt
                grad[col] += float(np.sum(part(dvf * np.conj(current) + vf * np.conj(dcur))))
        return (total, grad) if derivative else total

    def h(self, x, z, setpoints, signals):
        """Values of the signals (entries of :meth:`signal_index`)."""
        _, _, per_generator = self._evaluate(x, z, setpoints)
        voltage = np.asarray(z, float).view(complex)
        out = []
        for entry in signals:
            if entry[0] == "port":
                _, k, kind, index = entry
                out.append(per_generator[k][1][index] if kind == "y" else setpoints[index])
            elif entry[0] == "V":
                out.append(abs(voltage[entry[1]]))
            elif entry[0] == "angle":
                out.append(float(np.angle(voltage[entry[1]])))
            else:
                part = np.real if entry[0] == "P" else np.imag
                out.append(self._line_flow(entry[1], entry[2], voltage, part=part))
        return np.array(out, float)

    # -- initialisation ----------------------------------------------------------------------
    def initialise(self, voltage, currents):
        """States and set points at the steady state of a load flow.

        Parameters
        ----------
        voltage : ndarray (n_bus,) complex
            Bus voltages, pu.
        currents : ndarray (n_generators,) complex
            Current each generator injects, pu on the system base.

        Returns
        -------
        x : ndarray
            States (without the reference machine's angle, kept in :attr:`reference_angle`).
        z : ndarray
            ``(Re V, Im V)`` per bus.
        setpoints : ndarray
            Over :attr:`setpoint_names`.

        Raises
        ------
        ModelError
            When a block has no steady state there, a set point is solved by no block, or the
            assembled equations are not at rest (naming the worst state).
        """
        voltage = np.asarray(voltage, complex)
        full = np.zeros(self.layout.n_states)
        setpoints = np.full(len(self.setpoint_names), np.nan)
        for k, gen in enumerate(self.generators):
            v, i = voltage[gen.bus], complex(currents[k])
            known = {"V_re": v.real, "V_im": v.imag, "I_re": i.real, "I_im": i.imag}
            if self.layout.ports[k].get("Vs", ("y",))[0] == "s":
                known["Vs"] = 0.0         # no stabiliser: nothing at the exciter's junction
            for b, block in enumerate(gen.blocks):
                x0, ports = block.initialise(dict(known))
                full[self.layout.state_slices[k][b]] = x0
                for port, value in ports.items():
                    known.setdefault(port, float(value))
            for port, (kind, index) in self.layout.ports[k].items():
                if kind == "s":
                    if port not in known:
                        raise ModelError(f"{gen.name}: no block solves the set point "
                                         f"{port!r} at initialisation")
                    setpoints[index] = known[port]
        states, solved = self.devices.initialise(voltage)
        for k, device in enumerate(self.devices.devices):
            full[self.devices.slices[k]] = states[k]
            for port, (kind, index) in self.devices.ports[k].items():
                if kind == "s":
                    if port not in solved[k]:
                        raise ModelError(f"{device.name}: its initialisation does not solve "
                                         f"the set point {port!r}")
                    setpoints[index] = solved[k][port]
        if self.reference is not None:
            self.reference_angle = float(full[self.delta_index[self.reference]])
        x = full[self.keep]
        z = np.column_stack([voltage.real, voltage.imag]).ravel()
        rates, mismatch, _ = self._evaluate(x, z, setpoints)
        scale = np.maximum(1.0, np.abs(x))
        worst = int(np.argmax(np.abs(rates) / scale)) if rates.size else 0
        if rates.size and abs(rates[worst]) > 1e-7 * scale[worst]:
            raise ModelError(f"the assembled system is not at rest after initialisation: "
                             f"d({self.state_names[worst]})/dt = {rates[worst]:.3g}")
        if np.max(np.abs(mismatch)) > 1e-7:
            bus = int(np.argmax(np.abs(mismatch))) // 2
            raise ModelError(f"the network does not balance after initialisation at "
                             f"{self.bus_names[bus]} ({np.max(np.abs(mismatch)):.3g} pu)")
        return x, z, setpoints

    # -- linearisation -------------------------------------------------------------------------
    def jacobians(self, x, z, setpoints, signals):
        """Analytic partial derivatives at ``(x, z, setpoints)``: ``fx, fz, fs, gx, gz, gs,
        hx, hz, hs`` (``s``: the set points; ``h``: the ``signals`` of
        :meth:`signal_index`). Per generator, with its blocks' ``u = S y + T v + R s`` and
        ``dy = Hx dx + Hu du``, ``dy = (I - Hu S)^-1 (Hx dx + Hu T dv + Hu R ds)``."""
        full = self._full(np.asarray(x, float))
        voltage = np.asarray(z, float).view(complex)
        n, nz, ns = self.layout.n_states, 2 * self.n_bus, len(self.setpoint_names)
        fx, fz, fs = np.zeros((n, n)), np.zeros((n, nz)), np.zeros((n, ns))
        gx, gs = np.zeros((nz, n)), np.zeros((nz, ns))
        gz = np.zeros((nz, nz))
        local = []
        for k, gen in enumerate(self.generators):
            inputs, _ = self._generator(k, full, voltage, setpoints)
            slices = self.layout.state_slices[k]
            jacs = [block.jacobians(full[sl], u) for block, sl, u in
                    zip(gen.blocks, slices, inputs)]
            Fx, Fu, Hx, Hu = (_block_diagonal([getattr(j, m) for j in jacs])
                              for m in ("fx", "fu", "hx", "hu"))
            S, T, R, own = self.connections[k]
            rhs = np.hstack([Hx, Hu @ T, Hu @ R])
            dy = np.linalg.solve(np.eye(Hu.shape[0]) - Hu @ S, rhs)
            n_g = Hx.shape[1]
            dy_dx, dy_dv, dy_ds = dy[:, :n_g], dy[:, n_g:n_g + 2], dy[:, n_g + 2:]
            cols = np.arange(slices[0].start, slices[-1].stop)
            bus = np.array([2 * gen.bus, 2 * gen.bus + 1])
            fx[np.ix_(cols, cols)] = Fx + Fu @ (S @ dy_dx)
            fz[np.ix_(cols, bus)] += Fu @ (S @ dy_dv + T)
            fs[np.ix_(cols, own)] += Fu @ (S @ dy_ds + R)
            gx[np.ix_(bus, cols)] += dy_dx[:2]
            gz[np.ix_(bus, bus)] += dy_dv[:2]
            gs[np.ix_(bus, own)] += dy_ds[:2]
            local.append((cols, bus, dy_dx, dy_dv, dy_ds, own))
        for k in range(len(self.devices.devices)):
            Fx, Fz, Fs, Hx, Hz, Hs, own = self.devices.jacobian_blocks(k, full, voltage,
                                                                        setpoints)
            sl, zc, rows = self.devices.slices[k], self.devices.zcols[k], \
                self.devices.current_rows[k]
            cols = np.arange(sl.start, sl.stop)
            fx[np.ix_(cols, cols)] = Fx
            fz[np.ix_(cols, zc)] += Fz
            fs[np.ix_(cols, own)] += Fs
            gx[np.ix_(zc, cols)] += Hx[rows]
            gz[np.ix_(zc, zc)] += Hz[rows]
            gs[np.ix_(zc, own)] += Hs[rows]
            local.append((cols, zc, Hx, Hz, Hs, own))
        if self.reference is not None:
            fx[self.delta_index, self.omega_index[self.reference]] -= self.omega_b
        ybus = self.ybus.toarray() if sp.issparse(self.ybus) else self.ybus
        gz[0::2, 0::2] -= ybus.real
        gz[0::2, 1::2] += ybus.imag
        gz[1::2, 0::2] -= ybus.imag
        gz[1::2, 1::2] -= ybus.real
        d_re, d_im = self.loads.derivatives(voltage)
        at = np.arange(self.n_bus)
        gz[2 * at, 2 * at] -= d_re.real
        gz[2 * at, 2 * at + 1] -= d_im.real
        gz[2 * at + 1, 2 * at] -= d_re.imag
        gz[2 * at + 1, 2 * at + 1] -= d_im.imag
        m = len(signals)
        hx, hz, hs = np.zeros((m, n)), np.zeros((m, nz)), np.zeros((m, ns))
        for row, entry in enumerate(signals):
            if entry[0] == "port":
                _, k, kind, index = entry
                if kind == "s":
                    hs[row, index] = 1.0
                    continue
                cols, bus, dy_dx, dy_dv, dy_ds, own = local[k]
                hx[row, cols], hz[row, bus], hs[row, own] = dy_dx[index], dy_dv[index], \
                    dy_ds[index]
            elif entry[0] == "V":
                b = entry[1]
                hz[row, 2 * b:2 * b + 2] = np.array([voltage[b].real, voltage[b].imag]) \
                    / abs(voltage[b])
            elif entry[0] == "angle":
                b = entry[1]
                hz[row, 2 * b:2 * b + 2] = np.array([-voltage[b].imag, voltage[b].real]) \
                    / abs(voltage[b]) ** 2
            else:
                kind, f, t = entry
                _, grad = self._line_flow(f, t, voltage, derivative=True,
                                          part=np.real if kind == "P" else np.imag)
                hz[row, [2 * f, 2 * f + 1, 2 * t, 2 * t + 1]] += grad
        keep = self.keep
        return {"fx": fx[np.ix_(keep, keep)], "fz": fz[keep], "fs": fs[keep],
                "gx": gx[:, keep], "gz": gz, "gs": gs, "hx": hx[:, keep], "hz": hz, "hs": hs}


def state_space(jacobians: Mapping[str, np.ndarray], inputs: Sequence[int] = ()):
    """``(A, B, C, D)`` after eliminating the network, ``dz = -gz^-1 (gx dx + gs ds)``
    (Sauer & Pai 1998 sec. 8.2), with the set points ``inputs`` (column indices) as inputs.

    Raises
    ------
    ModelError
        When ``gz`` is singular (no locally unique network solution).
    """
    j = jacobians
    inputs = list(inputs)
    try:
        lu = la.lu_factor(j["gz"], check_finite=True)
    except (ValueError, la.LinAlgError) as exc:
        raise ModelError(f"the network Jacobian cannot be factorised ({exc})") from None
    if np.min(np.abs(np.diag(lu[0]))) < 1e-14 * np.max(np.abs(np.diag(lu[0]))):
        raise ModelError("the network Jacobian gz is singular: no locally unique network "
                         "solution here")
    solved = la.lu_solve(lu, np.hstack([j["gx"], j["gs"][:, inputs]]))
    n = j["fx"].shape[0]
    zx, zu = solved[:, :n], solved[:, n:]
    return (j["fx"] - j["fz"] @ zx, j["fs"][:, inputs] - j["fz"] @ zu,
            j["hx"] - j["hz"] @ zx, j["hs"][:, inputs] - j["hz"] @ zu)
