"""Small control blocks written to the Block contract, for tests of the assembler and of the
psse-case plant before the library's own exciters and governors exist."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcscframe.grid.components import BlockJacobians


@dataclass
class FirstOrderExciter:
    """Efd' = (K (Vref - Vt + Vs) - Efd) / T."""
    name: str
    gain: float = 50.0
    time: float = 0.05
    states = ("Efd",)
    inputs = ("Vt", "Vref", "Vs")
    outputs = ("Efd",)

    def f(self, x, u):
        return np.array([(self.gain * (u[1] - u[0] + u[2]) - x[0]) / self.time])

    def h(self, x, u):
        return np.array([x[0]])

    def jacobians(self, x, u):
        k = self.gain / self.time
        return BlockJacobians(np.array([[-1 / self.time]]), np.array([[-k, k, k]]),
                              np.array([[1.0]]), np.zeros((1, 3)))

    def initialise(self, known):
        vs = known["Vs"]              # the assembler's 0 without a stabiliser
        return np.array([known["Efd"]]), {"Vref": known["Efd"] / self.gain + known["Vt"] - vs}


@dataclass
class Droop:
    """Pm = Pref - (omega - 1) / R: no state, direct feedthrough."""
    name: str
    droop: float = 0.05
    states = ()
    inputs = ("omega", "Pref")
    outputs = ("Pm",)

    def f(self, x, u):
        return np.zeros(0)

    def h(self, x, u):
        return np.array([u[1] - (u[0] - 1) / self.droop])

    def jacobians(self, x, u):
        return BlockJacobians(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)),
                              np.array([[-1 / self.droop, 1.0]]))

    def initialise(self, known):
        return np.zeros(0), {"Pref": known["Pm"]}
