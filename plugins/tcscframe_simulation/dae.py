"""A plant DAE with a linear controller in the loop, reduced to an ODE in the states.

The plant is a semi-explicit index-1 DAE ``x' = f(x, z, u)``, ``0 = g(x, z, u)``,
``y = h(x, z, u)``; the controller ``xc' = Ac xc + Bc (ym - ym0)``,
``u = u0 + S (Cc xc + Dc (ym - ym0))`` reads the plant outputs ``ym`` it names and acts on the
plant inputs it names (``S`` selects them; the rest stay at ``u0``). Index 1 means that ``gz``
is invertible along the trajectory, so ``z`` is an implicit function of ``x`` and can be
eliminated: the stiff integrator then sees the ODE ``X' = F(X)`` in ``X = [x; xc]``, and every
evaluation of ``F`` solves ``g = 0`` for ``z`` by Newton's method (the "nested" or "state-space"
approach of Brenan, Campbell & Petzold 1996, sec. 2.5; power-system simulators call it the
partitioned solution, Kundur 1994, sec. 13.3.2).

When the controller has a feedthrough ``Dc`` the input depends on the measured outputs, which
may depend on the input (``hu``) and on ``z`` whose equations may contain the input (``gu``): an
algebraic loop. The measured outputs ``v`` are then solved for together with ``z``
(``w = [z; v]``), which handles every case with one Newton iteration.

Why Newton by hand and not :func:`scipy.optimize.root`: the call happens thousands of times per
simulation from a warm start that is almost the solution, so a chord iteration that keeps the LU
factors of the algebraic Jacobian between calls (refreshed only when convergence slows down)
costs one or two residual evaluations and one triangular solve, where ``root`` would rebuild a
Jacobian every call.

References
----------
K. E. Brenan, S. L. Campbell and L. R. Petzold, "Numerical Solution of Initial-Value Problems in
Differential-Algebraic Equations", SIAM 1996.
P. Kundur, "Power System Stability and Control", McGraw-Hill 1994, ch. 13.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from tcscframe.errors import ConfigurationError, ModelError
from tcscframe.loops import closed_loop
from tcscframe.types import Equilibrium, LinearModel


class AlgebraicSolveError(ModelError):
    """Newton's method for the algebraic variables did not converge (e.g. voltage collapse)."""


def _selector(names_from, names_to, what) -> np.ndarray:
    missing = [name for name in names_to if name not in names_from]
    if missing:
        raise ConfigurationError([("", None, what, f"signals {missing} are not among "
                                                   f"{list(names_from)}")])
    selector = np.zeros((len(names_to), len(names_from)))
    for row, name in enumerate(names_to):
        selector[row, list(names_from).index(name)] = 1.0
    return selector


@dataclass
class NewtonStatistics:
    """Counters for the diagnostics of a simulation."""

    solves: int = 0
    iterations: int = 0
    jacobians: int = 0
    state_jacobians: int = 0


class ClosedLoopDae:
    """The closed loop as an ODE in ``X = [x; xc]`` for a stiff integrator.

    Parameters
    ----------
    plant : tcscframe.interfaces.Plant
    equilibrium : Equilibrium
        The starting equilibrium: ``u0`` and ``y0`` define the controller's deviations.
    controller : LinearModel or None
    input_limits : mapping name -> (low, high)
        Clamp on the plant inputs as applied (after the controller), plant units.
    algebraic_tolerance : float
        Newton stops when ``max|g| <= algebraic_tolerance`` (plant units of ``g``).
    max_newton_iterations : int
    jacobian : {"auto", "finite-difference"}
        Source of the partial derivatives: the plant's analytic :meth:`Plant.jacobians` when it
        offers them (evaluated at the current point, not only at an equilibrium), else forward
        differences.
    """

    def __init__(self, plant, equilibrium: Equilibrium, controller: LinearModel | None,
                 input_limits=None, algebraic_tolerance: float = 1e-10,
                 max_newton_iterations: int = 25, jacobian: str = "auto"):
        self.plant = plant
        self.equilibrium = equilibrium
        self.n = len(plant.state_names)
        self.k = len(plant.algebraic_names)
        self.m = len(plant.input_names)
        self.p = len(plant.output_names)
        for label, size, vector in (("x", self.n, equilibrium.x), ("z", self.k, equilibrium.z),
                                    ("u", self.m, equilibrium.u), ("y", self.p, equilibrium.y)):
            if vector.shape != (size,):
                raise ModelError(f"equilibrium {label} has shape {vector.shape}, but plant "
                                 f"{plant.name!r} has {size} {label} signals")
        self.u0 = np.array(equilibrium.u, dtype=float)
        self.algebraic_tolerance = float(algebraic_tolerance)
        self.max_newton_iterations = int(max_newton_iterations)
        self.jacobian_mode = jacobian
        self.stats = NewtonStatistics()
        self._set_controller(controller)
        self._set_limits(input_limits or {})
        self.y0m = self.measure @ np.asarray(equilibrium.y, dtype=float)
        self.w = np.concatenate([np.asarray(equilibrium.z, float), self.y0m if self.loop else []])
        self._lu = None
        self._analytic = self._has_analytic_jacobians()

    # -- set-up -----------------------------------------------------------------------------
    def _set_controller(self, controller):
        self.controller = controller
        if controller is None:
            self.nc = 0
            self.measure = np.zeros((0, self.p))
            self.actuate = np.zeros((self.m, 0))
            self.Ac = np.zeros((0, 0))
            self.Bc = np.zeros((0, 0))
            self.Cc = np.zeros((0, 0))
            self.Dc = np.zeros((0, 0))
            self.loop = False
            return
        self.nc = controller.n_states
        self.measure = _selector(self.plant.output_names, controller.input_names,
                                 "controller.input_names")
        self.actuate = _selector(self.plant.input_names, controller.output_names,
                                 "controller.output_names").T
        self.Ac, self.Bc, self.Cc, self.Dc = (np.asarray(controller.A), np.asarray(controller.B),
                                              np.asarray(controller.C), np.asarray(controller.D))
        self.loop = bool(np.any(self.Dc))
        self.pc = controller.n_inputs

    def _set_limits(self, limits):
        self.low = np.full(self.m, -np.inf)
        self.high = np.full(self.m, np.inf)
        for name, (low, high) in dict(limits).items():
            if name not in self.plant.input_names:
                raise ConfigurationError([("", None, "input_limits", f"{name!r} is not an input "
                                           f"of the plant; inputs are {list(self.plant.input_names)}")])
            if not low < high:
                raise ConfigurationError([("", None, f"input_limits.{name}",
                                           f"need low < high, got ({low}, {high})")])
            index = self.plant.input_names.index(name)
            self.low[index], self.high[index] = low, high
        self.limited = bool(np.any(np.isfinite(self.low) | np.isfinite(self.high)))

    def set_plant(self, plant):
        """Switch to another plant with the same signals (an event); forget cached factors."""
        self.plant = plant
        self._lu = None
        self._analytic = self._has_analytic_jacobians()

    def _has_analytic_jacobians(self):
        if self.jacobian_mode != "auto":
            return False
        return self.plant.jacobians(self.equilibrium) is not None

    # -- signals ----------------------------------------------------------------------------
    def split(self, X):
        return X[:self.n], X[self.n:]

    def split_algebraic(self, w):
        return w[:self.k], w[self.k:]

    def inputs(self, xc, measured):
        """Plant inputs as applied, from the controller state and the measured outputs."""
        if self.controller is None:
            return self.u0.copy()
        command = self.Cc @ xc
        if self.loop:
            command = command + self.Dc @ (measured - self.y0m)
        u = self.u0 + self.actuate @ command
        return np.clip(u, self.low, self.high) if self.limited else u

    def _point(self, x, xc, w):
        """(z, u) at a state and a solution ``w`` of the algebraic equations."""
        z, measured = self.split_algebraic(w)
        return z, self.inputs(xc, measured)

    def algebraic_residual(self, w, x, xc):
        z, measured = self.split_algebraic(w)
        u = self.inputs(xc, measured)
        residual = np.asarray(self.plant.g(x, z, u), dtype=float)
        if self.loop:
            output = np.asarray(self.plant.h(x, z, u), dtype=float)
            residual = np.concatenate([residual, measured - self.measure @ output])
        return residual

    # -- Newton for the algebraic variables -------------------------------------------------
    def _algebraic_jacobian(self, w, x, xc):
        """d(residual)/dw at the current point (analytic partials when available)."""
        self.stats.jacobians += 1
        z, measured = self.split_algebraic(w)
        u = self.inputs(xc, measured)
        partials = self.partials(x, z, u, need=("gz", "gu", "hz", "hu") if self.loop else
                                 ("gz",))
        if not self.loop:
            return partials["gz"]
        # u depends on the measured outputs through Dc (zero where a limit is active).
        du_dv = self._active()[:, None] * (self.actuate @ self.Dc)
        top = np.hstack([partials["gz"], partials["gu"] @ du_dv])
        bottom = np.hstack([-self.measure @ partials["hz"],
                            np.eye(self.pc) - self.measure @ partials["hu"] @ du_dv])
        return np.vstack([top, bottom])

    def _active(self):
        """1 for an input not pinned at a limit (at the last evaluated point), else 0."""
        if not self.limited:
            return np.ones(self.m)
        u = getattr(self, "_last_u", self.u0)
        return ((u > self.low) & (u < self.high)).astype(float)

    def solve_algebraic(self, x, xc, guess=None):
        """Solve the algebraic equations for ``w = [z; v]`` by a chord Newton iteration."""
        self.stats.solves += 1
        w = np.array(self.w if guess is None else guess, dtype=float)
        if self.k + (self.pc if self.loop else 0) == 0:
            return w
        previous = np.inf
        for iteration in range(self.max_newton_iterations):
            residual = self.algebraic_residual(w, x, xc)
            norm = float(np.max(np.abs(residual)))
            if not np.isfinite(norm):
                break
            if norm <= self.algebraic_tolerance:
                return w
            if self._lu is None or norm > 0.25 * previous:
                # Slow (or no) contraction: the chord is stale, refresh it here.
                self._factor(w, x, xc)
            step = lu_solve(self._lu, residual)
            w = w - step
            self.stats.iterations += 1
            previous = norm
            if np.max(np.abs(step)) <= 1e-14 * (1.0 + np.max(np.abs(w))):
                return w
        raise AlgebraicSolveError(
            f"Newton's method for the algebraic variables of plant {self.plant.name!r} did not "
            f"converge in {self.max_newton_iterations} iterations (last max|g| = {norm:.3g}); the "
            "trajectory may have left the region where the network equations are solvable "
            "(voltage collapse, loss of synchronism)")

    def _factor(self, w, x, xc):
        jacobian = self._algebraic_jacobian(w, x, xc)
        if not np.all(np.isfinite(jacobian)):
            raise AlgebraicSolveError("the algebraic Jacobian has non-finite entries")
        with np.errstate(all="ignore"):
            self._lu = lu_factor(jacobian, check_finite=False)
        if np.min(np.abs(np.diag(self._lu[0]))) <= 1e-14 * np.max(np.abs(jacobian)):
            raise AlgebraicSolveError("the algebraic Jacobian gz is singular: the DAE is not of "
                                      "index 1 at this point")

    # -- the ODE ----------------------------------------------------------------------------
    def evaluate(self, X):
        """``(Xdot, z, u, y)`` at the extended state ``X``; updates the warm start."""
        x, xc = self.split(X)
        w = self.solve_algebraic(x, xc)
        self.w = w
        z, u = self._point(x, xc, w)
        self._last_u = u
        xdot = np.asarray(self.plant.f(x, z, u), dtype=float)
        y = np.asarray(self.plant.h(x, z, u), dtype=float)
        if self.controller is None:
            return xdot, z, u, y
        xcdot = self.Ac @ xc + self.Bc @ (self.measure @ y - self.y0m)
        return np.concatenate([xdot, xcdot]), z, u, y

    def rhs(self, t, X):
        return self.evaluate(X)[0]

    def state_jacobian(self, t, X):
        """dX'/dX of the closed loop: the plant's ``A = fx - fz gz^-1 gx`` (and B, C, D) at the
        current point, closed with the controller as in :func:`tcscframe.loops.closed_loop`."""
        self.stats.state_jacobians += 1
        x, xc = self.split(X)
        w = self.solve_algebraic(x, xc)
        z, u = self._point(x, xc, w)
        A, B, C, D = self.linearise(x, z, u)
        if self.controller is None:
            return A
        active = self._active()
        plant = LinearModel(A, B * active, C, D * active, state_names=self.plant.state_names,
                            input_names=self.plant.input_names,
                            output_names=self.plant.output_names)
        return closed_loop(plant, self.controller).A

    # -- derivatives ------------------------------------------------------------------------
    def linearise(self, x, z, u):
        """``(A, B, C, D)`` of the plant at ``(x, z, u)`` with ``z`` eliminated."""
        d = self.partials(x, z, u)
        if self.k:
            try:
                lu = lu_factor(d["gz"], check_finite=False)
            except (ValueError, np.linalg.LinAlgError) as exc:
                raise AlgebraicSolveError(f"gz is singular: {exc}") from None
            dz_dx, dz_du = -lu_solve(lu, d["gx"]), -lu_solve(lu, d["gu"])
            return (d["fx"] + d["fz"] @ dz_dx, d["fu"] + d["fz"] @ dz_du,
                    d["hx"] + d["hz"] @ dz_dx, d["hu"] + d["hz"] @ dz_du)
        return d["fx"], d["fu"], d["hx"], d["hu"]

    def partials(self, x, z, u, need=None):
        """Partial derivatives of f, g, h at ``(x, z, u)``: the plant's analytic ones when it has
        them and ``jacobian == "auto"``, else forward differences."""
        if self._analytic:
            y = np.asarray(self.plant.h(x, z, u), dtype=float)
            point = Equilibrium(self.equilibrium.operating_point, x, z, u, y)
            analytic = self.plant.jacobians(point)
            if analytic is not None:
                return {key: np.asarray(value, dtype=float).reshape(self._shape(key))
                        for key, value in analytic.items()}
        return self._finite_difference_partials(x, z, u, need)

    def _shape(self, key):
        sizes = {"f": self.n, "g": self.k, "h": self.p, "x": self.n, "z": self.k, "u": self.m}
        return sizes[key[0]], sizes[key[1]]

    def _finite_difference_partials(self, x, z, u, need=None):
        functions = {"f": self.plant.f, "g": self.plant.g, "h": self.plant.h}
        keys = need or [a + b for a in "fgh" for b in "xzu"]
        wanted = {key[1] for key in keys}
        base = {name: np.asarray(fn(x, z, u), dtype=float) for name, fn in functions.items()
                if any(key[0] == name for key in keys)}
        result = {key: np.zeros(self._shape(key)) for key in keys}
        arguments = {"x": x, "z": z, "u": u}
        for variable in wanted:
            value = arguments[variable]
            for column in range(value.size):
                # Forward differences with the square-root-of-epsilon step (Dennis & Schnabel
                # 1996, sec. 5.4): accurate enough for Newton and the integrator's Jacobian.
                h = 1.5e-8 * max(1.0, abs(value[column]))
                shifted = dict(arguments)
                shifted[variable] = value.copy()
                shifted[variable][column] += h
                for name in base:
                    key = name + variable
                    if key in result:
                        column_value = functions[name](shifted["x"], shifted["z"], shifted["u"])
                        result[key][:, column] = (np.asarray(column_value) - base[name]) / h
        return result
