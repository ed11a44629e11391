"""Linear blocks as their state-space matrices, so that many evaluate as arrays.

A block whose equations are affine in its states and inputs (a control chain of gains, lags
and lead-lags with no limit and no saturation, e.g. a static exciter) *is* its Jacobians:
``x' = A x + B u + c``, ``y = C x + D u + d`` exactly. A plant with one such block per machine
evaluates all of them with a few array operations instead of a Python call per block (a
block's chain on plain floats costs about 10 us per call; a simulation calls ``f`` tens of
thousands of times). :func:`affine_form` takes the matrices from the block's own analytic
Jacobians and refuses a block that is not affine.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcscframe.errors import ModelError

__all__ = ["AffineForm", "affine_form"]


@dataclass(frozen=True)
class AffineForm:
    """``x' = A x + B u + c``, ``y = C x + D u + d`` of one block (its states, inputs and
    outputs in the block's order and units)."""

    A: np.ndarray
    B: np.ndarray
    c: np.ndarray
    C: np.ndarray
    D: np.ndarray
    d: np.ndarray

    def rates(self, x, u):
        return self.A @ x + self.B @ u + self.c


def affine_form(block, x, u, *, tolerance: float = 1e-12) -> AffineForm:
    """The matrices of an affine ``block`` from its Jacobians at ``(x, u)``.

    The block is checked to be affine: its Jacobians at a second point (every state and
    input moved by 0.1 + 10 % of its size) must equal those at ``(x, u)``, and its ``f``,
    ``h`` there the affine prediction, within ``tolerance`` relative (a limit or a
    saturation active at either point, or any nonlinear term, fails the check).

    Raises
    ------
    ModelError
        When the block is not affine, naming it.
    """
    x, u = np.asarray(x, float), np.asarray(u, float)
    jac = block.jacobians(x, u)
    f0, h0 = block.f(x, u), block.h(x, u)
    c = f0 - jac.fx @ x - jac.fu @ u
    d = h0 - jac.hx @ x - jac.hu @ u
    form = AffineForm(jac.fx, jac.fu, c, jac.hx, jac.hu, d)
    x1, u1 = x + 0.1 + 0.1 * np.abs(x), u + 0.1 + 0.1 * np.abs(u)
    other = block.jacobians(x1, u1)
    pairs = [(jac.fx, other.fx), (jac.fu, other.fu), (jac.hx, other.hx), (jac.hu, other.hu),
             (form.rates(x1, u1), block.f(x1, u1)),
             (form.C @ x1 + form.D @ u1 + d, block.h(x1, u1))]
    for expected, found in pairs:
        scale = 1.0 + np.max(np.abs(expected), initial=0.0)
        if np.max(np.abs(expected - found), initial=0.0) > tolerance * scale:
            raise ModelError(f"{block.name} is not linear (a limit, a saturation or a "
                             f"nonlinear term): it cannot be evaluated as A x + B u")
    return form
