"""Seeded controllers and plants for the reducer checks, and references computed
independently of any reducer: Hankel singular values from SciPy's Lyapunov solver, the DC gain,
and a dense frequency sweep of an error (a lower bound of its H-infinity norm that does not use
the Hamiltonian algorithm of :func:`tcscframe.lti.norms.hinf_norm`)."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..lti.norms import frequency_response, hinf_norm
from ..types import LinearModel

#: The grid of :func:`sweep_error` (rad/s), refined near every lightly damped pole.
SWEEP_RAD_S = np.logspace(-4, 5, 6000)


def random_stable(n, m, p, seed, with_d=True):
    """A random stable model with poles spread over three decades and a random basis."""
    rng = np.random.default_rng(seed)
    pairs = n // 2
    blocks = []
    for _ in range(pairs):
        sigma, omega = -np.exp(rng.uniform(np.log(0.05), np.log(50))), rng.uniform(0.3, 30)
        blocks.append(np.array([[sigma, omega], [-omega, sigma]]))
    blocks += [np.array([[-np.exp(rng.uniform(np.log(0.1), np.log(100)))]])
               for _ in range(n - 2 * pairs)]
    modal = np.zeros((n, n))
    i = 0
    for block in blocks:
        k = block.shape[0]
        modal[i:i + k, i:i + k] = block
        i += k
    T = rng.standard_normal((n, n)) + 2 * np.eye(n)
    A = T @ modal @ np.linalg.inv(T)
    B, C = rng.standard_normal((n, m)), rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if with_d else np.zeros((p, m))
    return LinearModel(A, B, C, D, input_names=[f"y{k}" for k in range(m)],
                       output_names=[f"u{k}" for k in range(p)], name=f"random-{seed}")


def with_unstable_part(stable: LinearModel, poles, seed) -> LinearModel:
    """``stable + unstable`` realised in a mixed basis; ``poles`` are real or complex (given
    once per conjugate pair)."""
    rng = np.random.default_rng(seed)
    blocks = []
    for pole in poles:
        if np.iscomplexobj(pole) and pole.imag != 0:
            blocks.append(np.array([[pole.real, pole.imag], [-pole.imag, pole.real]]))
        else:
            blocks.append(np.array([[float(np.real(pole))]]))
    k = sum(b.shape[0] for b in blocks)
    Au = np.zeros((k, k))
    i = 0
    for block in blocks:
        Au[i:i + block.shape[0], i:i + block.shape[0]] = block
        i += block.shape[0]
    n = stable.n_states + k
    A = np.block([[stable.A, np.zeros((stable.n_states, k))], [np.zeros((k, stable.n_states)),
                                                                Au]])
    B = np.vstack([stable.B, rng.standard_normal((k, stable.n_inputs))])
    C = np.hstack([stable.C, rng.standard_normal((stable.n_outputs, k))])
    T = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    T_inv = np.linalg.inv(T)
    return LinearModel(T @ A @ T_inv, T @ B, C @ T_inv, stable.D,
                       input_names=stable.input_names, output_names=stable.output_names,
                       name=f"{stable.name}+unstable")


def small_gain_plants(controller: LinearModel, count=2, seed=0):
    """Stable plants with ``||G|| ||K|| <= 0.5``: every loop with ``K`` is stable (small gain),
    so loop-aware reducers have valid weights on any stable controller."""
    norm_k = hinf_norm(controller)
    plants = []
    for k in range(count):
        raw = random_stable(4, controller.n_outputs, controller.n_inputs, seed + 100 + k,
                            with_d=False)
        scale = 0.5 / (norm_k * hinf_norm(raw))
        plants.append(LinearModel(raw.A, raw.B * scale, raw.C,
                                  input_names=controller.output_names,
                                  output_names=controller.input_names, name=f"plant-{k}"))
    return plants


def hankel_singular_values(model: LinearModel) -> np.ndarray:
    """Hankel singular values of a stable model, decreasing: ``sqrt(eig(P Q))`` with the
    Gramians ``A P + P A^T + B B^T = 0`` and ``A^T Q + Q A + C^T C = 0`` solved by SciPy's
    Bartels-Stewart solver (Glover 1984, sec. 4), independently of any reducer's balancing."""
    A, B, C = model.A, model.B, model.C
    P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    Q = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    eigenvalues = np.linalg.eigvals(P @ Q).real
    return np.sort(np.sqrt(np.clip(eigenvalues, 0.0, None)))[::-1]


def dc_gain(model: LinearModel) -> np.ndarray:
    """``G(0) = D - C A^-1 B`` (the model must have no pole at the origin)."""
    return model.D - model.C @ np.linalg.solve(model.A, model.B)


def sweep_error(full: LinearModel, reduced: LinearModel) -> float:
    """Peak of ``sigma_max(G - Gr)`` on a dense grid: a lower bound of the H-infinity error,
    computed without the Hamiltonian algorithm."""
    # dense near every lightly damped pole of either model, where sharp peaks hide
    near_poles = [abs(pole.imag) * (1 + np.linspace(-0.03, 0.03, 601))
                  for pole in np.concatenate([full.poles(), reduced.poles()])
                  if abs(pole.imag) > 0]
    f = np.concatenate([SWEEP_RAD_S, *near_poles]) / (2 * np.pi)
    difference = frequency_response(full, f) - frequency_response(reduced, f)
    return float(np.max(np.linalg.norm(difference, 2, axis=(1, 2))))

__all__ = [
    "random_stable", "with_unstable_part", "small_gain_plants", "hankel_singular_values",
    "dc_gain", "sweep_error",
]
