"""Robustness maps: the minimum damping ratio over a 2-D grid of operating points.

At every point of the grid the plant is brought to its equilibrium and linearised, and the
eigenvalues of the open loop and of the closed loop with each controller give the minimum
damping ratio :math:`\\zeta_{\\min} = \\min_i -\\Re\\lambda_i / |\\lambda_i|` and the frequency
(Hz) of the least-damped mode. This is the classical "damping map" of small-signal stability
studies (Kundur, *Power System Stability and Control*, 1994, sec. 12.8; Rogers, *Power System
Oscillations*, 2000, ch. 6): it shows how far from the design polytope's vertices the
specification still holds, which a certificate on the polytope says nothing about.

YAML (an experiment's ``maps:`` list)::

    maps:
      - name: loads
        grid:                                   # exactly two axes (tcscframe.study.grids)
          L7: {set: [loads.L7.p, loads.L7.q], from: 0.85, to: 1.15, num: 21, unset: 1.0}
          L9: {set: [loads.L9.p, loads.L9.q], from: 0.85, to: 1.15, num: 21, unset: 1.0}
        plant_parameters: {variant: full}       # overrides for the map's model
        controllers: [full, reduced]            # default: every controller of the run

The points are cut into chunks and evaluated on the current executor
(:func:`tcscframe.study.executors.current_executor`): in-process, a process pool or Dask.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from pydantic import Field, field_validator

from tcscframe.interfaces import StrictParameters

from .grids import GridAxis, get_dotted, grid_points

OPEN_LOOP = "open loop"


class MapSpec(StrictParameters):
    """One robustness map of an experiment."""

    name: str
    grid: dict[str, GridAxis]
    parameters: dict[str, Any] = Field(default_factory=dict,
                                       description="operating-point parameters shared by the grid")
    plant_parameters: dict[str, Any] = Field(default_factory=dict,
                                             description="overrides of the plant's parameters")
    controllers: list[str] | None = Field(None, description="labels (full, reduced, "
                                          "reduced:NAME); default every controller of the run")

    @field_validator("grid")
    @classmethod
    def _two_axes(cls, grid):
        if len(grid) != 2:
            raise ValueError(f"a map has exactly two axes (got {len(grid)})")
        return grid

    def points(self) -> list[dict]:
        return grid_points(self.grid, None, self.parameters)

    def first_point(self) -> dict:
        """The grid's first point, without expanding the grid (a map of 10^6 points would
        take seconds and a gigabyte to expand only for its first point to be checked)."""
        first = {name: axis.model_copy(update={"values": [axis.points()[0]], "start": None,
                                               "stop": None, "num": None})
                 for name, axis in self.grid.items()}
        return grid_points(first, None, self.parameters)[0]

    @property
    def shape(self) -> tuple[int, int]:
        a, b = self.grid.values()
        return len(a.points()), len(b.points())


def least_damped(poles: np.ndarray) -> tuple[float, float]:
    """``(minimum damping ratio, frequency in Hz of that mode)`` of a set of poles."""
    from tcscframe.types import damping_ratio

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
    from tcscframe.errors import TcscframeError
    from tcscframe.lti.loops import closed_loop
    from tcscframe.types import LinearModel, OperatingPoint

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


def run_map(pipeline, spec: MapSpec, executor=None) -> dict:
    """Evaluate one map of ``pipeline``'s experiment with the plugins of its registry; return
    its JSON-able record."""
    from .executors import current_executor

    executor = executor or current_executor()
    exp = pipeline.experiment
    controllers = pipeline.controllers()
    if spec.controllers is not None:
        controllers = {k: controllers[k] for k in spec.controllers if k in controllers}
    plant = (exp.plant.name, {**exp.plant.parameters, **spec.plant_parameters})
    lineariser = (exp.lineariser.name, dict(exp.lineariser.parameters))
    points = spec.points()
    started = time.perf_counter()
    chunks = _chunks(points, 4 * executor.workers)
    packed = {label: pack_model(model) for label, model in controllers.items()}
    results = executor.map(evaluate_chunk, [(pipeline.registry, plant, lineariser, c, packed)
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
    zeta0 = pipeline.specification().min_damping_ratio
    return {
        "name": spec.name, "axes": axes, "plant_parameters": dict(spec.plant_parameters),
        "n_points": len(points), "executor": executor.name, "workers": executor.workers,
        "wall_time_s": wall, "specification_min_damping_ratio": zeta0,
        "min_damping_ratio": {k: v.tolist() for k, v in zeta.items()},
        "least_damped_frequency_hz": {k: v.tolist() for k, v in freq.items()},
        "worst": {k: _worst(zeta[k], freq[k], axes) for k in labels},
        "share_meeting_specification": {
            k: float(np.mean(np.nan_to_num(zeta[k], nan=-np.inf) >= zeta0)) for k in labels},
        "vertices": vertices, "failed_points": failures,
    }


def _worst(zeta: np.ndarray, freq: np.ndarray, axes) -> dict | None:
    if np.all(np.isnan(zeta)):
        return None
    i, j = np.unravel_index(np.nanargmin(zeta), zeta.shape)
    return {"min_damping_ratio": float(zeta[i, j]), "frequency_hz": float(freq[i, j]),
            axes[0]["name"]: axes[0]["values"][i], axes[1]["name"]: axes[1]["values"][j]}


def map_figure(record: dict, path) -> None:
    """:func:`tcscframe.report.plots.plot_damping_map` of one map's record, saved at
    ``path``."""
    from ..report.figures import save
    from ..report.plots import plot_damping_map

    save(plot_damping_map(record), path, dpi=110)


def map_point_issues(experiment, op_model, file, lines) -> list[tuple]:
    """Phase-two check of the maps' grids: one generated point's parameters against the
    plant's ``OperatingPointParameters`` (all points share the keys, only values differ)."""
    from pydantic import ValidationError

    from tcscframe.yamlio import line_of

    issues = []
    for index, spec in enumerate(experiment.maps):
        where = ("maps", index, "grid")
        try:
            op_model.model_validate(spec.first_point()["parameters"])
        except ValidationError as exc:
            for error in exc.errors():
                issues.append((file, line_of(lines, where), ".".join(map(str, where)),
                               f"{'.'.join(map(str, error['loc']))}: {error['msg']}"))
        except ValueError as exc:
            issues.append((file, line_of(lines, where), ".".join(map(str, where)), str(exc)))
        if spec.controllers is not None:
            allowed = {"full", "reduced"} | {f"reduced:{n}" for n in (
                experiment.reduction.compare if experiment.reduction else [])}
            for k, label in enumerate(spec.controllers):
                if label not in allowed:
                    issues.append((file, line_of(lines, ("maps", index, "controllers", k)),
                                   f"maps.{index}.controllers.{k}",
                                   f"unknown controller {label!r}; one of {sorted(allowed)}"))
    if experiment.maps and experiment.plant is None:
        issues.append((file, line_of(lines, ("maps",)), "maps", "'maps' needs a 'plant'"))
    return issues


def run_maps(pipeline) -> dict:
    """Every map of the pipeline's experiment, by name (the pipeline's ``maps`` stage)."""
    records = {}
    for spec in pipeline.experiment.maps:
        pipeline.progress(f"map {spec.name!r}: {spec.shape[0]} x {spec.shape[1]} operating "
                          "points")
        records[spec.name] = run_map(pipeline, spec)
        pipeline.progress(f"map {spec.name!r}: {records[spec.name]['wall_time_s']:.1f} s on "
                          f"{records[spec.name]['executor']}")
    return records


def map_report(report, result: dict, figures: dict) -> None:
    """The maps' section of an experiment's report."""
    from tcscframe.report.document import fmt

    report.heading("Robustness maps")
    for name, record in result["maps"].items():
        axes = record["axes"]
        report.paragraph(
            f"Map {name!r}: {record['n_points']} operating points, {axes[0]['name']} "
            f"({', '.join(axes[0]['set'])}) from {fmt(axes[0]['values'][0])} to "
            f"{fmt(axes[0]['values'][-1])} by {axes[1]['name']} ({', '.join(axes[1]['set'])}) "
            f"from {fmt(axes[1]['values'][0])} to {fmt(axes[1]['values'][-1])}; "
            f"{record['wall_time_s']:.1f} s on {record['executor']} ({record['workers']} "
            f"workers); {len(record['failed_points'])} points without an equilibrium.")
        rows = []
        for label, worst in record["worst"].items():
            if worst is None:
                continue
            rows.append([label, f"{100 * worst['min_damping_ratio']:.2f}",
                         fmt(worst["frequency_hz"], 3), fmt(worst[axes[0]["name"]], 3),
                         fmt(worst[axes[1]["name"]], 3),
                         f"{100 * record['share_meeting_specification'][label]:.1f}"])
        report.table(["loop", "worst damping (%)", "its frequency (Hz)", f"at {axes[0]['name']}",
                      f"at {axes[1]['name']}", "share of the map meeting the spec (%)"], rows)
        if f"map_{name}" in figures:
            report.figure(figures[f"map_{name}"], f"Minimum damping ratio over map {name!r}")
