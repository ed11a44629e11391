"""What the exciter, stabiliser and governor blocks share: their elementary stages, the
generic :class:`ControlBlock` and the reading of a DYR record's parameters.

A control block writes its equations once, as a chain of stages (:class:`Chain`): a first-
order lag, a lead-lag, a washout, a rational transfer function, an integrator, a limiter.
Running the chain on :class:`~tcscframe.grid.components.dual.Dual` numbers gives ``f``, ``h``
and the four partial-derivative matrices together. A stage whose time constant is zero has no
state, as in the references (a lag with ``T = 0`` is its gain; IEEE Std 421.5-2016, §D.2); the
block's state names are those of the stages that have one, found by running the chain once.

Limits, as IEEE Std 421.5-2016 Annex E defines them:

- *windup* (a limiter on a signal, :meth:`Chain.clip`): the signal is clipped, the stage
  before it is not;
- *non-windup* on a lag or integrator (:meth:`Chain.lag` with ``low``/``high``,
  :meth:`Chain.hold`): the state's derivative is zero while the state is at a limit and the
  input drives it further out.

:meth:`ControlBlock.initialise` solves for the steady state without limits (Newton on ``f = 0``
and the output the machine fixes), then evaluates the chain with its limits and raises a
:class:`~tcscframe.errors.ModelError` naming the block and the limit when a limited signal
sits on (or beyond) its limit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from tcscframe.errors import ModelError

from .base import BlockJacobians
from .dual import Dual, gradient, magnitude, sqrt, value

#: Relative margin within which a signal counts as on its limit at a steady state.
_ON_LIMIT = 1e-9


class ParameterError(ModelError):
    """A block parameter is out of range; ``parameter`` names it (for ``FILE:LINE`` errors).
    """

    def __init__(self, block: str, parameter: str, message: str):
        self.block, self.parameter, self.reason = block, parameter, message
        super().__init__(f"{block}: {parameter}: {message}")


class Chain:
    """The stages of one evaluation of a block (see the module docstring).

    Parameters
    ----------
    x, u : sequence of Dual, or None
        States and inputs; ``None`` when only the state names are wanted (every signal is
        then a placeholder of value 1).
    inputs : tuple of str
        Names of ``u``.
    limits : bool
        Whether limits act (off while solving for an unlimited steady state).
    """

    def __init__(self, x, u, inputs: tuple[str, ...], limits: bool = True):
        self._x = x
        self.u = dict(zip(inputs, u)) if u is not None else {name: 1.0 for name in inputs}
        self.limits = limits
        self.names: list[str] = []
        self.rates: list = []
        self.outputs: dict[str, object] = {}
        self.on_limit: list[str] = []

    @property
    def placeholder(self) -> bool:
        """Whether the chain runs on placeholder values (only the state names are wanted)."""
        return self._x is None

    def state(self, name: str):
        """The next state (named ``name``); its derivative is set by :meth:`rate`."""
        k = len(self.names)
        self.names.append(name)
        self.rates.append(0.0)
        return 1.0 if self._x is None else self._x[k]

    def rate(self, name: str, derivative) -> None:
        """Set the derivative of the state ``name`` (created by :meth:`state`)."""
        self.rates[len(self.names) - 1 - self.names[::-1].index(name)] = derivative

    def output(self, name: str, signal) -> None:
        self.outputs[name] = signal

    def _note(self, label: str, signal, low, high) -> None:
        v = value(signal)
        scale = _ON_LIMIT * max(1.0, abs(v))
        if high is not None and v >= value(high) - scale:
            self.on_limit.append(f"{label} = {v:.6g} at its upper limit {value(high):.6g}")
        if low is not None and v <= value(low) + scale:
            self.on_limit.append(f"{label} = {v:.6g} at its lower limit {value(low):.6g}")

    def clip(self, label: str, signal, low=None, high=None):
        """A windup limiter: ``signal`` clipped to ``[low, high]`` (``None``: no bound)."""
        self._note(label, signal, low, high)
        if not self.limits:
            return signal
        if high is not None and signal > high:
            return high
        if low is not None and signal < low:
            return low
        return signal

    def lag(self, name: str, signal, gain: float, time_constant: float, low=None, high=None):
        """``gain / (1 + s T)``; non-windup limits ``[low, high]`` on its output when given
        (IEEE 421.5 Fig. E.4); with ``T = 0`` the clipped gain (no state)."""
        if time_constant <= 0:
            return self.clip(name, signal * gain, low, high)
        y = self.state(name)
        self.rate(name, self.hold(name, y, (signal * gain - y) / time_constant, low, high))
        return y

    def hold(self, label: str, y, derivative, low=None, high=None):
        """A non-windup limit on the state ``y``: ``derivative``, or 0 while ``y`` is at a
        limit and ``derivative`` points outwards (IEEE 421.5 Figs. E.4, E.6)."""
        self._note(label, y, low, high)
        if self.limits and ((high is not None and y >= high and derivative > 0)
                            or (low is not None and y <= low and derivative < 0)):
            return 0.0
        return derivative

    def lead_lag(self, name: str, signal, lead: float, lag: float):
        """``(1 + s T_lead)/(1 + s T_lag)``; the state is the lag's output, equal to the input at
        a steady state (IEEE 421.5 Fig. E.3); with ``T_lag = 0`` the stage is absent
        (a block's parameter check rejects ``T_lead != 0`` then, the stage being improper)."""
        if lag <= 0:
            return signal
        x = self.state(name)
        self.rates[-1] = (signal - x) / lag
        return x + (signal - x) * (lead / lag)

    def washout(self, name: str, signal, gain: float, time_constant: float):
        """``gain s T / (1 + s T)`` (zero output at a steady state)."""
        x = self.state(name)
        self.rates[-1] = (signal - x) / time_constant
        return (signal - x) * gain

    def rational(self, name: str, signal, numerator: Sequence[float],
                 denominator: Sequence[float]):
        """``N(s)/D(s)``, coefficients in ascending powers of ``s``, ``deg N <= deg D`` and
        ``D(0) != 0``, in controllable canonical form (states ``name1, name2...``; Kailath,
        *Linear Systems*, 1980, §2.1); with ``deg D = 0`` the gain ``N(0)/D(0)``."""
        # Written here rather than with scipy.signal.tf2ss: the stage is evaluated on dual
        # numbers inside the chain (its input may be any signal), not as constant matrices.
        den, num = _trim(denominator), _trim(numerator)
        if len(num) > len(den) or den[0] == 0:
            raise ValueError(f"{name}: N(s)/D(s) must be proper with D(0) != 0")
        num = num + [0.0] * (len(den) - len(num))
        order = len(den) - 1
        if order == 0:
            return signal * (num[0] / den[0])
        z = [self.state(f"{name}{k + 1}") for k in range(order)]
        top = (signal - sum(z[k] * den[k] for k in range(order))) / den[order]
        for k in range(order - 1):
            self.rates[len(self.rates) - order + k] = z[k + 1]
        self.rates[-1] = top
        out = sum(z[k] * (num[k] - num[order] * den[k] / den[order]) for k in range(order))
        return out + signal * (num[order] / den[order])


def _trim(coefficients: Sequence[float]) -> list[float]:
    c = [float(v) for v in coefficients]
    while len(c) > 1 and c[-1] == 0.0:
        c.pop()
    return c


class ControlBlock:
    """A :class:`~tcscframe.grid.components.base.Block` written as a :class:`Chain`.

    Subclasses are frozen dataclasses with a ``name`` field and their parameters; they set
    ``inputs``, ``outputs``, the set point they solve for (``setpoint``: ``"Vref"`` for an
    exciter, ``"Pref"`` for a governor, ``None`` for a stabiliser), the output the machine
    fixes (``target``: ``"Efd"``, ``"Pm"``), the rest value of inputs nobody fixes
    (``rest``: a stabiliser's ``Vs = 0``), and implement ``_chain(chain)`` and
    ``_check()`` (raising :class:`ParameterError`).
    """

    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    setpoint: str | None = None
    target: str | None = None
    rest: Mapping[str, float] = {"Vs": 0.0}

    def __post_init__(self):
        self._check()

    def _check(self) -> None:
        """Raise :class:`ParameterError` for a parameter out of range."""

    def _chain(self, chain: Chain) -> None:
        raise NotImplementedError

    def _require(self, condition: bool, parameter: str, message: str) -> None:
        if not condition:
            raise ParameterError(self.name, parameter, message)

    @cached_property
    def states(self) -> tuple[str, ...]:
        chain = Chain(None, None, self.inputs)
        self._chain(chain)
        return tuple(chain.names)

    def _run(self, x, u, limits: bool = True, derivatives: bool = True) -> Chain:
        x = np.asarray(x, float)
        u = np.asarray(u, float)
        if derivatives:
            n = x.size + u.size
            eye = np.eye(n)
            xs = [Dual(v, eye[k]) for k, v in enumerate(x)]
            us = [Dual(v, eye[x.size + k]) for k, v in enumerate(u)]
        else:
            # plain floats run the same lines (every operation of dual.py accepts them) about
            # fifteen times faster than duals with zero gradients: f and h are what a
            # simulation evaluates at every step
            xs, us = x.tolist(), u.tolist()
        chain = Chain(xs, us, self.inputs, limits)
        self._chain(chain)
        return chain

    def f(self, x, u) -> np.ndarray:
        return np.array([value(r) for r in self._run(x, u, derivatives=False).rates])

    def h(self, x, u) -> np.ndarray:
        chain = self._run(x, u, derivatives=False)
        return np.array([value(chain.outputs[name]) for name in self.outputs])

    def evaluate(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        """``(f(x, u), h(x, u))`` from one evaluation of the chain."""
        chain = self._run(x, u, derivatives=False)
        return (np.array([value(r) for r in chain.rates], float),
                np.array([value(chain.outputs[name]) for name in self.outputs], float))

    def jacobians(self, x, u) -> BlockJacobians:
        chain = self._run(x, u)
        nx = len(self.states)
        n = nx + len(self.inputs)
        rows = np.array([gradient(r, n) for r in chain.rates]).reshape(nx, n)
        out = np.array([gradient(chain.outputs[name], n) for name in self.outputs])
        out = out.reshape(len(self.outputs), n)
        return BlockJacobians(rows[:, :nx], rows[:, nx:], out[:, :nx], out[:, nx:])

    def _guess(self, known: Mapping[str, float]) -> np.ndarray:
        """Starting point of the steady-state Newton iteration."""
        start = known.get(self.target, 0.0) if self.target else 0.0
        return np.full(len(self.states), float(start))

    def initialise(self, known: Mapping[str, float]) -> tuple[np.ndarray, dict[str, float]]:
        """Steady state with the set point that gives the known output (class docstring).

        Raises
        ------
        ModelError
            When an input is missing, Newton does not converge, or the steady state sits on
            a limit (naming the limit).
        """
        u = np.zeros(len(self.inputs))
        for k, port in enumerate(self.inputs):
            if port == self.setpoint:
                continue
            if port in known:
                u[k] = known[port]
            elif port in self.rest:
                u[k] = self.rest[port]
            else:
                raise ModelError(f"{self.name}: initialisation needs {port}")
        x = self._guess(known)
        if self.target is not None and self.target not in known:
            raise ModelError(f"{self.name}: initialisation needs {self.target}")
        x, u = self._solve(x, u, known)
        chain = self._run(x, u, derivatives=False)
        if chain.on_limit:
            raise ModelError(f"{self.name}: the steady state is on a limit: "
                             f"{'; '.join(chain.on_limit)}")
        outputs = {name: value(chain.outputs[name]) for name in self.outputs}
        ports = {port: float(u[k]) for k, port in enumerate(self.inputs) if port not in known}
        ports.update({name: v for name, v in outputs.items() if name not in known})
        return x, ports

    def _solve(self, x, u, known):
        """Newton on ``f(x, u) = 0`` (limits off) and ``h_target = known[target]``, the
        unknowns being ``x`` and the set point."""
        k_set = self.inputs.index(self.setpoint) if self.setpoint else None
        k_out = self.outputs.index(self.target) if self.target else None
        for _ in range(50):
            chain = self._run(x, u, limits=False)
            nx, n = x.size, x.size + u.size
            residual = [value(r) for r in chain.rates]
            rows = [gradient(r, n) for r in chain.rates]
            if k_out is not None:
                out = chain.outputs[self.target]
                residual.append(value(out) - known[self.target])
                rows.append(gradient(out, n))
            residual = np.array(residual)
            if not residual.size or np.max(np.abs(residual)) < 1e-13:
                return x, u
            if not np.all(np.isfinite(residual)):
                break
            matrix = np.array(rows).reshape(len(residual), n)
            columns = list(range(nx)) + ([nx + k_set] if k_set is not None else [])
            try:
                step = np.linalg.solve(matrix[:, columns], -residual)
            except np.linalg.LinAlgError:
                raise ModelError(f"{self.name}: no isolated steady state (singular "
                                 "equations at the initial point)") from None
            x = x + step[:nx]
            if k_set is not None:
                u = u.copy()
                u[k_set] += step[nx]
            # converged when the step is at rounding level (the residual of a fast stage,
            # K/T of order 1e4, cannot fall below 1e-13 in absolute terms)
            size = max(1.0, float(np.max(np.abs(x), initial=0.0)), float(np.max(np.abs(u))))
            if np.max(np.abs(step)) <= 1e-12 * size:
                return x, u
        raise ModelError(f"{self.name}: no steady state found for "
                         f"{ {p: known[p] for p in known} }")


@dataclass(frozen=True)
class QuadraticSaturation:
    """PSS/E's exciter saturation ``S_E(E) E = B (E - A)^2`` for ``E > A`` (0 below), through
    the two points ``(E_1, S_E(E_1))``, ``(E_2, S_E(E_2))`` (Siemens PTI, *PSS/E Model
    Library*, exciter saturation; IEEE Std 421.5-2016 §D.3 defines the points)."""

    a: float
    b: float

    @classmethod
    def through(cls, block: str, e1: float, se1: float, e2: float, se2: float):
        if se1 == 0 and se2 == 0:
            return cls(0.0, 0.0)
        if se1 < 0 or se2 <= 0 or e1 <= 0 or e2 <= 0 or e1 == e2:
            raise ParameterError(block, "SE(E2)" if se2 <= 0 else "E1",
                                 f"saturation points ({e1:g}, {se1:g}), ({e2:g}, {se2:g}) "
                                 "need E1, E2 > 0 and distinct, SE(E1) >= 0, SE(E2) > 0")
        ratio = math.sqrt(se1 * e1 / (se2 * e2))
        if ratio == 1.0:
            raise ParameterError(block, "SE(E2)", "SE(E1) E1 = SE(E2) E2: no quadratic fits")
        a = (e1 - ratio * e2) / (1.0 - ratio)
        return cls(a, se2 * e2 / (e2 - a) ** 2)

    def times(self, e):
        """``S_E(e) e``."""
        if self.b == 0 or e <= self.a:
            return 0.0 * e
        return (e - self.a) * (e - self.a) * self.b


def rectifier_regulation(current):
    """``F_EX(I_N)`` of a rectifier (IEEE Std 421.5-2016 §D.6, Fig. D.3)."""
    if current <= 0:
        return 0.0 * current + 1.0
    if current <= 0.433:
        return 1.0 - current * 0.577
    if current <= 0.75:
        return sqrt(0.75 - current * current)
    if current <= 1.0:
        return (1.0 - current) * 1.732
    return 0.0 * current


def compound_source_voltage(c: "Chain", kp: float, theta_p_deg: float, ki: float, xl: float,
                            current_scale: float = 1.0):
    """``V_E = |K_P V + j (K_I + K_P X_L) I|`` of a compound (potential and current) source,
    ``K_P = kp e^(j theta_p)``, from the chain's inputs ``V_re, V_im`` and ``I_re, I_im``
    (the current times ``current_scale``: system to machine base) (IEEE Std 421.5-2016 §7.7,
    ESST3A; PST ``exc_st3.m``)."""
    angle = math.radians(theta_p_deg)
    ar, ai = kp * math.cos(angle), kp * math.sin(angle)
    br, bi = -ai * xl, ki + ar * xl
    vr, vi = c.u["V_re"], c.u["V_im"]
    ir, ii = c.u["I_re"] * current_scale, c.u["I_im"] * current_scale
    return magnitude(vr * ar - vi * ai + ir * br - ii * bi,
                     vi * ar + vr * ai + ii * br + ir * bi)


def from_record(cls, names: Sequence[str], record, name: str, **extra):
    """``cls(name, *values, **extra)`` from a DYR record whose values are ``names`` in order.

    Raises
    ------
    ModelError
        ``FILE:LINE: MODEL ...`` for a wrong parameter count, a switch that is not an integer
        or a parameter out of range (naming it and its value).
    """
    values = record.values
    if values.size != len(names):
        raise ModelError(f"{record.where}: {record.model} has {values.size} parameters, "
                         f"expected {len(names)} ({' '.join(names)})")
    try:
        return cls(name, *(float(v) for v in values), **extra)
    except ParameterError as exc:
        shown = exc.parameter
        where = names.index(shown) if shown in names else None
        number = f" = {values[where]:g}" if where is not None else ""
        raise ModelError(f"{record.where}: {record.model} {shown}{number}: {exc.reason}") \
            from None
