"""Generic linearisation of a DAE plant and elimination of its algebraic variables.

For ``x' = f(x, z, u)``, ``0 = g(x, z, u)``, ``y = h(x, z, u)`` linearised at an equilibrium,
``dz = -gz^-1 (gx dx + gu du)`` on the solution manifold (implicit function theorem, valid
while ``gz`` is non-singular), which gives (Sauer & Pai 1998, section 8.2, "network
reduction" in Kuiava et al. 2007, section IV.A)::

    A = fx - fz gz^-1 gx      B = fu - fz gz^-1 gu
    C = hx - hz gz^-1 gx      D = hu - hz gz^-1 gu
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as sla

from tcscframe.errors import ModelError
from tcscframe.types import Equilibrium, LinearModel

BLOCKS = ("fx", "fz", "fu", "gx", "gz", "gu", "hx", "hz", "hu")


def eliminate_algebraic(jacobians) -> tuple[np.ndarray, ...]:
    """(A, B, C, D) from the nine partial-derivative blocks (see the module docstring).

    Raises
    ------
    ModelError
        When ``gz`` is singular (the algebraic equations do not define z locally: e.g. a
        voltage collapse point), with its condition number.
    """
    fx, fz, fu, gx, gz, gu, hx, hz, hu = (np.asarray(jacobians[k], float) for k in BLOCKS)
    if gz.size == 0:
        return fx, fu, hx, hu
    # One LU factorisation of gz serves the condition test and all four products; LAPACK's
    # 1-norm estimate from it (gecon, O(n^2)) replaces the SVD of np.linalg.cond, which was a
    # quarter of a 600-state linearisation. The two condition numbers differ by at most n.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sla.LinAlgWarning)  # singular: rcond says so below
        lu, pivots = sla.lu_factor(gz, check_finite=False)
    rcond, _info = sla.lapack.dgecon(lu, np.linalg.norm(gz, 1), norm="1")
    condition = np.inf if not rcond > 0 else 1.0 / rcond
    if not np.isfinite(condition) or condition > 1e14:
        raise ModelError(f"algebraic Jacobian gz is singular (condition number {condition:.3g}):"
                         " the network equations have no locally unique solution here")
    solved = sla.lu_solve((lu, pivots), np.hstack([gx, gu]), check_finite=False)
    n = fx.shape[0]
    return (fx - fz @ solved[:, :n], fu - fz @ solved[:, n:],
            hx - hz @ solved[:, :n], hu - hz @ solved[:, n:])


def central_difference_jacobians(plant, equilibrium: Equilibrium,
                                 relative_step: float = 6e-6) -> dict:
    """The nine blocks by central differences of ``f, g, h`` with a scaled step.

    The step for variable ``v_j`` is ``relative_step * max(1, |v_j|)``: the default is about
    the cube root of machine epsilon, which balances truncation (O(h^2)) and rounding (O(eps/h))
    errors of a central difference (Nocedal & Wright 2006, section 8.1).
    """
    x, z, u = (np.asarray(v, float) for v in (equilibrium.x, equilibrium.z, equilibrium.u))
    point = {"x": x, "z": z, "u": u}
    out = {}
    for wrt, base in point.items():
        columns = {name: [] for name in "fgh"}
        for j in range(base.size):
            step = relative_step * max(1.0, abs(base[j]))
            values = {}
            for sign in (1.0, -1.0):
                shifted = dict(point)
                shifted[wrt] = base.copy()
                shifted[wrt][j] += sign * step
                args = (shifted["x"], shifted["z"], shifted["u"])
                values[sign] = (plant.f(*args), plant.g(*args), plant.h(*args))
            for k, name in enumerate("fgh"):
                columns[name].append((values[1.0][k] - values[-1.0][k]) / (2 * step))
        sizes = {"f": x.size, "g": z.size, "h": np.size(plant.h(x, z, u))}
        for name in "fgh":
            out[name + wrt] = (np.column_stack(columns[name]) if columns[name]
                               else np.zeros((sizes[name], 0)))
    return out


def linear_model(plant, equilibrium: Equilibrium, jacobians, method: str) -> LinearModel:
    """Assemble the :class:`LinearModel` with the plant's names and metadata."""
    A, B, C, D = eliminate_algebraic(jacobians)
    metadata = dict(plant.linear_metadata())
    metadata["lineariser"] = method
    metadata["equilibrium_x"] = [float(v) for v in equilibrium.x]
    return LinearModel(A, B, C, D, state_names=plant.state_names,
                       input_names=plant.input_names, output_names=plant.output_names,
                       name=equilibrium.operating_point.name, metadata=metadata)
