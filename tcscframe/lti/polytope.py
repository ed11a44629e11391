"""Polytopes of linear models: the convex hull of vertex models ``[A_i B_i; C_i D_i]``.

A model belongs to the polytope when its matrices are a convex combination of the vertices'
(Boyd et al. 1994, sec. 4.3: polytopic linear differential inclusions). Interior points are
sampled with weights drawn uniformly on the simplex (Dirichlet(1, ..., 1)).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import ConfigurationError, ModelError
from ..interfaces import UncertaintySet
from ..types import LinearModel


def _stack(model: LinearModel) -> np.ndarray:
    return np.block([[model.A, model.B], [model.C, model.D]]).ravel()


def check_common_signals(models: Sequence[LinearModel], source: str = "uncertainty set"):
    """Raise :class:`ConfigurationError` unless every model has the same sizes and names."""
    if not models:
        raise ConfigurationError([(source, None, "", "no models: an uncertainty set needs at "
                                   "least one vertex")])
    first = models[0]
    for model in models[1:]:
        if (model.A.shape, model.B.shape, model.C.shape) != (first.A.shape, first.B.shape,
                                                             first.C.shape):
            raise ConfigurationError([(source, None, "", (
                f"model {model.name!r} has shape A{model.A.shape} B{model.B.shape} "
                f"C{model.C.shape}, model {first.name!r} A{first.A.shape} B{first.B.shape} "
                f"C{first.C.shape}"))])
        if not model.same_signals(first):
            raise ConfigurationError([(source, None, "", (
                f"models {first.name!r} and {model.name!r} name their signals differently"))])


def check_design_models(models: Sequence[LinearModel], synthesiser: str) -> None:
    """Raise :class:`~tcscframe.errors.ModelError` unless ``models`` are vertices a synthesiser
    can take: at least one, with states, inputs and outputs, strictly proper (``D = 0``: the
    closed loop is then affine in each vertex), of one size and the same signals, with
    distinct names. ``synthesiser`` names the caller in the messages."""
    if not models:
        raise ModelError(f"{synthesiser}: the uncertainty set has no vertices")
    first = models[0]
    if first.n_states == 0 or first.n_inputs == 0 or first.n_outputs == 0:
        raise ModelError(f"{synthesiser} needs states, inputs and outputs; vertex "
                         f"{first.name!r} has {first.n_states}, {first.n_inputs}, "
                         f"{first.n_outputs}")
    for model in models:
        if np.any(model.D != 0):
            raise ModelError(f"vertex {model.name!r} has a direct feedthrough D != 0; "
                             f"{synthesiser} needs strictly proper plants")
        if ((model.A.shape, model.B.shape, model.C.shape)
                != (first.A.shape, first.B.shape, first.C.shape)
                or not model.same_signals(first)):
            raise ModelError(f"{synthesiser}: vertex {model.name!r} differs in size or "
                             f"signals from {first.name!r}")
    names = [m.name for m in models]
    if len(set(names)) != len(names):
        raise ModelError(f"{synthesiser}: vertex names must be distinct, got {names}")


def convex_combination(models: Sequence[LinearModel], weights, name: str) -> LinearModel:
    """The model ``sum_i w_i M_i`` (weights must be >= 0 and sum to 1)."""
    weights = np.asarray(weights, dtype=float)
    if weights.shape != (len(models),) or np.any(weights < -1e-12) or \
            abs(weights.sum() - 1) > 1e-9:
        raise ValueError("weights must be a probability vector, one per model")
    first = models[0]

    def mix(attribute):
        return sum(w * getattr(m, attribute) for w, m in zip(weights, models))

    metadata = dict(first.metadata)
    metadata["weights"] = [float(w) for w in weights]
    return LinearModel(mix("A"), mix("B"), mix("C"), mix("D"), state_names=first.state_names,
                       input_names=first.input_names, output_names=first.output_names,
                       name=name, metadata=metadata)


class VertexPolytope(UncertaintySet):
    """Base class of uncertainty sets defined as the convex hull of vertex models.

    Subclasses implement :meth:`_load_vertices`; sampling and membership come from here.
    """

    def vertices(self) -> tuple[LinearModel, ...]:
        if not hasattr(self, "_vertices"):
            vertices = tuple(self._load_vertices())
            check_common_signals(vertices, f"uncertainty set {self.name!r}")
            self._vertices = vertices
        return self._vertices

    def _load_vertices(self) -> Sequence[LinearModel]:
        return self._input_models

    def sample(self, count: int, seed: int | None = 0) -> tuple[LinearModel, ...]:
        vertices = self.vertices()
        rng = np.random.default_rng(seed)
        weights = rng.dirichlet(np.ones(len(vertices)), size=count)
        return tuple(convex_combination(vertices, w, f"interior-{k}")
                     for k, w in enumerate(weights))

    def weights_of(self, model: LinearModel, tol: float = 1e-9):
        """Convex weights reproducing ``model`` (least violation LP), or ``None``."""
        vertices = self.vertices()
        if model.A.shape != vertices[0].A.shape or model.B.shape != vertices[0].B.shape \
                or model.C.shape != vertices[0].C.shape:
            return None
        V = np.column_stack([_stack(v) for v in vertices])
        target = _stack(model)
        scale = max(1.0, float(np.max(np.abs(V))))
        k, count = V.shape
        # minimise t subject to |V w - target| <= t, w >= 0, sum w = 1
        c = np.zeros(count + 1)
        c[-1] = 1.0
        A_ub = np.block([[V / scale, -np.ones((k, 1))], [-V / scale, -np.ones((k, 1))]])
        b_ub = np.concatenate([target / scale, -target / scale])
        A_eq = np.concatenate([np.ones(count), [0.0]])[None, :]
        from scipy.optimize import linprog  # here: its import is a third of start-up's

        result = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=[1.0],
                         bounds=[(0, None)] * count + [(0, None)], method="highs")
        if result.status != 0 or result.x[-1] > tol:  # tol relative to the largest entry
            return None
        return result.x[:-1]

    def contains(self, model: LinearModel, tol: float = 1e-9) -> bool:
        return self.weights_of(model, tol) is not None
