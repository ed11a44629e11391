"""Small DAE plants whose responses are known, for the simulator checks (and any test).

They implement :class:`tcscframe.interfaces.Plant` completely (equilibrium, events, Jacobians)
but are not registered: a simulator is checked against answers written independently of it.

- :class:`LinearDaePlant`: ``x' = Fx x + Fz z + Fu u + d``, ``0 = Gx x + Gz z + Gu u + e``,
  ``y = Hx x + Hz z + Hu u``. Its response to a step of ``d`` is a matrix exponential
  (:func:`eliminated`, :func:`affine_step`).
- :class:`SwingPlant`: a classical machine against an infinite bus (Kundur 1994, sec. 12.3),
  nonlinear, whose linearisation is written in closed form (:meth:`SwingPlant.linear_model`):
  a small step of mechanical power must follow it.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import scipy.linalg
from pydantic import Field

from ..errors import ModelError
from ..interfaces import Plant, StrictParameters
from ..types import Equilibrium, LinearModel, OperatingPoint


# --------------------------------------------------------------------------------------------
# Linear DAE
# --------------------------------------------------------------------------------------------
class LinearDaeParameters(StrictParameters):
    fx: list[list[float]]
    fz: list[list[float]]
    fu: list[list[float]]
    gx: list[list[float]]
    gz: list[list[float]]
    gu: list[list[float]]
    hx: list[list[float]]
    hz: list[list[float]]
    hu: list[list[float]]
    forcing: list[float] | None = Field(None, description="d in f (default zeros)")
    algebraic_forcing: list[float] | None = Field(None, description="e in g (default zeros)")
    analytic_jacobians: bool = True


class LinearDaePlant(Plant):
    """A linear index-1 DAE with constant forcing terms (see the module docstring).

    Events: ``{"forcing_offset": [...]}`` adds to ``d`` (relative to this plant's own ``d``).
    Operating points: ``{"u": [...]}`` sets the constant input (default zeros).
    """

    name = "linear-dae-example"
    Parameters = LinearDaeParameters

    def __init__(self, parameters=None):
        super().__init__(parameters)
        p = self.parameters
        self.matrices = {key: np.atleast_2d(np.array(getattr(p, key), float)).reshape(
            len(getattr(p, key)), -1) for key in ("fx", "fz", "fu", "gx", "gz", "gu", "hx",
                                                  "hz", "hu")}
        n, k = self.matrices["fx"].shape[0], self.matrices["gz"].shape[0]
        self.d = np.zeros(n) if p.forcing is None else np.array(p.forcing, float)
        self.e = np.zeros(k) if p.algebraic_forcing is None else np.array(p.algebraic_forcing,
                                                                           float)

    @property
    def state_names(self):
        return tuple(f"x{i}" for i in range(self.matrices["fx"].shape[0]))

    @property
    def algebraic_names(self):
        return tuple(f"z{i}" for i in range(self.matrices["gz"].shape[0]))

    @property
    def input_names(self):
        return tuple(f"u{i}" for i in range(self.matrices["fu"].shape[1]))

    @property
    def output_names(self):
        return tuple(f"y{i}" for i in range(self.matrices["hx"].shape[0]))

    def f(self, x, z, u):
        M = self.matrices
        return M["fx"] @ x + M["fz"] @ z + M["fu"] @ u + self.d

    def g(self, x, z, u):
        M = self.matrices
        return M["gx"] @ x + M["gz"] @ z + M["gu"] @ u + self.e

    def h(self, x, z, u):
        M = self.matrices
        return M["hx"] @ x + M["hz"] @ z + M["hu"] @ u

    def equilibrium(self, operating_point: OperatingPoint) -> Equilibrium:
        M = self.matrices
        u = np.array(operating_point.parameters.get("u", np.zeros(len(self.input_names))), float)
        system = np.block([[M["fx"], M["fz"]], [M["gx"], M["gz"]]])
        right = -np.concatenate([M["fu"] @ u + self.d, M["gu"] @ u + self.e])
        try:
            solution = np.linalg.solve(system, right)
        except np.linalg.LinAlgError:
            raise ModelError("the linear DAE has no unique equilibrium") from None
        n = len(self.state_names)
        x, z = solution[:n], solution[n:]
        return Equilibrium(operating_point, x, z, u, self.h(x, z, u))

    def jacobians(self, equilibrium):
        if not self.parameters.analytic_jacobians:
            return None
        return dict(self.matrices)

    def perturbed(self, changes: Mapping[str, Any]) -> "LinearDaePlant":
        unknown = set(changes) - {"forcing_offset"}
        if unknown:
            raise ModelError(f"unknown changes {sorted(unknown)}; this plant accepts "
                             "'forcing_offset'")
        offset = np.array(changes.get("forcing_offset", np.zeros(self.d.size)), float)
        if offset.shape != self.d.shape:
            raise ModelError(f"forcing_offset needs {self.d.size} entries")
        return LinearDaePlant(self.parameters.model_copy(
            update={"forcing": (self.d + offset).tolist()}))


def linear_dae(seed=0, n=4, k=2, analytic=True):
    """A stable linear DAE with a non-trivial algebraic part, input into g and output from u."""
    rng = np.random.default_rng(seed)
    fx = -np.diag(rng.uniform(0.5, 2.0, n)) + 0.3 * rng.standard_normal((n, n))
    fx[0, 1], fx[1, 0] = 3.0, -3.0  # an oscillatory pair
    gz = np.eye(k) * 2.0 + 0.2 * rng.standard_normal((k, k))
    matrices = dict(fx=fx, fz=0.4 * rng.standard_normal((n, k)),
                    fu=rng.standard_normal((n, 2)), gx=0.5 * rng.standard_normal((k, n)),
                    gz=gz, gu=0.3 * rng.standard_normal((k, 2)),
                    hx=rng.standard_normal((2, n)), hz=0.5 * rng.standard_normal((2, k)),
                    hu=0.2 * rng.standard_normal((2, 2)))
    params = {key: value.tolist() for key, value in matrices.items()}
    params["analytic_jacobians"] = analytic
    params["forcing"] = rng.standard_normal(n).tolist()
    return LinearDaePlant(params)


def eliminated(plant: LinearDaePlant):
    """(A, B_u, B_d, C, D_u) of the linear DAE with z eliminated (forcing d as an input)."""
    M = plant.matrices
    solve = np.linalg.solve
    A = M["fx"] - M["fz"] @ solve(M["gz"], M["gx"])
    B = M["fu"] - M["fz"] @ solve(M["gz"], M["gu"])
    C = M["hx"] - M["hz"] @ solve(M["gz"], M["gx"])
    D = M["hu"] - M["hz"] @ solve(M["gz"], M["gu"])
    return A, B, np.eye(A.shape[0]), C, D


def affine_step(A, B, state0, input_value, time):
    """Exact solution of ``s' = A s + B w`` with constant ``w`` (augmented exponential)."""
    n = A.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n] = A, B @ input_value
    return (scipy.linalg.expm(block * time) @ np.r_[state0, 1.0])[:n]


# --------------------------------------------------------------------------------------------
# Classical machine against an infinite bus
# --------------------------------------------------------------------------------------------
class SwingParameters(StrictParameters):
    """Per-unit data on the machine base (defaults: a 1.7 Hz swing mode, 1.4 % damped)."""

    inertia_s: float = Field(3.5, gt=0, description="H, s")
    damping_pu: float = Field(2.0, ge=0, description="D, pu torque per pu speed")
    reactance_pu: float = Field(0.5, gt=0, description="X, machine and line, pu")
    emf_pu: float = Field(1.1, gt=0, description="E behind the transient reactance, pu")
    bus_voltage_pu: float = Field(1.0, gt=0, description="V of the infinite bus, pu")
    mechanical_power_pu: float = Field(0.8, ge=0, description="Pm, pu")
    frequency_hz: float = Field(60.0, gt=0)


class SwingPlant(Plant):
    """``delta' = omega_b omega``, ``omega' = (Pm + u - Pe - D omega) / 2H``,
    ``0 = Pe - E V sin(delta) / X``; outputs ``omega`` and ``Pe``.

    States ``delta`` (rad), ``omega`` (speed deviation, pu); algebraic ``Pe`` (pu); input
    ``Pm_offset`` (pu, added to Pm); outputs ``omega``, ``Pe``. Events:
    ``{"mechanical_power_offset": dPm}`` adds ``dPm`` (pu) to this plant's Pm.
    """

    name = "swing-example"
    Parameters = SwingParameters
    state_names = ("delta", "omega")
    algebraic_names = ("Pe",)
    input_names = ("Pm_offset",)
    output_names = ("omega", "Pe")

    @property
    def _omega_b(self) -> float:
        return 2 * np.pi * self.parameters.frequency_hz

    def _stiffness(self, delta: float) -> float:
        """``dPe/ddelta = E V cos(delta) / X`` (pu per rad)."""
        p = self.parameters
        return p.emf_pu * p.bus_voltage_pu * np.cos(delta) / p.reactance_pu

    def f(self, x, z, u):
        p = self.parameters
        return np.array([self._omega_b * x[1], (p.mechanical_power_pu + u[0] - z[0]
                                                - p.damping_pu * x[1]) / (2 * p.inertia_s)])

    def g(self, x, z, u):
        p = self.parameters
        return np.array([z[0] - p.emf_pu * p.bus_voltage_pu * np.sin(x[0]) / p.reactance_pu])

    def h(self, x, z, u):
        return np.array([x[1], z[0]])

    def equilibrium(self, operating_point: OperatingPoint) -> Equilibrium:
        p = self.parameters
        ratio = p.mechanical_power_pu * p.reactance_pu / (p.emf_pu * p.bus_voltage_pu)
        if ratio >= 1.0:
            raise ModelError(f"{self.name}: Pm = {p.mechanical_power_pu} pu exceeds the "
                             "transfer limit E V / X")
        x = np.array([np.arcsin(ratio), 0.0])
        z = np.array([p.mechanical_power_pu])
        u = np.zeros(1)
        return Equilibrium(operating_point, x, z, u, self.h(x, z, u))

    def jacobians(self, equilibrium):
        p = self.parameters
        two_h = 2 * p.inertia_s
        return {"fx": np.array([[0.0, self._omega_b], [0.0, -p.damping_pu / two_h]]),
                "fz": np.array([[0.0], [-1.0 / two_h]]), "fu": np.array([[0.0], [1.0 / two_h]]),
                "gx": np.array([[-self._stiffness(equilibrium.x[0]), 0.0]]),
                "gz": np.eye(1), "gu": np.zeros((1, 1)),
                "hx": np.array([[0.0, 1.0], [0.0, 0.0]]), "hz": np.array([[0.0], [1.0]]),
                "hu": np.zeros((2, 1))}

    def perturbed(self, changes: Mapping[str, Any]) -> "SwingPlant":
        unknown = set(changes) - {"mechanical_power_offset"}
        if unknown:
            raise ModelError(f"unknown changes {sorted(unknown)}; this plant accepts "
                             "'mechanical_power_offset'")
        offset = float(changes.get("mechanical_power_offset", 0.0))
        return SwingPlant(self.parameters.model_copy(update={
            "mechanical_power_pu": self.parameters.mechanical_power_pu + offset}))

    def linear_model(self, equilibrium: Equilibrium) -> LinearModel:
        """The small-signal model at ``equilibrium`` in closed form, ``Pe`` eliminated:
        ``A = [[0, omega_b], [-K/2H, -D/2H]]`` with ``K = E V cos(delta0) / X`` (Kundur 1994,
        eq. 12.47); input ``Pm_offset``, outputs ``omega`` and ``Pe``."""
        p = self.parameters
        k, two_h = self._stiffness(equilibrium.x[0]), 2 * p.inertia_s
        A = np.array([[0.0, self._omega_b], [-k / two_h, -p.damping_pu / two_h]])
        return LinearModel(A, [[0.0], [1.0 / two_h]], [[0.0, 1.0], [k, 0.0]], np.zeros((2, 1)),
                           state_names=self.state_names, input_names=self.input_names,
                           output_names=self.output_names, name=equilibrium.operating_point.name)

__all__ = [
    "LinearDaeParameters", "LinearDaePlant", "linear_dae", "eliminated", "affine_step",
    "SwingParameters", "SwingPlant",
]
