"""A plant DAE with a linear controller in the loop, reduced to an ODE in the states.

The plant is a semi-explicit index-1 DAE ``x' = f(x, z, u)``, ``0 = g(x, z, u)``,
``y = h(x, z, u)``; the controller ``xc' = Ac xc + Bc (ym - ym0)``,
``u = u0 + S (Cc xc + Dc (ym - ym0))`` reads the plant outputs ``ym`` it names and acts on the
plant inputs it names (``S`` selects them; the rest stay at ``u0``). Index 1 means that ``gz``
is invertible along the trajectory, so ``z`` is an implicit function of ``x`` and can be
eliminated: the stiff integrator then sees the ODE ``X' = F(X)`` in ``X = [x; xc]``, and every
evaluation of ``F`` solves ``g = 0`` for ``z`` by Newton's method (the "nested" or "state-space"
approach of Brenan, Campbell & Petzold 1996, ch. 2; power-system simulators call it the
partitioned solution, Kundur 1994, ch. 13).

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

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from tcscframe.errors import ConfigurationError, ModelError
from tcscframe.lti.loops import closed_loop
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
    residuals: int = 0
    jacobians: int = 0
    state_jacobians: int = 0
    unchecked: int = 0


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
    jacobian : {"auto", "analytic", "finite-difference"}
        Source of the partial derivatives: forward differences of ``f, g, h``, or
        the plant's :meth:`Plant.jacobians` called at the current point (an ``Equilibrium``
        carrying the starting equilibrium's diagnostics, which is what plants such as the
        Kundur plant read their setpoints from). Either is only an iteration matrix: for the
        chord Newton of ``z`` and for the integrator's Newton, so an inexact Jacobian slows
        convergence down but cannot change the converged result. ``auto`` takes the analytic
        ones when the plant has them (its ``jacobians`` does not return ``None``).
    """

    def __init__(self, plant, equilibrium: Equilibrium, controller: LinearModel | None,
                 input_limits=None, algebraic_tolerance: float = 1e-9,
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
        self._read_at_rest = self.Bc @ self.y0m if controller is not None else None
        self.w = np.concatenate([np.asarray(equilibrium.z, float), self.y0m if self.loop else []])
        self._inverse = self._predictor = None
        self._recent = {}
        self._contraction, self._solves_since_check = 1.0, 0
        self._w_state = np.concatenate([np.asarray(equilibrium.x, float), np.zeros(self.nc)])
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
        # products formed once: the inputs and the controller's rate run at every evaluation
        self._drive = self.actuate @ self.Cc
        self._feed = self.actuate @ self.Dc
        self._read = self.Bc @ self.measure

    def _set_limits(self, limits):
        self.low = np.full(self.m, -np.inf)
        self.high = np.full(self.m, np.inf)
        for name, (low, high) in dict(limits).items():
            if name not in self.plant.input_names:
                inputs = list(self.plant.input_names)
                raise ConfigurationError([("", None, "input_limits", f"{name!r} is not an input "
                                           f"of the plant; inputs are {inputs}")])
            if not low < high:
                raise ConfigurationError([("", None, f"input_limits.{name}",
                                           f"need low < high, got ({low}, {high})")])
            index = self.plant.input_names.index(name)
            self.low[index], self.high[index] = low, high
        self.limited = bool(np.any(np.isfinite(self.low) | np.isfinite(self.high)))

    def set_plant(self, plant):
        """Switch to another plant with the same signals (an event); forget cached factors."""
        self.plant = plant
        self._inverse = self._predictor = None
        self._recent = {}
        self._analytic = self._has_analytic_jacobians()

    def _has_analytic_jacobians(self):
        if self.jacobian_mode == "finite-difference":
            return False
        available = self.plant.jacobians(self.equilibrium) is not None
        if self.jacobian_mode == "auto":
            return available
        if not available:
            raise ConfigurationError([("", None, "jacobian", f"plant {self.plant.name!r} has "
                                       "no analytic Jacobians; use 'finite-difference'")])
        return True

    # -- signals ----------------------------------------------------------------------------
    def split(self, X):
        return X[:self.n], X[self.n:]

    def split_algebraic(self, w):
        return w[:self.k], w[self.k:]

    def inputs(self, xc, measured):
        """Plant inputs as applied, from the controller state and the measured outputs."""
        if self.controller is None:
            return self.u0.copy()
        u = self.u0 + self._drive @ xc
        if self.loop:
            u += self._feed @ (measured - self.y0m)
        return np.clip(u, self.low, self.high) if self.limited else u

    def point(self, x, xc, w):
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
    def _algebraic_derivatives(self, w, x, xc):
        """d(residual)/dw and d(residual)/dX at the current point (analytic partials when the
        plant has them); dX is used for the first-order predictor of the warm start."""
        self.stats.jacobians += 1
        z, measured = self.split_algebraic(w)
        u = self.inputs(xc, measured)
        d = self.partials(x, z, u, need=("gx", "gz", "gu", "hx", "hz", "hu") if self.loop
                          else ("gx", "gz", "gu"))
        active = self._active(u)[:, None]
        du_dxc = active * (self.actuate @ self.Cc) if self.nc else np.zeros((self.m, 0))
        if not self.loop:
            return d["gz"], np.hstack([d["gx"], d["gu"] @ du_dxc])
        # u depends on the measured outputs through Dc (not where a limit is active).
        du_dv = active * (self.actuate @ self.Dc)
        jacobian = np.block([[d["gz"], d["gu"] @ du_dv],
                             [-self.measure @ d["hz"],
                              np.eye(self.pc) - self.measure @ d["hu"] @ du_dv]])
        by_state = np.block([[d["gx"], d["gu"] @ du_dxc],
                             [-self.measure @ d["hx"], -self.measure @ d["hu"] @ du_dxc]])
        return jacobian, by_state

    def _active(self, u):
        """1 for an input inside its limits, 0 for one pinned at a limit."""
        if not self.limited:
            return np.ones(self.m)
        return ((u > self.low) & (u < self.high)).astype(float)

    def solve_algebraic(self, x, xc, t=None):
        """Solve the algebraic equations for ``w = [z; v]`` from a recent solution, moved by
        the first-order predictor ``dw = -Jw^-1 JX dX``.

        The iteration matrix is an approximate inverse ``H`` of ``Jw`` kept between calls and
        improved by Broyden's rank-one ("good") update after every step (Dennis & Schnabel
        1996, ch. 8), which follows the slow drift of the Jacobian along a trajectory at no
        cost in residual evaluations; it is rebuilt from the partial derivatives only when a
        step contracts the residual by less than ``REFRESH_RATIO``.

        ``t`` (optional, s) chooses the warm start: an implicit integrator's Newton iteration
        evaluates the derivatives again and again at the same stage times, with states that
        differ by its shrinking corrections, so the solution last found at the same time (or
        failing that, the nearest time) is a better start than the latest one, which belongs
        to another stage. On the paper's simulations this saved a fifth of the Newton
        iterations and a sixth of the residual evaluations.
        """
        X = np.concatenate([x, xc]) if self.nc else np.array(x, dtype=float)
        return self._solve(X, x, xc, t, None if self.loop else self.inputs(xc, None))

    def _solve(self, X, x, xc, t, u):
        """Newton from the warm start; ``X`` is a copy the caller does not modify, ``u`` the
        inputs when they do not depend on ``w`` (no algebraic loop), else None."""
        self.stats.solves += 1
        if self.w.size == 0:
            return self.w.copy()
        base_X, base_w, extrapolated = self._warm_start(t)
        try:
            solution = self._newton_from(base_X, base_w, X, x, xc, u, learn=not extrapolated)
        except AlgebraicSolveError:
            if not extrapolated:
                raise
            # a poor extrapolation must not cost a solution the nearest start finds
            base_X, base_w = self._nearest(t)
            solution = self._newton_from(base_X, base_w, X, x, xc, u, learn=True)
        if t is not None:
            recent = self._recent
            recent[t] = (X, solution)
            if len(recent) > self.RECENT:
                del recent[next(iter(recent))]
        return solution

    def _newton_from(self, base_X, base_w, X, x, xc, u, learn):
        moved = X - base_X
        w = base_w + self._predictor @ moved if self._predictor is not None else base_w.copy()
        solution = self._chord_newton(w, x, xc, u)
        if learn:
            # (an extrapolated start carries the extrapolation's error, not the sensitivity)
            self._learn_sensitivity(moved, solution - base_w)
        return solution

    def _warm_start(self, t):
        """``(X, w, extrapolated)`` to start from at time ``t``: the solution found at ``t``,
        else the quadratic through the three nearest times when they are well spread and
        ``t`` is not farther from them than ``EXTRAPOLATE_SPANS`` times their span (the
        stages of the integrator's next step, from those of the last one, as Radau itself
        extrapolates its stages; a sample between stages), else the nearest solution. On the
        paper's simulations the quadratic saved a quarter of the Newton iterations and an
        eighth of the residual evaluations against the nearest solution."""
        recent = self._recent
        if t is None or not recent:
            return self._w_state, self.w, False
        found = recent.get(t)
        if found is not None:
            return found[0], found[1], False
        nodes = sorted(recent, key=lambda known: abs(known - t))[:3]
        if len(nodes) == 3:
            a, b, c = nodes
            span = max(nodes) - min(nodes)
            if (abs(a - t) <= self.EXTRAPOLATE_SPANS * span
                    and min(abs(a - b), abs(a - c), abs(b - c)) >= self.NODE_SPREAD * span):
                weights = ((t - b) * (t - c) / ((a - b) * (a - c)),
                           (t - a) * (t - c) / ((b - a) * (b - c)),
                           (t - a) * (t - b) / ((c - a) * (c - b)))
                (Xa, wa), (Xb, wb), (Xc, wc) = recent[a], recent[b], recent[c]
                return (weights[0] * Xa + weights[1] * Xb + weights[2] * Xc,
                        weights[0] * wa + weights[1] * wb + weights[2] * wc, True)
        return recent[nodes[0]][0], recent[nodes[0]][1], False

    def _nearest(self, t):
        recent = self._recent
        return recent[min(recent, key=lambda known: abs(known - t))]

    def _learn_sensitivity(self, moved, change):
        """Rank-one (Broyden) update of the predictor ``dw/dX`` along the direction the state
        moved, so that the warm start keeps up with the trajectory between refreshes."""
        if self._predictor is None:
            return
        squared = float(moved @ moved)
        # The change in w carries Newton's error (about the tolerance): learning from a tiny
        # move would amplify it by 1/|move| and spoil the predictor.
        if squared > self.LEARN_MIN_MOVE ** 2:
            self._predictor += (change - self._predictor @ moved)[:, None] * (
                moved / squared)[None, :]

    def _residual_at(self, w, x, xc, u):
        """The residual at fixed states; without an algebraic loop the inputs ``u`` do not
        depend on ``w`` and are computed once for the whole Newton iteration."""
        if u is None:
            return self.algebraic_residual(w, x, xc)
        return np.asarray(self.plant.g(x, w, u), dtype=float)

    def _chord_newton(self, w, x, xc, u):
        stats = self.stats
        residual = self._residual_at(w, x, xc, u)
        stats.residuals += 1
        norm = float(np.abs(residual).max())
        self._solves_since_check += 1
        tolerance = self.algebraic_tolerance
        for _ in range(self.max_newton_iterations):
            if not math.isfinite(norm):
                break
            if norm <= tolerance:
                return w
            if self._inverse is None:
                self._factor(w, x, xc)
            step = self._inverse @ residual
            trial = w - step
            stats.iterations += 1
            if (self._contraction * norm <= self.SAFETY * tolerance
                    and self._solves_since_check < self.CHECK_EVERY):
                # The observed contraction rate says this step lands well inside the
                # tolerance: skip the residual evaluation that would only confirm it (the
                # rate is re-measured every CHECK_EVERY solves and after every refresh).
                stats.unchecked += 1
                return trial
            trial_residual = self._residual_at(trial, x, xc, u)
            stats.residuals += 1
            trial_norm = float(np.abs(trial_residual).max())
            rate = trial_norm / norm
            self._contraction = max(rate, 0.5 * self._contraction)
            self._solves_since_check = 0
            if not rate <= self.REFRESH_RATIO:
                # Poor contraction: the iteration matrix is stale, rebuild it at the better
                # of the two points.
                if trial_norm < norm:
                    w, residual, norm = trial, trial_residual, trial_norm
                self._factor(w, x, xc)
                continue
            self._broyden(-step, trial_residual - residual)
            w, residual, norm = trial, trial_residual, trial_norm
        raise AlgebraicSolveError(
            f"Newton's method for the algebraic variables of plant {self.plant.name!r} did not "
            f"converge in {self.max_newton_iterations} iterations (last max|g| = {norm:.3g}); the "
            "trajectory may have left the region where the network equations are solvable "
            "(voltage collapse, loss of synchronism)")

    #: How many recent solutions (by time) are kept as warm starts.
    RECENT = 8
    #: Extrapolate only from times at least this share of their span apart ...
    NODE_SPREAD = 0.1
    #: ... and to a time at most this many spans from the nearest of them.
    EXTRAPOLATE_SPANS = 2.0
    #: Smallest state move (2-norm) the predictor learns from.
    LEARN_MIN_MOVE = 1e-4
    #: A step must shrink max|g| at least this much, else the iteration matrix is rebuilt.
    REFRESH_RATIO = 0.1
    #: A step is accepted unchecked when (observed contraction) x max|g| is below SAFETY x tol.
    SAFETY = 0.1
    #: ... but a residual is evaluated at least once every CHECK_EVERY solves.
    CHECK_EVERY = 8

    def _broyden(self, step, change):
        """Good Broyden update of the inverse: ``H += (s - H y) s^T H / (s^T H y)``."""
        h_change = self._inverse @ change
        denominator = float(step @ h_change)
        if denominator * denominator > 1e-28 * float(step @ step) * float(h_change @ h_change):
            # broadcasting rather than np.outer: this runs thousands of times on small arrays
            self._inverse += (step - h_change)[:, None] * ((step @ self._inverse)
                                                           / denominator)[None, :]

    def _factor(self, w, x, xc):
        """Refresh the chord: an explicit inverse rather than LU factors, because the many
        solves with one small dense matrix are then a single matrix-vector product."""
        jacobian, by_state = self._algebraic_derivatives(w, x, xc)
        if not (np.all(np.isfinite(jacobian)) and np.all(np.isfinite(by_state))):
            raise AlgebraicSolveError("the algebraic Jacobian has non-finite entries")
        if np.linalg.cond(jacobian) > 1e13:
            raise AlgebraicSolveError("the algebraic Jacobian gz is singular: the DAE is not of "
                                      "index 1 at this point")
        self._inverse = np.linalg.inv(jacobian)
        self._predictor = -self._inverse @ by_state
        self._contraction = 1.0  # unknown until measured with the new matrix

    def restart(self, X):
        """Solve the algebraic equations afresh at ``X`` (after an event) and warm-start from
        there."""
        X = np.array(X, dtype=float)
        x, xc = X[:self.n], X[self.n:]
        self.w = self._solve(X, x, xc, None, None if self.loop else self.inputs(xc, None))
        self._w_state = X

    # -- the ODE ----------------------------------------------------------------------------
    def evaluate(self, X, t=None):
        """``(Xdot, z, u, y)`` at the extended state ``X`` (at time ``t``, s, which only keys
        the warm start); updates the warm start. ``y`` is None in the open loop, where
        nothing reads it (the recorder evaluates the outputs on its grid)."""
        X = np.array(X, dtype=float)
        x, xc = X[:self.n], X[self.n:]
        u = None if self.loop else self.inputs(xc, None)
        w = self._solve(X, x, xc, t, u)
        self.w, self._w_state = w, X
        z = w[:self.k]
        if u is None:
            u = self.inputs(xc, w[self.k:])
        xdot = np.asarray(self.plant.f(x, z, u), dtype=float)
        if self.controller is None:
            return xdot, z, u, None
        y = np.asarray(self.plant.h(x, z, u), dtype=float)
        xcdot = self.Ac @ xc + self._read @ y - self._read_at_rest
        return np.concatenate([xdot, xcdot]), z, u, y

    def rhs(self, t, X):
        """``X'`` for the integrator (the outputs are evaluated only to drive a controller)."""
        return self.evaluate(X, t)[0]

    def state_jacobian(self, t, X):
        """dX'/dX of the closed loop: the plant's ``A = fx - fz gz^-1 gx`` (and B, C, D) at the
        current point, closed with the controller as in :func:`tcscframe.lti.loops.closed_loop`."""
        self.stats.state_jacobians += 1
        x, xc = self.split(X)
        w = self.solve_algebraic(x, xc)
        z, u = self.point(x, xc, w)
        A, B, C, D = self.linearise(x, z, u)
        if self.controller is None:
            return A
        active = self._active(u)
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
        """Partial derivatives of f, g, h at ``(x, z, u)``: the plant's analytic ones when
        ``jacobian == "analytic"``, else forward differences."""
        if self._analytic:
            y = np.asarray(self.plant.h(x, z, u), dtype=float)
            point = Equilibrium(self.equilibrium.operating_point, x, z, u, y,
                                self.equilibrium.diagnostics)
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
                # 1996, ch. 5): accurate enough for Newton and the integrator's Jacobian.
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
