"""The finite-difference check of tcscframe.testing.components catches a wrong derivative."""

from dataclasses import dataclass

import numpy as np
import pytest

from tcscframe.grid.components import Block, BlockJacobians
from tcscframe.testing.components import check_block_jacobians


@dataclass(frozen=True)
class SquaringLag:
    """dx/dt = (Vt^2 - x) / T, y = 2 x: a block whose derivatives are known by hand."""

    time_constant: float = 0.1
    wrong_factor: float = 1.0
    name: str = "lag"
    states: tuple = ("x",)
    inputs: tuple = ("Vt",)
    outputs: tuple = ("y",)

    def f(self, x, u):
        return np.array([(u[0] ** 2 - x[0]) / self.time_constant])

    def h(self, x, u):
        return np.array([2 * x[0]])

    def jacobians(self, x, u):
        t = self.time_constant
        return BlockJacobians(np.array([[-1 / t]]), np.array([[2 * u[0] / t * self.wrong_factor]]),
                              np.array([[2.0]]), np.zeros((1, 1)))

    def initialise(self, known):
        return np.array([known["Vt"] ** 2]), {"y": 2 * known["Vt"] ** 2}


def test_a_correct_block_passes_and_is_a_block():
    block = SquaringLag()
    assert isinstance(block, Block)
    x0, ports = block.initialise({"Vt": 1.05})
    np.testing.assert_allclose(block.f(x0, np.array([1.05])), 0.0)
    worst = check_block_jacobians(block, x0, np.array([1.05]))
    assert max(worst.values()) < 1e-8


def test_a_wrong_derivative_is_named():
    with pytest.raises(AssertionError, match=r"lag: df/du\[x, Vt\]"):
        check_block_jacobians(SquaringLag(wrong_factor=0.5), np.array([1.0]), np.array([1.1]))
