"""Values carrying their exact first derivatives (forward-mode differentiation).

The control blocks of :mod:`tcscframe.grid.components` are chains of lags, lead-lags,
limiters, saturation and rectifier functions. Writing each model's equations once on
:class:`Dual` numbers gives ``f``, ``h`` and their analytic partial derivatives from the same
lines (the chain rule applied operation by operation, exact to rounding), so the derivatives
cannot drift from the equations. None of the project's dependencies offers automatic
differentiation of scalar Python code, and the handful of operations the blocks use (sums,
products, quotients, square roots, exponentials, magnitudes, selections by a limit) fit in
this module.

Reference: L. B. Rall, G. F. Corliss, *An introduction to automatic differentiation*, in
*Computational Differentiation: Techniques, Applications, and Tools*, SIAM, 1996.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Dual", "value", "gradient", "sqrt", "exp", "magnitude"]


class Dual:
    """A value and its gradient with respect to the block's variables ``[x; u]``.

    Parameters
    ----------
    value : float
    grad : ndarray of float, shape (n,)
        Partial derivatives of ``value`` with respect to the ``n`` variables.
    """

    __slots__ = ("value", "grad")

    def __init__(self, value: float, grad: np.ndarray):
        self.value = float(value)
        self.grad = grad

    def __repr__(self):
        return f"Dual({self.value!r})"

    def __add__(self, other):
        if isinstance(other, Dual):
            return Dual(self.value + other.value, self.grad + other.grad)
        return Dual(self.value + other, self.grad)

    __radd__ = __add__

    def __neg__(self):
        return Dual(-self.value, -self.grad)

    def __sub__(self, other):
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if isinstance(other, Dual):
            return Dual(self.value * other.value,
                        self.grad * other.value + other.grad * self.value)
        return Dual(self.value * other, self.grad * other)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if isinstance(other, Dual):
            quotient = self.value / other.value
            return Dual(quotient, (self.grad - other.grad * quotient) / other.value)
        return Dual(self.value / other, self.grad / other)

    def __rtruediv__(self, other):
        quotient = other / self.value
        return Dual(quotient, -self.grad * (quotient / self.value))

    def __pow__(self, exponent: float):
        return Dual(self.value ** exponent,
                    self.grad * (exponent * self.value ** (exponent - 1)))

    # Comparisons read the value: a limiter selects a branch, and the derivative is that of
    # the branch taken (one-sided at the switching point).
    def __lt__(self, other):
        return self.value < value(other)

    def __le__(self, other):
        return self.value <= value(other)

    def __gt__(self, other):
        return self.value > value(other)

    def __ge__(self, other):
        return self.value >= value(other)


def value(a) -> float:
    """The value of a :class:`Dual` or a plain number."""
    return a.value if isinstance(a, Dual) else float(a)


def gradient(a, n: int) -> np.ndarray:
    """The gradient of a :class:`Dual` (zeros for a plain number), shape ``(n,)``."""
    return a.grad if isinstance(a, Dual) else np.zeros(n)


def sqrt(a):
    if not isinstance(a, Dual):
        return math.sqrt(a)
    root = math.sqrt(a.value)
    return Dual(root, a.grad / (2.0 * root))


def exp(a):
    if not isinstance(a, Dual):
        return math.exp(a)
    e = math.exp(a.value)
    return Dual(e, a.grad * e)


def magnitude(re, im):
    """``|re + j im|``."""
    return sqrt(re * re + im * im)
