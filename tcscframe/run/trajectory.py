"""The linear model of a simulated plant on its own trajectory (``operating_point:
trajectory`` in ``simulation.ring_downs``).

After an event that changes the network (a line trip) the simulated system keeps the
mechanical powers and exciter references it had; without governors it does not settle at the
load flow of the new topology but drifts. Its small oscillations about the trajectory obey
the Jacobian of the post-event plant *on* the trajectory, not at that load flow: this module
linearises the plant after the window's last event at the simulated states and inputs
averaged over the start of the window (one period of the band's slowest mode by default, so
that the swing itself averages out), the algebraic variables solved again from them.

Why not the experiment's lineariser: a :class:`tcscframe.interfaces.Lineariser` binds the
plant to its equilibrium's setpoints (:meth:`tcscframe.interfaces.Plant.at`), which for a
plant after an event are the pre-event ones; the partial derivatives are taken here from the
post-event plant itself (its analytic :meth:`~tcscframe.interfaces.Plant.jacobians`, or
central differences of its ``f``, ``g``, ``h`` when it has none) and the algebraic variables
eliminated as every lineariser does (Sauer & Pai 1998, sec. 8.2).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..errors import ModelError
from ..types import Equilibrium, LinearModel, OperatingPoint

_BLOCKS = ("fx", "fz", "fu", "gx", "gz", "gu", "hx", "hz", "hu")


def _central_differences(plant, x, z, u) -> dict:
    """The nine partial-derivative blocks by central differences (step 6e-6 scaled to each
    variable, the central-difference lineariser's default)."""
    functions = {"f": plant.f, "g": plant.g, "h": plant.h}
    point = (x, z, u)
    out = {}
    for position, variable in enumerate("xzu"):
        value = point[position]
        columns = {name: [] for name in functions}
        for k in range(value.size):
            step = 6e-6 * max(1.0, abs(value[k]))
            plus, minus = list(point), list(point)
            plus[position], minus[position] = value.copy(), value.copy()
            plus[position][k] += step
            minus[position][k] -= step
            for name, fn in functions.items():
                # by position: the Plant interface defines f(x, z, u), g and h so, not the
                # names of their parameters
                columns[name].append((np.asarray(fn(*plus), float)
                                      - np.asarray(fn(*minus), float)) / (2 * step))
        for name, fn in functions.items():
            rows = np.asarray(fn(x, z, u), float).size
            out[name + variable] = (np.column_stack(columns[name]) if columns[name]
                                    else np.zeros((rows, 0)))
    return out


def _partials(plant, point: Equilibrium) -> dict:
    analytic = plant.jacobians(point)
    if analytic is None:
        return _central_differences(plant, np.array(point.x), np.array(point.z),
                                    np.array(point.u))
    return {key: np.asarray(analytic[key], float) for key in _BLOCKS}


def _solve_algebraic(plant, x, z, u, operating_point, diagnostics, tolerance=1e-10,
                     iterations=20) -> Equilibrium:
    """Newton on ``g(x, z, u) = 0`` for ``z`` from ``z``; the point with its outputs."""
    for _ in range(iterations + 1):
        residual = np.asarray(plant.g(x, z, u), float)
        point = Equilibrium(operating_point, x, z, u, np.asarray(plant.h(x, z, u), float),
                            diagnostics)
        if residual.size == 0 or np.max(np.abs(residual)) <= tolerance:
            return point
        z = z - np.linalg.solve(_partials(plant, point)["gz"], residual)
    raise ModelError(f"the algebraic equations on the trajectory did not converge in "
                     f"{iterations} Newton iterations (max|g| {np.max(np.abs(residual)):.2e})")


def _after_last_event(bound_plant, events, time: float):
    """The plant the simulator integrates at ``time``: the last event's changes, relative to
    the plant the run started from."""
    before = [event for event in events if event.time <= time]
    return bound_plant.perturbed(before[-1].changes) if before else bound_plant


def averaging_span(ring) -> float:
    """How long from a window's start the trajectory is averaged over, s:
    ``ring.trajectory_average_s``, by default one period of the band's lower edge (the slowest
    mode compared swings once, so its swing averages out).

    Raises
    ------
    ModelError
        Without ``trajectory_average_s`` when the band starts at 0 Hz (no period; the schema
        refuses it at the ring-down's line, this for a specification built without it: the
        window's error, as for a window without a trajectory).
    """
    if ring.trajectory_average_s is not None:
        return float(ring.trajectory_average_s)
    if not ring.band_hz[0] > 0:
        raise ModelError(f"ring-down {ring.label or ring.signal!r}: band_hz "
                         f"{list(ring.band_hz)} starts at 0 Hz, no period to average the "
                         "trajectory over: set trajectory_average_s")
    return 1.0 / ring.band_hz[0]


def trajectory_model(context, spec, ring, sim) -> tuple[LinearModel, np.ndarray, np.ndarray]:
    """The post-event plant linearised on the simulated trajectory at a window's start.

    Parameters
    ----------
    context : the run's context (the experiment and its plant factory)
    spec : SimulationSpec
    ring : RingDownSpec
        ``trajectory_average_s`` (s): the states and inputs are averaged over
        ``[window start, window start + trajectory_average_s]``; default one period of the
        band's lower frequency (:func:`averaging_span`; none at 0 Hz).
    sim : SimulationResult

    Returns
    -------
    model : LinearModel
        Named ``trajectory@<start> s``; inputs, outputs and states the plant's.
    x_mean, xc_mean : ndarray
        The averaged plant and controller states (the model's point).
    """
    experiment = context.experiment
    plant = context.plant(spec.plant_parameters)
    points = {op.name: op for op in experiment.operating_points}
    start_name = spec.operating_point or experiment.operating_points[0].name
    start = OperatingPoint(start_name, points[start_name].parameters)
    equilibrium = plant.equilibrium(start)
    after = _after_last_event(plant.at(equilibrium), sorted(spec.events, key=lambda e: e.time),
                              ring.window_s[0])
    span = averaging_span(ring)
    t = np.asarray(sim.t)
    inside = (t >= ring.window_s[0] - 1e-12) & (t <= ring.window_s[0] + span + 1e-12)
    if not inside.any():
        raise ModelError(f"no simulated sample at the window's start ({ring.window_s[0]} s)")
    x = np.mean(np.asarray(sim.x)[inside], axis=0)
    u = np.mean(np.asarray(sim.u)[inside], axis=0)
    xc = (np.mean(np.asarray(sim.xc)[inside], axis=0) if np.size(sim.xc)
          else np.zeros(0))
    name = f"trajectory@{ring.window_s[0]:g} s"
    point = _solve_algebraic(after, x, np.array(equilibrium.z, float), u,
                             OperatingPoint(name, {}), equilibrium.diagnostics)
    d = _partials(after, point)
    if d["gz"].size:
        lu = sla.lu_factor(d["gz"])
        dz_dx, dz_du = -sla.lu_solve(lu, d["gx"]), -sla.lu_solve(lu, d["gu"])
        A, B = d["fx"] + d["fz"] @ dz_dx, d["fu"] + d["fz"] @ dz_du
        C, D = d["hx"] + d["hz"] @ dz_dx, d["hu"] + d["hz"] @ dz_du
    else:
        A, B, C, D = d["fx"], d["fu"], d["hx"], d["hu"]
    metadata = dict(after.linear_metadata())
    metadata["lineariser"] = "trajectory"
    model = LinearModel(A, B, C, D, state_names=after.state_names,
                        input_names=after.input_names, output_names=after.output_names,
                        name=name, metadata=metadata)
    return model, x, xc


__all__ = ["averaging_span", "trajectory_model"]
