"""Second methods for the tests: closed loops, damping, frequency responses and Hankel singular
values computed here with numpy and scipy only, never with the tcscframe code under test."""

from __future__ import annotations

import numpy as np
import scipy.linalg as la


def closed_loop_matrix(plant, controller) -> np.ndarray:
    """``A`` of the loop ``u = K(s) y`` (positive feedback, the paper's ``u = Cc xc``), spelt out
    from the textbook formula: with ``u = w + Cc xc + Dc y``, ``y = C x + D u`` and
    ``E = (I - Dc D)^-1``, the closed loop is ``[[A + B E Dc C, B E Cc],
    [Bc (C + D E Dc C), Ac + Bc D E Cc]]``. Signals are matched by name."""
    outputs = [plant.output_names.index(n) for n in controller.input_names]
    inputs = [plant.input_names.index(n) for n in controller.output_names]
    A, B, C, D = (np.asarray(M, float) for M in (plant.A, plant.B, plant.C, plant.D))
    B, C, D = B[:, inputs], C[outputs, :], D[np.ix_(outputs, inputs)]
    Ac, Bc, Cc, Dc = (np.asarray(M, float) for M in (controller.A, controller.B,
                                                     controller.C, controller.D))
    E = np.linalg.inv(np.eye(len(inputs)) - Dc @ D)
    return np.block([[A + B @ E @ Dc @ C, B @ E @ Cc],
                     [Bc @ (C + D @ E @ Dc @ C), Ac + Bc @ D @ E @ Cc]])


def min_damping(matrix) -> float:
    """``min -Re(s)/|s|`` over the eigenvalues of ``matrix`` (numpy's)."""
    s = np.linalg.eigvals(np.asarray(matrix, float))
    return float(np.min(-s.real / np.abs(s)))


def loop_min_damping(plants, controller) -> float:
    """The smallest closed-loop damping ratio of ``controller`` over ``plants``."""
    return min(min_damping(closed_loop_matrix(p, controller)) for p in plants)


def frequency_response(model, omega) -> np.ndarray:
    """``C (j w I - A)^-1 B + D`` at each frequency (rad/s), shape ``(len(omega), p, m)``."""
    A, B, C, D = (np.asarray(M, float) for M in (model.A, model.B, model.C, model.D))
    n = A.shape[0]
    return np.array([C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D for w in omega])


def hankel_singular_values(model) -> np.ndarray:
    """Square roots of the eigenvalues of ``P Q`` (the controllability and observability
    gramians from scipy's Lyapunov solver), decreasing; ``model`` must be stable."""
    A, B, C = (np.asarray(M, float) for M in (model.A, model.B, model.C))
    P = la.solve_continuous_lyapunov(A, -B @ B.T)
    Q = la.solve_continuous_lyapunov(A.T, -C.T @ C)
    return np.sort(np.sqrt(np.abs(np.linalg.eigvals(P @ Q))))[::-1]


def sector_lmi_margin(M, X, min_damping_ratio: float) -> float:
    """Largest eigenvalue of the conic-sector LMI block of ``N = M X`` (Chilali & Gahinet
    1996): ``[[s (N + N^T), c (N - N^T)], [c (N^T - N), s (N + N^T)]]`` with ``theta =
    arccos(zeta_0)``, ``s = sin(theta)``, ``c = cos(theta)``; negative (with ``X > 0``) proves
    every eigenvalue of ``M`` has damping ratio above ``zeta_0``. Built here, not by tcscframe."""
    theta = np.arccos(min_damping_ratio)
    N = np.asarray(M, float) @ np.asarray(X, float)
    symmetric, skew = np.sin(theta) * (N + N.T), np.cos(theta) * (N - N.T)
    block = np.block([[symmetric, skew], [-skew, symmetric]])
    return float(np.linalg.eigvalsh(0.5 * (block + block.T)).max())
