"""Interconnections of linear models (plant and controller)."""

from __future__ import annotations

import numpy as np

from ..types import LinearModel


def _selector(names_from, names_to, what):
    """Matrix S with S @ v_from = the entries of v_from named in names_to."""
    missing = [n for n in names_to if n not in names_from]
    if missing:
        raise ValueError(f"{what} {missing} not found among {list(names_from)}")
    selector = np.zeros((len(names_to), len(names_from)))
    for row, name in enumerate(names_to):
        selector[row, names_from.index(name)] = 1.0
    return selector


def closed_loop(plant: LinearModel, controller: LinearModel) -> LinearModel:
    """Close the loop ``u = K(s) y`` (positive feedback: the controller output is *added* to
    the plant input, the sign convention of the paper's ``u = Cc xc``).

    The controller's inputs are matched by name to the plant's outputs and its outputs to the
    plant's inputs; unmatched plant inputs stay open and are the closed loop's inputs.

    Parameters
    ----------
    plant : LinearModel
        ``x' = A x + B u, y = C x + D u``.
    controller : LinearModel
        ``xc' = Ac xc + Bc y, u = Cc xc + Dc y``.

    Returns
    -------
    LinearModel
        States ``[x; xc]``, inputs the plant's inputs (external disturbance channel), outputs
        the plant's outputs.
    """
    measure = _selector(plant.output_names, controller.input_names, "controller inputs")
    actuate = _selector(plant.input_names, controller.output_names, "controller outputs").T
    A, B, C, D = plant.A, plant.B, plant.C, plant.D
    Ac, Bc, Cc, Dc = controller.A, controller.B @ measure, actuate @ controller.C, \
        actuate @ controller.D @ measure
    # u = w + Cc xc + Dc y and y = C x + D u give u = E (w + Cc xc + Dc C x), E = (I - Dc D)^-1
    m = plant.n_inputs
    E = np.linalg.solve(np.eye(m) - Dc @ D, np.eye(m))
    Ax = A + B @ E @ Dc @ C
    Axc = B @ E @ Cc
    Ayc = Bc @ (C + D @ E @ Dc @ C)
    Ac_cl = Ac + Bc @ D @ E @ Cc
    A_cl = np.block([[Ax, Axc], [Ayc, Ac_cl]])
    B_cl = np.vstack([B @ E, Bc @ D @ E])
    C_cl = np.hstack([C + D @ E @ Dc @ C, D @ E @ Cc])
    D_cl = D @ E
    return LinearModel(A_cl, B_cl, C_cl, D_cl,
                       state_names=plant.state_names + tuple(
                           f"controller.{n}" for n in controller.state_names),
                       input_names=plant.input_names, output_names=plant.output_names,
                       name=plant.name, metadata=plant.metadata)


def closed_loop_state_matrices(plants, controller: LinearModel) -> np.ndarray:
    """The state matrices of :func:`closed_loop` of every plant with one ``controller``,
    stacked ``(len(plants), n + nc, n + nc)``: the same formula on stacked arrays (numpy's
    batched ``matmul`` and ``solve``), without building a :class:`LinearModel` per plant. For
    the hundreds of interior samples a verification checks, the per-model construction and
    validation cost more than the eigenvalues themselves.

    Parameters
    ----------
    plants : sequence of LinearModel
        With the same signal names as the first (:meth:`LinearModel.same_signals`).
    controller : LinearModel

    Returns
    -------
    ndarray, shape (k, n + nc, n + nc)
        ``closed_loop(plants[i], controller).A`` (1/s) in row ``i``, equal to round-off.
    """
    plants = list(plants)
    first = plants[0]
    if any(not p.same_signals(first) for p in plants[1:]):
        raise ValueError("closed_loop_state_matrices needs plants with common signals")
    measure = _selector(first.output_names, controller.input_names, "controller inputs")
    actuate = _selector(first.input_names, controller.output_names, "controller outputs").T
    A, B, C, D = (np.stack([getattr(p, name) for p in plants]) for name in "ABCD")
    Ac, Bc, Cc, Dc = controller.A, controller.B @ measure, actuate @ controller.C, \
        actuate @ controller.D @ measure
    m = first.n_inputs
    E = np.linalg.solve(np.eye(m) - Dc @ D, np.broadcast_to(np.eye(m), D.shape[:1] + (m, m)))
    Ax = A + B @ E @ Dc @ C
    Axc = B @ E @ Cc
    Ayc = Bc @ (C + D @ E @ Dc @ C)
    Ac_cl = Ac + Bc @ D @ E @ Cc
    return np.concatenate([np.concatenate([Ax, Axc], axis=2),
                           np.concatenate([Ayc, np.broadcast_to(Ac_cl, Ayc.shape[:1] +
                                                                Ac_cl.shape[1:])], axis=2)],
                          axis=1)

