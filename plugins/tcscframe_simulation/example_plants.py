"""A small DAE plant whose response is known, for tests, benchmarks and documentation.

It implements :class:`tcscframe.interfaces.Plant` completely (equilibrium, events) but is not
registered: it exists to check the simulator against analytic answers. (The linear DAE the
simulator conformance checks use is :class:`tcscframe.testing.plants.LinearDaePlant`.)

- :class:`SmibPlant`: a classical generator (Kundur 1994, sec. 12.3) behind its transient
  reactance, a terminal bus whose voltage is algebraic, an optional constant-power load there,
  and a line with a first-order series compensator (TCSC, ``X' = (Xref + u - X)/T`` with a
  non-windup limiter keeping it capacitive) to an infinite bus. Without the load the
  electromechanical mode is analytic: ``s^2 + (D/2H) s + omega_b K_s/(2H) = 0`` with
  ``K_s = E V cos(delta0)/(X'd + XL - Xc)``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
from pydantic import Field

from tcscframe.errors import ModelError
from tcscframe.interfaces import Plant, StrictParameters
from tcscframe.types import Equilibrium, OperatingPoint


# --------------------------------------------------------------------------------------------
# Single machine, terminal bus, series compensator, infinite bus
# --------------------------------------------------------------------------------------------
class SmibParameters(StrictParameters):
    """Per-unit data on the machine base (defaults: a lightly damped 1-1.5 Hz swing mode)."""

    inertia_h: float = Field(3.5, gt=0, description="H, s")
    damping: float = Field(1.0, ge=0, description="D, pu torque per pu speed")
    base_frequency_hz: float = Field(60.0, gt=0)
    transient_reactance: float = Field(0.3, gt=0, description="X'd, pu")
    line_reactance: float = Field(0.7, gt=0, description="XL, pu")
    internal_voltage: float = Field(1.1, gt=0, description="E', pu (constant)")
    infinite_bus_voltage: float = Field(1.0, gt=0)
    mechanical_power: float = Field(0.8, ge=0, description="Pm, pu")
    load_p: float = Field(0.0, description="constant-power load at the terminal bus, pu")
    load_q: float = Field(0.0)
    compensation: float = Field(0.2, ge=0, description="Xc reference (capacitive), pu")
    tcsc_time_constant: float = Field(0.01, gt=0, description="T, s")
    tcsc_min: float = Field(0.0, description="lowest Xc (0 keeps it capacitive), pu")
    tcsc_max: float = Field(0.5, description="highest Xc, pu")


class SmibPlant(Plant):
    """Classical machine - terminal bus (load) - TCSC line - infinite bus.

    States ``delta`` (rad), ``speed_deviation`` (pu), ``x_tcsc`` (pu); algebraic ``v_terminal``
    (pu), ``theta_terminal`` (rad); input ``x_sup`` (pu, added to the TCSC reference); outputs
    ``p_line`` (pu, sent into the line) and ``speed_deviation``.

    Events: ``{"loads": {"L": {"p": 1.1, "q": 1.1}}, "mechanical_power": 1.05}`` scale the load
    and the mechanical power relative to this plant's data (``{}`` is the plant itself).
    """

    name = "smib-example"
    Parameters = SmibParameters

    state_names = ("delta", "speed_deviation", "x_tcsc")
    algebraic_names = ("v_terminal", "theta_terminal")
    input_names = ("x_sup",)
    output_names = ("p_line", "speed_deviation")

    def _line(self, x_tcsc):
        p = self.parameters
        return p.line_reactance - min(max(float(x_tcsc), p.tcsc_min), p.tcsc_max)

    def _powers(self, x, z):
        """Generator (P, Q) into the terminal bus and line (P, Q) out of it."""
        # Scalar math rather than numpy: these are a handful of scalars evaluated thousands
        # of times, where numpy's per-call overhead would dominate.
        p = self.parameters
        delta, x_tcsc = float(x[0]), float(x[2])
        v, theta = float(z[0]), float(z[1])
        angle = delta - theta
        e, xd = p.internal_voltage, p.transient_reactance
        p_gen = e * v * math.sin(angle) / xd
        q_gen = (e * v * math.cos(angle) - v * v) / xd
        xe, vb = self._line(x_tcsc), p.infinite_bus_voltage
        p_line = v * vb * math.sin(theta) / xe
        q_line = (v * v - v * vb * math.cos(theta)) / xe
        return p_gen, q_gen, p_line, q_line

    def f(self, x, z, u):
        p = self.parameters
        p_gen = self._powers(x, z)[0]
        omega_b = 2 * np.pi * p.base_frequency_hz
        speed = x[1]
        rate = (p.compensation + u[0] - x[2]) / p.tcsc_time_constant
        # Non-windup limiter (IEEE Std 421.5 terminology): the state stops at a limit while the
        # input pushes it further, and leaves as soon as the input turns back.
        if (x[2] >= p.tcsc_max and rate > 0) or (x[2] <= p.tcsc_min and rate < 0):
            rate = 0.0
        return np.array([omega_b * speed,
                         (p.mechanical_power - p_gen - p.damping * speed) / (2 * p.inertia_h),
                         rate])

    def g(self, x, z, u):
        p = self.parameters
        p_gen, q_gen, p_line, q_line = self._powers(x, z)
        return np.array([p_gen - p.load_p - p_line, q_gen - p.load_q - q_line])

    def h(self, x, z, u):
        return np.array([self._powers(x, z)[2], x[1]])

    def equilibrium(self, operating_point: OperatingPoint) -> Equilibrium:
        p = self.parameters
        if operating_point.parameters:
            raise ModelError(f"operating points of {self.name!r} take no parameters; use "
                             "perturbed() or the plant parameters")
        if not p.tcsc_min <= p.compensation <= p.tcsc_max:
            raise ModelError("the compensation reference lies outside the TCSC limits")
        x_tcsc = p.compensation
        # No-load closed form as the first guess: E' and V_inf through X'd + Xe.
        total = p.transient_reactance + self._line(x_tcsc)
        ratio = p.mechanical_power * total / (p.internal_voltage * p.infinite_bus_voltage)
        if abs(ratio) >= 1:
            raise ModelError("the mechanical power exceeds the transfer limit E V / X")
        delta = np.arcsin(ratio)
        terminal = p.infinite_bus_voltage + (p.internal_voltage * np.exp(1j * delta)
                                             - p.infinite_bus_voltage) * self._line(x_tcsc) / total

        def residual(unknowns):
            delta_, v, theta = unknowns
            x = np.array([delta_, 0.0, x_tcsc])
            return np.concatenate([[self._powers(x, (v, theta))[0] - p.mechanical_power],
                                   self.g(x, np.array([v, theta]), np.zeros(1))])

        guess = np.array([delta, abs(terminal), np.angle(terminal)])
        from scipy.optimize import fsolve  # here: not at plugin discovery (a slow import)

        solution, info, flag, message = fsolve(residual, guess, full_output=True, xtol=1e-13)
        if flag != 1 or np.max(np.abs(residual(solution))) > 1e-10:
            raise ModelError(f"no equilibrium found for {self.name!r}: {message}")
        x = np.array([solution[0], 0.0, x_tcsc])
        z = solution[1:]
        u = np.zeros(1)
        return Equilibrium(operating_point, x, z, u, self.h(x, z, u),
                           diagnostics={"residual": float(np.max(np.abs(residual(solution))))})

    def perturbed(self, changes: Mapping[str, Any]) -> "SmibPlant":
        unknown = set(changes) - {"loads", "mechanical_power"}
        if unknown:
            raise ModelError(f"unknown changes {sorted(unknown)}; accepted: 'loads', "
                             "'mechanical_power'")
        loads = dict(changes.get("loads", {}))
        if set(loads) - {"L"}:
            raise ModelError(f"unknown loads {sorted(set(loads) - {'L'})}; the only load is 'L'")
        scale = dict(loads.get("L", {}))
        p = self.parameters
        return SmibPlant(p.model_copy(update={
            "load_p": p.load_p * float(scale.get("p", 1.0)),
            "load_q": p.load_q * float(scale.get("q", 1.0)),
            "mechanical_power": p.mechanical_power * float(changes.get("mechanical_power", 1.0)),
        }))

    # -- analytic small-signal data (no load) -----------------------------------------------
    def electromechanical_mode(self, equilibrium: Equilibrium) -> complex:
        """The swing-mode eigenvalue (upper half-plane) without load: roots of
        ``s^2 + (D/2H) s + omega_b K_s / (2H)`` (Kundur 1994, sec. 12.3)."""
        p = self.parameters
        if p.load_p or p.load_q:
            raise ModelError("the closed form holds without the terminal load only")
        total = p.transient_reactance + self._line(equilibrium.x[2])
        k_s = p.internal_voltage * p.infinite_bus_voltage * np.cos(equilibrium.x[0]) / total
        roots = np.roots([1.0, p.damping / (2 * p.inertia_h),
                          2 * np.pi * p.base_frequency_hz * k_s / (2 * p.inertia_h)])
        return complex(roots[np.argmax(roots.imag)])
