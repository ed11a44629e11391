"""Structured controllers of several devices: the parametrisation ``theta -> (Ac, Bc, Cc, Dc)``
that the ``coordinated`` synthesiser optimises, and its Jacobian.

A *device* is one actuator with its own controller block. Two structures:

- **decentralised**: each device reads its own local signal (a machine's speed) and drives its
  own input (that machine's exciter reference); the controller is block diagonal, one block per
  device, and its off-diagonal entries are never parameters, so they stay exactly zero;
- **wide-area**: one block reads every device's signal and drives every device's input (MIMO).

Block forms (each with a washout ``Tw s / (1 + Tw s)`` on every input, so that a steady offset
of the measurement never moves the actuator: zero DC gain by construction):

- ``lead-lag``: ``K * Tw s/(1 + Tw s) * prod_i (1 + T1_i s)/(1 + T2_i s)`` (the IEEE PSS1A /
  PST ``pss`` form; Kundur 1994, sec. 12.5), order ``1 + stages``. Its poles ``-1/Tw``,
  ``-1/T2_i`` are real and negative: stable by construction. The parameters are unconstrained
  reals mapped onto bounded physical values (``T2_i`` in ``time_constant_range_s`` on a log
  scale, ``T1_i/T2_i`` in ``[1/r, r]`` with ``r = max_stage_ratio``), and the gain is
  ``K = G tanh(g) / prod_i e^{softplus(ln(T1_i/T2_i))}``. Since the washout and each stage have
  ``|(1 + j w T1)/(1 + j w T2)| <= max(1, T1/T2) <= e^{softplus(ln(T1/T2))}``, the block's
  gain is at most ``|K| prod_i max(1, T1_i/T2_i) <= G = max_peak_gain`` at every frequency:
  the peak-gain bound holds by construction;
- ``state-space``: a washout state per input followed by a free strictly proper block of the
  remaining order (``order - inputs`` states, every entry a parameter); its stability is a
  constraint of the optimisation (the controller-pole region of :mod:`.nonsmooth`).

The Jacobian ``d vec(Ac, Bc, Cc, Dc) / d theta`` is computed by complex-step differentiation
(Squire & Trapp, "Using complex variables to estimate derivatives of real functions", SIAM
Review 40, 1998): the builders are analytic in ``theta``, so ``Im f(theta + i h e_j) / h`` is
the exact derivative to rounding (no subtractive cancellation), and no hand-written derivative
of the cascade realisation can drift from the realisation itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .eigengrad import Layout

#: Step of the complex-step derivative; any tiny step is exact to rounding.
COMPLEX_STEP = 1e-30


def _softplus(x):
    """``log(1 + e^x)``, analytic (complex arguments of the complex step) and without overflow
    for the bounded arguments used here (|x| <= log of the largest stage ratio)."""
    return np.log1p(np.exp(x))


@dataclass(frozen=True)
class LeadLagForm:
    """Washout + gain + ``stages`` lead-lag stages (module docstring); times in s, gain in
    output units per input unit."""

    stages: int = 2
    washout_time_constant_s: float = 10.0
    max_peak_gain: float = 50.0
    max_stage_ratio: float = 20.0
    time_constant_range_s: tuple[float, float] = (0.02, 2.0)

    def order(self, n_in: int) -> int:
        return 1 + self.stages

    def size(self, n_in: int, n_out: int) -> int:
        return 1 + 2 * self.stages

    def values(self, theta):
        """``(K, [T1_i], [T2_i])`` of a parameter vector (complex-step safe)."""
        lo, hi = np.log(self.time_constant_range_s[0]), np.log(self.time_constant_range_s[1])
        log_r = np.log(self.max_stage_ratio)
        t1, t2, excess = [], [], 0.0
        for i in range(self.stages):
            tau, r = theta[1 + 2 * i], theta[2 + 2 * i]
            T2 = np.exp(lo + (hi - lo) * (1 + np.tanh(tau)) / 2)
            rho = log_r * np.tanh(r)
            t2.append(T2)
            t1.append(T2 * np.exp(rho))
            excess = excess + _softplus(rho)
        gain = self.max_peak_gain * np.tanh(theta[0]) * np.exp(-excess)
        return gain, t1, t2

    def parameters_for(self, gain: float, t1: Sequence[float], t2: Sequence[float]):
        """The parameter vector of given physical values, clipped into their ranges (the
        inverse of :meth:`values`, for starts)."""
        lo, hi = np.log(self.time_constant_range_s[0]), np.log(self.time_constant_range_s[1])
        log_r = np.log(self.max_stage_ratio)
        theta, excess = [0.0], 0.0
        for a, b in zip(t1, t2):
            u = np.clip(2 * (np.log(b) - lo) / (hi - lo) - 1, -0.999, 0.999)
            rho = np.clip(np.log(a / b) / log_r, -0.999, 0.999)
            theta += [float(np.arctanh(u)), float(np.arctanh(rho))]
            excess += float(_softplus(log_r * rho))
        scaled = np.clip(gain * np.exp(excess) / self.max_peak_gain, -0.999, 0.999)
        theta[0] = float(np.arctanh(scaled))
        return np.array(theta)

    def matrices(self, theta, n_in: int, n_out: int):
        """``(A, B, C, D)`` of the cascade washout -> stages -> gain (SISO)."""
        if n_in != 1 or n_out != 1:
            raise ValueError("a lead-lag block has one input and one output")
        gain, t1, t2 = self.values(theta)
        k = self.stages + 1
        dtype = np.result_type(np.asarray(theta).dtype, float)
        A, B = np.zeros((k, k), dtype), np.zeros((k, 1), dtype)
        tw = self.washout_time_constant_s
        # z_0 = y - x_0 (washout output); z_i = (1 - a_i) x_i + a_i z_{i-1}; written as
        # z = row_c x + row_d y, row by row (every stage feeds through to the next)
        A[0, 0], B[0, 0] = -1 / tw, 1 / tw
        row_c, row_d = np.zeros(k, dtype), dtype.type(1.0)
        row_c[0] = -1.0
        for i in range(self.stages):
            a = t1[i] / t2[i]
            j = i + 1
            A[j, :] = row_c / t2[i]
            A[j, j] = -1 / t2[i]
            B[j, 0] = row_d / t2[i]
            row_c = a * row_c
            row_c[j] += 1 - a
            row_d = a * row_d
        return A, B, (gain * row_c)[None, :], np.array([[gain * row_d]])

    def peak_gain_bound(self, theta) -> float:
        """``|K| prod_i max(1, T1_i/T2_i)``: the block's gain at no frequency exceeds it."""
        gain, t1, t2 = self.values(np.real(theta))
        return float(abs(gain) * np.prod([max(1.0, a / b) for a, b in zip(t1, t2)]))


@dataclass(frozen=True)
class StateSpaceForm:
    """A washout per input, then a free strictly proper block: ``order`` states in all."""

    order_total: int = 4
    washout_time_constant_s: float = 10.0

    def order(self, n_in: int) -> int:
        return self.order_total

    def free_order(self, n_in: int) -> int:
        q = self.order_total - n_in
        if q < 1:
            raise ValueError(f"a state-space block of order {self.order_total} with {n_in} "
                             f"washed-out input(s) leaves no free state: order must be > "
                             f"{n_in}")
        return q

    def size(self, n_in: int, n_out: int) -> int:
        q = self.free_order(n_in)
        return q * q + q * n_in + n_out * q

    def matrices(self, theta, n_in: int, n_out: int):
        q, p, m = self.free_order(n_in), n_in, n_out
        theta = np.asarray(theta)
        Af = theta[:q * q].reshape(q, q)
        Bf = theta[q * q:q * q + q * p].reshape(q, p)
        Cf = theta[q * q + q * p:].reshape(m, q)
        tw = self.washout_time_constant_s
        dtype = theta.dtype
        # washout states w' = (y - w)/Tw; the free block is driven by y - w
        A = np.zeros((p + q, p + q), dtype)
        A[:p, :p] = -np.eye(p) / tw
        A[p:, :p] = -Bf
        A[p:, p:] = Af
        B = np.vstack([np.eye(p, dtype=dtype) / tw, Bf])
        C = np.hstack([np.zeros((m, p), dtype), Cf])
        return A, B, C, np.zeros((m, p), dtype)


@dataclass(frozen=True)
class Block:
    """One controller block: the plant outputs it reads, the plant inputs it drives, its
    form."""

    reads: tuple[str, ...]
    drives: tuple[str, ...]
    form: LeadLagForm | StateSpaceForm

    @property
    def order(self) -> int:
        return self.form.order(len(self.reads))

    @property
    def size(self) -> int:
        return self.form.size(len(self.reads), len(self.drives))


@dataclass(frozen=True)
class Structure:
    """The whole controller: blocks on the diagonal (decentralised) or a single block
    (wide-area), reading the plant outputs ``inputs`` and driving the plant inputs
    ``outputs`` (each block's signals in this order)."""

    blocks: tuple[Block, ...]

    @property
    def inputs(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(s for b in self.blocks for s in b.reads))

    @property
    def outputs(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(s for b in self.blocks for s in b.drives))

    @property
    def order(self) -> int:
        return sum(b.order for b in self.blocks)

    @property
    def size(self) -> int:
        return sum(b.size for b in self.blocks)

    @property
    def layout(self) -> Layout:
        return Layout(self.order, len(self.inputs), len(self.outputs), feedthrough=True)

    def split(self, theta) -> list:
        out, i = [], 0
        for block in self.blocks:
            out.append(theta[i:i + block.size])
            i += block.size
        return out

    def matrices(self, theta):
        """``(Ac, Bc, Cc, Dc)`` of the whole controller: each block written into its own rows
        and columns, every other entry zero."""
        theta = np.asarray(theta)
        dtype = np.result_type(theta.dtype, float)
        k, p, m = self.order, len(self.inputs), len(self.outputs)
        Ac, Bc = np.zeros((k, k), dtype), np.zeros((k, p), dtype)
        Cc, Dc = np.zeros((m, k), dtype), np.zeros((m, p), dtype)
        row = 0
        for block, part in zip(self.blocks, self.split(theta)):
            A, B, C, D = block.form.matrices(part, len(block.reads), len(block.drives))
            cols = [self.inputs.index(s) for s in block.reads]
            outs = [self.outputs.index(s) for s in block.drives]
            states = slice(row, row + block.order)
            Ac[states, states] = A
            Bc[states, cols] = B
            Cc[np.ix_(outs, range(row, row + block.order))] = C
            Dc[np.ix_(outs, cols)] = D
            row += block.order
        return Ac, Bc, Cc, Dc

    def vector(self, theta) -> np.ndarray:
        """The controller as the full parameter vector of :class:`.eigengrad.Layout`."""
        Ac, Bc, Cc, Dc = self.matrices(theta)
        return np.concatenate([Ac.ravel(), Bc.ravel(), Cc.ravel(), Dc.ravel()])

    def positions(self) -> list[np.ndarray]:
        """Per block, the indices in :meth:`vector` of its ``(A, B, C, D)`` entries (each
        raveled row-major, in that order): where :meth:`matrices` writes them."""
        k, p, m = self.order, len(self.inputs), len(self.outputs)
        offsets = (0, k * k, k * k + k * p, k * k + k * p + m * k)
        out, row = [], 0
        for block in self.blocks:
            states = np.arange(row, row + block.order)
            cols = np.array([self.inputs.index(s) for s in block.reads])
            outs = np.array([self.outputs.index(s) for s in block.drives])
            out.append(np.concatenate([
                offsets[0] + (states[:, None] * k + states[None, :]).ravel(),
                offsets[1] + (states[:, None] * p + cols[None, :]).ravel(),
                offsets[2] + (outs[:, None] * k + states[None, :]).ravel(),
                offsets[3] + (outs[:, None] * p + cols[None, :]).ravel()]))
            row += block.order
        return out

    def jacobian(self, theta) -> np.ndarray:
        """``d vector / d theta`` by complex step (module docstring), block by block: a
        block's parameters move only its own entries, so each column is the complex step of
        that block's small realisation, written at its :meth:`positions` (the whole
        controller rebuilt per column cost a tenth of a 68-bus design)."""
        theta = np.asarray(theta, float)
        J = np.zeros((self.layout.size, theta.size))
        start = 0
        for block, where in zip(self.blocks, self.positions()):
            part = theta[start:start + block.size]
            for j in range(block.size):
                shifted = part.astype(complex)
                shifted[j] += 1j * COMPLEX_STEP
                mats = block.form.matrices(shifted, len(block.reads), len(block.drives))
                J[where, start + j] = np.concatenate([np.ravel(x) for x in mats]).imag \
                    / COMPLEX_STEP
            start += block.size
        return J

    def peak_gain_bounds(self, theta) -> dict:
        """``{block label: bound}`` of the lead-lag blocks (their gain never exceeds it)."""
        return {"+".join(b.drives): b.form.peak_gain_bound(part)
                for b, part in zip(self.blocks, self.split(theta))
                if isinstance(b.form, LeadLagForm)}


__all__ = ["Block", "LeadLagForm", "StateSpaceForm", "Structure"]
