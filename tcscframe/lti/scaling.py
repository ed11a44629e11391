"""One common balancing of a family of linear models, and what undoes it.

:class:`PolytopeScaling`: a diagonal state balancing (``scipy.linalg.matrix_balance`` of the mean
``|A_i|``), a time scaling and input/output scalings shared by every vertex of a polytope, so
that the LMIs of a design or a verification see matrices of unit order (the power-system
matrices span 0.1 to 100 1/s).

References
----------
B. N. Parlett, C. Reinsch, "Balancing a matrix for calculation of eigenvalues and
eigenvectors", Numerische Mathematik 13, 1969.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg

from ..types import LinearModel
from .polytope import check_design_models


@dataclass(frozen=True)
class PolytopeScaling:
    """``x = T x_s``, ``t = t_s / frequency``, ``u = Su u_s``, ``y = Sy y_s`` with ``T``,
    ``Su``, ``Sy`` diagonal (stored as vectors).

    Scaled model: ``A_s = T^-1 A T / w``, ``B_s = T^-1 B Su / w``, ``C_s = Sy^-1 C T``. The conic
    sector is a cone, so it is invariant under the time scaling; strip and disk bounds are
    divided by ``w``. A family scaled by its state matrices alone (:func:`scale_state_matrices`)
    has empty ``input`` and ``output``.
    """

    state: np.ndarray
    frequency: float
    input: np.ndarray
    output: np.ndarray

    @classmethod
    def identity(cls, n_states: int, n_inputs: int = 0, n_outputs: int = 0):
        """No scaling (``T = I``, ``w = 1``): what ``balance=False`` means everywhere."""
        return cls(np.ones(n_states), 1.0, np.ones(n_inputs), np.ones(n_outputs))

    def state_matrix(self, A):
        """``A_s = T^-1 A T / w``."""
        T = self.state
        return (np.asarray(A, float) / T[:, None]) * T[None, :] / self.frequency

    def model(self, A, B, C):
        T, w = self.state, self.frequency
        B_s = (B / T[:, None]) * self.input[None, :] / w
        C_s = (C / self.output[:, None]) * T[None, :]
        return self.state_matrix(A), B_s, C_s

    def rate(self, value):
        """A rate or a pole magnitude (1/s) in scaled time (``None`` stays ``None``)."""
        return None if value is None else float(value) / self.frequency

    def controller(self, Ac_s, Bc_s, Cc_s):
        """Undo the scaling of a controller designed on the scaled models (controller states
        scaled like the plant states: ``xc = T xc_s``)."""
        T, w = self.state, self.frequency
        Ac = (Ac_s * T[:, None]) / T[None, :] * w
        Bc = (Bc_s * T[:, None]) / self.output[None, :] * w
        Cc = (Cc_s * self.input[:, None]) / T[None, :]
        return Ac, Bc, Cc

    def unscale_right(self, X_s):
        """``X = T X_s T``: a Lyapunov matrix on the right (``N = A X``) in original
        coordinates. ``A X = w T (A_s X_s) T``, so every region block of the original family is
        congruent to the scaled one (times ``w > 0``), same sign."""
        T = self.state
        return np.asarray(X_s, float) * T[:, None] * T[None, :]

    def unscale_left(self, P_s, power: int = 1):
        """``P = T^-1 P_s T^-1 / w**power``: a matrix on the left (``N = P A``) in original
        coordinates; ``power = 2`` for a slack that multiplies two ``A`` factors
        (:func:`tcscframe.analysis.certificates.extended_region_block`)."""
        T = self.state
        return np.asarray(P_s, float) / T[:, None] / T[None, :] / self.frequency ** power


def time_scale(eigenvalues) -> float:
    """The geometric mean of the smallest and largest non-negligible (above ``1e-6`` of the
    largest) magnitudes of ``eigenvalues``: dividing by it centres a spectrum around 1 on a log
    scale (0.1..100 1/s becomes about 0.03..30). 1 when every eigenvalue is negligible."""
    magnitudes = np.abs(np.asarray(eigenvalues))
    if not magnitudes.size:
        return 1.0
    significant = magnitudes[magnitudes > 1e-6 * max(magnitudes.max(), 1e-300)]
    return float(np.sqrt(significant.min() * significant.max())) if significant.size else 1.0


def balance_polytope(A_list: Sequence[np.ndarray], B_list: Sequence[np.ndarray] | None = None,
                     C_list: Sequence[np.ndarray] | None = None) -> PolytopeScaling:
    """One common scaling for every vertex.

    The state scaling is ``scipy.linalg.matrix_balance`` (Parlett & Reinsch) of the mean
    ``|A_i|`` (no permutation), so every vertex sees the same coordinates and a common Lyapunov
    matrix keeps its meaning. The time scaling ``w`` is :func:`time_scale` of the eigenvalues of
    the mean ``A``. Inputs and outputs are scaled so that the scaled mean ``B`` columns and
    ``C`` rows have unit 2-norm; without ``B_list`` and ``C_list`` (a family of state matrices)
    there are none.
    """
    mean_abs = np.mean([np.abs(A) for A in A_list], axis=0)
    n = mean_abs.shape[0]
    if n == 0:
        raise ValueError("cannot balance models without states")
    _, (state, _perm) = scipy.linalg.matrix_balance(mean_abs + np.finfo(float).tiny,
                                                    permute=False, separate=True)
    state = np.asarray(state, float)
    frequency = time_scale(np.linalg.eigvals(np.mean(A_list, axis=0)))
    if B_list is None or C_list is None:
        return PolytopeScaling(state, frequency, np.ones(0), np.ones(0))
    B_mean = np.mean(B_list, axis=0) / state[:, None] / frequency
    C_mean = np.mean(C_list, axis=0) * state[None, :]
    b_norm = np.linalg.norm(B_mean, axis=0)
    c_norm = np.linalg.norm(C_mean, axis=1)
    inputs = np.where(b_norm > 0, 1.0 / np.where(b_norm > 0, b_norm, 1.0), 1.0)
    outputs = np.where(c_norm > 0, c_norm, 1.0)
    return PolytopeScaling(state, frequency, inputs, outputs)


def scale_state_matrices(matrices: Mapping[str, np.ndarray], balance: bool = True):
    """``(scaling, {name: A_s})``: one common balancing and time scaling of a family of state
    matrices (:func:`balance_polytope`; identity when ``balance`` is false). The region LMIs of
    the scaled family are congruent to those of the original one (``unscale_right``,
    ``unscale_left``)."""
    matrices = {name: np.asarray(A, float) for name, A in matrices.items()}
    n = next(iter(matrices.values())).shape[0]
    scaling = balance_polytope(list(matrices.values())) if balance \
        else PolytopeScaling.identity(n)
    return scaling, {name: scaling.state_matrix(A) for name, A in matrices.items()}


def scale_models(models: Sequence[LinearModel], balance: bool = True):
    """``(scaling, [(A_s, B_s, C_s), ...])`` for a family of strictly proper models (identity
    scaling when ``balance`` is false).

    Raises
    ------
    ModelError
        When the models are not vertices an LMI design can take
        (:func:`tcscframe.lti.polytope.check_design_models`: e.g. a direct feedthrough
        ``D != 0``, sizes or signals that differ).
    """
    models = tuple(models)
    check_design_models(models, "the LMI design")
    if balance:
        scaling = balance_polytope([m.A for m in models], [m.B for m in models],
                                   [m.C for m in models])
    else:
        first = models[0]
        scaling = PolytopeScaling.identity(first.n_states, first.n_inputs, first.n_outputs)
    return scaling, [scaling.model(m.A, m.B, m.C) for m in models]


__all__ = ["PolytopeScaling", "balance_polytope", "scale_models", "scale_state_matrices",
           "time_scale"]
