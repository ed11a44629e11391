"""The ``maps`` stage: robustness maps, the minimum damping ratio over a 2-D grid of
operating points (the grid and its YAML are :mod:`tcscframe.config.maps`).

At every point of the grid the plant is brought to its equilibrium and linearised, and the
eigenvalues of the open loop and of the closed loop with each controller give the minimum
damping ratio :math:`\\zeta_{\\min} = \\min_i -\\Re\\lambda_i / |\\lambda_i|` and the frequency
(Hz) of the least-damped mode. This is the classical "damping map" of small-signal stability
studies (Kundur, *Power System Stability and Control*, 1994, sec. 12.8; Rogers, *Power System
Oscillations*, 2000, ch. 6): it shows how far from the design polytope's vertices the
specification still holds, which a certificate on the polytope says nothing about.

The points are cut into chunks and evaluated on the current executor
(:func:`tcscframe.run.executors.current_executor`): in-process, a process pool or Dask, with
the plugins of the run's own registry.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..config.grids import get_dotted
from ..config.maps import MapSpec
from ..types import LinearModel, Specification
from .executors import current_executor
from .state import RunContext

#: The label of the open loop among a map's loops (the others are controller labels).
OPEN_LOOP = "open loop"


@dataclass(frozen=True)
class MapOutcome:
    """One evaluated map. Damping ratios are fractions, frequencies Hz, times s; the grids
    are row-major (first axis = rows); NaN where a point has no equilibrium."""

    name: str
    axes: tuple  #: per axis ``{"name", "set" (dotted paths), "values"}``
    plant_parameters: Mapping[str, Any]
    n_points: int
    executor: str
    workers: int
    wall_time_s: float
    specification_min_damping_ratio: float | None
    #: per loop (:data:`OPEN_LOOP` and each controller label), the grid of minimum damping
    min_damping_ratio: Mapping[str, np.ndarray]
    #: per loop, the grid of the least-damped mode's frequency (Hz)
    least_damped_frequency_hz: Mapping[str, np.ndarray]
    #: per loop, the worst point (``None`` when no point was evaluated)
    worst: Mapping[str, dict | None]
    #: per loop, the share of evaluated points meeting the specification (0-1)
    share_meeting_specification: Mapping[str, float]
    vertices: tuple  #: the experiment's operating points on the map's axes
    failed_points: tuple  #: ``{"name", "error"}`` per point without an equilibrium

    def as_dict(self) -> dict:
        """The JSON-able record of ``result.json``'s ``maps`` entry."""
        return {
            "name": self.name, "axes": [dict(a) for a in self.axes],
            "plant_parameters": dict(self.plant_parameters), "n_points": self.n_points,
            "executor": self.executor, "workers": self.workers,
            "wall_time_s": self.wall_time_s,
            "specification_min_damping_ratio": self.specification_min_damping_ratio,
            "min_damping_ratio": {k: v.tolist() for k, v in self.min_damping_ratio.items()},
            "least_damped_frequency_hz": {k: v.tolist()
                                          for k, v in self.least_damped_frequency_hz.items()},
            "worst": dict(self.worst),
            "share_meeting_specification": dict(self.share_meeting_specification),
            "vertices": [dict(v) for v in self.vertices],
            "failed_points": [dict(f) for f in self.failed_points],
        }


def least_damped(poles: np.ndarray) -> tuple[float, float]:
    """``(minimum damping ratio, frequency in Hz of that mode)`` of a set of poles."""
    from ..types import damping_ratio

    if poles.size == 0:
        return float("nan"), float("nan")
    zeta = damping_ratio(poles)
    k = int(np.argmin(zeta))
    return float(zeta[k]), float(abs(poles[k].imag) / (2 * np.pi))


def pack_model(model) -> dict:
    """A linear model as plain arrays and names, for shipping to other processes (its
    ``metadata`` is a read-only mapping, which pickle refuses, and the eigenvalues of a closed
    loop do not need it)."""
    return {"A": np.asarray(model.A), "B": np.asarray(model.B), "C": np.asarray(model.C),
            "D": np.asarray(model.D), "state_names": tuple(model.state_names),
            "input_names": tuple(model.input_names), "output_names": tuple(model.output_names),
            "name": model.name}


def evaluate_chunk(registry, plant: tuple[str, dict], lineariser: tuple[str, dict],
                   points: list[dict], controllers: dict[str, dict]) -> list[dict]:
    """Linearise ``plant`` at each point and return, per point, ``{label: [zeta_min, f_Hz]}``
    for the open loop and each controller (or ``{"error": message}`` where the equilibrium or
    the linearisation fails). A module-level function so that process pools and Dask can ship
    it by reference; ``registry`` is the run's :class:`~tcscframe.registry.Registry` (it
    pickles: its plugin classes travel by reference), ``controllers`` are :func:`pack_model`
    dicts."""
    from ..errors import TcscframeError
    from ..lti.loops import closed_loop
    from ..types import OperatingPoint

    controllers = {label: LinearModel(**packed) for label, packed in controllers.items()}

    model_plant = registry.create("plant", plant[0], plant[1])
    linear = registry.create("lineariser", lineariser[0], lineariser[1])
    out = []
    for point in points:
        try:
            equilibrium = model_plant.equilibrium(OperatingPoint(point["name"],
                                                                 point["parameters"]))
            model = linear.linearise(model_plant, equilibrium)
        except (TcscframeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            out.append({"error": f"{type(exc).__name__}: {exc}"})
            continue
        entry = {OPEN_LOOP: least_damped(model.poles())}
        for label, controller in controllers.items():
            entry[label] = least_damped(closed_loop(model, controller).poles())
        out.append(entry)
    return out


def _chunks(items: list, count: int) -> list[list]:
    size = max(1, -(-len(items) // max(1, count)))
    return [items[k:k + size] for k in range(0, len(items), size)]


def run_map(context: RunContext, spec: MapSpec, controllers: Mapping[str, LinearModel],
            specification: Specification, executor=None) -> MapOutcome:
    """Evaluate one map of the run's experiment with the plugins of ``context.registry``
    and the run's ``controllers`` by label, on ``executor`` (default: the current one)."""
    executor = executor or current_executor()
    exp = context.experiment
    if spec.controllers is not None:
        controllers = {k: controllers[k] for k in spec.controllers if k in controllers}
    plant = (exp.plant.name, {**exp.plant.parameters, **spec.plant_parameters})
    lineariser = (exp.lineariser.name, dict(exp.lineariser.parameters))
    points = spec.points()
    started = time.perf_counter()
    chunks = _chunks(points, 4 * executor.workers)
    packed = {label: pack_model(model) for label, model in controllers.items()}
    results = executor.map(evaluate_chunk, [(context.registry, plant, lineariser, c, packed)
                                            for c in chunks])
    entries = [entry for chunk in results for entry in chunk]
    wall = time.perf_counter() - started
    shape = spec.shape
    labels = [OPEN_LOOP, *controllers]
    zeta = {label: np.full(shape, np.nan) for label in labels}
    freq = {label: np.full(shape, np.nan) for label in labels}
    failures = []
    for k, (point, entry) in enumerate(zip(points, entries)):
        i, j = divmod(k, shape[1])
        if "error" in entry:
            failures.append({"name": point["name"], "error": entry["error"]})
            continue
        for label in labels:
            zeta[label][i, j], freq[label][i, j] = entry[label]
    names = list(spec.grid)
    axes = [{"name": n, "set": spec.grid[n].paths(n), "values": spec.grid[n].points()}
            for n in names]
    vertices = []
    for op in exp.operating_points:
        coordinates = [get_dotted(op.parameters, spec.grid[n].paths(n)[0], spec.grid[n].unset)
                       for n in names]
        if all(c is not None for c in coordinates):
            vertices.append({"name": op.name, "coordinates": coordinates})
    zeta0 = specification.min_damping_ratio
    return MapOutcome(
        name=spec.name, axes=tuple(axes), plant_parameters=dict(spec.plant_parameters),
        n_points=len(points), executor=executor.name, workers=executor.workers,
        wall_time_s=wall, specification_min_damping_ratio=zeta0, min_damping_ratio=zeta,
        least_damped_frequency_hz=freq,
        worst={k: _worst(zeta[k], freq[k], axes) for k in labels},
        share_meeting_specification={
            k: float(np.mean(np.nan_to_num(zeta[k], nan=-np.inf) >= zeta0)) for k in labels},
        vertices=tuple(vertices), failed_points=tuple(failures))


def _worst(zeta: np.ndarray, freq: np.ndarray, axes) -> dict | None:
    if np.all(np.isnan(zeta)):
        return None
    i, j = np.unravel_index(np.nanargmin(zeta), zeta.shape)
    return {"min_damping_ratio": float(zeta[i, j]), "frequency_hz": float(freq[i, j]),
            axes[0]["name"]: axes[0]["values"][i], axes[1]["name"]: axes[1]["values"][j]}


def run_maps(context: RunContext, controllers: Mapping[str, LinearModel],
             specification: Specification, executor=None) -> dict[str, MapOutcome]:
    """Every map of the run's experiment, by name (the pipeline's ``maps`` stage)."""
    outcomes = {}
    for spec in context.experiment.maps:
        context.progress(f"map {spec.name!r}: {spec.shape[0]} x {spec.shape[1]} operating "
                         "points")
        outcome = outcomes[spec.name] = run_map(context, spec, controllers, specification,
                                                executor)
        context.progress(f"map {spec.name!r}: {outcome.wall_time_s:.1f} s on "
                         f"{outcome.executor}")
    return outcomes


__all__ = ["OPEN_LOOP", "MapOutcome", "least_damped", "pack_model", "evaluate_chunk",
           "run_map", "run_maps"]
