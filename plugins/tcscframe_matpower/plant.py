"""The matpower-case plant: a static MATPOWER case (or the load-flow data of a PSS/E RAW file)
with a classical machine on every generator (the psse-case plant, with DYR dynamics, is in
:mod:`tcscframe_matpower.psse`).

Model (the classical model, Kundur 1994 sec. 12.3; Sauer & Pai 1998 sec. 7.9.3): every
in-service generator is a constant voltage ``E'`` behind its transient reactance ``X'd`` with
the swing equation on its own rating ``S_n``,

    d(delta)/dt = omega_b (omega - omega_ref),
    d(omega)/dt = (P_m + u - P_e - D (omega - 1)) / (2 H),   P_e = Re(E' conj(I)) (S_base/S_n),

angles measured in the frame of a reference generator (its angle fixed: no zero eigenvalue
from the rotation of all angles together); the network is algebraic (the Y-bus of
:mod:`tcscframe.grid`), loads are constant admittances at their load-flow voltage (the
standard choice for classical-model studies). ``S_n`` is the larger of the generator's
``mBase`` and ``Pmax`` (MATPOWER files often leave ``mBase`` at 100 MVA for every unit).

Defaults when no dynamics data is given, the same for every generator: ``H = 5 s``,
``D = 2 pu`` (torque per pu speed), ``X'd = 0.3 pu`` on ``S_n`` (typical values of large
thermal units, Kundur 1994 tables 3.2 and 4.3); ``machines`` overrides them per generator.

Units: angles rad, speeds pu, ``P_m``, ``P_e`` pu on the machine's rating, network voltages pu
rectangular (``bus<k>.e``, ``bus<k>.f``), outputs ``G<n>.Pe`` pu on the machine rating.
Generators are named ``G<row>`` by their 1-based row in ``mpc.gen``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import Field, PositiveFloat

from tcscframe import grid
from tcscframe.errors import ModelError
from tcscframe.interfaces import Plant, PlantVocabulary, StrictParameters
from tcscframe.types import Equilibrium, OperatingPoint

CASES_DIR = Path(__file__).resolve().parent / "cases"


class MachineData(StrictParameters):
    """Classical machine data on the machine's rating."""

    inertia_h: PositiveFloat = Field(5.0, description="H, s")
    damping: float = Field(2.0, ge=0, description="D, pu torque per pu speed")
    transient_reactance: PositiveFloat = Field(0.3, description="X'd, pu")


class ClassicalParameters(StrictParameters):
    """What the classical-machine plants share: ``machines`` overrides the default machine
    data per generator (``{"G1": {"inertia_h": 500}}``); ``inputs`` are ``G<n>.Pm`` (pu on the
    machine rating, added to the mechanical power), ``outputs`` any of ``G<n>.omega``,
    ``G<n>.delta``, ``G<n>.Pe``, ``bus<k>.V``."""

    default_machine: MachineData = MachineData()
    machines: dict[str, MachineData] = Field(default_factory=dict)
    reference_generator: str | None = Field(None, description="default: the slack bus's")
    base_frequency_hz: PositiveFloat = 60.0
    q_limits: bool = False
    inputs: list[str] = Field(default_factory=lambda: ["G1.Pm"])
    outputs: list[str] = Field(default_factory=lambda: ["G1.omega"])


class MatpowerParameters(ClassicalParameters):
    """``file`` is a shipped case (``case14``, ``case39``) or a path to a ``.m`` file, or to a
    PSS/E ``.raw`` file (its load-flow data, :mod:`tcscframe.grid.psse`), absolute or relative
    to the current directory; the rest as :class:`ClassicalParameters`."""

    file: str = "case39"


class OperatingPointParameters(StrictParameters):
    """``load_scale`` multiplies every load (P and Q); ``generation_scale`` the scheduled P of
    every generator but the slack's (the slack takes the rest)."""

    load_scale: PositiveFloat = 1.0
    generation_scale: PositiveFloat = 1.0


@dataclass(frozen=True)
class Setpoints:
    """What an operating point fixes besides the states: internal EMF magnitudes (pu),
    mechanical powers (pu, machine rating), the reference generator's angle (rad), the load
    admittances (pu, system base)."""

    emf: np.ndarray
    mechanical: np.ndarray
    reference_angle: float
    load_admittance: np.ndarray


def resolve_case_file(name: str) -> Path:
    path = Path(name).expanduser()
    if path.is_file():
        return path.resolve()
    for candidate in (CASES_DIR / name, CASES_DIR / f"{name}.m"):
        if candidate.is_file():
            return candidate
    shipped = ", ".join(sorted(p.name if p.suffix == ".raw" else p.stem
                               for p in CASES_DIR.iterdir() if p.suffix in (".m", ".raw")))
    raise ModelError(f"MATPOWER case {name!r} not found (neither a file nor a shipped case; "
                     f"shipped: {shipped})")


class MatpowerCasePlant(Plant):
    """A MATPOWER case with classical machines (module docstring)."""

    name = "matpower-case"
    summary = "static MATPOWER case (.m) with a classical machine on every generator"
    Parameters = MatpowerParameters
    OperatingPointParameters = OperatingPointParameters

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        return [{"file": "case14", "inputs": ["G2.Pm"], "outputs": ["G2.omega", "bus9.V"]},
                {"file": "case39", "machines": {"G10": {"inertia_h": 50.0}},
                 "outputs": ["G1.delta", "G5.Pe"]}]

    def __init__(self, parameters=None, setpoints: Setpoints | None = None):
        super().__init__(parameters)
        p = self.parameters
        path = resolve_case_file(self._case_file())
        reader = grid.read_psse_raw if path.suffix.lower() == ".raw" else grid.read_matpower
        self.case = reader(path)
        self.network = grid.matpower_network(self.case)
        self.ybus = self.network.admittance_matrix(dense=True)
        gen = self.case.gen
        row_of = {int(b): k for k, b in enumerate(self.case.bus[self.network.buses, 0])}
        on = np.flatnonzero((gen[:, 7] > 0) & np.isin(gen[:, 0], list(row_of)))
        self.labels = tuple(f"G{g + 1}" for g in on)
        self.machine_bus = np.array([row_of[int(gen[g, 0])] for g in on], int)
        if len(set(self.machine_bus)) != len(on):
            bus = next(int(gen[g, 0]) for g in on
                       if np.sum(self.machine_bus == row_of[int(gen[g, 0])]) > 1)
            raise ModelError(f"{self.case.file}: several generators in service at bus {bus}: "
                             "the matpower-case plant takes one machine per bus")
        unknown = sorted(set(p.machines) - set(self.labels))
        if unknown:
            raise ModelError(f"machines: {unknown[0]!r} is not an in-service generator "
                             f"(generators: {', '.join(self.labels)})")
        data = [p.machines.get(label, p.default_machine) for label in self.labels]
        inertia, damping, reactance, rating = self._machine_data(on, data)
        self.inertia, self.damping, self.rating = inertia, damping, rating
        self.reactance = reactance * self.case.base_mva / rating        # on the system base
        slack_bus = int(np.flatnonzero(self.network.bus_type == grid.BusType.SLACK)[0])
        reference = p.reference_generator or self.labels[
            int(np.flatnonzero(self.machine_bus == slack_bus)[0])]
        if reference not in self.labels:
            raise ModelError(f"reference_generator {reference!r} is not an in-service generator")
        self.reference = self.labels.index(reference)
        self.moving = np.array([k for k in range(len(self.labels)) if k != self.reference], int)
        self.omega_b = 2 * np.pi * p.base_frequency_hz
        self._setpoints = setpoints
        self._signals()

    def _case_file(self) -> str:
        return self.parameters.file

    def _machine_data(self, on: np.ndarray, data: list) -> tuple[np.ndarray, ...]:
        """``(H s, D pu, X'd pu on the rating, rating MVA)`` per machine: the parameters' data
        on the larger of ``mBase`` and ``Pmax``."""
        gen = self.case.gen
        rating = np.maximum(gen[on, 6], gen[on, 8])
        return (np.array([m.inertia_h for m in data]), np.array([m.damping for m in data]),
                np.array([m.transient_reactance for m in data]),
                np.where(rating > 0, rating, self.case.base_mva))

    # -- names ----------------------------------------------------------------------------
    def _signals(self):
        p = self.parameters
        n_bus = len(self.network.buses)
        self._state_names = tuple([f"{self.labels[k]}.delta" for k in self.moving]
                                  + [f"{label}.omega" for label in self.labels])
        self._algebraic_names = tuple(name for k in range(n_bus)
                                      for name in (f"{self.network.names[k]}.e",
                                                   f"{self.network.names[k]}.f"))
        pm = {f"{label}.Pm": k for k, label in enumerate(self.labels)}
        bad = [name for name in p.inputs if name not in pm]
        if bad:
            raise ModelError(f"inputs: {bad[0]!r} is not an input of this case (inputs are "
                             f"G<n>.Pm for {', '.join(self.labels)})")
        self._input_machine = np.array([pm[name] for name in p.inputs], int)
        available = self._output_catalogue()
        bad = [name for name in p.outputs if name not in available]
        if bad:
            raise ModelError(f"outputs: {bad[0]!r} is not an output of this case (G<n>.omega, "
                             "G<n>.delta, G<n>.Pe, bus<k>.V)")
        self._outputs = [available[name] for name in p.outputs]

    def _output_catalogue(self):
        out = {}
        for k, label in enumerate(self.labels):
            out[f"{label}.omega"] = ("omega", k)
            out[f"{label}.delta"] = ("delta", k)
            out[f"{label}.Pe"] = ("Pe", k)
        for k, name in enumerate(self.network.names):
            out[f"{name}.V"] = ("V", k)
        return out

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
        return tuple(self.parameters.outputs)

    def vocabulary(self) -> PlantVocabulary:
        return PlantVocabulary(signals=tuple(dict.fromkeys(
            self.output_names + self.state_names + self.input_names)))

    def linear_metadata(self):
        return {"speed_states": {f"{label}.omega": "system" for label in self.labels},
                "plant": self.name, "case_file": self.case.file,
                "reference_machine": self.labels[self.reference],
                "system_base_mva": self.case.base_mva,
                "units": {"omega": "pu speed", "delta": "rad", "Pe": "pu on the machine rating",
                          "Pm": "pu on the machine rating", "V": "pu", "time": "s"}}

    # -- binding --------------------------------------------------------------------------
    @property
    def setpoints(self) -> Setpoints:
        if self._setpoints is None:
            raise ModelError("this matpower-case plant is not bound to an operating point: use "
                             "plant.at(plant.equilibrium(operating_point))")
        return self._setpoints

    def at(self, equilibrium: Equilibrium) -> "MatpowerCasePlant":
        raw = equilibrium.diagnostics["setpoints"]
        bound = type(self).__new__(type(self))
        bound.__dict__.update(self.__dict__)
        bound._setpoints = Setpoints(np.array(raw["emf"]), np.array(raw["mechanical"]),
                                     float(raw["reference_angle"]),
                                     np.array(raw["load_g"]) + 1j * np.array(raw["load_b"]))
        return bound

    # -- equations ------------------------------------------------------------------------
    def _unpack(self, x, z):
        sp = self.setpoints
        n_m = len(self.labels)
        delta = np.full(n_m, sp.reference_angle)
        delta[self.moving] = x[:len(self.moving)]
        omega = x[len(self.moving):len(self.moving) + n_m]
        voltage = z[0::2] + 1j * z[1::2]
        emf = sp.emf * np.exp(1j * delta)
        current = (emf - voltage[self.machine_bus]) / (1j * self.reactance)
        electrical = (emf * np.conj(current)).real * self.case.base_mva / self.rating
        return delta, omega, voltage, current, electrical

    def f(self, x, z, u):
        delta, omega, _, _, electrical = self._unpack(x, z)
        mechanical = self.setpoints.mechanical.copy()
        np.add.at(mechanical, self._input_machine, u)
        accel = (mechanical - electrical - self.damping * (omega - 1.0)) / (2 * self.inertia)
        angle_rate = self.omega_b * (omega[self.moving] - omega[self.reference])
        return np.concatenate([angle_rate, accel])

    def g(self, x, z, u):
        _, _, voltage, current, _ = self._unpack(x, z)
        injection = np.zeros(voltage.size, complex)
        injection[self.machine_bus] = current
        mismatch = injection - self.ybus @ voltage - self.setpoints.load_admittance * voltage
        return np.column_stack([mismatch.real, mismatch.imag]).ravel()

    def h(self, x, z, u):
        delta, omega, voltage, _, electrical = self._unpack(x, z)
        values = {"omega": omega, "delta": delta, "Pe": electrical, "V": np.abs(voltage)}
        return np.array([values[kind][k] for kind, k in self._outputs])

    def jacobians(self, equilibrium: Equilibrium):
        """Analytic Jacobians at ``equilibrium``. With ``E = |E| e^{j delta}``, ``V = e + jf``:
        ``P_e = c |E| (e sin(delta) - f cos(delta)) / X'd`` (``c = S_base/S_n``), the machine
        current ``(E - V)/(j X'd)`` and the network ``-(Y + Y_load) V`` complex-linear in
        ``V`` (block ``[[Re A, -Im A], [Im A, Re A]]`` per bus pair)."""
        b = self.at(equilibrium)
        delta, _, voltage, _, _ = b._unpack(equilibrium.x, equilibrium.z)
        n_m, n_mov, n_bus = len(b.labels), len(b.moving), voltage.size
        n_x, n_u = n_mov + n_m, len(b.input_names)
        emf, bus, mov = b.setpoints.emf, b.machine_bus, b.moving
        c = b.case.base_mva / b.rating
        e, f = voltage.real[bus], voltage.imag[bus]
        dpe_ddelta = c * emf * (e * np.cos(delta) + f * np.sin(delta)) / b.reactance
        dpe_de = c * emf * np.sin(delta) / b.reactance
        dpe_df = -c * emf * np.cos(delta) / b.reactance
        # the column of each machine's angle in x (-1: the reference, its angle fixed)
        angle_col = np.full(n_m, -1)
        angle_col[mov] = np.arange(n_mov)
        speed = n_mov + np.arange(n_m)              # speed columns, and acceleration rows
        two_h = 2 * b.inertia
        fx = np.zeros((n_x, n_x))
        fx[np.arange(n_mov), speed[mov]] = b.omega_b
        fx[np.arange(n_mov), speed[b.reference]] = -b.omega_b
        fx[speed[mov], angle_col[mov]] = -dpe_ddelta[mov] / two_h[mov]
        fx[speed, speed] = -b.damping / two_h
        fz = np.zeros((n_x, 2 * n_bus))
        fz[speed, 2 * bus] = -dpe_de / two_h
        fz[speed, 2 * bus + 1] = -dpe_df / two_h
        fu = np.zeros((n_x, n_u))
        np.add.at(fu, (speed[b._input_machine], np.arange(n_u)),
                  1.0 / two_h[b._input_machine])
        # g = machine currents - (Y + Y_load) V, rows (Re, Im) per bus
        a = -(b.ybus + np.diag(b.setpoints.load_admittance))
        a[bus, bus] += 1j / b.reactance
        gz = np.zeros((2 * n_bus, 2 * n_bus))
        gz[0::2, 0::2], gz[0::2, 1::2] = a.real, -a.imag
        gz[1::2, 0::2], gz[1::2, 1::2] = a.imag, a.real
        gx = np.zeros((2 * n_bus, n_x))
        d_current = emf * np.exp(1j * delta) / b.reactance       # dI/d delta
        gx[2 * bus[mov], angle_col[mov]] = d_current[mov].real
        gx[2 * bus[mov] + 1, angle_col[mov]] = d_current[mov].imag
        hx = np.zeros((len(b._outputs), n_x))
        hz = np.zeros((len(b._outputs), 2 * n_bus))
        for row, (kind, k) in enumerate(b._outputs):
            if kind == "omega":
                hx[row, speed[k]] = 1.0
            elif kind in ("delta", "Pe") and angle_col[k] >= 0:
                hx[row, angle_col[k]] = 1.0 if kind == "delta" else dpe_ddelta[k]
            if kind == "Pe":
                hz[row, 2 * bus[k]], hz[row, 2 * bus[k] + 1] = dpe_de[k], dpe_df[k]
            elif kind == "V":
                hz[row, 2 * k:2 * k + 2] = np.array([voltage[k].real, voltage[k].imag]) / abs(voltage[k])
        return {"fx": fx, "fz": fz, "fu": fu, "gx": gx, "gz": gz,
                "gu": np.zeros((2 * n_bus, n_u)), "hx": hx, "hz": hz,
                "hu": np.zeros((len(b._outputs), n_u))}

    # -- equilibrium ----------------------------------------------------------------------
    def equilibrium(self, operating_point: OperatingPoint) -> Equilibrium:
        op = OperatingPointParameters(**dict(operating_point.parameters))
        net = self.network
        load = net.load * op.load_scale
        generation = net.generation.copy()
        scaled = net.bus_type != grid.BusType.SLACK
        generation[scaled] = generation[scaled].real * op.generation_scale \
            + 1j * generation[scaled].imag
        limits = {"q_min": net.q_min, "q_max": net.q_max} if self.parameters.q_limits else {}
        parts = {} if net.load_current is None else {
            "load_current": net.load_current * op.load_scale,
            "load_admittance": net.load_admittance * op.load_scale}
        flow = grid.solve_load_flow(self.ybus, net.bus_type, generation, load,
                                    (net.magnitude, net.angle), bus_names=net.names, **limits,
                                    regulated=net.regulated, **parts)
        voltage = flow.voltage
        if parts:           # a RAW file's constant-current and -admittance parts, as drawn
            m = np.abs(voltage)
            load = load + parts["load_current"] * m + parts["load_admittance"] * m ** 2
        terminal = voltage[self.machine_bus]
        current = np.conj(flow.generation[self.machine_bus] / terminal)
        emf = terminal + 1j * self.reactance * current
        delta = np.angle(emf)
        electrical = (emf * np.conj(current)).real * self.case.base_mva / self.rating
        load_admittance = np.conj(load) / np.abs(voltage) ** 2
        setpoints = {"emf": np.abs(emf).tolist(), "mechanical": electrical.tolist(),
                     "reference_angle": float(delta[self.reference]),
                     "load_g": load_admittance.real.tolist(),
                     "load_b": load_admittance.imag.tolist()}
        x = np.concatenate([delta[self.moving], np.ones(len(self.labels))])
        z = np.column_stack([voltage.real, voltage.imag]).ravel()
        u = np.zeros(len(self.input_names))
        diagnostics = {"setpoints": setpoints,
                       "load_flow": {"iterations": flow.iterations, "mismatch_pu": flow.mismatch,
                                     "limited_buses": [net.names[k] for k in flow.limited]},
                       "generators": {label: {"p_mw": float(flow.generation[b].real
                                                            * self.case.base_mva),
                                              "q_mvar": float(flow.generation[b].imag
                                                              * self.case.base_mva)}
                                      for label, b in zip(self.labels, self.machine_bus)}}
        bound = type(self).__new__(type(self))
        bound.__dict__.update(self.__dict__)
        bound._setpoints = Setpoints(np.abs(emf), electrical, float(delta[self.reference]),
                                     load_admittance)
        return Equilibrium(operating_point, x, z, u, bound.h(x, z, u), diagnostics=diagnostics)
