"""The ``scipy-dae`` simulator: a plant DAE with a linear controller in the loop, integrated by
one of scipy's stiff solvers, with parameter-change events.

Integration is piecewise between event times. At each event the plant is replaced by
``base_plant.perturbed(changes)`` (changes are relative to the plant the simulation started
with, so an event with empty changes restores it), the algebraic variables are solved again
from the same states (states are continuous, network variables jump) and the integrator is
restarted. Outputs are sampled on a uniform grid (``output_step``) from the integrator's dense
output, which keeps them usable by :mod:`tcscframe.analysis.identification` without resampling.
"""

from __future__ import annotations

import time
import warnings
from typing import Literal, Mapping, Sequence

import numpy as np
from pydantic import Field

from tcscframe.errors import ConfigurationError, ModelError
from tcscframe.interfaces import Simulator, StrictParameters
from tcscframe.types import Equilibrium, Event, LinearModel, SimulationResult

from .dae import AlgebraicSolveError, ClosedLoopDae


class ScipyDaeParameters(StrictParameters):
    """Parameters of the ``scipy-dae`` simulator (YAML ``simulator.parameters``)."""

    method: Literal["Radau", "BDF", "LSODA"] = Field(
        "Radau", description="scipy stiff integrator: Radau IIA order 5 (default), BDF or LSODA")
    rtol: float = Field(1e-6, gt=0, lt=1, description="relative tolerance of the integrator")
    atol: float = Field(1e-8, gt=0, description="absolute tolerance of the integrator")
    max_step: float | None = Field(
        0.05, gt=0, description="largest integrator step (s); bounds how far a trial step can "
                                "wander from the solvable region of the network equations")
    output_step: float = Field(0.01, gt=0, description="sampling step of the result (s)")
    algebraic_tolerance: float = Field(1e-9, gt=0,
                                       description="Newton stops when max|g| is below this")
    max_newton_iterations: int = Field(25, ge=1)
    jacobian: Literal["auto", "analytic", "finite-difference", "solver"] = Field(
        "auto", description="partial derivatives behind the iteration matrices (Newton for "
        "z, the integrator's Jacobian fx - fz gz^-1 gx): the plant's analytic jacobians() at "
        "the current point (analytic; auto when the plant has them), forward differences of "
        "f, g, h (finite-difference, auto otherwise), or, for the integrator only, scipy's "
        "own differences of the reduced ODE (solver)")
    equilibrium_tolerance: float | None = Field(
        1e-6, gt=0, description="largest |f|, |g| and |h - y0| accepted at the start (flat-start "
        "check); null to skip the check")
    input_limits: Mapping[str, tuple[float, float]] = Field(
        default_factory=dict, description="clamp (low, high) on named plant inputs as applied, "
        "after the controller; limits inside the plant (TCSC range, anti-windup) are the "
        "plant's own")
    divergence_limit: float | None = Field(
        1e3, gt=0, description="stop, as a failed integration, when a plant state deviates "
        "from its initial value by more than this (in its own units: rad, pu...): an unstable "
        "loop is reported at once instead of integrated for minutes; null: no check")
    max_wall_time: float | None = Field(
        600.0, gt=0, description="stop, as a failed integration, after this many seconds of "
        "wall time (null: no limit)")
    on_failure: Literal["raise", "truncate"] = Field(
        "raise", description="when the integration fails (Newton diverges, step too small): "
        "raise a ModelError, or return the response up to the failure with "
        "diagnostics.status = 'failed'")


class ScipyDaeSimulator(Simulator):
    """Nonlinear simulation of an index-1 plant DAE with a linear controller in the loop.

    The algebraic variables are eliminated by Newton's method inside every evaluation of the
    state derivatives (:class:`ClosedLoopDae`), and the resulting stiff ODE in the plant and
    controller states is integrated by scipy's Radau IIA (Hairer & Wanner 1996), BDF or LSODA,
    with the closed-loop state Jacobian ``fx - fz gz^-1 gx`` (closed with the controller)
    supplied to the integrator.

    References
    ----------
    E. Hairer and G. Wanner, "Solving Ordinary Differential Equations II: Stiff and
    Differential-Algebraic Problems", 2nd ed., Springer 1996.
    """

    name = "scipy-dae"
    Parameters = ScipyDaeParameters
    summary = ("stiff scipy integrator (Radau/BDF/LSODA) on the DAE with z eliminated by "
               "Newton; controller in the loop; parameter-change events")

    @classmethod
    def estimated_steps(cls, parameters, duration: float) -> int:
        """At least one sample per ``output_step`` and one integrator step per ``max_step``."""
        per_second = max(1.0 / parameters.output_step,
                         1.0 / parameters.max_step if parameters.max_step else 0.0)
        return int(duration * per_second) + 1

    def simulate(self, plant, equilibrium: Equilibrium, controller: LinearModel | None,
                 events: Sequence[Event], duration: float) -> SimulationResult:
        """Integrate from ``equilibrium`` for ``duration`` seconds.

        Parameters
        ----------
        plant : tcscframe.interfaces.Plant
        equilibrium : Equilibrium
            Initial condition; the controller starts at rest (``xc = 0``) and reads deviations
            from ``equilibrium.y``.
        controller : LinearModel or None
            ``None`` for the open loop.
        events : sequence of Event
            Applied at their times with ``plant.perturbed(changes)`` (relative to ``plant``).
            Events at or after ``duration`` are ignored (listed in the diagnostics).
        duration : float
            Seconds.

        Returns
        -------
        SimulationResult
            Sampled every ``output_step``; ``diagnostics`` hold the flat-start residuals,
            integrator and Newton counters, wall time and status.

        Raises
        ------
        ConfigurationError
            Bad duration or events, controller signals not found on the plant.
        ModelError
            The start is not an equilibrium, the plant refuses an event, or (with
            ``on_failure="raise"``) the integration fails.
        """
        options = self.parameters
        duration = _check_duration(duration)
        schedule, ignored = _schedule(events, duration)
        # The plant bound to the equilibrium's setpoints; events are relative to it.
        plant = plant.at(equilibrium)
        plants = _event_plants(plant, schedule)
        dae = ClosedLoopDae(plant, equilibrium, controller, options.input_limits,
                            options.algebraic_tolerance, options.max_newton_iterations,
                            "auto" if options.jacobian == "solver" else options.jacobian)
        started = time.perf_counter()
        flat = _flat_start(plant, equilibrium, options.equilibrium_tolerance)
        count = int(np.floor(duration / options.output_step + 1e-9)) + 1
        recorder = _Recorder(options.output_step * np.arange(count), dae)
        counters = {"nfev": 0, "njev": 0, "nlu": 0, "steps": 0}
        guard = _Guard(np.asarray(equilibrium.x, float), plant.state_names,
                       options.divergence_limit, options.max_wall_time)
        status, message = "completed", ""
        try:
            self._run_segments(dae, equilibrium, schedule, plants, duration, recorder, counters,
                               guard)
        except (AlgebraicSolveError, _IntegrationFailure) as exc:
            status = "failed"
            message = f"integration failed at t = {recorder.t_reached:.4g} s: {exc}"
            if options.on_failure == "raise":
                raise ModelError(message) from None
            warnings.warn(message, RuntimeWarning, stacklevel=2)
        diagnostics = {
            "status": status, "message": message, "method": options.method,
            "rtol": options.rtol, "atol": options.atol,
            "wall_time_s": time.perf_counter() - started, "flat_start_residual": flat,
            "events_applied": [{"time": e.time, "label": e.label} for e in schedule],
            "events_ignored": [{"time": e.time, "label": e.label} for e in ignored],
            "newton_solves": dae.stats.solves, "newton_iterations": dae.stats.iterations,
            "newton_unchecked_steps": dae.stats.unchecked,
            "algebraic_residuals": dae.stats.residuals,
            "algebraic_jacobians": dae.stats.jacobians,
            "state_jacobians": dae.stats.state_jacobians, **counters,
        }
        return recorder.result(plant, schedule, diagnostics)

    def _run_segments(self, dae, equilibrium, schedule, plants, duration, recorder, counters,
                      guard):
        """Integrate between consecutive event times; at each event switch the plant, solve
        the algebraic variables again from the same states and restart the integrator."""
        X = np.concatenate([np.asarray(equilibrium.x, float), np.zeros(dae.nc)])
        boundaries = [event.time for event in schedule] + [duration]
        segment_start = 0.0
        for index, segment_end in enumerate(boundaries):
            if index > 0:  # the event schedule[index - 1] happens at segment_start
                dae.set_plant(plants[index - 1])
                dae.restart(X)
            if segment_end > segment_start:
                X = self._integrate(dae, X, segment_start, segment_end, recorder, counters,
                                    guard, last=index == len(boundaries) - 1)
            segment_start = segment_end

    def _integrate(self, dae, X, t_start, t_end, recorder, counters, guard, last):
        """One segment with the step-by-step solver interface (rather than ``solve_ivp``), so
        that the response up to a failure is kept. Returns the state at ``t_end``."""
        options = self.parameters
        kwargs = dict(rtol=options.rtol, atol=options.atol,
                      max_step=np.inf if options.max_step is None else options.max_step)
        if options.jacobian != "solver":
            kwargs["jac"] = dae.state_jacobian
        # imported here, not when plugins are discovered (start-up of every command); the
        # method is one of the class names of scipy.integrate (the Literal of the parameters)
        import scipy.integrate

        solver = getattr(scipy.integrate, options.method)(dae.rhs, t_start, X, t_end, **kwargs)
        recorder.sample_point(t_start, X)
        try:
            while solver.status == "running":
                t_old = solver.t
                message = solver.step()
                counters["steps"] += 1
                if solver.status == "failed":
                    raise _IntegrationFailure(message or "step size became too small")
                recorder.sample_interval(solver, t_old, solver.t, t_end, last)
                guard.check(dae.split(solver.y)[0])
        finally:
            for key in ("nfev", "njev", "nlu"):
                counters[key] += getattr(solver, key)
        return np.array(solver.y)


class _IntegrationFailure(RuntimeError):
    pass


class _Guard:
    """Stops an integration that diverges or runs too long (raises _IntegrationFailure)."""

    def __init__(self, x0, names, divergence_limit, max_wall_time):
        self.x0, self.names = x0, names
        self.divergence_limit, self.max_wall_time = divergence_limit, max_wall_time
        self.started = time.perf_counter()

    def check(self, x):
        if self.divergence_limit is not None:
            deviation = np.abs(x - self.x0)
            worst = int(np.argmax(deviation))
            if not np.isfinite(deviation[worst]) or deviation[worst] > self.divergence_limit:
                raise _IntegrationFailure(
                    f"state {self.names[worst]} deviates by {deviation[worst]:.3g} from its "
                    f"initial value (divergence_limit {self.divergence_limit:g}): the loop is "
                    "unstable or has lost synchronism")
        if self.max_wall_time is not None and \
                time.perf_counter() - self.started > self.max_wall_time:
            raise _IntegrationFailure(f"wall time exceeded max_wall_time = "
                                      f"{self.max_wall_time:g} s")


# --------------------------------------------------------------------------------------------
# Checks and schedule
# --------------------------------------------------------------------------------------------
def _check_duration(duration):
    try:
        duration = float(duration)
    except (TypeError, ValueError):
        raise ConfigurationError([("", None, "duration", f"must be a number, got "
                                                         f"{duration!r}")]) from None
    if not np.isfinite(duration) or duration <= 0:
        raise ConfigurationError([("", None, "duration", f"must be positive (s), got "
                                                         f"{duration}")])
    return duration


def _schedule(events, duration):
    """Events sorted by time (stable), those inside ``[0, duration)`` and those beyond."""
    events = list(events or ())
    for event in events:
        if not isinstance(event, Event):
            raise ConfigurationError([("", None, "events", f"expected tcscframe.types.Event, "
                                                           f"got {type(event).__name__}")])
        if not np.isfinite(event.time) or event.time < 0:
            raise ConfigurationError([("", None, "events", f"event {event.label!r} has time "
                                       f"{event.time}; times are seconds from the start, >= 0")])
    events.sort(key=lambda event: event.time)
    for first, second in zip(events, events[1:]):
        if abs(second.time - first.time) <= 1e-12 * max(1.0, duration):
            raise ConfigurationError([("", None, "events", f"two events at t = {first.time} s "
                                       "(each event's changes replace the previous ones, "
                                       "relative to the base plant): merge them into one")])
    inside = [event for event in events if event.time < duration]
    return inside, [event for event in events if event.time >= duration]


def _event_plants(plant, schedule):
    """Build every perturbed plant before integrating, so a refused event fails at once."""
    plants = []
    for event in schedule:
        try:
            plants.append(plant.perturbed(dict(event.changes)) if event.changes else plant)
        except NotImplementedError as exc:
            raise ModelError(f"event at t = {event.time} s: {exc}") from None
        except (ModelError, KeyError, TypeError, ValueError) as exc:
            raise ModelError(f"event at t = {event.time} s: plant {plant.name!r} rejected "
                             f"changes {dict(event.changes)!r}: {exc}") from None
        if (plants[-1].state_names, plants[-1].algebraic_names, plants[-1].input_names,
                plants[-1].output_names) != (plant.state_names, plant.algebraic_names,
                                             plant.input_names, plant.output_names):
            raise ModelError(f"event at t = {event.time} s changed the plant's signals")
    return plants


def _flat_start(plant, equilibrium, tolerance):
    """Residuals of ``f``, ``g`` and ``h - y0`` at the initial point (the flat-start check)."""
    x, z, u = (np.asarray(v, float) for v in (equilibrium.x, equilibrium.z, equilibrium.u))
    residual = {
        "f": float(np.max(np.abs(plant.f(x, z, u)), initial=0.0)),
        "g": float(np.max(np.abs(plant.g(x, z, u)), initial=0.0)),
        "h": float(np.max(np.abs(np.asarray(plant.h(x, z, u)) - equilibrium.y), initial=0.0)),
    }
    if tolerance is not None and max(residual.values()) > tolerance:
        raise ModelError(f"the initial point is not an equilibrium of plant {plant.name!r}: "
                         f"max|f| = {residual['f']:.3g}, max|g| = {residual['g']:.3g}, "
                         f"max|h - y0| = {residual['h']:.3g} (tolerance {tolerance:g}); a "
                         "simulation from it would not start flat")
    return residual


# --------------------------------------------------------------------------------------------
# Output sampling
# --------------------------------------------------------------------------------------------
class _Recorder:
    """Fills the uniform output grid from each step's dense output; a grid point on an event
    time takes the value just after the event."""

    def __init__(self, grid, dae):
        self.grid = grid
        self.dae = dae
        self.next = 0
        self.t_reached = 0.0
        size = grid.size
        self.X = np.full((size, dae.n + dae.nc), np.nan)
        self.u = np.full((size, dae.m), np.nan)
        self.y = np.full((size, dae.p), np.nan)

    def _store(self, index, X):
        t = float(self.grid[index])
        x, xc = self.dae.split(X)
        w = self.dae.solve_algebraic(x, xc, t)
        z, u = self.dae.point(x, xc, w)
        self.X[index] = X
        self.u[index] = u
        self.y[index] = self.dae.plant.h(x, z, u)
        self.t_reached = t

    def _tolerance(self):
        return 1e-9 * max(1.0, float(self.grid[-1]))

    def sample_point(self, t, X):
        while self.next < self.grid.size and abs(self.grid[self.next] - t) <= self._tolerance():
            self._store(self.next, X)
            self.next += 1

    def sample_interval(self, solver, t_old, t_new, t_end, last):
        """Store the grid points the step ``(t_old, t_new]`` covers, from the step's dense
        output (built only for a step that covers grid points, evaluated once for all)."""
        eps = self._tolerance()
        stop = t_new + eps if (last or t_new < t_end - eps) else t_end - eps
        end = int(np.searchsorted(self.grid, stop, side="right"))
        if end > self.next:
            times = np.clip(self.grid[self.next:end], t_old, t_new)
            states = solver.dense_output()(times)
            for offset, index in enumerate(range(self.next, end)):
                self._store(index, states[:, offset])
            self.next = end
        self.t_reached = max(self.t_reached, float(t_new))

    def result(self, plant, schedule, diagnostics):
        filled = self.next
        n = self.dae.n
        return SimulationResult(
            t=self.grid[:filled], x=self.X[:filled, :n], y=self.y[:filled], u=self.u[:filled],
            xc=self.X[:filled, n:], state_names=tuple(plant.state_names),
            output_names=tuple(plant.output_names), input_names=tuple(plant.input_names),
            events=tuple(schedule), diagnostics=diagnostics)
