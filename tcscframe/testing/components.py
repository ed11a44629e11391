"""A finite-difference check of a :class:`~tcscframe.grid.components.Block`'s Jacobians."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from tcscframe.grid.components import Block

__all__ = ["check_block_jacobians"]


def _central_difference(function, point: np.ndarray, step: float) -> np.ndarray:
    columns = []
    for k in range(point.size):
        delta = np.zeros_like(point)
        delta[k] = step * max(1.0, abs(point[k]))
        columns.append((function(point + delta) - function(point - delta)) / (2 * delta[k]))
    return np.column_stack(columns) if columns else np.zeros((function(point).size, 0))


def check_block_jacobians(block: Block, x: np.ndarray, u: np.ndarray, *, step: float = 1e-6,
                          rtol: float = 1e-5, atol: float = 1e-7) -> Mapping[str, float]:
    """Compare a block's analytic Jacobians with central differences at ``(x, u)``.

    Central differences have truncation error O(step^2) and rounding error
    O(eps / step); ``step = 1e-6`` balances them near 1e-10 relative, well inside ``rtol``.

    Returns
    -------
    mapping of str to float
        The largest absolute difference per matrix (``fx``, ``fu``, ``hx``, ``hu``).

    Raises
    ------
    AssertionError
        Naming the block, the matrix and the worst entry (row and column names) when any
        entry differs by more than ``atol + rtol * |finite difference|``.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    analytic = block.jacobians(x, u)
    numeric = {
        "fx": _central_difference(lambda z: block.f(z, u), x, step),
        "fu": _central_difference(lambda z: block.f(x, z), u, step),
        "hx": _central_difference(lambda z: block.h(z, u), x, step),
        "hu": _central_difference(lambda z: block.h(x, z), u, step),
    }
    rows = {"fx": block.states, "fu": block.states, "hx": block.outputs, "hu": block.outputs}
    columns = {"fx": block.states, "fu": block.inputs, "hx": block.states, "hu": block.inputs}
    worst = {}
    for key, expected in numeric.items():
        actual = np.asarray(getattr(analytic, key), dtype=float)
        if actual.shape != expected.shape:
            raise AssertionError(f"{block.name}: {key} has shape {actual.shape}, "
                                 f"expected {expected.shape}")
        error = np.abs(actual - expected)
        worst[key] = float(error.max()) if error.size else 0.0
        excess = error - (atol + rtol * np.abs(expected))
        if excess.size and excess.max() > 0:
            i, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
            raise AssertionError(
                f"{block.name}: d{key[0]}/d{key[1]}[{rows[key][i]}, {columns[key][j]}] is "
                f"{actual[i, j]:.10g} analytically, {expected[i, j]:.10g} by central "
                f"differences")
    return worst
