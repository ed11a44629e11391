"""Islands of a network: the connected components of its branch graph, found before a load
flow so that a split network is named instead of reported as a singular Jacobian."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from tcscframe.errors import ModelError

#: Buses listed per island in an error message before it is shortened.
_LISTED = 8


def islands(ybus) -> list[np.ndarray]:
    """The 0-based bus indices of each island of ``ybus`` (sparse or dense), largest first.

    Two buses are connected when their off-diagonal admittance is non-zero (a branch out of
    service contributes exactly zero).
    """
    graph = sp.csr_matrix(ybus)
    graph = sp.csr_matrix((np.abs(graph.data), graph.indices, graph.indptr), shape=graph.shape)
    graph.eliminate_zeros()                 # csgraph counts a stored zero as an edge
    count, label = connected_components(graph, directed=False)
    parts = [np.flatnonzero(label == k) for k in range(count)]
    return sorted(parts, key=lambda part: (-len(part), part[0]))


def _describe(part: np.ndarray, names: Sequence[str], slack: set) -> str:
    listed = [names[k] for k in part[:_LISTED]]
    more = f" and {len(part) - _LISTED} more" if len(part) > _LISTED else ""
    anchor = [names[k] for k in part if k in slack]
    held = f"slack {', '.join(anchor)}" if anchor else "no slack bus"
    if len(part) == 1:
        return f"{listed[0]} alone ({held})"
    return f"{len(part)} buses {', '.join(listed)}{more} ({held})"


def check_single_island(ybus, bus_names: Sequence[str] | None = None,
                        slack: Sequence[int] = ()) -> None:
    """Raise a one-line :class:`ModelError` naming every island when ``ybus`` is split.

    Parameters
    ----------
    ybus : sparse or ndarray (n, n)
    bus_names : sequence of str, optional
        A name per bus for the message (default ``bus1`` ... by index).
    slack : sequence of int
        0-based slack buses, to say which island holds the angle reference.
    """
    parts = islands(ybus)
    if len(parts) <= 1:
        return
    n = sp.csr_matrix(ybus).shape[0]
    names = list(bus_names) if bus_names is not None else [f"bus{k + 1}" for k in range(n)]
    described = "; ".join(f"island {k + 1}: {_describe(part, names, set(slack))}"
                          for k, part in enumerate(parts))
    raise ModelError(f"the network splits into {len(parts)} islands ({described}): a load "
                     "flow needs one connected network; put a branch back in service or "
                     "remove the isolated buses")
