"""A decentralised controller split into its devices: independent SISO channels.

A controller built for several devices, each from its own signal (a block-diagonal
controller), is one state-space model with m inputs and m outputs whose states, inputs and
outputs fall into m groups that share no nonzero entry of ``A``, ``B``, ``C`` or ``D``. The
groups are the connected components of the graph whose nodes are the states, inputs and
outputs and whose edges are those entries (each device is then installed from its own group:
washout, lead-lag blocks, a ``pss_con`` row). Structural zeros are exact zeros: a controller
whose cross-couplings are merely small is not decentralised, and is not split.
"""

from __future__ import annotations

import numpy as np

from ..types import LinearModel


def _components(size: int, edges) -> np.ndarray:
    parent = np.arange(size)

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in edges:
        ri, rj = root(i), root(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    return np.array([root(i) for i in range(size)])


def siso_channels(controller: LinearModel) -> tuple[LinearModel, ...] | None:
    """The independent SISO channels of ``controller``, one per input, in input order; None
    when it has fewer than two inputs, unequal numbers of inputs and outputs, or a channel that
    couples two inputs or two outputs.

    States that no input reaches and no output sees (in no channel) are dropped: they do not
    affect the input-output behaviour.
    """
    A, B, C, D = (np.asarray(M, float) for M in (controller.A, controller.B, controller.C,
                                                  controller.D))
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if m < 2 or m != p:
        return None
    inputs, outputs = n + np.arange(m), n + m + np.arange(p)
    edges = [(i, j) for i, j in zip(*np.nonzero(A))]
    edges += [(i, inputs[k]) for i, k in zip(*np.nonzero(B))]
    edges += [(outputs[l], i) for l, i in zip(*np.nonzero(C))]
    edges += [(outputs[l], inputs[k]) for l, k in zip(*np.nonzero(D))]
    label = _components(n + m + p, edges)
    channels = []
    for k in range(m):
        group = label[inputs[k]]
        outs = [l for l in range(p) if label[outputs[l]] == group]
        ins = [j for j in range(m) if label[inputs[j]] == group]
        if len(outs) != 1 or len(ins) != 1:
            return None
        states = [i for i in range(n) if label[i] == group]
        l = outs[0]
        channels.append(LinearModel(
            A[np.ix_(states, states)], B[np.ix_(states, [k])], C[np.ix_([l], states)],
            D[np.ix_([l], [k])], tuple(controller.state_names[i] for i in states),
            (controller.input_names[k],), (controller.output_names[l],),
            name=f"{controller.name}:{controller.input_names[k]}->{controller.output_names[l]}",
            metadata=dict(controller.metadata)))
    return tuple(channels)


__all__ = ["siso_channels"]
